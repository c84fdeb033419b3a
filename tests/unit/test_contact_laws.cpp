// Contact laws called on the host (the same KOKKOS_INLINE_FUNCTION code the pair kernel runs)
// against hand-computed forces, plus the mixing rules, input validation and time-step figures.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <functional>
#include <string>

#include "contact/contact_factory.hpp"
#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/law_dispatch.hpp"
#include "contact/material_table.hpp"
#include "contact/parallel_bond.hpp"
#include "core/error.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

// Grain i at the origin-side of +x: d = x_i - x_j = (r, 0, 0) so n = +x.
// Two grains of radius 1 and mass 2 (m* = 1, R* = 0.5).
ContactGeometry geometry(real r, Vec3 v_rel, Vec3 n = {1, 0, 0}, real R = 1, real m = 2) {
  return make_pair_geometry(r * n, r, R, R, m, m, v_rel, Vec3{0, 0, 0}, Vec3{0, 0, 0}, Vec3{0, 0, 0});
}

HookeLaw::PairParams hooke_params(real kn, real kt, real gn, real gt, real mu) {
  HookeLaw::PairParams p;
  p.kn = kn;
  p.kt = kt;
  p.gamma_n = gn;
  p.gamma_t = gt;
  p.mu = mu;
  return p;
}

Material material(const char* name, real E, real nu, real rho, real mu) {
  Material m;
  m.name = name;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = rho;
  m.friction = mu;
  return m;
}

bool throws_naming(const std::function<void()>& f, const std::string& key) {
  try {
    f();
  } catch (const InputError& e) {
    return std::string(e.what()).find(key) != std::string::npos;
  }
  return false;
}

}  // namespace

TEST_CASE("geometry: overlap, effective radius and mass, relative velocity", "[contact][unit]") {
  const auto g = geometry(1.9, Vec3{-0.5, 0.2, 0});
  CHECK(g.delta == Approx(0.1));
  CHECK(g.R_star == Approx(0.5));
  CHECK(g.m_star == Approx(1.0));
  CHECK(g.v_n == Approx(-0.5));
  CHECK(g.v_t.y == Approx(0.2));
  CHECK(g.v_t.x == Approx(0.0).margin(1e-15));
}

TEST_CASE("hooke: normal spring-dashpot force", "[contact][unit][hooke]") {
  const auto p = hooke_params(1000, 800, 10, 5, 1.0);
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(1.9, Vec3{-0.5, 0, 0});  // approaching at 0.5
  const auto f = HookeLaw::compute(p, g, 1e-3, h);
  // F_n = kn delta - m* gamma_n v_n = 1000 * 0.1 + 1 * 10 * 0.5 = 105
  CHECK(f.force.x == Approx(105.0));
  CHECK(f.force.y == Approx(0.0).margin(1e-14));
  CHECK(f.normal_stiffness == Approx(1000.0));
  // separating at 0.5: 100 - 5 = 95
  const auto f2 = HookeLaw::compute(p, geometry(1.9, Vec3{0.5, 0, 0}), 1e-3, h);
  CHECK(f2.force.x == Approx(95.0));
}

TEST_CASE("hooke: tangential spring-dashpot with shear history", "[contact][unit][hooke]") {
  const auto p = hooke_params(1000, 800, 10, 5, 1.0);
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(1.9, Vec3{-0.5, 0.2, 0});
  const real dt = 1e-3;
  const auto f = HookeLaw::compute(p, g, dt, h);
  // s = v_t dt = 2e-4; F_t = -(kt s + m* gamma_t v_t) = -(0.16 + 1.0)
  CHECK(h[1] == Approx(2e-4));
  CHECK(f.tangential.y == Approx(-1.16));
  CHECK(f.force.y == Approx(-1.16));
  CHECK(f.force.x == Approx(105.0));
  // Second step: s accumulates.
  const auto f2 = HookeLaw::compute(p, g, dt, h);
  CHECK(h[1] == Approx(4e-4));
  CHECK(f2.tangential.y == Approx(-(800 * 4e-4 + 1.0)));
}

TEST_CASE("hooke: Coulomb limit and history consistent with the limited force", "[contact][unit][hooke]") {
  auto p = hooke_params(1000, 800, 10, 5, 0.005);
  const auto g = geometry(1.9, Vec3{-0.5, 0.2, 0});
  SECTION("passive (default): the dashpot shrinks to the limit, then the spring alone slides") {
    REQUIRE(p.lammps == 0);
    real h[4] = {0, 0, 0, 0};
    const auto f = HookeLaw::compute(p, g, 1e-3, h);
    // Trial: spring -kt v dt = -0.16, dashpot -m* gamma_t v_t = -1.0, limit mu |F_n| = 0.525:
    // |spring| < limit, so F_t = spring + lambda dashpot at the limit and the spring is kept.
    CHECK(f.tangential.y == Approx(-0.525));
    CHECK(std::abs(f.tangential.x) < 1e-15);
    CHECK(h[1] == Approx(2e-4));
    // Keep sliding: the force stays at the limit; once the spring alone exceeds it, the stored
    // displacement carries exactly the limited force (kt |s| = 0.525) and the dashpot is off.
    for (int k = 0; k < 10; ++k) {
      const auto fk = HookeLaw::compute(p, g, 1e-3, h);
      CHECK(norm(fk.tangential) == Approx(0.525));
    }
    CHECK(h[1] == Approx(0.525 / 800));
    CHECK(-p.kt * h[1] == Approx(HookeLaw::compute(p, g, 1e-3, h).tangential.y));
  }
  SECTION("lammps: spring + dashpot scaled, the spring stored consistent with the total") {
    p.lammps = 1;
    real h[4] = {0, 0, 0, 0};
    const auto f = HookeLaw::compute(p, g, 1e-3, h);
    // |F_t| = mu |F_n| = 0.005 * 105, along -v_t
    CHECK(f.tangential.y == Approx(-0.525));
    CHECK(std::abs(f.tangential.x) < 1e-15);
    // kt s = -(F_t + m* gamma_t v_t) = -(-0.525 + 1.0)
    CHECK(h[1] == Approx(-0.475 / 800));
    // The stored s reproduces the limited force exactly.
    CHECK(-(p.kt * h[1] + 1.0 * p.gamma_t * 0.2) == Approx(f.tangential.y));
    // Keep sliding: the force stays at the limit.
    for (int k = 0; k < 10; ++k) {
      const auto fk = HookeLaw::compute(p, g, 1e-3, h);
      CHECK(norm(fk.tangential) == Approx(0.525));
    }
  }
}

