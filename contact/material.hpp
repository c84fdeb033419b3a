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
};

using MaterialList = std::vector<Material>;

}  // namespace kdem
