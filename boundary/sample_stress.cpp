#include "boundary/sample_stress.hpp"

#include <vector>

#include "boundary/membrane_stage.hpp"
#include "boundary/stress_invariants.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/bond_moment.hpp"
#include "contact/contact_network.hpp"

namespace kdem {

std::vector<std::string> SampleStressStage::thermo_columns() const {
  return {"stress_xx",
          "stress_yy",
          "stress_zz",
          "stress_xy",
          "stress_xz",
          "stress_yz",
          "mean_stress",
          "deviator_stress",
          "stress_ratio",
          "b_value",
          "principal_stress_1",
          "principal_stress_2",
          "principal_stress_3",
          "principal_direction_1_x",
          "principal_direction_1_y",
          "principal_direction_1_z",
          "sample_volume"};
}

double SampleStressStage::sample_volume(const Simulation& sim) {
  if (const auto* m = sim.find_stage<MembraneStage>())
    if (m->has_surface()) return m->sample_volume();
  if (const auto* w = sim.find_stage<WallStageBase>()) return w->volume();
  const auto& d = sim.domain().settings();
  return (d.hi[0] - d.lo[0]) * (d.hi[1] - d.lo[1]) * (d.hi[2] - d.lo[2]);
}

std::array<double, 9> SampleStressStage::stress(const Simulation& sim, double* volume) const {
  std::vector<double> m(9, 0.0);
  if (const auto* src = sim.find_stage<ContactMomentSource>()) {
    const std::array<double, 9> local = src->contact_network(sim).moment;
    m.assign(local.begin(), local.end());
  }
  if (const auto* bonds = sim.find_stage<BondBook>()) {
    const std::array<double, 9> local = bond_moment(*bonds, sim);
    for (int c = 0; c < 9; ++c) m[c] += local[c];
  }
  sim.comm().sum_in_place(m);
  // Boundary contacts (already totals over ranks): walls r F_n along their axis, membrane faces
  // p a R along theirs.
  if (const auto* w = sim.find_stage<WallStageBase>())
    for (int k = 0; k < w->wall_count(); ++k) m[4 * w->spec(k).axis] += w->contact_moment(k);
  if (const auto* mem = sim.find_stage<MembraneStage>())
    for (int d = 0; d < 3; ++d) m[4 * d] += mem->contact_moment(d);
  const double v = sample_volume(sim);
  if (volume) *volume = v;
  std::array<double, 9> s{};
  for (int c = 0; c < 9; ++c) s[c] = v > 0 ? m[c] / v : 0.0;
  return s;
}

void SampleStressStage::thermo_values(Simulation& sim, ThermoValues& row) {
  double v = 0;
  const std::array<double, 9> s = stress(sim, &v);
  const StressInvariants inv = stress_invariants(s);
  row.emplace_back("stress_xx", s[0]);
  row.emplace_back("stress_yy", s[4]);
  row.emplace_back("stress_zz", s[8]);
  // The symmetric part of the off-diagonal entries.
  row.emplace_back("stress_xy", 0.5 * (s[1] + s[3]));
  row.emplace_back("stress_xz", 0.5 * (s[2] + s[6]));
  row.emplace_back("stress_yz", 0.5 * (s[5] + s[7]));
  row.emplace_back("mean_stress", (s[0] + s[4] + s[8]) / 3.0);
  row.emplace_back("deviator_stress", inv.q);
  row.emplace_back("stress_ratio", inv.eta);
  row.emplace_back("b_value", inv.b);
  row.emplace_back("principal_stress_1", inv.principal[0]);
  row.emplace_back("principal_stress_2", inv.principal[1]);
  row.emplace_back("principal_stress_3", inv.principal[2]);
  row.emplace_back("principal_direction_1_x", inv.direction_1[0]);
  row.emplace_back("principal_direction_1_y", inv.direction_1[1]);
  row.emplace_back("principal_direction_1_z", inv.direction_1[2]);
  row.emplace_back("sample_volume", v);
}

std::unique_ptr<SampleStressStage> make_sample_stress_stage() { return std::make_unique<SampleStressStage>(); }

}  // namespace kdem