TEST_CASE("hooke: shear history follows a rotating contact plane, magnitude kept", "[contact][unit][hooke]") {
  const auto p = hooke_params(1000, 800, 0, 0, 10.0);
  real h[4] = {0, 0, 0, 0};
  HookeLaw::compute(p, geometry(1.9, Vec3{0, 0.2, 0}), 1e-3, h);  // s = (0, 2e-4, 0)
  const real s0 = 2e-4;
  // Rotate n about z by 30 degrees, no relative motion: s must rotate with the plane.
  const real th = M_PI / 6;
  const Vec3 n{std::cos(th), std::sin(th), 0};
  const auto f = HookeLaw::compute(p, geometry(1.9, Vec3{0, 0, 0}, n), 1e-3, h);
  const Vec3 s{h[0], h[1], h[2]};
  CHECK(norm(s) == Approx(s0));
  CHECK(std::abs(dot(s, n)) < 1e-18);
  CHECK(s.x == Approx(-s0 * std::sin(th)));
  CHECK(s.y == Approx(s0 * std::cos(th)));
  CHECK(norm(f.tangential) == Approx(800 * s0));
}

TEST_CASE("hooke-no-history: dashpot-only tangential force, no history", "[contact][unit][hooke]") {
  static_assert(HookeNoHistoryLaw::history_size == 0, "gran/hooke keeps no per-pair history");
  static_assert(HookeLaw::history_size == 3, "gran/hooke/history keeps the shear displacement");
  HookeNoHistoryLaw::PairParams p;
  p.kn = 1000;
  p.gamma_n = 10;
  p.gamma_t = 5;
  p.mu = 1.0;
  const auto g = geometry(1.9, Vec3{-0.5, 0.2, 0});
  const auto f = HookeNoHistoryLaw::compute(p, g, 1e-3, nullptr);
  CHECK(f.force.x == Approx(105.0));
  CHECK(f.tangential.y == Approx(-1.0));  // -m* gamma_t v_t
  p.mu = 0.005;
  const auto f2 = HookeNoHistoryLaw::compute(p, g, 1e-3, nullptr);
  CHECK(f2.tangential.y == Approx(-0.525));
}

TEST_CASE("hertz (gran/hertz/history): every coefficient scaled by sqrt(delta R*)", "[contact][unit][hertz]") {
  HertzLaw::PairParams p;
  p.kn = 1000;
  p.kt = 800;
  p.gamma_n = 10;
  p.gamma_t = 5;
  p.mu = 1.0;
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(1.9, Vec3{-0.5, 0.2, 0});
  const real a = std::sqrt(0.1 * 0.5);
  const auto f = HertzLaw::compute(p, g, 1e-3, h);
  CHECK(f.force.x == Approx(a * (1000 * 0.1 + 10 * 0.5)));
  CHECK(f.tangential.y == Approx(-a * (800 * 2e-4 + 5 * 0.2)));
  CHECK(f.normal_stiffness == Approx(1.5 * 1000 * a));
  // Coulomb limit with the scaled coefficients. Passive (default): the spring (a k_t v dt =
  // 0.16 a) is below the limit (0.525 a), so it is kept and the dashpot shrinks.
  p.mu = 0.005;
  real h2[4] = {0, 0, 0, 0};
  const auto f2 = HertzLaw::compute(p, g, 1e-3, h2);
  CHECK(norm(f2.tangential) == Approx(0.005 * a * 105));
  CHECK(h2[1] == Approx(2e-4));
  // lammps: the history consistent with the limited spring + dashpot.
  p.lammps = 1;
  real h3[4] = {0, 0, 0, 0};
  const auto f3 = HertzLaw::compute(p, g, 1e-3, h3);
  CHECK(norm(f3.tangential) == Approx(0.005 * a * 105));
  CHECK(-a * (p.kt * h3[1] + p.gamma_t * 0.2) == Approx(f3.tangential.y));
}

