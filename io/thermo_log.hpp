#pragma once
// DIR/thermo.csv: a header row (Simulation::thermo_columns()) then one row per thermo step.
// Numbers round-trip: doubles in their shortest exact form (<= 17 significant digits),
// integral values as integers.
//
// Life cycle: rows go to DIR/thermo.csv.tmp (flushed after every row, so `tail -f` works);
// finish() renames it to DIR/thermo.csv. The driver calls finish() after a complete run and
// also after a NumericalError (the rows before the failure are kept; see docs/scenes.md).
// Any other failure leaves only thermo.csv.tmp, never a half-written thermo.csv.
//
// Under MPI the thermo values are already totals over ranks; rank 0 writes the file and the
// other ranks make their log with write_file = false: it checks and keeps the rows (last_row,
// rows) and touches no file.
#include <fstream>
#include <string>
#include <vector>

#include "core/stage.hpp"

namespace kdem {

class ThermoLog {
 public:
  ThermoLog(const std::string& dir, std::vector<std::string> columns, bool write_file = true);
  ~ThermoLog();
  ThermoLog(const ThermoLog&) = delete;
  ThermoLog& operator=(const ThermoLog&) = delete;

  // Append a row; its names must equal the header's (same order). Throws std::logic_error
  // otherwise (a programming error, not input).
  void write(const ThermoValues& row);
  // Close and rename to thermo.csv.
  void finish();
  // Close and delete the temporary file (the run never started).
  void abandon();

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  const ThermoValues& last_row() const { return last_; }
  long rows() const { return rows_; }

  // One CSV field for a value: integral values (|v| < 2^53) as integers, others round-trip.
  static std::string format_value(double v);

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::ofstream out_;
  ThermoValues last_;
  long rows_ = 0;
  bool open_ = false;
  bool write_file_ = true;
};

}  // namespace kdem
