#pragma once
// The physics on the progress line: a few thermo columns, taken from the latest thermo row
// (docs/scenes.md "[output]" progress_columns). A servo wall's `NAME_stress` (stress servo on
// the wall's own face area) and `NAME_force` (any servo) are shown against their targets:
// "zhi_stress 9.8e+05/1e+06".
//
// Default (no progress_columns key): kinetic_energy, contacts, max_overlap_ratio, then
// `NAME_stress` (or `NAME_force`) of every wall that is servo-controlled at that row, else
// mean_wall_stress in scenes with walls; the sample's mean_stress and deviator_stress (p, q)
// where both are thermo columns, else mean_stress with a membrane; bonds_broken with bonds.
//
// Rows are computed collectively on every rank at the same steps; capture() only reads the row
// and the walls' replicated state, so rank 0 may call it alone.
#include <string>
#include <vector>

#include "core/stage.hpp"
#include "io/scene.hpp"

namespace kdem {

class WallStageBase;

class ProgressColumns {
 public:
  ProgressColumns() = default;
  // Checks output.progress_columns against the thermo columns: InputError
  // "<file:line:col>: output.progress_columns[k]: unknown thermo column "x"; columns: ..." (exit 2).
  ProgressColumns(const OutputSettings& out, const std::vector<std::string>& thermo_columns,
                  const WallStageBase* walls);

  // The text of the latest row ("kinetic_energy 0.012  contacts 5230 ..."); "" when none.
  void capture(const ThermoValues& row);
  const std::string& text() const { return text_; }
  // The columns shown (the scene's list, or the default list at the last capture).
  const std::vector<std::string>& shown() const { return shown_; }

 private:
  std::vector<std::string> default_columns() const;
  std::string target_of(const std::string& column) const;  // "/1e+06" or ""

  std::vector<std::string> explicit_;  // the scene's list
  bool given_ = false;
  std::vector<std::string> columns_;  // every thermo column
  const WallStageBase* walls_ = nullptr;
  std::vector<std::string> shown_;
  std::string text_;
};

}  // namespace kdem
