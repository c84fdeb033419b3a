#pragma once
// (Internal to contact/) make_pair_stage's two halves: make_pair_stage_of<false> (the plain
// kernels, compiled in contact_factory.cpp) and make_pair_stage_of<true> (the energy-audited
// kernels, compiled in energy_audit_pairs.cpp), so that the two sets build in parallel.
#include <memory>

#include "contact/bond_settings.hpp"
#include "contact/contact_settings.hpp"
#include "contact/law_dispatch.hpp"
#include "contact/material_table.hpp"
#include "contact/pair_stage.hpp"

namespace kdem {

template <class Law, bool Audit>
std::unique_ptr<Stage> make_pair_stage_for(const ContactSettings& contact, const MaterialList& materials,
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
    return std::make_unique<PairStage<Law, true, Audit>>(make_pair_table<Law>(contact, materials), bp,
                                                         bond_reach(*bond));
  }
  return std::make_unique<PairStage<Law, false, Audit>>(make_pair_table<Law>(contact, materials));
}

template <bool Audit>
std::unique_ptr<Stage> make_pair_stage_of(const ContactSettings& contact, const MaterialList& materials,
                                          const BondSettings* bond) {
  return dispatch_law(contact, materials, [&](auto tag) {
    using Law = typename decltype(tag)::type;
    return make_pair_stage_for<Law, Audit>(contact, materials, bond);
  });
}

}  // namespace kdem