TEST_CASE("hertz-mindlin: Hertz normal force and incremental Mindlin shear force", "[contact][unit][mindlin]") {
  static_assert(HertzMindlinLaw::history_size == 4, "shear force history and the last k_s");
  HertzMindlinLaw::PairParams p;
  p.E_star = 2.5e10;
  p.G_star = 1.1e10;
  p.mu = 0.3;
  // R = 0.01, m = 0.0117: R* = 0.005; overlap 1e-5.
  const real R = 0.01, m = 0.0117, delta = 1e-5, dt = 1e-7;
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(2 * R - delta, Vec3{-1.0, 0.05, 0}, {1, 0, 0}, R, m);
  const auto f = HertzMindlinLaw::compute(p, g, dt, h);
  const real Fn = 4.0 / 3.0 * 2.5e10 * std::sqrt(0.005) * std::pow(delta, 1.5);
  CHECK(f.force.x == Approx(Fn));  // no dashpot: independent of v_n
  CHECK(f.normal_stiffness == Approx(2 * 2.5e10 * std::sqrt(0.005 * delta)));
  const real ks = 8 * 1.1e10 * std::sqrt(0.005 * delta);
  CHECK(f.tangential.y == Approx(-ks * 0.05 * dt));
  CHECK(h[1] == Approx(-ks * 0.05 * dt));
  // The history is the force itself: a second step adds another increment.
  const auto f2 = HertzMindlinLaw::compute(p, g, dt, h);
  CHECK(f2.tangential.y == Approx(-2 * ks * 0.05 * dt));
}

TEST_CASE("hertz-mindlin: sliding reaches and stays at the Coulomb limit", "[contact][unit][mindlin]") {
  HertzMindlinLaw::PairParams p;
  p.E_star = 2.5e10;
  p.G_star = 1.1e10;
  p.mu = 0.3;
  const real R = 0.01, m = 0.0117, delta = 1e-5, dt = 1e-7;
  const real Fn = 4.0 / 3.0 * 2.5e10 * std::sqrt(0.005) * std::pow(delta, 1.5);
  const real ks = 8 * 1.1e10 * std::sqrt(0.005 * delta);
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(2 * R - delta, Vec3{0, 0, 0.5}, {1, 0, 0}, R, m);
  // Steps until the spring alone would exceed mu F_n.
  const int n_stick = static_cast<int>(std::floor(0.3 * Fn / (ks * 0.5 * dt)));
  REQUIRE(n_stick > 10);
  ContactForce f;
  for (int k = 1; k <= n_stick; ++k) {
    f = HertzMindlinLaw::compute(p, g, dt, h);
    REQUIRE(f.tangential.z == Approx(-k * ks * 0.5 * dt));  // linear growth while sticking
  }
  for (int k = 0; k < 20; ++k) {
    f = HertzMindlinLaw::compute(p, g, dt, h);
    CHECK(f.tangential.z == Approx(-0.3 * Fn));
    CHECK(h[2] == Approx(-0.3 * Fn));
  }
  // Reversal: unloads elastically from the limit by ks v dt per step.
  const auto gr = geometry(2 * R - delta, Vec3{0, 0, -0.5}, {1, 0, 0}, R, m);
  f = HertzMindlinLaw::compute(p, gr, dt, h);
  CHECK(f.tangential.z == Approx(-0.3 * Fn + ks * 0.5 * dt));
}

TEST_CASE("hertz-mindlin: rigid rotation of the contact plane keeps |F_s|", "[contact][unit][mindlin]") {
  HertzMindlinLaw::PairParams p;
  p.E_star = 2.5e10;
  p.G_star = 1.1e10;
  p.mu = 0.5;
  const real R = 0.01, m = 0.0117, delta = 1e-5, dt = 1e-7;
  real h[4] = {0, 0, 0, 0};
  // Load tangentially along y (a few steps), then stop.
  for (int k = 0; k < 50; ++k)
    HertzMindlinLaw::compute(p, geometry(2 * R - delta, Vec3{0, 0.2, 0}, {1, 0, 0}, R, m), dt, h);
  const Vec3 F0{h[0], h[1], h[2]};
  const real F0mag = norm(F0);
  REQUIRE(F0mag > 0);
  // Rotate the whole loaded pair about z in 200 steps of 0.9 degrees (180 degrees in all) with
  // no relative motion at the contact: the shear force turns with the plane, |F_s| unchanged.
  const int steps = 200;
  Vec3 fs;
  for (int k = 1; k <= steps; ++k) {
    const real th = M_PI * k / steps;
    const Vec3 n{std::cos(th), std::sin(th), 0};
    const auto f = HertzMindlinLaw::compute(p, geometry(2 * R - delta, Vec3{0, 0, 0}, n, R, m), dt, h);
    fs = f.tangential;
    REQUIRE(norm(fs) == Approx(F0mag).epsilon(1e-12));
    REQUIRE(std::abs(dot(fs, n)) < 1e-12 * F0mag);
  }
  // After a half turn about z, the force that pointed along -y points along +y.
  CHECK(fs.y == Approx(-F0.y).epsilon(1e-9));
  // A rotation about an axis in the plane (x -> z) also keeps the magnitude.
  for (int k = 1; k <= steps; ++k) {
    const real th = 0.5 * M_PI * k / steps;
    const Vec3 n{-std::cos(th), 0, std::sin(th)};
    const auto f = HertzMindlinLaw::compute(p, geometry(2 * R - delta, Vec3{0, 0, 0}, n, R, m), dt, h);
    REQUIRE(norm(f.tangential) == Approx(F0mag).epsilon(1e-12));
  }
}

