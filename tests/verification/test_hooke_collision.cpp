// Two-grain Hooke (gran/hooke/history) head-on collisions against the damped-oscillator closed
// forms. With F_n = k_n delta - m* gamma_n v_n (LAMMPS: gamma_n is a rate, times m*)
// the overlap obeys delta'' + gamma_n delta' + (k_n/m*) delta = 0, so with
//   omega_0^2 = k_n / m*,  omega_d = sqrt(omega_0^2 - gamma_n^2 / 4):
//   contact duration t_c = pi / omega_d   (the law does not clip the tensile end of the dashpot
//                                           force, as LAMMPS, so contact ends at delta = 0),
//   restitution       e  = exp(-gamma_n pi / (2 omega_d)).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include "impact_harness.hpp"

using namespace kdem;
using namespace kdem::verification;
using Catch::Approx;

namespace {

ImpactCase hooke_case(real gamma_n, real v0, int steps_per_contact) {
  ImpactCase c;
  Material m;
  m.name = "grain";
  m.density = 2500;
  m.friction = 0.5;
  c.materials = {m};
  c.contact.law = ContactLawKind::hooke;
  c.contact.kn = 1e5;
  c.contact.kt = 2.0 / 7.0 * 1e5;
  c.contact.gamma_n = gamma_n;
  c.contact.gamma_t = 0.5 * gamma_n;
  c.R1 = c.R2 = 0.01;
  c.v1 = Vec3{0.5 * v0, 0, 0};
  c.v2 = Vec3{-0.5 * v0, 0, 0};
  const real mstar = 0.5 * sphere_mass(2500, 0.01);
  c.dt = M_PI * std::sqrt(mstar / 1e5) / steps_per_contact;
  return c;
}

}  // namespace

TEST_CASE("hooke collision, undamped: duration pi sqrt(m*/k_n), restitution 1", "[verification][hooke][collision]") {
  const real v0 = 1.0;
  const auto c = hooke_case(0, v0, 2000);
  const real mstar = 0.5 * sphere_mass(2500, 0.01);
  const auto r = run_impact(c);
  REQUIRE(r.separated);
  const real tc = M_PI * std::sqrt(mstar / 1e5);
  const real e = (r.v2_after.x - r.v1_after.x) / v0;
  INFO("duration " << r.duration << " vs " << tc << ", e = " << e);
  CHECK(r.duration == Approx(tc).epsilon(0.005));
  CHECK(e == Approx(1.0).epsilon(0.005));
  // Peak overlap v0 / omega_0 and force k_n v0 / omega_0 (undamped).
  const real w0 = std::sqrt(1e5 / mstar);
  CHECK(r.peak_overlap == Approx(v0 / w0).epsilon(0.005));
  CHECK(r.peak_force == Approx(1e5 * v0 / w0).epsilon(0.005));
  CHECK(r.momentum_error < 1e-12);
  // Head-on: no tangential motion, no spin.
  CHECK(std::abs(r.v1_after.y) < 1e-14);
  CHECK(std::abs(r.w1_after.z) < 1e-14);
}

TEST_CASE("hooke collision, damped: restitution exp(-gamma_n pi / (2 omega_d)), duration pi/omega_d",
          "[verification][hooke][collision]") {
  const real mstar = 0.5 * sphere_mass(2500, 0.01);
  const real w0 = std::sqrt(1e5 / mstar);
  for (const real ratio : {0.1, 0.4, 1.0}) {
    const real gamma_n = ratio * w0;
    const real wd = std::sqrt(w0 * w0 - 0.25 * gamma_n * gamma_n);
    const real e_exact = std::exp(-gamma_n * M_PI / (2 * wd));
    const real tc = M_PI / wd;
    const real v0 = 2.0;
    auto c = hooke_case(gamma_n, v0, 2000);
    c.dt = tc / 2000;
    const auto r = run_impact(c);
    REQUIRE(r.separated);
    const real e = (r.v2_after.x - r.v1_after.x) / v0;
    INFO("gamma_n / omega_0 = " << ratio << ": e = " << e << " vs " << e_exact << ", t_c = " << r.duration << " vs "
                                << tc);
    CHECK(e == Approx(e_exact).epsilon(0.005));
    CHECK(r.duration == Approx(tc).epsilon(0.005));
    CHECK(r.momentum_error < 1e-12);
  }
}
