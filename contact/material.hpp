#pragma once
// Named materials as a scene gives them. Laws derive their per-pair parameters from these
// once, on the host (mixing rules), into a device table indexed by (material_i, material_j).
#include <string>
#include <vector>

#include "core/types.hpp"

namespace kdem {

struct Material {
  std::string name;
  real density = 0;
  real youngs_modulus = 0;  // E = 2 G (1 + nu) when the scene gives the shear modulus
  real shear_modulus = 0;
  real poisson_ratio = 0;
  real friction = 0;
  real restitution = -1;  // optional (< 0 = not given)
  // EPSD rolling and twisting resistance (contact/contact_law.hpp EpsdRolling); all 0 = none.
  real rolling_friction = 0;   // mu_r: rolling torque limit mu_r R* |F_n|
  real rolling_damping = 0;    // eta_r in [0, 1]: rolling dashpot / its critical value
  real twisting_friction = 0;  // mu_tw: twisting torque limit mu_tw a |F_n|, a = sqrt(delta R*)
  real twisting_damping = 0;   // eta_tw in [0, 1]
};

using MaterialList = std::vector<Material>;

}  // namespace kdem