TEST_CASE("materials: mixing rules give the hand-computed pair values", "[contact][unit][materials]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3), material("steel", 210e9, 0.30, 7800, 0.6)};
  ContactSettings c;
  c.law = ContactLawKind::hertz_mindlin;
  // Hand values: G_glass = 48e9 / 2.4 = 2.0e10, G_steel = 210e9 / 2.6 = 8.0769230769e10.
  // E* = 1 / (0.96 / 48e9 + 0.91 / 210e9), G* = 1 / (1.8 / 2.0e10 + 1.7 / 8.0769230769e10).
  const real E_gs = 4.10958904e10;
  const real G_gs = 9.0051457976e9;
  const real E_gg = 48e9 / (2 * 0.96);  // 2.5e10
  const real G_gg = 2.0e10 / (2 * 1.8);
  CHECK(shear_modulus_of(mats[0]) == Approx(2.0e10));
  CHECK(effective_youngs_modulus(mats[0], mats[1]) == Approx(E_gs));
  CHECK(effective_shear_modulus(mats[0], mats[1]) == Approx(G_gs));

  const auto pgs = pair_params<HertzMindlinLaw>(c, mats, 0, 1);
  const auto psg = pair_params<HertzMindlinLaw>(c, mats, 1, 0);
  const auto pgg = pair_params<HertzMindlinLaw>(c, mats, 0, 0);
  CHECK(pgs.E_star == Approx(E_gs));
  CHECK(pgs.G_star == Approx(G_gs));
  CHECK(psg.E_star == pgs.E_star);
  CHECK(pgg.E_star == Approx(E_gg));
  CHECK(pgg.G_star == Approx(G_gg));
  CHECK(pgs.mu == Approx(std::sqrt(0.3 * 0.6)));  // geometric mean
  CHECK(pgg.mu == Approx(0.3));

  // The force of a glass (R 10 mm) - steel (R 5 mm) pair at 20 um overlap, by hand.
  const real Ri = 0.01, Rj = 0.005, delta = 2e-5;
  const real Rs = Ri * Rj / (Ri + Rj);
  const auto g = make_pair_geometry(Vec3{Ri + Rj - delta, 0, 0}, Ri + Rj - delta, Ri, Rj, 0.01, 0.004, Vec3{0, 0, 0},
                                    Vec3{0, 0, 0}, Vec3{0, 0, 0}, Vec3{0, 0, 0});
  real h[4] = {0, 0, 0, 0};
  const auto f = HertzMindlinLaw::compute(pgs, g, 1e-7, h);
  CHECK(f.force.x == Approx(4.0 / 3.0 * 4.10958904e10 * std::sqrt(Rs) * std::pow(delta, 1.5)));

  // Per-pair override, either order; the table on the device holds the same values.
  c.friction_overrides.push_back({1, 0, 0.11});
  CHECK(pair_friction(c, mats, 0, 1) == Approx(0.11));
  CHECK(pair_friction(c, mats, 1, 0) == Approx(0.11));
  CHECK(pair_friction(c, mats, 1, 1) == Approx(0.6));
  auto table = make_pair_table<HertzMindlinLaw>(c, mats);
  auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), table);
  REQUIRE(ht.extent(0) == 2);
  CHECK(ht(0, 1).mu == Approx(0.11));
  CHECK(ht(1, 0).E_star == Approx(E_gs));
  CHECK(ht(1, 1).G_star == Approx(8.0769230769e10 / (2 * 1.7)));

  // A wall of steel: grain material rows mixed with the wall material.
  auto wall = make_wall_table<HertzMindlinLaw>(c, mats, 1);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), wall);
  CHECK(hw(0).E_star == Approx(E_gs));
  CHECK(hw(0).mu == Approx(0.11));
  CHECK(hw(1).E_star == Approx(210e9 / (2 * 0.91)));

  // Hooke takes kn etc from the settings and friction from the materials.
  ContactSettings ch;
  ch.kn = 1e5;
  ch.kt = 2e4;
  ch.gamma_n = 50;
  ch.gamma_t = 25;
  const auto ph = pair_params<HookeLaw>(ch, mats, 0, 1);
  CHECK(ph.kn == 1e5);
  CHECK(ph.kt == 2e4);
  CHECK(ph.gamma_n == 50);
  CHECK(ph.gamma_t == 25);
  CHECK(ph.mu == Approx(std::sqrt(0.18)));
}

TEST_CASE("materials: shear modulus given instead of Young's modulus", "[contact][unit][materials]") {
  Material m;
  m.shear_modulus = 2.9e10;
  m.poisson_ratio = 0.2;
  m.density = 2500;
  CHECK(youngs_modulus_of(m) == Approx(2 * 2.9e10 * 1.2));
  MaterialList mats{m};
  ContactSettings c;
  c.law = ContactLawKind::hertz_mindlin;
  const auto p = pair_params<HertzMindlinLaw>(c, mats, 0, 0);
  CHECK(p.E_star == Approx(2 * 2.9e10 * 1.2 / (2 * 0.96)));
  CHECK(p.G_star == Approx(2.9e10 / (2 * 1.8)));
}

