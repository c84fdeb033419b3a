#pragma once
// Linear spring-dashpot laws (PHYSICS.md law 1).
//  - HookeLaw: LAMMPS gran/hooke/history, with shear-displacement history and Coulomb limit.
//  - HookeNoHistoryLaw: LAMMPS gran/hooke, tangential dashpot only, no per-pair history.
// Both are compositions (contact/contact_law.hpp); the pair kernel only sees history_size,
// PairParams and compute().
#include "contact/contact_law.hpp"

namespace kdem {

// F_n = (k_n delta - m* gamma_n v_n) n; s <- rotate(s) + v_t dt;
// F_t = -(k_t s + m* gamma_t v_t), |F_t| <= mu |F_n| with s made consistent with the limit.
// PairParams fields: kn, gamma_n, kt, gamma_t, mu.
struct HookeLaw : ContactLaw<HookeNormal, MassVelocityDamping, LinearHistoryTangential<false>> {
  static constexpr const char* name = "hooke";
  static constexpr const char* rolling_name = "hooke-rolling";
};

// F_n as HookeLaw; F_t = -m* gamma_t v_t limited to mu |F_n| (no history, history_size 0).
// PairParams fields: kn, gamma_n, gamma_t, mu.
struct HookeNoHistoryLaw : ContactLaw<HookeNormal, MassVelocityDamping, ViscousTangential> {
  static constexpr const char* name = "hooke-no-history";
  static constexpr const char* rolling_name = "hooke-no-history-rolling";
};

}  // namespace kdem
