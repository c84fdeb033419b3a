// Mindlin tangential behaviour of the hertz-mindlin law in full simulations:
//  - a sphere dragged tangentially over a fixed larger sphere at constant overlap: the shear
//    force grows as k_s u t, then slides at exactly mu F_n; torques are -R (n x F_t);
//  - oblique impact on a fixed sphere (Chung & Ooi 2011 Test 4 style, alumina): for
//    tan(theta) >= 3.5 mu (1 + e) the sphere slides throughout, so
//    v_t' = v_t - mu (1 + e) v_n and w' = -(5/2) mu (1 + e) v_n / R; below it, |J_t| < mu J_n;
//  - the same on a fixed planar wall (boundary/), the closed form's own geometry.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include "contact/material_table.hpp"
#include "impact_harness.hpp"
#include "wall_harness.hpp"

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

TEST_CASE("mindlin: a dragged sphere sticks (F_t = k_s u t), then slides at mu F_n",
          "[verification][mindlin][sliding]") {
  const real R0 = 0.01, R1 = 0.05, delta0 = 1e-5, u = 0.01, mu = 0.3, dt = 1e-6;
  MaterialList mats{material("glass", 48e9, 0.20, 2800, mu)};
  ContactSettings contact;
  contact.law = ContactLawKind::hertz_mindlin;

  DomainSettings dom;
  dom.lo = {-1, -1, -1};
  dom.hi = {1, 1, 1};
  RunSettings run;
  run.dt = dt;
  Simulation sim(dom, run);
  GrainSet g;
  g.resize(2);
  g.x[0] = -(R0 + R1 - delta0);  // grain 0 (tag 0, "i") on the -x side: n = -x
  g.radius[0] = R0;
  g.radius[1] = R1;
  g.tag[0] = 0;
  g.tag[1] = 1;
  load_grains(sim.particles(), g, {2800});
  GroupMotion drag;
  drag.name = "drag";
  drag.set_velocity = true;
  drag.velocity = Vec3{0, u, 0};
  drag.set_angular_velocity = true;
  sim.add_group(drag, {0});
  GroupMotion fixed;
  fixed.name = "fixed";
  fixed.set_velocity = true;
  fixed.set_angular_velocity = true;
  sim.add_group(fixed, {1});
  sim.add_stage(make_pair_stage(contact, mats));

  const real E_star = 48e9 / (2 * 0.96);
  const real G_star = (48e9 / 2.4) / (2 * 1.8);
  const real R_star = R0 * R1 / (R0 + R1);
  const real Fn0 = 4.0 / 3.0 * E_star * std::sqrt(R_star) * std::pow(delta0, 1.5);
  const real ks = 8 * G_star * std::sqrt(R_star * delta0);
  const long n_stick = static_cast<long>(mu * Fn0 / (ks * u * dt));
  REQUIRE(n_stick > 100);

  Particles& p = sim.particles();
  double worst_stick = 0, worst_slide = 0, worst_torque = 0;
  for (long s = 1; s <= 4 * n_stick; ++s) {
    sim.step();
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto hf = Kokkos::create_mirror_view_and_copy(HostSpace(), p.f);
    auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.torque);
    const Vec3 d{hx(0, 0) - hx(1, 0), hx(0, 1) - hx(1, 1), hx(0, 2) - hx(1, 2)};
    const Vec3 n = (1.0 / norm(d)) * d;
    const Vec3 F{hf(0, 0), hf(0, 1), hf(0, 2)};
    const real Fn = dot(F, n);
    const Vec3 Ft = F - Fn * n;
    // Torques on both grains: -R (n x F_t) (the fixed grain's torque is computed all the same).
    const Vec3 tau0 = -R0 * cross(n, Ft), tau1 = -R1 * cross(n, Ft);
    worst_torque = std::max(
        {worst_torque, std::abs(ht(0, 2) - tau0.z) / (R0 * mu * Fn0), std::abs(ht(1, 2) - tau1.z) / (R1 * mu * Fn0)});
    REQUIRE(Ft.y < 0);  // opposes the motion of grain 0
    if (s < n_stick - 5) {
      // Sticking: the spring force grows linearly (k_s at the current overlap).
      const real delta = R0 + R1 - norm(d);
      const real ks_now = 8 * G_star * std::sqrt(R_star * delta);
      worst_stick = std::max(worst_stick, std::abs(norm(Ft) - ks_now * u * dt * s) / (mu * Fn0));
    } else if (s > n_stick + 5) {
      worst_slide = std::max(worst_slide, std::abs(norm(Ft) / Fn - mu) / mu);
    }
  }
  INFO("stick error " << worst_stick << ", slide error " << worst_slide << ", torque error " << worst_torque);
  CHECK(worst_stick < 1e-3);  // relative to the sliding force
  CHECK(worst_slide < 1e-9);  // exactly at the Coulomb limit
  CHECK(worst_torque < 1e-9);
}

