#pragma once
// Settings of the deforming periodic cell (scene section [periodic_cell], docs/scenes.md
// "Deforming periodic cell"). Plain data: io/scene_cell reads it, boundary/periodic_cell uses it.
//
// Per axis one control of the box length L_a (the box deforms about its centre):
//   fixed        L_a does not change (an axis the section does not name);
//   strain_rate  the true strain rate  eps_dot_a = dL_a/dt / L_a  (1/s, extension positive) is an
//                expression of the cell's variables (boundary/periodic_cell.hpp);
//   stress       a servo on the cell's average stress sigma_aa (compression positive, the
//                contact and bond moments over the box volume) toward the target expression
//                (Pa, > 0): eps_dot_a = G (sigma_aa - target), |eps_dot_a| <= max_strain_rate,
//                G = alpha / (C_a dt) with gain = "auto" (C_a: the cell's affine stiffness
//                estimate, boundary/periodic_cell.hpp), else the given G (1/(Pa s)).
#include <array>
#include <optional>
#include <string>

#include "core/types.hpp"

namespace kdem {

enum class CellControl { fixed, strain_rate, stress };

struct CellAxisSpec {
  CellControl mode = CellControl::fixed;
  std::string strain_rate;  // expression, 1/s (mode strain_rate)
  std::string stress;       // expression, Pa (mode stress)
  bool gain_auto = true;
  real gain = 0;             // 1/(Pa s), when !gain_auto
  real alpha = 0.5;          // gain = "auto": G = alpha / (C_a dt), 0 < alpha <= 1
  real max_strain_rate = 0;  // 1/s, > 0 (mode stress)
  // "file:line:col: periodic_cell.x.strain_rate" style prefixes for messages.
  std::string where, rate_at, stress_at, max_rate_at;
};

struct PeriodicCellSettings {
  std::array<CellAxisSpec, 3> axis;
  std::string where;  // "file:line:col: periodic_cell"
  bool any_stress() const {
    for (const auto& a : axis)
      if (a.mode == CellControl::stress) return true;
    return false;
  }
};

// A [[phase]]'s change of the controls (phase.periodic_cell = { z = { strain_rate = ... } }):
// the axes given take their new control at the phase start, the others keep theirs.
struct PeriodicCellChange {
  std::array<std::optional<CellAxisSpec>, 3> axis;
  std::string where;  // "file:line:col: phase[k].periodic_cell"
};

// The largest box change per step a control may ask for, as a fraction of the neighbour skin:
// |eps_dot_a| L_a dt <= cell_step_skin_fraction x skin (so the box alone forces a rebuild at most
// every 1 / (2 x fraction) = 10 steps).
constexpr real cell_step_skin_fraction = 0.05;

}  // namespace kdem
