#pragma once
// DIR/thermo.csv: a header row (Simulation::thermo_columns()) then one row per thermo step.
// Numbers round-trip: doubles in their shortest exact form (<= 17 significant digits),
// integral values as integers.
//
// Life cycle: rows go to DIR/thermo.csv.tmp (flushed after every row, so `tail -f` works);
// finish() renames it to DIR/thermo.csv. The driver calls finish() after a complete run and
// also after a NumericalError (the rows before the failure are kept; see docs/scenes.md).
// Any other failure leaves only thermo.csv.tmp, never a half-written thermo.csv. A row that
// cannot be written whole (disk full, file size limit) is cut off: the file always ends with
// the last complete row.
//
// A restart into the folder of the run it continues keeps that run's rows before the restart
// step (earlier_rows + keep_rows), so the folder ends as one uninterrupted run leaves it.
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
  // `file`: the file's name in dir (DIR/signals.csv is written the same way, io/signals).
  ThermoLog(const std::string& dir, std::vector<std::string> columns, bool write_file = true,
            const std::string& file = "thermo.csv");
  ~ThermoLog();
  ThermoLog(const ThermoLog&) = delete;
  ThermoLog& operator=(const ThermoLog&) = delete;

  // Append a row; its names must equal the header's (same order). Throws std::logic_error
  // otherwise (a programming error, not input).
  void write(const ThermoValues& row);
  // Append rows kept from an earlier file (CSV lines, no newline), before any write().
  void keep_rows(const std::vector<std::string>& lines);
  // Close and rename to thermo.csv.
  void finish();
  // Close and delete the temporary file (the run never started).
  void abandon();

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  const ThermoValues& last_row() const { return last_; }
  long rows() const { return rows_; }

  // The data rows of DIR/FILE.tmp (a killed run), else of DIR/FILE (FILE: thermo.csv), whose step
  // column is below `step`, into `rows`; has_step: whether it also holds a row of `step`.
  // False (nothing kept) when neither file exists or its header is not exactly `columns`.
  static bool earlier_rows(const std::string& dir, const std::vector<std::string>& columns, long step,
                           std::vector<std::string>& rows, bool& has_step, const std::string& file = "thermo.csv");

  // One CSV field for a value: integral values (|v| < 2^53) as integers, others round-trip.
  static std::string format_value(double v);

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::ofstream out_;
  ThermoValues last_;
  void append(const std::string& text);
  [[noreturn]] void fail_write();
  long rows_ = 0;
  std::streamoff complete_bytes_ = 0;  // bytes of the file up to its last complete row
  bool open_ = false;
  bool write_file_ = true;
  bool write_file_failed_ = false;  // a row could not be written: no more rows go to the file
};

}  // namespace kdem