TEST_CASE("validation: bad inputs are InputErrors naming the key", "[contact][unit][validation]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e5;
  REQUIRE_NOTHROW(validate_contact(c, mats));
  c.kn = 0;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "kn"));
  c.kn = 1e5;
  c.kt = -1;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "kt"));
  c.kt = 0;
  c.gamma_n = -1;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "gamma_n"));
  c.gamma_n = 0;
  c.gamma_t = -1;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "gamma_t"));
  c.gamma_t = 0;
  mats[0].friction = -0.1;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "friction"));
  mats[0].friction = 0.3;
  c.friction_overrides.push_back({0, 3, 0.2});
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "friction override"));
  c.friction_overrides.clear();

  c.law = ContactLawKind::hertz_mindlin;
  REQUIRE_NOTHROW(validate_contact(c, mats));
  mats[0].poisson_ratio = 0.5;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "poisson_ratio"));
  mats[0].poisson_ratio = -1.0;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "poisson_ratio"));
  mats[0].poisson_ratio = 0.2;
  mats[0].youngs_modulus = 0;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "youngs_modulus"));
  mats[0].shear_modulus = 2e10;
  REQUIRE_NOTHROW(validate_contact(c, mats));
  mats[0].youngs_modulus = 50e9;  // inconsistent with G and nu
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "youngs_modulus"));
  CHECK(throws_naming([&] { validate_contact(c, MaterialList{}); }, "material"));
}

TEST_CASE("critical time step: spring and Rayleigh figures", "[contact][unit][timestep]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3), material("limestone", 20e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e5;
  const auto e1 = critical_time_step(c, mats, 0.001, 1e-5);
  // Two of the lightest grains: reduced mass m* = m_min / 2 (docs/verification.md).
  CHECK(e1.critical_dt == Approx(2 * std::sqrt(0.5e-5 / 1e5)));
  CHECK(e1.basis.find("spring") != std::string::npos);

  c.law = ContactLawKind::hertz_mindlin;
  const auto e2 = critical_time_step(c, mats, 0.01, 1e-3);
  // glass: G = 2e10; limestone: G = 8e9 -> limestone is slower: T_R = pi R sqrt(rho/G)/(...)
  const real tg = M_PI * 0.01 * std::sqrt(2800 / 2e10) / (0.1631 * 0.20 + 0.8766);
  const real tl = M_PI * 0.01 * std::sqrt(2500 / 8e9) / (0.1631 * 0.25 + 0.8766);
  CHECK(e2.critical_dt == Approx(std::min(tg, tl)));
  CHECK(e2.critical_dt == Approx(1.292843e-5).epsilon(1e-5));
  CHECK(e2.basis.find("Rayleigh") != std::string::npos);

  c.law = ContactLawKind::hertz;
  const auto e3 = critical_time_step(c, mats, 0.01, 1e-3);
  const real k = 1.5 * 1e5 * std::sqrt(0.05 * 0.01 * 0.005);
  CHECK(e3.critical_dt == Approx(2 * std::sqrt(0.5e-3 / k)));
}

TEST_CASE("critical time step: the rolling spring governs above mu_r = 1 / sqrt(1.25 kappa_r)",
          "[contact][unit][timestep][rolling]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e5;
  const real normal = 2 * std::sqrt(0.5e-5 / 1e5);
  mats[0].rolling_friction = 0.5;  // sqrt(1.25 * 2.25) * 0.5 = 0.84: the normal spring governs
  CHECK(critical_time_step(c, mats, 0.001, 1e-5).critical_dt == Approx(normal));
  mats[0].rolling_friction = 1.0;  // a grain on a wall: omega_r = 1.677 omega_n
  const auto e = critical_time_step(c, mats, 0.001, 1e-5);
  CHECK(e.critical_dt == Approx(normal / std::sqrt(1.25 * 2.25)));
  CHECK(e.basis.rfind("rolling spring: ", 0) == 0);
  c.rolling_stiffness_factor = 0.5;  // sqrt(0.625) < 1
  CHECK(critical_time_step(c, mats, 0.001, 1e-5).critical_dt == Approx(normal));
}

TEST_CASE("critical time step: the tangential spring with rotation governs above k_t = 2 k_n / 7",
          "[contact][unit][timestep]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e5;
  c.kt = 0.28 * c.kn;  // below 2/7: the normal spring governs
  auto e = critical_time_step(c, mats, 0.001, 1e-5);
  CHECK(e.critical_dt == Approx(2 * std::sqrt(0.5e-5 / 1e5)));
  CHECK(e.basis.rfind("spring: ", 0) == 0);
  // k_t = k_n: tangential mode of two solid spheres, m_t = m I / (I + m R^2) / 2 = m / 7.
  c.kt = c.kn;
  e = critical_time_step(c, mats, 0.001, 1e-5);
  CHECK(e.critical_dt == Approx(2 * std::sqrt(1e-5 / 7 / 1e5)));
  CHECK(e.basis.rfind("tangential spring: ", 0) == 0);
  // hooke-no-history has no tangential spring: k_t is not a mode.
  c.law = ContactLawKind::hooke_no_history;
  CHECK(critical_time_step(c, mats, 0.001, 1e-5).critical_dt == Approx(2 * std::sqrt(0.5e-5 / 1e5)));
  // hertz: both springs at the reference overlap, k_t a against 1.5 k_n a.
  c.law = ContactLawKind::hertz;
  const real a = std::sqrt(0.05 * 0.01 * 0.005);
  e = critical_time_step(c, mats, 0.01, 1e-3);
  CHECK(e.critical_dt == Approx(2 * std::sqrt(1e-3 / 7 / (1e5 * a))));
  CHECK(e.basis.rfind("tangential spring: ", 0) == 0);

  // Velocity Verlet on the tangential mode itself (two grains, spring k_t with rotation): the
  // step 0.95 x this limit stays bounded, 1.05 x grows.
  auto grows = [&](real frac) {
    HookeLaw::PairParams p = hooke_params(1e5, 1e5, 0, 0, 100);
    const real R = 0.001, m = 1e-5, I = 0.4 * m * R * R;
    const real dt = frac * 2 * std::sqrt(m / 7 / p.kt);
    // Grain i at +x, j at -x, centres held (the pure tangential mode): y velocities, z spins.
    real vi = 1e-3, vj = -1e-3, wi = 0, wj = 0;
    real h[4] = {0, 0, 0, 0};
    real e0 = 0, emax = 0;
    for (int k = 0; k < 500; ++k) {
      const ContactGeometry g = make_pair_geometry(Vec3{1.99 * R, 0, 0}, 1.99 * R, R, R, m, m, Vec3{0, vi, 0},
                                                   Vec3{0, vj, 0}, Vec3{0, 0, wi}, Vec3{0, 0, wj});
      const auto f = HookeLaw::compute(p, g, dt, h);
      const real tz = -R * cross(g.n, f.tangential).z;  // torque on each grain
      vi += dt * f.tangential.y / m;
      vj -= dt * f.tangential.y / m;
      wi += dt * tz / I;
      wj += dt * tz / I;
      const real en =
          0.5 * m * (vi * vi + vj * vj) + 0.5 * I * (wi * wi + wj * wj) + 0.5 * p.kt * norm2(Vec3{h[0], h[1], h[2]});
      if (k == 0) e0 = en;
      emax = std::max(emax, en);
    }
    return emax / e0;
  };
  CHECK(grows(0.95) < 10);
  CHECK(grows(1.05) > 1e3);
}

