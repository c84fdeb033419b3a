#include "contact/contact_factory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "contact/damping_stage.hpp"
#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/law_dispatch.hpp"
#include "contact/material_table.hpp"
#include "contact/pair_stage.hpp"
#include "contact/pair_stage_factory.hpp"
#include "core/error.hpp"

namespace kdem {

// The audited kernels are compiled in energy_audit_pairs.cpp (in parallel with this file).
extern template std::unique_ptr<Stage> make_pair_stage_of<true>(const ContactSettings&, const MaterialList&,
                                                                const BondSettings*);

// The closed list of compiled pair kernels (contact/law_dispatch.hpp: the same selection as
// every other per-law factory).
std::unique_ptr<Stage> make_pair_stage(const ContactSettings& contact, const MaterialList& materials,
                                       const BondSettings* bond, bool energy_audit) {
  // The audited instantiation only when asked for: the audit costs nothing otherwise.
  if (energy_audit) return make_pair_stage_of<true>(contact, materials, bond);
  return make_pair_stage_of<false>(contact, materials, bond);
}

std::unique_ptr<Stage> make_damping_stage(const DampingSettings& damping, bool energy_audit) {
  auto stage = std::make_unique<DampingStage>(damping, energy_audit);  // validates
  if (stage->viscous() == 0 && stage->viscous_rotational() == 0 && stage->local() == 0) return nullptr;
  return stage;
}

// Reference overlap for the Hertz (gran/hertz/history) spring estimate, as a fraction of the
// smallest radius: the stiffness 1.5 k_n sqrt(delta R*) is evaluated at delta = 0.05 R_min and
// R* = R_min / 2 (two smallest grains), a deliberately large overlap (DEM runs aim for < 1 %).
constexpr real hertz_reference_overlap = 0.05;

// Spring laws: velocity Verlet is stable for a contact of stiffness k between masses m_i, m_j
// while dt < 2 / omega, omega = sqrt(k / m*), m* = m_i m_j / (m_i + m_j). The stiffest case is two
// of the lightest grains, m* = m_min / 2 (a grain on a wall has m* = m_i, a limit sqrt(2) longer).
// The tangential spring moves the contact point through translation and rotation: for two solid
// spheres (I = 0.4 m R^2) 1 / m_t = 2 / m + 2 R^2 / I = 7 / m, m_t = m_min / 7 (for one grain,
// m I / (I + m R^2) = 2 m / 7), so k_t governs when k_t > 2 k_n / 7.
namespace {

// The smaller of the normal and tangential limits, with its basis.
void spring_limit(TimeStepEstimate& est, real mass_min, real kn, real kt, const char* normal_basis,
                  const char* tangential_basis) {
  est.critical_dt = 2 * std::sqrt(0.5 * mass_min / kn);
  est.basis = normal_basis;
  if (kt > 0) {
    const real t = 2 * std::sqrt(mass_min / (7 * kt));
    if (t < est.critical_dt) {
      est.critical_dt = t;
      est.basis = tangential_basis;
    }
  }
}

// The EPSD rolling spring (contact/contact_law.hpp EpsdRolling) against the normal spring of the
// same contact, S_n: k_r = kappa_r S_n (mu_r R*)^2 turns a grain of inertia I = 0.4 m R^2. Its
// fastest case, a grain on a wall (R* = R, no partner inertia; frictionless, so I alone),
// omega_r^2 = 2.5 kappa_r mu_r^2 S_n / m, against the normal limit's 2 S_n / m (two grains,
// m* = m / 2): the rolling mode is faster by sqrt(1.25 kappa_r) mu_r (two grains: by
// sqrt(0.625 kappa_r) mu_r). The twisting spring k_tw = kappa_tw S_n delta R* on I = 0.4 m R^2,
// omega^2 = 2.5 kappa_tw (delta / R) S_n / m, is slower than the normal mode at any overlap
// below 0.8 R / kappa_tw (1.6 R at the default), so it never governs.
void rolling_limit(TimeStepEstimate& est, const ContactSettings& contact, const MaterialList& materials) {
  real mu_r = 0;
  for (const Material& m : materials) mu_r = std::max(mu_r, m.rolling_friction);
  const real factor = std::sqrt(1.25 * contact.rolling_stiffness_factor) * mu_r;
  if (factor > 1) {
    est.critical_dt /= factor;
    est.basis = "rolling spring: (" + est.basis + ") / (sqrt(1.25 kappa_r) mu_r,max), k_r = kappa_r S_n (mu_r R*)^2";
  }
}

}  // namespace

TimeStepEstimate critical_time_step(const ContactSettings& contact, const MaterialList& materials, real radius_min,
                                    real mass_min) {
  validate_contact(contact, materials);
  if (!(radius_min > 0) || !(mass_min > 0))
    throw InputError("critical time step: the scene has no grains with positive radius and mass");
  TimeStepEstimate est;
  switch (contact.law) {
    case ContactLawKind::hooke:
    case ContactLawKind::hooke_no_history:  // (no tangential spring: kt is not used)
      spring_limit(est, mass_min, contact.kn, contact.law == ContactLawKind::hooke ? contact.kt : 0,
                   "spring: 2 sqrt(m* / k_n), m* = m_min / 2",
                   "tangential spring: 2 sqrt(m_t / k_t), m_t = m_min / 7 (translation and rotation)");
      break;
    case ContactLawKind::hertz: {
      const real delta = hertz_reference_overlap * radius_min;
      const real a = std::sqrt(delta * 0.5 * radius_min);
      spring_limit(est, mass_min, 1.5 * contact.kn * a, contact.kt * a,
                   "spring: 2 sqrt(m* / k_ref), m* = m_min / 2, k_ref = 1.5 k_n sqrt(delta R*) at "
                   "delta = 0.05 R_min, R* = R_min / 2",
                   "tangential spring: 2 sqrt(m_t / k_t,ref), m_t = m_min / 7, k_t,ref = k_t sqrt(delta R*) at "
                   "delta = 0.05 R_min, R* = R_min / 2");
      break;
    }
    case ContactLawKind::hertz_mindlin: {
      real t = std::numeric_limits<real>::infinity();
      for (const Material& m : materials) {
        const real G = shear_modulus_of(m), nu = m.poisson_ratio;
        const real tr = M_PI * radius_min * std::sqrt(m.density / G) / (0.1631 * nu + 0.8766);
        t = std::min(t, tr);
      }
      est.critical_dt = t;
      est.basis = "Rayleigh time: pi R_min sqrt(rho / G) / (0.1631 nu + 0.8766), min over materials";
      break;
    }
  }
  rolling_limit(est, contact, materials);
  return est;
}

}  // namespace kdem
