#include "contact/damping_stage.hpp"

#include <sstream>

#include "contact/energy_audit.hpp"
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

KOKKOS_INLINE_FUNCTION real sign_of(real x) { return x > real(0) ? real(1) : (x < real(0) ? real(-1) : real(0)); }

}  // namespace

DampingStage::DampingStage(const DampingSettings& s, bool energy_audit) : audit_(energy_audit) {
  if (!(s.viscous >= 0)) bad("viscous", "must be >= 0", s.viscous);
  if (!(s.local >= 0 && s.local < 1)) bad("local", "must be in [0, 1)", s.local);
  if (!(s.viscous_rotational == s.viscous_rotational))
    bad("viscous_rotational", "must be a number", s.viscous_rotational);
  c_v_ = s.viscous;
  c_w_ = s.viscous_rotational < 0 ? s.viscous : s.viscous_rotational;
  alpha_ = s.local;
}

void DampingStage::set(const DampingSettings& s) {
  const DampingStage fresh(s, audit_);  // validates
  c_v_ = fresh.c_v_;
  c_w_ = fresh.c_w_;
  alpha_ = fresh.alpha_;
}

void DampingStage::apply(Simulation& sim) {
  Particles& p = sim.particles();
  const int n = p.n_local;
  if (n == 0) return;
  auto f = p.f;
  auto t = p.torque;
  auto v = p.v;
  auto w = p.w;
  if (audit_) {
    const real alpha = alpha_, cv = c_v_, cw = c_w_;
    auto m = p.mass;
    auto I = p.inertia;
    double power = 0;
    Kokkos::parallel_reduce(
        "kdem::contact::damping_audit", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(const int i, double& e) {
          for (int d = 0; d < 3; ++d) {
            // local first (on the contact force sum), then viscous: both take out power >= 0
            e += alpha * (math::abs(f(i, d)) * math::abs(v(i, d)) + math::abs(t(i, d)) * math::abs(w(i, d)));
            e += cv * m(i) * v(i, d) * v(i, d) + cw * I(i) * w(i, d) * w(i, d);
          }
        },
        power);
    latest_ = sim.increment_dt() * power;
    dissipated_ += latest_;
  }
  if (alpha_ > 0) {
    const real alpha = alpha_;
    Kokkos::parallel_for(
        "kdem::contact::damping_local", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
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
        "kdem::contact::damping_viscous", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
          const real a = cv * m(i), b = cw * I(i);
          for (int d = 0; d < 3; ++d) {
            f(i, d) -= a * v(i, d);
            t(i, d) -= b * w(i, d);
          }
        });
  }
}

}  // namespace kdem

namespace kdem {

std::vector<std::string> DampingStage::thermo_columns() const {
  if (!audit_) return {};
  return {"energy_dissipated_numerical"};
}

void DampingStage::thermo_values(Simulation& sim, ThermoValues& row) {
  if (audit_)
    row.emplace_back("energy_dissipated_numerical",
                     reported_dissipation(sim.comm().sum(dissipated_), sim.comm().sum(latest_)));
}

void DampingStage::save_state(StateWriter& w) const {
  // Collective (every rank writes the checkpoint): the total, restored on rank 0.
  if (audit_) w.attribute("energy_dissipated_numerical", Comm::world().sum(dissipated_));
}

void DampingStage::load_state(StateReader& r) {
  if (audit_ && r.has("energy_dissipated_numerical"))
    dissipated_ = Comm::world().rank() == 0 ? r.attribute_double("energy_dissipated_numerical") : 0.0;
}

}  // namespace kdem
