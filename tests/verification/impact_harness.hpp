#pragma once
// Two-grain impact harness shared by the verification tests and perf/error_vs_runtime:
// builds a Simulation in code (no scene file), lets grain 0 (on the -x side; tag 0 unless
// swap_tags) and grain 1 (on the +x side) start exactly touching (overlap 0 at t = 0), steps until they
// separate, and records peak normal force, peak overlap, contact duration (end of contact
// interpolated linearly between the two steps around overlap = 0), the velocities after
// separation and the worst relative momentum error of the pair.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

#include "contact/contact_factory.hpp"
#include "core/simulation.hpp"

namespace kdem::verification {

struct ImpactCase {
  ContactSettings contact;
  MaterialList materials;
  real R1 = 0.01, R2 = 0.01;
  int mat1 = 0, mat2 = 0;
  Vec3 v1{0, 0, 0}, v2{0, 0, 0};  // initial velocities (v1.x > v2.x to approach)
  Vec3 w1{0, 0, 0}, w2{0, 0, 0};
  bool fix_second = false;  // grain 1 held fixed (group with zero velocity and spin)
  bool swap_tags = false;   // grain 0 gets tag 1 and grain 1 tag 0 (the law then sees the pair
                            // the other way round: canonical i = smaller tag)
  std::optional<DampingSettings> damping;
  real dt = 1e-8;
  long max_steps = 2000000;
  long steps_after = 3;  // steps run after separation before the velocities are read
};

struct ImpactResult {
  double peak_force = 0;    // max over steps of the normal contact force on grain 0
  double peak_overlap = 0;  // max over steps of R1 + R2 - r
  double duration = 0;      // interpolated time from first touch (t = 0) to separation
  bool separated = false;
  Vec3 v1_after, v2_after, w1_after, w2_after;
  double momentum_error = 0;  // max |P - P0| / |P0| (free pairs only)
  double wall_seconds = 0;    // wall time of the stepping loop (host read-backs included)
  long steps = 0;
};

inline ImpactResult run_impact(const ImpactCase& c) {
  const real L = 20 * (c.R1 + c.R2);
  DomainSettings dom;
  dom.lo = {-L, -L, -L};
  dom.hi = {L, L, L};
  RunSettings run;
  run.dt = c.dt;
  Simulation sim(dom, run);

  GrainSet g;
  g.resize(2);
  g.x[0] = -c.R1;
  g.x[1] = c.R2;
  g.radius[0] = c.R1;
  g.radius[1] = c.R2;
  g.vx[0] = c.v1.x;
  g.vy[0] = c.v1.y;
  g.vz[0] = c.v1.z;
  g.vx[1] = c.v2.x;
  g.vy[1] = c.v2.y;
  g.vz[1] = c.v2.z;
  g.wx[0] = c.w1.x;
  g.wy[0] = c.w1.y;
  g.wz[0] = c.w1.z;
  g.wx[1] = c.w2.x;
  g.wy[1] = c.w2.y;
  g.wz[1] = c.w2.z;
  g.material[0] = c.mat1;
  g.material[1] = c.mat2;
  g.tag[0] = c.swap_tags ? 1 : 0;
  g.tag[1] = c.swap_tags ? 0 : 1;
  std::vector<real> densities;
  for (const auto& m : c.materials) densities.push_back(m.density);
  load_grains(sim.particles(), g, densities);
  if (c.fix_second) {
    GroupMotion fixed;
    fixed.name = "fixed";
    fixed.set_velocity = true;
    fixed.set_angular_velocity = true;
    sim.add_group(fixed, {g.tag[1]});
  }
  sim.add_stage(make_pair_stage(c.contact, c.materials));
  if (c.damping)
    if (auto d = make_damping_stage(*c.damping)) sim.add_stage(std::move(d));

  Particles& p = sim.particles();
  auto hx = Kokkos::create_mirror_view(p.x);
  auto hv = Kokkos::create_mirror_view(p.v);
  auto hw = Kokkos::create_mirror_view(p.w);
  auto hf = Kokkos::create_mirror_view(p.f);
  auto ht = Kokkos::create_mirror_view(p.tag);
  // Grains are reordered spatially at rebuilds: find the two by tag after every step.
  int a = 0, b = 1;
  auto locate = [&] {
    Kokkos::deep_copy(ht, p.tag);
    a = ht(0) == g.tag[0] ? 0 : 1;
    b = 1 - a;
  };
  const auto hm_raw = Kokkos::create_mirror_view_and_copy(HostSpace(), p.mass);
  locate();
  const double m1 = hm_raw(a), m2 = hm_raw(b);
  const double P0[3] = {m1 * c.v1.x + m2 * c.v2.x, m1 * c.v1.y + m2 * c.v2.y, m1 * c.v1.z + m2 * c.v2.z};
  const double P0mag = std::sqrt(P0[0] * P0[0] + P0[1] * P0[1] + P0[2] * P0[2]);

  ImpactResult res;
  double prev_delta = 0;
  long after = -1;
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 1; s <= c.max_steps; ++s) {
    sim.step();
    res.steps = s;
    locate();
    Kokkos::deep_copy(hx, p.x);
    Kokkos::deep_copy(hf, p.f);
    const double d[3] = {hx(a, 0) - hx(b, 0), hx(a, 1) - hx(b, 1), hx(a, 2) - hx(b, 2)};
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double delta = c.R1 + c.R2 - r;
    const double fn = (hf(a, 0) * d[0] + hf(a, 1) * d[1] + hf(a, 2) * d[2]) / r;
    res.peak_overlap = std::max(res.peak_overlap, delta);
    res.peak_force = std::max(res.peak_force, fn);
    if (!c.fix_second && P0mag > 0) {
      Kokkos::deep_copy(hv, p.v);
      double e2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double dp = m1 * hv(a, k) + m2 * hv(b, k) - P0[k];
        e2 += dp * dp;
      }
      res.momentum_error = std::max(res.momentum_error, std::sqrt(e2) / P0mag);
    }
    if (!res.separated && prev_delta > 0 && delta <= 0) {
      res.separated = true;
      res.duration = (s - 1) * c.dt + c.dt * prev_delta / (prev_delta - delta);
      after = 0;
    }
    prev_delta = delta;
    if (after >= 0 && ++after > c.steps_after) break;
  }
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Kokkos::deep_copy(hv, p.v);
  Kokkos::deep_copy(hw, p.w);
  locate();
  res.v1_after = Vec3{hv(a, 0), hv(a, 1), hv(a, 2)};
  res.v2_after = Vec3{hv(b, 0), hv(b, 1), hv(b, 2)};
  res.w1_after = Vec3{hw(a, 0), hw(a, 1), hw(a, 2)};
  res.w2_after = Vec3{hw(b, 0), hw(b, 1), hw(b, 2)};
  return res;
}

