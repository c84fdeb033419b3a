#pragma once
// Hertzian laws (PHYSICS.md laws 2 and 3).
//  - HertzLaw: LAMMPS gran/hertz/history: HookeLaw with k_n, k_t, gamma_n, gamma_t each
//    multiplied by sqrt(delta R*); the stored shear displacement keeps its force when the
//    contact loads (LinearHistoryTangential<true>; not with tangential_limit = "lammps").
//  - HertzMindlinLaw: the seed's gran/shm/history: F_n = (4/3) E* sqrt(R*) delta^(3/2),
//    incremental Mindlin shear force with k_s = 8 G* sqrt(R* delta), rescaled with k_s when the
//    contact unloads (mindlin_rescale; not with "lammps"), Coulomb limit, no dashpot
//    (energy is taken out by a damping stage).
//  - HertzMindlinDampedLaw: HertzMindlinLaw plus restitution-based normal and tangential
//    dashpots (LIGGGHTS hertz / LAMMPS granular form), chosen by the factory for
//    law = "hertz-mindlin" when every material gives a restitution coefficient.
#include "contact/contact_law.hpp"

namespace kdem {

// PairParams fields: kn, gamma_n, kt, gamma_t, mu.
struct HertzLaw : ContactLaw<HertzNormal, MassVelocityDamping, LinearHistoryTangential<true>> {
  static constexpr const char* name = "hertz";
  static constexpr const char* rolling_name = "hertz-rolling";
};

// PairParams fields: E_star, G_star, mu (mixed on the host, contact/material_table.hpp).
struct HertzMindlinLaw : ContactLaw<HertzMaterialNormal, NoDamping, MindlinTangential> {
  static constexpr const char* name = "hertz-mindlin";
  static constexpr const char* rolling_name = "hertz-mindlin-rolling";
};

// PairParams fields: E_star, beta, G_star, beta_t, mu.
struct HertzMindlinDampedLaw : ContactLaw<HertzMaterialNormal, RestitutionDamping, MindlinDampedTangential> {
  static constexpr const char* name = "hertz-mindlin-damped";
  static constexpr const char* rolling_name = "hertz-mindlin-damped-rolling";
};

}  // namespace kdem