TEST_CASE("mindlin: oblique impact on a fixed sphere, gross sliding v_t' = v_t - mu (1+e) v_n",
          "[verification][mindlin][oblique]") {
  // Chung & Ooi (2011) Test 4 material: alumina, E 380 GPa, nu 0.23, rho 4000, mu 0.092,
  // R 2.5 mm, impact speed 3.9 m/s. The target is a fixed sphere of radius 1 m (400 R), nearly
  // a plane: the contact normal turns by v_t t_c / (R0 + R1) ~ 4e-5 rad during the impact (with
  // a 10 R target it turns 1.5e-3 rad and biases dv_t by ~0.5 %, since the closed form is for a
  // plane).
  const real R0 = 0.0025, R1 = 1.0, mu = 0.092, speed = 3.9;
  const real threshold = 3.5 * mu * 2;  // 3.5 mu (1 + e), e = 1 (undamped)
  for (const real tan_theta : {0.3, 1.0, 2.0, 4.0}) {
    ImpactCase c;
    c.materials = {material("alumina", 380e9, 0.23, 4000, mu)};
    c.contact.law = ContactLawKind::hertz_mindlin;
    c.R1 = R0;
    c.R2 = R1;
    c.fix_second = true;
    const real theta = std::atan(tan_theta);
    const real vn = speed * std::cos(theta), vt = speed * std::sin(theta);
    c.v1 = Vec3{vn, vt, 0};
    const real E_star = 380e9 / (2 * (1 - 0.23 * 0.23));
    const auto cf = hertz_closed_form(E_star, R0 * R1 / (R0 + R1), sphere_mass(4000, R0), vn);
    c.dt = cf.duration / 2000;
    const auto r = run_impact(c);
    REQUIRE(r.separated);
    // The same impact with the tags swapped: the law sees the pair from the other grain
    // (canonical orientation, history in the smaller tag's frame): the result must not change.
    c.swap_tags = true;
    const auto rs = run_impact(c);
    CHECK(rs.v1_after.x == Approx(r.v1_after.x).epsilon(1e-12));
    CHECK(rs.v1_after.y == Approx(r.v1_after.y).epsilon(1e-12));
    CHECK(rs.w1_after.z == Approx(r.w1_after.z).epsilon(1e-12));
    const real e = -r.v1_after.x / vn;
    const real dvt = vt - r.v1_after.y;    // tangential velocity lost by the centre
    const real dw = r.w1_after.z;          // spin gained (about z)
    const real slide = mu * (1 + e) * vn;  // impulse ratio limit
    INFO("tan(theta) = " << tan_theta << ": e = " << e << ", dv_t = " << dvt << " vs " << slide << ", w' = " << dw
                         << " vs " << -2.5 * slide / R0);
    CHECK(e == Approx(1.0).epsilon(0.005));
    if (tan_theta >= threshold) {
      CHECK(dvt == Approx(slide).epsilon(0.005));
      CHECK(dw == Approx(-2.5 * slide / R0).epsilon(0.005));
    } else {
      CHECK(dvt < 0.99 * slide);
      CHECK(dvt > 0);
      // Same tangential impulse on centre and spin: w' = -(5/2) dv_t / R (up to the normal's turn).
      CHECK(dw == Approx(-2.5 * dvt / R0).epsilon(1e-3));
    }
  }
}

TEST_CASE("mindlin: oblique impact on a fixed wall (exact plane), gross sliding closed form",
          "[verification][mindlin][oblique][walls]") {
  const real R = 0.0025, mu = 0.092, speed = 3.9, rho = 4000;
  MaterialList mats{material("alumina", 380e9, 0.23, rho, mu)};
  ContactSettings contact;
  contact.law = ContactLawKind::hertz_mindlin;
  const real E_star = 380e9 / (2 * (1 - 0.23 * 0.23));  // grain and wall of the same material
  for (const real tan_theta : {1.0, 2.0, 4.0}) {
    const real theta = std::atan(tan_theta);
    const real vn = speed * std::cos(theta), vt = speed * std::sin(theta);
    const auto cf = hertz_closed_form(E_star, R, sphere_mass(rho, R), vn);
    DomainSettings dom;
    dom.lo = {-0.1, -0.1, -0.1};
    dom.hi = {0.1, 0.1, 0.1};
    // Grain touching the wall z = 0 (side lo: grains above it), moving along +x and down.
    auto ws =
        walltest::make_wall_sim(dom, cf.duration / 2000, walltest::single_grain(Vec3{0, 0, R}, R, Vec3{vt, 0, -vn}),
                                contact, mats, {walltest::wall("floor", 2, WallSide::lo, 0.0)});
    bool touched = false, separated = false;
    for (long s = 0; s < 10000 && !separated; ++s) {
      ws.sim->step();
      const walltest::Host h(ws.sim->particles());
      const bool in_contact = h.x(0, 2) < R;
      touched = touched || in_contact;
      separated = touched && !in_contact;
    }
    REQUIRE(separated);
    ws.sim->run(2);
    const walltest::Host h(ws.sim->particles());
    const real e = h.v(0, 2) / vn;
    const real slide = mu * (1 + e) * vn;
    INFO("tan(theta) = " << tan_theta << ": e = " << e << ", dv_t = " << vt - h.v(0, 0) << " vs " << slide
                         << ", w_y = " << h.w(0, 1) << " vs " << 2.5 * slide / R);
    CHECK(e == Approx(1.0).epsilon(0.005));
    // Sliding throughout: every step's |F_t| = mu F_n, so the impulse ratio is exactly mu
    // (measured to ~1e-14; the tolerance leaves room for other backends' rounding).
    CHECK(vt - h.v(0, 0) == Approx(slide).epsilon(1e-6));
    CHECK(h.w(0, 1) == Approx(2.5 * slide / R).epsilon(1e-6));  // friction at the bottom: +y spin
    CHECK(std::abs(h.v(0, 1)) < 1e-12);
  }
}
