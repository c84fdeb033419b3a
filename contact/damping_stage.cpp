#include "contact/damping_stage.hpp"

#include <sstream>

#include "core/error.hpp"
#include "core/simulation.hpp"

namespace kdem {

namespace {

[[noreturn]] void bad(const char* key, const char* what, double got) {
  std::ostringstream o;
  o.precision(17);
  o << "[damping] " << key << ": " << what << " (got " << got << ")";
  throw InputError(o.str());
}

KOKKOS_INLINE_FUNCTION real sign_of(real x) {
  return x > real(0) ? real(1) : (x < real(0) ? real(-1) : real(0));
}

}  // namespace

DampingStage::DampingStage(const DampingSettings& s) {
  if (!(s.viscous >= 0)) bad("viscous", "must be >= 0", s.viscous);
  if (!(s.local >= 0 && s.local < 1)) bad("local", "must be in [0, 1)", s.local);
  if (!(s.viscous_rotational == s.viscous_rotational))
    bad("viscous_rotational", "must be a number", s.viscous_rotational);
  c_v_ = s.viscous;
  c_w_ = s.viscous_rotational < 0 ? s.viscous : s.viscous_rotational;
  alpha_ = s.local;
}

void DampingStage::apply(Simulation& sim) {
  Particles& p = sim.particles();
  const int n = p.n_local;
  if (n == 0) return;
  auto f = p.f;
  auto t = p.torque;
  auto v = p.v;
  auto w = p.w;
  if (alpha_ > 0) {
    const real alpha = alpha_;
    Kokkos::parallel_for(
        "kdem::contact::damping_local", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const int i) {
          for (int d = 0; d < 3; ++d) {
            f(i, d) -= alpha * math::abs(f(i, d)) * sign_of(v(i, d));
            t(i, d) -= alpha * math::abs(t(i, d)) * sign_of(w(i, d));
          }
        });
  }
  if (c_v_ > 0 || c_w_ > 0) {
    const real cv = c_v_, cw = c_w_;
    auto m = p.mass;
    auto I = p.inertia;
    Kokkos::parallel_for(
        "kdem::contact::damping_viscous", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const int i) {
          const real a = cv * m(i), b = cw * I(i);
          for (int d = 0; d < 3; ++d) {
            f(i, d) -= a * v(i, d);
            t(i, d) -= b * w(i, d);
          }
        });
  }
}

}  // namespace kdem
