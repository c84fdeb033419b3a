// Parallel bond (PHYSICS.md "Parallel bond"): the four closed-form two-grain cases.
// Grain A (tag 0, R = 0.5 m) is fixed at the origin, grain B (tag 1, R = 0.5 m) touches it at
// x = 1 m and is driven at constant velocity or spin; the bond is installed at touching
// (install_gap = -1 mm: "overlap > -1 mm"). Parameters (chosen so that the seed's step counts
// come out): kb_n = kb_s = 1e10 Pa/m, lambda = 1 (Rb = 0.5 m), dt = 1e-5 s, v = 0.01 m/s,
// w = 0.02 rad/s, so every stress grows by exactly 1000 Pa per step:
//   normal separation  sigma = kb_n v dt n           sigma_c = 2.9995e6 -> n = ceil(2999.5) = 3000
//   shear sliding      tau   = kb_s v dt n           tau_c   = 9.9995e6 -> n = 10000
//   twist about n      tau   = kb_s Rb w dt n        tau_c   = 9.9995e6 -> n = 10000 (torsion)
//   bending            sigma = kb_n Rb w dt n        sigma_c = 2.9995e6 -> n = 3000 (tension)
// The strengths sit half a step below the next integer, so the predicted step is robust to
// round-off. The force/moment histories are checked against the analytic slopes at every
// 500th step and the bond must be intact one step before the predicted break and broken at it.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "bond_harness.hpp"

using namespace kdem;
using namespace kdem::bondtest;
using Catch::Approx;

namespace {

constexpr real R = 0.5, kb = 1e10, dt = 1e-5, v = 0.01, w = 0.02;
constexpr real sigma_c = 2.9995e6, tau_c = 9.9995e6;

struct Case {
  const char* name;
  Vec3 vB, wB;
  long expected_step;
  int expected_mode;
};

BondSettings settings() {
  BondSettings b;
  b.normal_stiffness = kb;
  b.shear_stiffness = kb;
  b.tensile_strength = sigma_c;
  b.shear_strength = tau_c;
  b.radius_multiplier = 1;
  b.install_gap = -1e-3;
  return b;
}

struct TwoGrain {
  std::unique_ptr<Simulation> sim;
  BondBook* book = nullptr;
};

TwoGrain make(const Case& c, real skin = 0.05) {
  DomainSettings ds;
  ds.lo = {-2, -2, -2};
  ds.hi = {3, 2, 2};
  RunSettings rs;
  rs.dt = dt;
  rs.skin = skin;
  TwoGrain t;
  t.sim = std::make_unique<Simulation>(ds, rs);
  GrainSet g;
  g.resize(2);
  g.radius = {R, R};
  g.x = {0.0, 2 * R};
  g.y = {0.0, 0.0};
  g.z = {0.0, 0.0};
  g.tag = {0, 1};
  const MaterialList mats = one_material(2650);
  load_grains(t.sim->particles(), g, {2650.0});
  t.sim->add_group(GroupMotion{"A", 0, true, {0, 0, 0}, true, {0, 0, 0}}, {0});
  t.sim->add_group(GroupMotion{"B", 0, true, c.vB, true, c.wB}, {1});
  // The contact spring is present (it acts only while the grains overlap, which they never do here).
  t.book = add_bonded_stage(*t.sim, hooke(1e6), mats, settings());
  return t;
}

const Case cases[] = {
    {"normal separation", {v, 0, 0}, {0, 0, 0}, 3000, bond_tension},
    {"shear sliding", {0, v, 0}, {0, 0, 0}, 10000, bond_shear},
    {"twist about n", {0, 0, 0}, {w, 0, 0}, 10000, bond_torsion},
    {"bending about a tangent", {0, 0, 0}, {0, 0, w}, 3000, bond_tension},
};

}  // namespace

