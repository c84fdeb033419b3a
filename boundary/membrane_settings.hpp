#pragma once
// Settings of the membrane boundary (scene section [membrane], docs/scenes.md; PHYSICS.md
// "Membrane boundary"). Plain data: io/scene_membrane reads it, boundary/membrane_stage uses it.
#include <array>
#include <limits>
#include <string>

#include "core/types.hpp"

namespace kdem {

struct MembranePressure {
  enum class Kind { none, value, expression };
  Kind kind = Kind::none;  // none: no membrane on this axis (a rigid wall holds it, or free)
  real value = 0;          // Pa, compression positive
  std::string expression;  // muparser text (variables: time, step, dt, phase_time, phase_step)
};

struct MembraneSettings {
  // Container box. The effective container at each update is this box grown to enclose every
  // grain (centre +- radius), so a bulging sample never leaves it. container_auto: the grains'
  // bounding box alone.
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  bool container_auto = false;
  std::array<MembranePressure, 3> pressure{};
  // Only grains whose centre lies within reach[d] of a side of a membrane axis d take part (the
  // seed's distx/y/z); infinity = every grain.
  std::array<real, 3> reach{std::numeric_limits<real>::infinity(), std::numeric_limits<real>::infinity(),
                            std::numeric_limits<real>::infinity()};
  // Tessellate every k steps (the last face areas x the current pressure in between). Default 10:
  // < 1 % force error in a fast-compacting sample (docs/performance.md, update_every sweep).
  int update_every = 10;
  bool enabled = true;  // false: built but inactive until a phase enables it
  std::string where;    // "file:line:col: membrane" for messages
};

}  // namespace kdem
