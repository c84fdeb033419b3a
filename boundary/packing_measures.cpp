#include "boundary/packing_measures.hpp"

#include <cmath>

#include "boundary/sample_stress.hpp"
#include "contact/contact_network.hpp"
#include "core/math.hpp"

namespace kdem {

namespace {

// Per owned grain: its volume, whether it has 0 or 1 grain-grain contacts, and |f| of the free
// grains with their count.
enum GrainSum : int { grain_volume_sum = 0, grain_n0, grain_n1, grain_force, grain_free, grain_sum_count };

struct GrainSumKernel {
  using value_type = double[];
  unsigned value_count = grain_sum_count;
  RealView radius;
  VecView f;
  Kokkos::View<std::uint32_t*, MemSpace> group_mask;
  Kokkos::View<int*, MemSpace> counts;
  std::uint32_t prescribed = 0;
  bool with_counts = false;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type s) const {
    const double r = radius(i);
    s[grain_volume_sum] += (4.0 / 3.0) * math::pi * r * r * r;
    if (!with_counts) return;
    const int c = counts(i);
    if (c == 0) s[grain_n0] += 1;
    if (c == 1) s[grain_n1] += 1;
    if ((group_mask(i) & prescribed) == 0) {
      s[grain_force] += math::sqrt(f(i, 0) * f(i, 0) + f(i, 1) * f(i, 1) + f(i, 2) * f(i, 2));
      s[grain_free] += 1;
    }
  }
};

std::vector<double> grain_sums(const Simulation& sim, const Kokkos::View<int*, MemSpace>* counts) {
  const auto& p = sim.particles();
  GrainSumKernel k;
  k.radius = p.radius;
  k.f = p.f;
  k.group_mask = p.group_mask;
  if (counts) k.counts = *counts;
  k.with_counts = counts != nullptr;
  for (const GroupMotion& g : sim.groups())
    if (g.set_velocity) k.prescribed |= 1u << g.bit;
  std::vector<double> out(grain_sum_count, 0.0);
  if (p.n_local > 0) {
    Kokkos::View<double*, HostSpace> result("kdem::boundary::grain_sums", grain_sum_count);
    Kokkos::parallel_reduce("kdem::boundary::grain_sums", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k, result);
    Kokkos::fence();
    for (int c = 0; c < grain_sum_count; ++c) out[c] = result(c);
  }
  sim.comm().sum_in_place(out);
  return out;
}

PackingFigures figures_from(double vs, const Simulation& sim) {
  PackingFigures p;
  p.grain_volume = vs;
  p.sample_volume = SampleStressStage::sample_volume(sim);
  p.porosity = p.sample_volume > 0 ? 1.0 - vs / p.sample_volume : 0.0;
  p.void_ratio = vs > 0 ? p.sample_volume / vs - 1.0 : 0.0;
  return p;
}

}  // namespace

std::vector<std::string> PackingMeasures::thermo_columns() const {
  return {"grain_volume",    "porosity",
          "void_ratio",      "mechanical_coordination_number",
          "rattlers",        "sliding_fraction",
          "fabric_xx",       "fabric_yy",
          "fabric_zz",       "fabric_xy",
          "fabric_xz",       "fabric_yz",
          "fabric_deviator", "unbalanced_force_ratio"};
}

PackingFigures PackingMeasures::volume_figures(const Simulation& sim) {
  return figures_from(grain_sums(sim, nullptr)[grain_volume_sum], sim);
}

void PackingMeasures::thermo_values(Simulation& sim, ThermoValues& row) {
  const int n_local = sim.particles().n_local;
  std::vector<double> net(3 + 6, 0.0);  // contacts, sliding, force sum, fabric
  Kokkos::View<int*, MemSpace> counts;
  if (const auto* src = sim.find_stage<ContactMomentSource>()) {
    const ContactNetwork cn = src->contact_network(sim);
    const ContactFabric& cf = cn.fabric;
    net = {cf.contacts, cf.sliding, cf.force_sum};
    net.insert(net.end(), cf.fabric.begin(), cf.fabric.end());
    counts = cn.grain_contacts;
  } else {
    if (static_cast<int>(counts_.extent(0)) < n_local)
      counts_ = Kokkos::View<int*, MemSpace>("kdem::boundary::grain_contact_counts", n_local + n_local / 8 + 16);
    if (n_local > 0) Kokkos::deep_copy(counts_, 0);
    counts = counts_;
  }
  sim.comm().sum_in_place(net);
  const std::vector<double> g = grain_sums(sim, &counts);
  const PackingFigures pf = figures_from(g[grain_volume_sum], sim);
  const double contacts = net[0];
  const double n_all = static_cast<double>(sim.grain_count());
  const double n0 = g[grain_n0], n1 = g[grain_n1];
  const double active = n_all - n0 - n1;
  std::array<double, 6> phi{};
  for (int c = 0; c < 6; ++c) phi[c] = contacts > 0 ? net[3 + c] / contacts : 0.0;
  const double tr3 = (phi[0] + phi[1] + phi[2]) / 3.0;
  double dd = 0;
  for (int c = 0; c < 3; ++c) dd += (phi[c] - tr3) * (phi[c] - tr3);
  for (int c = 3; c < 6; ++c) dd += 2 * phi[c] * phi[c];
  const double mean_contact = contacts > 0 ? net[2] / contacts : 0.0;
  const double mean_resultant = g[grain_free] > 0 ? g[grain_force] / g[grain_free] : 0.0;
  row.emplace_back("grain_volume", pf.grain_volume);
  row.emplace_back("porosity", pf.porosity);
  row.emplace_back("void_ratio", pf.void_ratio);
  row.emplace_back("mechanical_coordination_number", active > 0 ? (2 * contacts - n1) / active : 0.0);
  row.emplace_back("rattlers", n0 + n1);
  row.emplace_back("sliding_fraction", contacts > 0 ? net[1] / contacts : 0.0);
  const char* names[6] = {"fabric_xx", "fabric_yy", "fabric_zz", "fabric_xy", "fabric_xz", "fabric_yz"};
  for (int c = 0; c < 6; ++c) row.emplace_back(names[c], phi[c]);
  row.emplace_back("fabric_deviator", std::sqrt(1.5 * dd));
  row.emplace_back("unbalanced_force_ratio", mean_contact > 0 ? mean_resultant / mean_contact : 0.0);
}

}  // namespace kdem