inline real sphere_mass(real rho, real R) { return rho * 4.0 / 3.0 * M_PI * R * R * R; }

// Hertz closed forms for an undamped head-on impact at relative speed v0. duration uses
// PHYSICS.md's 2.868 (m*^2/(R* E*^2 v0))^(1/5); duration_exact the exact integral
// t_c = 2 (delta_max / v0) int_0^1 dx / sqrt(1 - x^(5/2)) = 2.9432751843 delta_max / v0
// (= 2.8682657 (...)^(1/5): the rounded 2.868 is 9.2e-5 low).
struct HertzClosedForm {
  double peak_overlap, peak_force, duration, duration_exact;
};
inline HertzClosedForm hertz_closed_form(double E_star, double R_star, double m_star, double v0) {
  HertzClosedForm h;
  h.peak_overlap = std::pow(15 * m_star * v0 * v0 / (16 * E_star * std::sqrt(R_star)), 0.4);
  h.peak_force = 4.0 / 3.0 * E_star * std::sqrt(R_star) * std::pow(h.peak_overlap, 1.5);
  h.duration = 2.868 * std::pow(m_star * m_star / (R_star * E_star * E_star * v0), 0.2);
  h.duration_exact = 2.9432751843247047 * h.peak_overlap / v0;
  return h;
}

}  // namespace kdem::verification
