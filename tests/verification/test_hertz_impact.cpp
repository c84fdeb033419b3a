// Hertz normal impact: peak force, peak overlap and contact duration of undamped
// head-on collisions against the closed forms
//   delta_max = (15 m* v0^2 / (16 E* sqrt(R*)))^(2/5),  F_max = (4/3) E* sqrt(R*) delta_max^1.5,
//   t_c = 2.868 (m*^2 / (R* E*^2 v0))^(1/5),
// and Chung & Ooi (2011) benchmark Test 1 (two identical spheres R = 10 mm at +-10 m/s).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include "contact/material_table.hpp"
#include "impact_harness.hpp"

using namespace kdem;
using namespace kdem::verification;
using Catch::Approx;

namespace {

Material material(const char* name, real E, real nu, real rho, real mu) {
  Material m;
  m.name = name;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = rho;
  m.friction = mu;
  return m;
}

}  // namespace

TEST_CASE("hertz-mindlin impact of unequal grains of two materials vs closed forms (0.5 %)",
          "[verification][hertz][impact]") {
  ImpactCase c;
  c.materials = {material("glass", 48e9, 0.20, 2800, 0.3), material("steel", 210e9, 0.30, 7800, 0.4)};
  c.contact.law = ContactLawKind::hertz_mindlin;
  c.R1 = 0.005;
  c.R2 = 0.008;
  c.mat1 = 0;
  c.mat2 = 1;
  const real v0 = 1.5;
  c.v1 = Vec3{1.0, 0, 0};
  c.v2 = Vec3{1.0 - v0, 0, 0};
  // Hand-computed mixing (independent of the library): E* of glass-steel.
  const real E_star = 1.0 / (0.96 / 48e9 + 0.91 / 210e9);
  const real R_star = 0.005 * 0.008 / 0.013;
  const real m1 = sphere_mass(2800, 0.005), m2 = sphere_mass(7800, 0.008);
  const real m_star = m1 * m2 / (m1 + m2);
  const auto cf = hertz_closed_form(E_star, R_star, m_star, v0);
  c.dt = cf.duration / 2000;
  const auto r = run_impact(c);
  REQUIRE(r.separated);
  INFO("F " << r.peak_force << " / " << cf.peak_force << ", delta " << r.peak_overlap << " / " << cf.peak_overlap
            << ", t_c " << r.duration << " / " << cf.duration);
  CHECK(r.peak_force == Approx(cf.peak_force).epsilon(0.005));
  CHECK(r.peak_overlap == Approx(cf.peak_overlap).epsilon(0.005));
  CHECK(r.duration == Approx(cf.duration).epsilon(0.005));
  // Undamped: relative normal velocity reversed (restitution 1), momentum conserved.
  CHECK((r.v2_after.x - r.v1_after.x) / v0 == Approx(1.0).epsilon(0.005));
  CHECK(r.momentum_error < 1e-12);
}

TEST_CASE("hertz (gran/hertz/history) undamped impact: E* = 3 k_n / 4 closed forms (0.5 %)",
          "[verification][hertz][impact]") {
  ImpactCase c;
  c.materials = {material("grain", 0, 0, 2500, 0.5)};
  c.contact.law = ContactLawKind::hertz;
  c.contact.kn = 2e9;  // F = kn delta sqrt(delta R*)
  c.contact.kt = 2.0 / 7.0 * 2e9;
  c.R1 = c.R2 = 0.002;
  const real v0 = 0.8;
  c.v1 = Vec3{0.5 * v0, 0, 0};
  c.v2 = Vec3{-0.5 * v0, 0, 0};
  const real m_star = 0.5 * sphere_mass(2500, 0.002);
  const auto cf = hertz_closed_form(0.75 * 2e9, 0.001, m_star, v0);
  c.dt = cf.duration / 2000;
  const auto r = run_impact(c);
  REQUIRE(r.separated);
  CHECK(r.peak_force == Approx(cf.peak_force).epsilon(0.005));
  CHECK(r.peak_overlap == Approx(cf.peak_overlap).epsilon(0.005));
  CHECK(r.duration == Approx(cf.duration).epsilon(0.005));
}

TEST_CASE("Chung & Ooi (2011) Test 1: glass and limestone spheres at +-10 m/s (1 %)",
          "[verification][hertz][impact][chung-ooi]") {
  struct Row {
    const char* name;
    real E, nu, rho;
    real force, overlap, duration;  // published: N, m, s
  };
  const Row rows[] = {{"glass", 48e9, 0.20, 2800, 10.70e3, 274e-6, 40.3e-6},
                      {"limestone", 20e9, 0.25, 2500, 7.11e3, 368e-6, 54.2e-6}};
  for (const Row& row : rows) {
    ImpactCase c;
    c.materials = {material(row.name, row.E, row.nu, row.rho, 0.35)};
    c.contact.law = ContactLawKind::hertz_mindlin;
    c.R1 = c.R2 = 0.01;
    c.v1 = Vec3{10, 0, 0};
    c.v2 = Vec3{-10, 0, 0};
    c.dt = 2e-8;  // ~2000 steps per contact; Rayleigh time T_R ~ 13 us (glass)
    const auto r = run_impact(c);
    REQUIRE(r.separated);
    INFO(row.name << ": F " << r.peak_force << ", delta " << r.peak_overlap << ", t_c " << r.duration);
    CHECK(r.peak_force == Approx(row.force).epsilon(0.01));
    CHECK(r.peak_overlap == Approx(row.overlap).epsilon(0.01));
    CHECK(r.duration == Approx(row.duration).epsilon(0.01));
  }
}

TEST_CASE("hertz-mindlin with restitution: e as given, independent of impact speed",
          "[verification][hertz][impact][restitution]") {
  // gamma_n = 2 sqrt(5/6) beta sqrt(S_n m*) with the normal force not clipped (LAMMPS/LIGGGHTS
  // default) returns the requested e to < 1e-4 at every speed (the Hertz viscoelastic impact is
  // self-similar). Clipping the tensile end would give e = 0.550 here instead of 0.5.
  // (../shared/peers quotes LIGGGHTS' measured e = 0.5016 for 0.5 in its dense scene's setup.)
  double e_first = -1;
  for (const real v0 : {0.1, 1.0, 5.0}) {
    ImpactCase c;
    Material m = material("glass", 48e9, 0.20, 2800, 0.3);
    m.restitution = 0.5;
    c.materials = {m};
    c.contact.law = ContactLawKind::hertz_mindlin;
    c.R1 = c.R2 = 0.005;
    c.v1 = Vec3{0.5 * v0, 0, 0};
    c.v2 = Vec3{-0.5 * v0, 0, 0};
    const real m_star = 0.5 * sphere_mass(2800, 0.005);
    const auto cf = hertz_closed_form(48e9 / (2 * 0.96), 0.0025, m_star, v0);
    c.dt = cf.duration / 4000;
    const auto r = run_impact(c);
    REQUIRE(r.separated);
    const real e = (r.v2_after.x - r.v1_after.x) / v0;
    INFO("v0 = " << v0 << ": e = " << e << ", t_c / t_c(undamped) = " << r.duration / cf.duration);
    CHECK(e == Approx(0.5).epsilon(0.005));
    if (e_first < 0) e_first = e;
    CHECK(e == Approx(e_first).epsilon(1e-4));
  }
}
