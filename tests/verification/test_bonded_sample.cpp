// A bonded sample compressed uniaxially between platens (groups of grains: the bottom layer
// fixed, the top layer driven down at constant speed): the platen force rises linearly with
// the stiffness of the bonds + contacts, peaks, and softens, and the bonds break mostly after
// the peak.
//
// Sample: 5 x 5 columns of 8 grains, radii 1 mm +- 2 % (uniform), lateral spacing 2.04 mm (no
// lateral overlap, gaps <= 80 um), each column stacked touching (z_{l+1} = z_l + R_l + R_{l+1}).
// Bonds: install_gap = -90 um (every lattice neighbour), kb_n = kb_s = 1e11 Pa/m, lambda = 1,
// sigma_c = 1e6 Pa, tau_c = 4e6 Pa, compressive strength 2e6 Pa. Contacts: Hooke k_n = 3e4 N/m
// (about 10 % of a bond's kb_n A). Viscous damping 1.6e4 1/s keeps the loading quasi-static
// (about 100 periods of the columns' lowest mode before the peak).
//
// Stiffness estimate: along each column the interfaces are springs in series, each
// k_l = kb_n pi (lambda min(R_l, R_l+1))^2 + k_n (the bond, and the contact that engages as
// soon as the touching grains are pressed together); columns act in parallel:
//   K = sum over columns of 1 / (sum_l 1 / k_l).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "bond_harness.hpp"
#include "contact/damping_stage.hpp"

using namespace kdem;
using namespace kdem::bondtest;

TEST_CASE("bonded sample under uniaxial compression: elastic slope, peak, softening, breakage after the peak",
          "[verification][bond]") {
  constexpr int nx = 5, ny = 5, nz = 8;
  constexpr real R = 1e-3, kbn = 1e11, kn = 3e4, vp = 0.01, dt = 1e-6;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(nx * ny * nz);
  std::vector<int> top, bottom;
  double K = 0;  // stiffness estimate
  int n = 0;
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < ny; ++b) {
      real z = 0, prev_r = 0, compliance = 0;
      for (int c = 0; c < nz; ++c, ++n) {
        const real r = R * (1 + 0.02 * u(rng));
        z = c == 0 ? r : z + prev_r + r;
        if (c > 0) {
          const real rb = std::min(r, prev_r);
          compliance += 1 / (kbn * M_PI * rb * rb + kn);
        }
        g.x[n] = 2.04 * R * a;
        g.y[n] = 2.04 * R * b;
        g.z[n] = z;
        g.radius[n] = r;
        g.tag[n] = n;
        if (c == 0) bottom.push_back(n);
        if (c == nz - 1) top.push_back(n);
        prev_r = r;
      }
      K += 1 / compliance;
    }
  DomainSettings ds;
  ds.lo = {-0.01, -0.01, -0.01};
  ds.hi = {0.02, 0.02, 0.03};
  RunSettings rs;
  rs.dt = dt;
  Simulation sim(ds, rs);
  load_grains(sim.particles(), g, {2500.0});
  sim.add_group(GroupMotion{"bottom", 0, true, {0, 0, 0}, true, {0, 0, 0}},
                std::vector<tag_t>(bottom.begin(), bottom.end()));
  sim.add_group(GroupMotion{"top", 0, true, {0, 0, -vp}, true, {0, 0, 0}}, std::vector<tag_t>(top.begin(), top.end()));
  BondSettings bs;
  bs.normal_stiffness = kbn;
  bs.shear_stiffness = kbn;
  bs.tensile_strength = 1e6;
  bs.shear_strength = 4e6;
  bs.compressive_strength = 2e6;
  bs.install_gap = -9e-5;
  BondBook* book = add_bonded_stage(sim, hooke(kn), one_material(2500), bs);
  DampingSettings damp;
  damp.viscous = 1.6e4;
  sim.add_stage(std::make_unique<DampingStage>(damp));
  sim.setup();
  const std::int64_t installed = book->bond_counts(sim).installed;
  // Lattice neighbours: vertical nx ny (nz-1) + lateral 2 nz nx (ny-1).
  REQUIRE(installed == nx * ny * (nz - 1) + 2 * nz * nx * (ny - 1));

  auto platen_force = [&] {
    const auto& p = sim.particles();
    auto hf = Kokkos::create_mirror_view_and_copy(HostSpace(), p.f);
    auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
    double F = 0;
    for (int i = 0; i < p.n_local; ++i)
      if (std::binary_search(top.begin(), top.end(), static_cast<int>(ht(i)))) F += hf(i, 2);
    return F;  // > 0: the sample pushes the top platen up (compression)
  };
  std::vector<double> disp, force;
  const long steps = 26000, every = 100;
  for (long s = every; s <= steps; s += every) {
    sim.run(every);
    disp.push_back(vp * dt * static_cast<double>(s));
    force.push_back(platen_force());
  }
  book->publish_events(sim);
  const auto& ev = book->events();
  REQUIRE(!ev.empty());
  const long first_break = ev.front().step;
  const std::size_t peak = static_cast<std::size_t>(std::max_element(force.begin(), force.end()) - force.begin());
  const long peak_step = static_cast<long>(peak + 1) * every;
  // Elastic slope: least squares over 20-60 % of the displacement at the first breakage.
  const double u_first = vp * dt * static_cast<double>(first_break);
  double su = 0, sf = 0, suu = 0, suf = 0;
  int m = 0;
  for (std::size_t k = 0; k < disp.size(); ++k)
    if (disp[k] >= 0.2 * u_first && disp[k] <= 0.6 * u_first) {
      su += disp[k];
      sf += force[k];
      suu += disp[k] * disp[k];
      suf += disp[k] * force[k];
      ++m;
    }
  REQUIRE(m >= 10);
  const double slope = (m * suf - su * sf) / (m * suu - su * su);
  long before = 0, after = 0;
  for (const auto& e : ev) (e.step <= peak_step ? before : after)++;
  INFO("slope " << slope << " N/m vs estimate " << K << " N/m (ratio " << slope / K << "); first break at step "
                << first_break << ", peak " << force[peak] << " N at step " << peak_step << ", final " << force.back()
                << " N; breaks before/after the peak " << before << "/" << after);
  CHECK(std::abs(slope / K - 1) < 0.10);
  CHECK(peak + 1 < force.size());           // a peak inside the run
  CHECK(force.back() < 0.7 * force[peak]);  // softening
  CHECK(after > before);                    // breakage concentrated after the peak
  CHECK(first_break > 0.5 * peak_step);     // nothing breaks early in the elastic range
}