TEST_CASE("hertz-mindlin-damped: restitution dashpots (LIGGGHTS hertz form)", "[contact][unit][mindlin]") {
  static_assert(HertzMindlinDampedLaw::history_size == 4, "elastic shear force history and the last k_s");
  MaterialList mats{material("a", 48e9, 0.20, 2800, 0.3), material("b", 48e9, 0.20, 2800, 0.3)};
  mats[0].restitution = 0.5;
  mats[1].restitution = 0.8;
  ContactSettings c;
  c.law = ContactLawKind::hertz_mindlin;
  REQUIRE(restitution_given(mats));
  const auto p = pair_params<HertzMindlinDampedLaw>(c, mats, 0, 1);
  const real e = std::sqrt(0.5 * 0.8);
  const real beta = -std::log(e) / std::sqrt(std::log(e) * std::log(e) + M_PI * M_PI);
  CHECK(p.beta == Approx(beta));
  CHECK(p.beta_t == Approx(beta));
  CHECK(p.E_star == Approx(2.5e10));
  CHECK(restitution_beta(1.0) == 0.0);

  const real R = 0.01, m = 0.0117, delta = 1e-5, dt = 1e-7;
  real h[4] = {0, 0, 0, 0};
  const auto g = geometry(2 * R - delta, Vec3{-1.0, 0.05, 0}, {1, 0, 0}, R, m);
  const auto f = HertzMindlinDampedLaw::compute(p, g, dt, h);
  const real ms = m / 2, a = std::sqrt(0.005 * delta);
  const real Sn = 2 * 2.5e10 * a, St = 8 * p.G_star * a;
  const real gn = 2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(Sn * ms);
  const real gt = 2 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(St * ms);
  CHECK(f.force.x == Approx(4.0 / 3.0 * 2.5e10 * a * delta + gn * 1.0));
  CHECK(f.tangential.y == Approx(-St * 0.05 * dt - gt * 0.05));
  CHECK(h[1] == Approx(-St * 0.05 * dt));  // the history keeps the elastic part only

  // Sliding, passive limit (default): the total force sits at mu |F_n|; the elastic part is
  // below the limit, so it is kept and the dashpot shrinks.
  auto ps = p;
  ps.mu = 1e-3;
  REQUIRE(ps.lammps == 0);
  real hs[4] = {0, 0, 0, 0};
  const auto fsl = HertzMindlinDampedLaw::compute(ps, g, dt, hs);
  CHECK(norm(fsl.tangential) == Approx(1e-3 * f.force.x));
  CHECK(hs[1] == Approx(-St * 0.05 * dt));
  // tangential_limit = "lammps": the history keeps F_t + gamma_t v_t.
  ps.lammps = 1;
  real hl[4] = {0, 0, 0, 0};
  const auto fl = HertzMindlinDampedLaw::compute(ps, g, dt, hl);
  CHECK(norm(fl.tangential) == Approx(1e-3 * f.force.x));
  CHECK(hl[1] == Approx(fl.tangential.y + gt * 0.05));

  // Some materials with, some without restitution: an InputError naming the key.
  mats[1].restitution = -1;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "restitution"));
  mats[1].restitution = 1.5;
  CHECK(throws_naming([&] { validate_contact(c, mats); }, "restitution"));
}

TEST_CASE("law dispatch: one closed list of laws for every factory", "[contact][unit][dispatch]") {
  MaterialList mats{material("glass", 48e9, 0.20, 2800, 0.3)};
  ContactSettings c;
  c.kn = 1e5;
  const auto picked = [&] {
    return dispatch_law(c, mats, [](auto tag) { return std::string(decltype(tag)::type::name); });
  };
  c.law = ContactLawKind::hooke;
  CHECK(picked() == "hooke");
  c.law = ContactLawKind::hooke_no_history;
  CHECK(picked() == "hooke-no-history");
  c.law = ContactLawKind::hertz;
  CHECK(picked() == "hertz");
  c.law = ContactLawKind::hertz_mindlin;
  CHECK(picked() == "hertz-mindlin");
  mats[0].restitution = 0.5;
  CHECK(picked() == "hertz-mindlin-damped");
  mats.push_back(material("steel", 210e9, 0.3, 7800, 0.4));  // no restitution: some but not all
  CHECK(throws_naming([&] { picked(); }, "restitution"));
}