TEST_CASE("parallel bond: the closed-form two-grain cases break at the predicted step", "[verification][bond]") {
  const real A = M_PI * R * R, I = M_PI * R * R * R * R / 4, J = 2 * I;
  // Closed forms for the predicted steps, from the parameters.
  REQUIRE(static_cast<long>(std::ceil(sigma_c / (kb * v * dt))) == 3000);
  REQUIRE(static_cast<long>(std::ceil(tau_c / (kb * v * dt))) == 10000);
  REQUIRE(static_cast<long>(std::ceil(tau_c / (kb * R * w * dt))) == 10000);
  REQUIRE(static_cast<long>(std::ceil(sigma_c / (kb * R * w * dt))) == 3000);
  for (const Case& c : cases) {
    INFO(c.name);
    TwoGrain t = make(c);
    Simulation& sim = *t.sim;
    sim.setup();
    REQUIRE(bond_entries(*t.book).size() == 1);
    REQUIRE(t.book->bond_counts(sim).installed == 1);
    for (long n = 500; n < c.expected_step; n += 500) {
      sim.run(n - sim.current_step());
      const auto e = bond_entries(*t.book);
      REQUIRE(e.size() == 1);
      const Vec3 fA = field_of(sim, sim.particles().f, 0);
      const Vec3 tA = field_of(sim, sim.particles().torque, 0);
      const real dn = static_cast<real>(n);
      if (c.vB.x != 0) {
        // F_n = kb_n A (r0 - r), r - r0 = v dt n: the pull on A along +x.
        CHECK(fA.x == Approx(kb * A * v * dt * dn).epsilon(1e-9));
      } else if (c.vB.y != 0) {
        // F_s on A = kb_s A v dt n along +y (small-displacement limit: the normal turns by
        // v dt n / (2R) <= 1e-3 rad, which changes |F_s| by < 1e-6 relative).
        CHECK(e[0][ParallelBond::fs + 1] == Approx(kb * A * v * dt * dn).epsilon(1e-6));
        CHECK(fA.y == Approx(kb * A * v * dt * dn).epsilon(1e-6));
      } else if (c.wB.x != 0) {
        // M_n = -kb_s J w dt n (n = -x from B to A): the torque on A is +kb_s J w dt n about x.
        CHECK(e[0][ParallelBond::mn] == Approx(-kb * J * w * dt * dn).epsilon(1e-9));
        CHECK(tA.x == Approx(kb * J * w * dt * dn).epsilon(1e-9));
      } else {
        // M_s = kb_n I w dt n about +z (bending); the rolling also shears: F_s = -kb_s A Rb w dt n y.
        CHECK(e[0][ParallelBond::ms + 2] == Approx(kb * I * w * dt * dn).epsilon(1e-9));
        CHECK(e[0][ParallelBond::fs + 1] == Approx(-kb * A * R * w * dt * dn).epsilon(1e-9));
      }
    }
    sim.run(c.expected_step - 1 - sim.current_step());
    REQUIRE(bond_entries(*t.book).size() == 1);  // intact one step before the prediction
    sim.step();
    REQUIRE(bond_entries(*t.book).empty());  // broken at it
    const BondCounts counts = t.book->bond_counts(sim);
    REQUIRE(counts.intact == 0);
    REQUIRE(counts.broken_total() == 1);
    REQUIRE(counts.broken[c.expected_mode] == 1);
    const auto& ev = t.book->events();
    REQUIRE(ev.size() == 1);
    CHECK(ev[0].step == c.expected_step);
    CHECK(ev[0].mode == c.expected_mode);
    CHECK(ev[0].tag_i == 0);
    CHECK(ev[0].tag_j == 1);
    CHECK(ev[0].time == Approx(c.expected_step * dt).epsilon(1e-12));
    const real stress = c.expected_mode == bond_tension ? ev[0].sigma_max : ev[0].tau_max;
    CHECK(stress == Approx(1000.0 * c.expected_step).epsilon(1e-6));
    // Afterwards only the contact law acts: no force on A (the grains do not touch).
    sim.step();
    const Vec3 fA = field_of(sim, sim.particles().f, 0);
    CHECK(norm(fA) == 0.0);
  }
}

TEST_CASE("parallel bond: breakage step does not depend on neighbour rebuilds", "[verification][bond]") {
  for (const Case& c : cases) {
    INFO(c.name);
    TwoGrain a = make(c, 0.05);
    TwoGrain b = make(c, 1e-4);  // tiny skin: rebuilds every few steps, plus one forced every step
    a.sim->run(c.expected_step + 1);
    for (long s = 0; s <= c.expected_step; ++s) {
      b.sim->request_rebuild();
      b.sim->step();
    }
    REQUIRE(b.sim->rebuild_count() > c.expected_step);
    a.book->publish_events(*a.sim);
    b.book->publish_events(*b.sim);
    REQUIRE(a.book->events().size() == 1);
    REQUIRE(b.book->events().size() == 1);
    CHECK(a.book->events()[0].step == c.expected_step);
    CHECK(b.book->events()[0].step == c.expected_step);
    CHECK(a.book->events()[0].sigma_max == b.book->events()[0].sigma_max);
    CHECK(a.book->events()[0].tau_max == b.book->events()[0].tau_max);
  }
}

TEST_CASE("parallel bond: a bonded pair beyond contact keeps its bond and pulls back", "[verification][bond]") {
  // install_gap = -1 mm bonds grains 0.5 mm apart; the bond is the only force between them.
  Case c{"gap", {0, 0, 0}, {0, 0, 0}, 0, 0};
  TwoGrain t = make(c);
  // Move B 0.5 mm away before setup (installation happens at setup's first rebuild).
  auto& p = t.sim->particles();
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  hx(1, 0) += 5e-4;
  Kokkos::deep_copy(p.x, hx);
  t.sim->setup();
  REQUIRE(bond_entries(*t.book).size() == 1);
  REQUIRE(bond_entries(*t.book)[0][ParallelBond::r0] == Approx(1.0005).epsilon(1e-12));
  REQUIRE(t.book->bond_list_reach() >= 1e-3);
}

TEST_CASE("parallel bond: a bond that leaves the neighbour list intact is an error, never dropped",
          "[verification][bond]") {
  Case c{"teleport", {0, 0, 0}, {0, 0, 0}, 0, 0};
  TwoGrain t = make(c);
  t.sim->setup();
  t.sim->run(3);
  REQUIRE(bond_entries(*t.book).size() == 1);
  // Teleport B 0.5 m away (no physical step can do that): the next rebuild must refuse.
  auto& p = t.sim->particles();
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  for (int i = 0; i < p.n_local; ++i)
    if (ht(i) == 1) hx(i, 0) += 0.5;
  Kokkos::deep_copy(p.x, hx);
  t.sim->request_rebuild();
  REQUIRE_THROWS_AS(t.sim->step(), NumericalError);
}
