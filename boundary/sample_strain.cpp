#include "boundary/sample_strain.hpp"

#include <cmath>

#include "boundary/membrane_stage.hpp"
#include "boundary/wall_stage.hpp"

namespace kdem {

int choose_axial_axis(int given, const std::vector<int>& translating_wall_axes) {
  if (given >= 0) return given;
  return translating_wall_axes.empty() ? 2 : translating_wall_axes.front();
}

std::vector<std::string> SampleStrain::column_names() {
  std::vector<std::string> c;
  for (const char* a : {"x", "y", "z"}) c.push_back(std::string("sample_length_") + a);
  for (const char* pre : {"", "phase_"})
    for (const char* kind : {"strain_", "log_strain_"}) {
      for (const char* a : {"x", "y", "z", "volumetric"}) c.push_back(std::string(pre) + kind + a);
    }
  for (const char* a : {"axial_strain", "axial_log_strain", "phase_axial_strain", "phase_axial_log_strain"})
    c.push_back(a);
  return c;
}

std::array<double, 3> SampleStrain::extents(const Simulation& sim) {
  const auto& d = sim.domain().settings();
  std::array<double, 3> l{};
  for (int a = 0; a < 3; ++a) l[a] = d.hi[a] - d.lo[a];
  if (const auto* w = sim.find_stage<WallStageBase>())
    for (int a = 0; a < 3; ++a) {
      int lo = -1, hi = -1;
      for (int k = 0; k < w->wall_count(); ++k) {
        if (w->spec(k).axis != a) continue;
        if (w->spec(k).side == WallSide::lo && lo < 0) lo = k;
        if (w->spec(k).side == WallSide::hi && hi < 0) hi = k;
      }
      if (lo >= 0 && hi >= 0) l[a] = w->position(hi) - w->position(lo);
    }
  if (const auto* m = sim.find_stage<MembraneStage>())
    for (int a = 0; a < 3; ++a)
      if (m->holds_axis(a)) l[a] = m->grain_extent(a);
  return l;
}

void SampleStrain::take_references(const Simulation& sim) {
  l0_ = lp_ = extents(sim);
  have_ = true;
}

void SampleStrain::start_phase(const Simulation& sim, bool reset_reference) {
  if (!have_) take_references(sim);
  lp_ = extents(sim);
  if (reset_reference) l0_ = lp_;
}

void SampleStrain::save_references(StateWriter& w) const {
  if (!have_) return;  // not taken yet (no row so far): the restarted run takes them at its first row
  w.write("strain_reference", std::vector<double>(l0_.begin(), l0_.end()));
  w.write("strain_phase_reference", std::vector<double>(lp_.begin(), lp_.end()));
}

void SampleStrain::load_references(StateReader& r) {
  if (!r.has("strain_reference") || !r.has("strain_phase_reference")) return;
  const auto a = r.read_doubles("strain_reference"), b = r.read_doubles("strain_phase_reference");
  if (a.size() != 3 || b.size() != 3) return;
  for (int d = 0; d < 3; ++d) {
    l0_[d] = a[d];
    lp_[d] = b[d];
  }
  have_ = true;
}

namespace {
double engineering(double ref, double now) { return ref > 0 ? (ref - now) / ref : 0.0; }
double logarithmic(double ref, double now) { return ref > 0 && now > 0 ? std::log(ref / now) : 0.0; }
}  // namespace

void SampleStrain::values(const Simulation& sim, ThermoValues& row) {
  if (!have_) take_references(sim);
  const std::array<double, 3> l = extents(sim);
  row.emplace_back("sample_length_x", l[0]);
  row.emplace_back("sample_length_y", l[1]);
  row.emplace_back("sample_length_z", l[2]);
  const char* axis_names[3] = {"x", "y", "z"};
  const double v = l[0] * l[1] * l[2];
  for (int phase = 0; phase < 2; ++phase) {
    const std::array<double, 3>& ref = phase ? lp_ : l0_;
    const std::string pre = phase ? "phase_" : "";
    const double v0 = ref[0] * ref[1] * ref[2];
    for (int a = 0; a < 3; ++a) row.emplace_back(pre + "strain_" + axis_names[a], engineering(ref[a], l[a]));
    row.emplace_back(pre + "strain_volumetric", engineering(v0, v));
    for (int a = 0; a < 3; ++a) row.emplace_back(pre + "log_strain_" + axis_names[a], logarithmic(ref[a], l[a]));
    row.emplace_back(pre + "log_strain_volumetric", logarithmic(v0, v));
  }
  row.emplace_back("axial_strain", engineering(l0_[axial_], l[axial_]));
  row.emplace_back("axial_log_strain", logarithmic(l0_[axial_], l[axial_]));
  row.emplace_back("phase_axial_strain", engineering(lp_[axial_], l[axial_]));
  row.emplace_back("phase_axial_log_strain", logarithmic(lp_[axial_], l[axial_]));
}

}  // namespace kdem
