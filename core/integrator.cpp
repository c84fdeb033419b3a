#include "core/integrator.hpp"

#include <limits>

#include "core/math.hpp"

namespace kdem::integrator {

void zero_forces(Particles& p, const Vec3& gravity) {
  const auto f = p.f, t = p.torque;
  const auto mass = p.mass;
  const real gx = gravity.x, gy = gravity.y, gz = gravity.z;
  Kokkos::parallel_for(
      "kdem::core::zero_forces", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        const real m = mass(i);
        f(i, 0) = m * gx;
        f(i, 1) = m * gy;
        f(i, 2) = m * gz;
        t(i, 0) = t(i, 1) = t(i, 2) = 0;
      });
}

int half_kick(Particles& p, real dt, bool check) {
  const auto v = p.v, w = p.w, f = p.f, t = p.torque;
  const auto mass = p.mass, inertia = p.inertia;
  const real half_dt = 0.5 * dt;
  const auto policy = Kokkos::RangePolicy<ExecSpace>(0, p.n_local);
  if (!check) {
    Kokkos::parallel_for(
        "kdem::core::half_kick", policy, KOKKOS_LAMBDA(const int i) {
          const real a = half_dt / mass(i), b = half_dt / inertia(i);
          for (int d = 0; d < 3; ++d) {
            v(i, d) += a * f(i, d);
            w(i, d) += b * t(i, d);
          }
        });
    return 0;
  }
  // The NaN/Inf guard rides on the kick: the same pass counts non-finite velocities (which a
  // non-finite force, torque, mass or inertia makes), so a checked step costs no extra pass.
  int bad = 0;
  Kokkos::parallel_reduce(
      "kdem::core::half_kick_checked", policy,
      KOKKOS_LAMBDA(const int i, int& count) {
        const real a = half_dt / mass(i), b = half_dt / inertia(i);
        bool ok = true;
        for (int d = 0; d < 3; ++d) {
          v(i, d) += a * f(i, d);
          w(i, d) += b * t(i, d);
          ok = ok && math::isfinite(v(i, d)) && math::isfinite(w(i, d));
        }
        if (!ok) ++count;
      },
      bad);
  return bad;
}

void apply_group_motion(Particles& p, const GroupMotion& g) {
  if (!g.set_velocity && !g.set_angular_velocity) return;
  const auto v = p.v, w = p.w;
  const auto mask = p.group_mask;
  const std::uint32_t bit = 1u << g.bit;
  const bool sv = g.set_velocity, sw = g.set_angular_velocity;
  const bool sx = sv && (g.velocity_axes & 1), sy = sv && (g.velocity_axes & 2), sz = sv && (g.velocity_axes & 4);
  const Vec3 gv = g.velocity, gw = g.angular_velocity;
  Kokkos::parallel_for(
      "kdem::core::group_motion", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        if (!(mask(i) & bit)) return;
        if (sx) v(i, 0) = gv.x;
        if (sy) v(i, 1) = gv.y;
        if (sz) v(i, 2) = gv.z;
        if (sw) {
          w(i, 0) = gw.x;
          w(i, 1) = gw.y;
          w(i, 2) = gw.z;
        }
      });
}

real drift(Particles& p, real dt) {
  const auto x = p.x, v = p.v, x0 = p.x_at_build;
  real max_d2 = 0;
  // The rebuild criterion is reduced in the same pass as the drift (one read of x).
  Kokkos::parallel_reduce(
      "kdem::core::drift", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, real& m) {
        real d2 = 0;
        for (int d = 0; d < 3; ++d) {
          x(i, d) += dt * v(i, d);
          const real dd = x(i, d) - x0(i, d);
          d2 += dd * dd;
        }
        if (d2 > m) m = d2;
      },
      Kokkos::Max<real>(max_d2));
  return p.n_local > 0 ? max_d2 : real(0);
}

real kick_drift(Particles& p, real dt, const Vec3* reset_gravity) {
  const auto x = p.x, v = p.v, w = p.w, f = p.f, t = p.torque, x0 = p.x_at_build;
  const auto mass = p.mass, inertia = p.inertia;
  const real half_dt = 0.5 * dt;
  const bool reset = reset_gravity != nullptr;
  const real gx = reset ? reset_gravity->x : real(0), gy = reset ? reset_gravity->y : real(0),
             gz = reset ? reset_gravity->z : real(0);
  real max_d2 = 0;
  Kokkos::parallel_reduce(
      "kdem::core::kick_drift", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, real& m) {
        const real mi = mass(i);
        const real a = half_dt / mi, b = half_dt / inertia(i);
        real d2 = 0;
        for (int d = 0; d < 3; ++d) {
          const real vd = v(i, d) + a * f(i, d);
          v(i, d) = vd;
          w(i, d) += b * t(i, d);
          x(i, d) += dt * vd;
          const real dd = x(i, d) - x0(i, d);
          d2 += dd * dd;
        }
        if (reset) {  // zero_forces, fused: the lines of f and torque are already in cache
          f(i, 0) = mi * gx;
          f(i, 1) = mi * gy;
          f(i, 2) = mi * gz;
          t(i, 0) = t(i, 1) = t(i, 2) = 0;
        }
        if (d2 > m) m = d2;
      },
      Kokkos::Max<real>(max_d2));
  return p.n_local > 0 ? max_d2 : real(0);
}

tag_t first_nonfinite(const Particles& p, const VecView& field) {
  const auto tag = p.tag;
  tag_t first = std::numeric_limits<tag_t>::max();
  Kokkos::parallel_reduce(
      "kdem::core::check_finite", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, tag_t& bad) {
        const bool ok = math::isfinite(field(i, 0)) && math::isfinite(field(i, 1)) && math::isfinite(field(i, 2));
        if (!ok && tag(i) < bad) bad = tag(i);
      },
      Kokkos::Min<tag_t>(first));
  return first;
}

}  // namespace kdem::integrator
