#pragma once
// Scene-level choice of contact law and damping stages (what [contact] and [damping] say).
#include <optional>
#include <string>
#include <vector>

#include "contact/material.hpp"

namespace kdem {

// hooke: LAMMPS gran/hooke/history; hooke_no_history: LAMMPS gran/hooke (tangential dashpot
// only, no per-pair history); hertz: gran/hertz/history; hertz_mindlin: the seed's shm.
enum class ContactLawKind { hooke, hertz, hertz_mindlin, hooke_no_history };

// The Coulomb limit of the spring-dashpot tangential laws (contact/contact_law.hpp,
// passive_limit): passive (default, adds no energy) or LAMMPS' legacy rescaling.
enum class TangentialLimit { passive, lammps };

struct FrictionOverride {
  int material_a = 0, material_b = 0;
  real friction = 0;
};

struct ContactSettings {
  ContactLawKind law = ContactLawKind::hooke;
  // hooke / hertz (LAMMPS gran/*/history semantics): spring constants and damping rates.
  real kn = 0, kt = 0;            // N/m (hertz: multiplied by sqrt(delta R*))
  real gamma_n = 0, gamma_t = 0;  // 1/s
  std::vector<FrictionOverride> friction_overrides;
  TangentialLimit tangential_limit = TangentialLimit::passive;
  // EPSD rolling and twisting stiffness factors (contact/contact_law.hpp EpsdRolling):
  // k_r = rolling_stiffness_factor S_n (mu_r R*)^2 (Ai et al. 2011: 2.25),
  // k_tw = twisting_stiffness_factor S_n a^2 (Marshall 2009's k_t a^2 / 2 with S_n for k_t: 0.5).
  real rolling_stiffness_factor = 2.25;
  real twisting_stiffness_factor = 0.5;
};

struct DampingSettings {
  real viscous = 0;              // c_v (1/s): F += -c_v m v, T += -c_v I w
  real viscous_rotational = -1;  // < 0: same as viscous
  real local = 0;                // PFC-style local damping alpha in [0, 1)
};

}  // namespace kdem
