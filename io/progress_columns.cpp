#include "io/progress_columns.hpp"

#include <algorithm>
#include <cstdio>

#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

ProgressColumns::ProgressColumns(const OutputSettings& out, const std::vector<std::string>& thermo_columns,
                                 const WallStageBase* walls)
    : explicit_(out.progress_columns), given_(out.progress_columns_given), columns_(thermo_columns), walls_(walls) {
  for (std::size_t k = 0; k < explicit_.size(); ++k) {
    if (has(columns_, explicit_[k])) continue;
    std::string list;
    for (const auto& c : columns_) list += (list.empty() ? "" : ", ") + c;
    const std::string at = k < out.progress_columns_where.size() ? out.progress_columns_where[k] + ": " : "";
    throw InputError(at + "output.progress_columns[" + std::to_string(k) + "]: unknown thermo column \"" +
                     explicit_[k] + "\"; columns: " + list);
  }
}

std::vector<std::string> ProgressColumns::default_columns() const {
  std::vector<std::string> cols;
  for (const char* c : {"kinetic_energy", "contacts", "max_overlap_ratio"})
    if (has(columns_, c)) cols.push_back(c);
  if (walls_ && walls_->wall_count() > 0) {
    bool servo = false;
    for (int k = 0; k < walls_->wall_count(); ++k) {
      const WallSpec& w = walls_->spec(k);
      if (w.motion.mode != WallMode::servo) continue;
      servo = true;
      const bool by_stress = !w.motion.servo.stress.empty() && w.motion.servo.area.empty();
      cols.push_back(w.name + (by_stress ? "_stress" : "_force"));
    }
    if (!servo && has(columns_, "mean_wall_stress")) cols.push_back("mean_wall_stress");
  }
  // The sample's p and q where the scene has both, else a membrane's mean stress.
  if (has(columns_, "mean_stress") && has(columns_, "deviator_stress")) {
    cols.push_back("mean_stress");
    cols.push_back("deviator_stress");
  } else if (has(columns_, "membrane_faces") && has(columns_, "mean_stress")) {
    cols.push_back("mean_stress");
  }
  if (has(columns_, "bonds_broken")) cols.push_back("bonds_broken");
  return cols;
}

std::string ProgressColumns::target_of(const std::string& column) const {
  if (!walls_) return "";
  for (int k = 0; k < walls_->wall_count(); ++k) {
    const WallSpec& w = walls_->spec(k);
    if (w.motion.mode != WallMode::servo) continue;
    if (column == w.name + "_force") return "/" + format_short(walls_->target(k));
    // The servo's target stress is target force / area; with an `area` expression that area is
    // not the face area the NAME_stress column divides by, so only NAME_force is comparable.
    if (column == w.name + "_stress" && !w.motion.servo.stress.empty() && w.motion.servo.area.empty()) {
      const double a = walls_->face_area(k);
      return a > 0 ? "/" + format_short(walls_->target(k) / a) : "";
    }
  }
  return "";
}

void ProgressColumns::capture(const ThermoValues& row) {
  shown_ = given_ ? explicit_ : default_columns();
  text_.clear();
  for (const std::string& c : shown_) {
    const auto it = std::find_if(row.begin(), row.end(), [&](const auto& kv) { return kv.first == c; });
    if (it == row.end()) continue;
    text_ += (text_.empty() ? "" : "  ") + c + " " + format_short(it->second) + target_of(c);
  }
}

}  // namespace kdem
