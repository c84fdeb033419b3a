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
#include "core/error.hpp"

namespace kdem {

namespace {

template <class Law>
std::unique_ptr<Stage> make_for(const ContactSettings& contact, const MaterialList& materials,
                                const BondSettings* bond) {
  if (bond) {
    validate_bond(*bond);
    BondParams bp;
    bp.kn = bond->normal_stiffness;
    bp.ks = bond->shear_stiffness;
    bp.sigma_c = bond->tensile_strength;
    bp.tau_c = bond->shear_strength;
    bp.sigma_comp = bond->compressive_strength;
    bp.lambda = bond->radius_multiplier;
    return std::make_unique<PairStage<Law, true>>(make_pair_table<Law>(contact, materials), bp, bond_reach(*bond));
  }
  return std::make_unique<PairStage<Law>>(make_pair_table<Law>(contact, materials));
}

}  // namespace

// The closed list of compiled pair kernels (contact/law_dispatch.hpp: the same selection as
// every other per-law factory).
std::unique_ptr<Stage> make_pair_stage(const ContactSettings& contact, const MaterialList& materials,
                                       const BondSettings* bond) {
  return dispatch_law(contact, materials, [&](auto tag) {
    using Law = typename decltype(tag)::type;
    return make_for<Law>(contact, materials, bond);
  });
}

std::unique_ptr<Stage> make_damping_stage(const DampingSettings& damping) {
  auto stage = std::make_unique<DampingStage>(damping);  // validates
  if (stage->viscous() == 0 && stage->viscous_rotational() == 0 && stage->local() == 0)
    return nullptr;
  return stage;
}

// Reference overlap for the Hertz (gran/hertz/history) spring estimate, as a fraction of the
// smallest radius: the stiffness 1.5 k_n sqrt(delta R*) is evaluated at delta = 0.05 R_min and
// R* = R_min / 2 (two smallest grains), a deliberately large overlap (DEM runs aim for < 1 %).
constexpr real hertz_reference_overlap = 0.05;

TimeStepEstimate critical_time_step(const ContactSettings& contact, const MaterialList& materials,
                                    real radius_min, real mass_min) {
  validate_contact(contact, materials);
  if (!(radius_min > 0) || !(mass_min > 0))
    throw InputError("critical time step: the scene has no grains with positive radius and mass");
  TimeStepEstimate est;
  switch (contact.law) {
    case ContactLawKind::hooke:
    case ContactLawKind::hooke_no_history:
      est.critical_dt = 2 * std::sqrt(mass_min / contact.kn);
      est.basis = "spring: 2 sqrt(m_min / k_n)";
      break;
    case ContactLawKind::hertz: {
      const real delta = hertz_reference_overlap * radius_min;
      const real k = 1.5 * contact.kn * std::sqrt(delta * 0.5 * radius_min);
      est.critical_dt = 2 * std::sqrt(mass_min / k);
      est.basis = "spring: 2 sqrt(m_min / k_ref), k_ref = 1.5 k_n sqrt(delta R*) at "
                  "delta = 0.05 R_min, R* = R_min / 2";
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
  return est;
}

}  // namespace kdem