// Two grains spun together rigidly about their contact normal (w_i = w_j = Omega n, no relative
// motion): the stored tangential history turns with them, so it is constant in the co-rotating
// frame and its energy is constant. Rotation about +x by theta takes (0, s, 0) to
// (0, s cos theta, s sin theta).
TEST_CASE("tangential history turns with the pair's common spin about the normal", "[contact][unit][spin]") {
  const real R = 0.5, m = 2, Omega = 10, dt = 1e-4;  // Omega dt = 1e-3 rad per step
  const Vec3 n{1, 0, 0}, w = Omega * n;
  const int steps = 1000;  // 1 rad in all
  const real th = steps * Omega * dt;
  auto spun = [&](real delta) {
    const ContactGeometry g =
        make_pair_geometry((2 * R - delta) * n, 2 * R - delta, R, R, m, m, Vec3{0, 0, 0}, Vec3{0, 0, 0}, w, w);
    REQUIRE(norm(g.v_t) == 0);
    CHECK(g.spin_n == Approx(Omega));
    return g;
  };
  auto check_turned = [&](const real* h, real s0) {
    CHECK(std::abs(h[0]) < 1e-12 * s0);
    CHECK(h[1] == Approx(s0 * std::cos(th)).margin(1e-6 * s0));
    CHECK(h[2] == Approx(s0 * std::sin(th)).margin(1e-6 * s0));
    CHECK(std::hypot(h[1], h[2]) == Approx(s0).epsilon(1e-12));  // elastic energy kept
  };
  SECTION("hooke contact: shear displacement") {
    const auto p = hooke_params(1000, 800, 10, 5, 10.0);
    const auto g = spun(0.01);
    const real s0 = 1e-4;
    real h[4] = {0, s0, 0, 0};
    for (int k = 0; k < steps; ++k) {
      const auto f = HookeLaw::compute(p, g, dt, h);
      CHECK(norm(f.tangential) == Approx(800 * s0).epsilon(1e-12));
    }
    check_turned(h, s0);
  }
  SECTION("hertz-mindlin-damped contact: elastic shear force") {
    MaterialList mats{material("a", 48e9, 0.20, 2800, 0.3)};
    mats[0].restitution = 0.5;
    ContactSettings c;
    c.law = ContactLawKind::hertz_mindlin;
    const auto p = pair_params<HertzMindlinDampedLaw>(c, mats, 0, 0);
    const auto g = spun(1e-4);
    const real f0 = 1e-3 * HertzMindlinDampedLaw::compute(p, g, dt, std::array<real, 4>{}.data()).force.x;
    real h[4] = {0, f0, 0, 0};
    for (int k = 0; k < steps; ++k) HertzMindlinDampedLaw::compute(p, g, dt, h);
    check_turned(h, f0);
  }
  SECTION("parallel bond: shear force and bending moment") {
    BondParams bp;
    bp.kn = 1e9;
    bp.ks = 4e8;
    bp.sigma_c = 1e20;
    bp.tau_c = 1e20;
    real st[ParallelBond::state_size];
    const real r = 2 * R;
    ParallelBond::install(r, st);
    const real F0 = 3.0, M0 = 0.2, Mn0 = 0.05;
    st[ParallelBond::fs + 1] = F0;
    st[ParallelBond::ms + 1] = M0;
    st[ParallelBond::mn] = Mn0;
    for (int k = 0; k < steps; ++k) {
      const BondResult br = ParallelBond::compute(bp, n, r, R, R, Vec3{0, 0, 0}, Vec3{0, 0, 0}, w, w, dt, st);
      REQUIRE(br.mode == bond_intact);
    }
    check_turned(st + ParallelBond::fs, F0);
    check_turned(st + ParallelBond::ms, M0);
    CHECK(st[ParallelBond::mn] == Mn0);  // no relative twist
  }
}

