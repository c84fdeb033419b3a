// Parallel bonds under MPI (run on 1, 2 and 4 ranks; every rank also runs the one-rank
// reference with Comm::self()):
//  - a bond between grains owned by different ranks (it straddles the sub-domain boundary at
//    x = 0) breaks at the same step, in the same mode, as on one rank, and is recorded once;
//  - a bonded, agitated cluster drifting through the periodic box crosses every sub-domain:
//    its bonds migrate with the grains, and the bond counts, the breakage events and the thermo
//    figures equal the one-rank run's.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <random>

#include "../verification/bond_harness.hpp"

using namespace kdem;
using namespace kdem::bondtest;

namespace {

constexpr real R = 0.5, kb = 1e10, dt = 1e-5;

BondSettings two_grain_bond() {
  BondSettings b;
  b.normal_stiffness = kb;
  b.shear_stiffness = kb;
  b.tensile_strength = 2.9995e6;
  b.shear_strength = 9.9995e6;
  b.install_gap = -1e-3;
  return b;
}

std::unique_ptr<Simulation> straddling_pair(const Comm& comm, Vec3 vB, Vec3 wB, BondBook** book) {
  DomainSettings ds;
  ds.lo = {-4, -1.5, -1.5};
  ds.hi = {4, 1.5, 1.5};
  RunSettings rs;
  rs.dt = dt;
  rs.skin = 0.05;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  GrainSet g;
  g.resize(2);
  g.radius = {R, R};
  g.x = {-R, R};  // the boundary between ranks 0 and 1 is x = 0 on 2 and 4 ranks
  g.y = {0.0, 0.0};
  g.z = {0.0, 0.0};
  g.tag = {0, 1};
  load_grains(sim->particles(), g, {2650.0});
  sim->add_group(GroupMotion{"A", 0, true, {0, 0, 0}, true, {0, 0, 0}}, {0});
  sim->add_group(GroupMotion{"B", 0, true, vB, true, wB}, {1});
  *book = add_bonded_stage(*sim, hooke(1e6), one_material(2650), two_grain_bond());
  return sim;
}

// A 3 x 3 x 3 lattice of touching grains, bonded, drifting at 40 m/s along x with random
// agitation strong enough to break some bonds.
std::unique_ptr<Simulation> drifting_cluster(const Comm& comm, BondBook** book) {
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {12, 4, 4};
  ds.periodic = {true, true, true};
  RunSettings rs;
  rs.dt = dt;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(27);
  int n = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c, ++n) {
        g.x[n] = 1.0 + 2 * R * a;
        g.y[n] = 1.0 + 2 * R * b;
        g.z[n] = 1.0 + 2 * R * c;
        g.radius[n] = R;
        g.vx[n] = 40 + 0.05 * u(rng);
        g.vy[n] = 0.05 * u(rng);
        g.vz[n] = 0.05 * u(rng);
        g.wx[n] = 0.1 * u(rng);
        g.wy[n] = 0.1 * u(rng);
        g.wz[n] = 0.1 * u(rng);
        g.tag[n] = n;
      }
  load_grains(sim->particles(), g, {2650.0});
  BondSettings b;
  b.normal_stiffness = kb;
  b.shear_stiffness = kb;
  b.tensile_strength = 1.5e5;
  b.shear_strength = 1.0e5;
  b.install_gap = -1e-3;
  *book = add_bonded_stage(*sim, hooke(1e8), one_material(2650), b);
  return sim;
}

}  // namespace

TEST_CASE("a bond straddling two ranks breaks at the one-rank step", "[mpi][bond]") {
  struct Drive {
    Vec3 v, w;
    long step;
    int mode;
  };
  const Drive drives[] = {{{0.01, 0, 0}, {0, 0, 0}, 3000, bond_tension},
                          {{0, 0.01, 0}, {0, 0, 0}, 10000, bond_shear},
                          {{0, 0, 0}, {0.02, 0, 0}, 10000, bond_torsion}};
  for (const Drive& d : drives) {
    BondBook *bp = nullptr, *br = nullptr;
    auto par = straddling_pair(Comm::world(), d.v, d.w, &bp);
    auto ref = straddling_pair(Comm::self(), d.v, d.w, &br);
    par->run(d.step + 5);
    ref->run(d.step + 5);
    const BondCounts cp = bp->bond_counts(*par), cr = br->bond_counts(*ref);
    REQUIRE(cp.installed == 1);
    REQUIRE(cp.broken_total() == 1);  // recorded once over all ranks
    REQUIRE(cp.broken[d.mode] == 1);
    REQUIRE(cr.broken[d.mode] == 1);
    REQUIRE(bp->events().size() == 1);
    REQUIRE(br->events().size() == 1);
    CHECK(bp->events()[0].step == d.step);
    CHECK(br->events()[0].step == d.step);
    CHECK(bp->events()[0].sigma_max == br->events()[0].sigma_max);
    CHECK(bp->events()[0].tau_max == br->events()[0].tau_max);
  }
}

TEST_CASE("bonds migrate with their grains: counts and events equal the one-rank run", "[mpi][bond]") {
  BondBook *bp = nullptr, *br = nullptr;
  auto par = drifting_cluster(Comm::world(), &bp);
  auto ref = drifting_cluster(Comm::self(), &br);
  const int blocks = 6;
  const long per_block = 5000;  // 6 x 5000 steps x 4e-4 m = 12 m: one trip around the 12 m box
  std::int64_t installed = 0;
  for (int blk = 0; blk <= blocks; ++blk) {
    if (blk > 0) {
      par->run(per_block);
      ref->run(per_block);
    }
    const ThermoValues a = par->thermo_values();
    const ThermoValues b = ref->thermo_values();
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      INFO(a[k].first << " at step " << par->current_step() << ": " << a[k].second << " vs " << b[k].second);
      REQUIRE(a[k].first == b[k].first);
      if (a[k].first.rfind("bonds_", 0) == 0)
        REQUIRE(a[k].second == b[k].second);
      else  // (+ 1e-14 m: overlaps are differences of coordinates up to 12 m, whose ulp is 1.8e-15 m)
        REQUIRE(std::abs(a[k].second - b[k].second) <= 1e-8 * std::max(std::abs(a[k].second), std::abs(b[k].second)) +
                                                           (a[k].first == "max_overlap"         ? 1e-14
                                                            : a[k].first == "max_overlap_ratio" ? 1e-14 / R
                                                                                                : 1e-300));
    }
    installed = bp->bond_counts(*par).installed;
  }
  REQUIRE(installed == 54);  // 3 x (3 x 3 x 2) lattice bonds
  const BondCounts c = bp->bond_counts(*par);
  INFO("intact " << c.intact << ", broken " << c.broken_total());
  REQUIRE(c.broken_total() > 0);  // some broke
  REQUIRE(c.intact > 0);          // and some survived the whole trip
  REQUIRE(c.intact + c.broken_total() == 54);
  const auto& ep = bp->events();
  const auto& er = br->events();
  REQUIRE(ep.size() == er.size());
  for (std::size_t k = 0; k < ep.size(); ++k) {
    CHECK(ep[k].step == er[k].step);
    CHECK(ep[k].tag_i == er[k].tag_i);
    CHECK(ep[k].tag_j == er[k].tag_j);
    CHECK(ep[k].mode == er[k].mode);
  }
  REQUIRE(par->rebuild_count() > 10);
}