TEST_CASE("EPSD rolling and twisting: spring, limit, dashpot off at the limit, rescale", "[contact][unit][rolling]") {
  using Law = WithRolling<HookeLaw>;
  static_assert(Law::has_rolling && !HookeLaw::has_rolling, "only the rolling law has the part");
  static_assert(Law::history_size == HookeLaw::history_size + 6, "6 rolling values");
  Law::PairParams p;
  p.kn = 1000;
  p.mu = 0;
  p.mu_r = 0.2;
  p.eta_r = 0.5;
  p.mu_tw = 0.4;
  p.eta_tw = 0.5;
  p.kappa_r = 2.25;
  p.kappa_tw = 0.5;
  // delta = 0.1, R* = 0.5, F_n = 100; k_r = 2.25 * 1000 * (0.2 * 0.5)^2 = 22.5, limit 0.2 * 0.5 * 100 = 10;
  // a^2 = 0.05: k_tw = 0.5 * 1000 * 0.05 = 25, limit 0.4 sqrt(0.05) 100 = 8.944.
  ContactGeometry g = geometry(1.9, Vec3{0, 0, 0});
  add_rotation_geometry(g, Vec3{0, 2, 1}, Vec3{0, 0, 0}, 1, 1, 2, 2);
  const real Ir = 0.5 * 1.4 * 2, It = 0.5 * 0.4 * 2;  // two spheres of m = 2, R = 1
  CHECK(g.I_roll == Approx(Ir));
  CHECK(g.I_twist == Approx(It));
  g.w_rel = Vec3{0.1, 0.2, 0};  // rolling (0, 0.2, 0), twisting 0.1 about n = +x
  real h[Law::history_size] = {};
  const real dt = 1e-3;
  auto f = Law::compute(p, g, dt, h);
  const real* roll = h + Law::rolling_offset;
  CHECK(roll[1] == Approx(-22.5 * 0.2 * dt));
  CHECK(roll[3] == Approx(-25 * 0.1 * dt));
  CHECK(roll[4] == Approx(22.5));
  CHECK(roll[5] == Approx(25));
  // below the limits: spring + dashpot 2 eta sqrt(I k)
  CHECK(f.moment.y == Approx(-22.5 * 0.2 * dt - 2 * 0.5 * std::sqrt(Ir * 22.5) * 0.2));
  CHECK(f.moment.x == Approx(-25 * 0.1 * dt - 2 * 0.5 * std::sqrt(It * 25) * 0.1));
  // many steps: both springs at their limits, no dashpot
  for (int s = 0; s < 5000; ++s) f = Law::compute(p, g, dt, h);
  CHECK(f.moment.y == Approx(-10));
  CHECK(f.moment.x == Approx(-0.4 * std::sqrt(0.05) * 100));
  CHECK(std::abs(f.moment.z) < 1e-12);
  // a wall partner (mj = 0): the grain's inertias about the contact point and its centre
  ContactGeometry gw = geometry(1.9, Vec3{0, 0, 0});
  add_rotation_geometry(gw, Vec3{0, 1, 0}, Vec3{0, 0, 0}, 1, 0, 2, 0);
  CHECK(gw.I_roll == Approx(2.8));
  CHECK(gw.I_twist == Approx(0.8));
  // spring within the limit, spring + dashpot beyond it: the dashpot reduced to the limit
  real h2[Law::history_size] = {};
  g.w_rel = Vec3{0, 20, 0};  // dashpot 2 * 0.5 * sqrt(1.4 * 22.5) * 20 = 112 > 10
  const auto fd = Law::compute(p, g, dt, h2);
  CHECK(fd.moment.y == Approx(-10));
  CHECK(h2[Law::rolling_offset + 1] == Approx(-22.5 * 20 * dt));  // the spring kept
  // a softer contact (the stiffness falls) scales the stored torques by k_new / k_old
  p.kappa_r = 2.25 / 2;
  p.kappa_tw = 0.25;
  g.w_rel = Vec3{0, 0, 0};
  f = Law::compute(p, g, dt, h);
  CHECK(roll[1] == Approx(-5));
  CHECK(roll[3] == Approx(-0.5 * 0.4 * std::sqrt(0.05) * 100));
}

TEST_CASE("Hertzian tangential springs: the force is kept on loading and falls with the stiffness on unloading",
          "[contact][unit][hertz][rescale]") {
  // hertz-mindlin: stored shear force F_s, k_s = 8 G* a; unloading from delta 0.1 to 0.05 scales
  // F_s by a_new / a_old = sqrt(1/2) (mindlin_rescale); "lammps" keeps it.
  MaterialList mats{material("a", 1e7, 0.25, 2800, 10.0)};
  ContactSettings c;
  c.law = ContactLawKind::hertz_mindlin;
  for (bool lammps : {false, true}) {
    c.tangential_limit = lammps ? TangentialLimit::lammps : TangentialLimit::passive;
    const auto p = pair_params<HertzMindlinLaw>(c, mats, 0, 0);
    real h[4] = {0, 0, 0, 0};
    HertzMindlinLaw::compute(p, geometry(1.9, Vec3{0, 0.2, 0}), 1e-3, h);
    const real f1 = h[1];
    REQUIRE(f1 < 0);
    HertzMindlinLaw::compute(p, geometry(1.95, Vec3{0, 0, 0}), 1e-3, h);  // unload
    CHECK(h[1] == Approx(lammps ? f1 : f1 * std::sqrt(0.5)));
    HertzMindlinLaw::compute(p, geometry(1.9, Vec3{0, 0, 0}), 1e-3, h);  // reload: force kept
    CHECK(h[1] == Approx(lammps ? f1 : f1 * std::sqrt(0.5)));
  }
  // hertz: stored displacement s, F_t = -a k_t s; loading from delta 0.05 to 0.1 scales s by
  // a_old / a_new (the force kept); unloading keeps s (the force falls with a); "lammps" keeps s.
  for (bool lammps : {false, true}) {
    HertzLaw::PairParams p;
    p.kn = 1000;
    p.kt = 800;
    p.mu = 10;
    p.lammps = lammps ? 1 : 0;
    real h[4] = {0, 0, 0, 0};
    const auto f1 = HertzLaw::compute(p, geometry(1.95, Vec3{0, 0.2, 0}), 1e-3, h);
    const real s1 = h[1];
    const auto f2 = HertzLaw::compute(p, geometry(1.9, Vec3{0, 0, 0}), 1e-3, h);  // load
    CHECK(h[1] == Approx(lammps ? s1 : s1 * std::sqrt(0.5)));
    CHECK(f2.tangential.y == Approx(lammps ? f1.tangential.y * std::sqrt(2.0) : f1.tangential.y));
    const auto f3 = HertzLaw::compute(p, geometry(1.95, Vec3{0, 0, 0}), 1e-3, h);  // unload
    CHECK(f3.tangential.y == Approx(f2.tangential.y * std::sqrt(0.5)));
  }
}
