#pragma once
// Planar walls as plain data (what a scene's [[wall]] says), and the kernel-side description of
// one wall. PHYSICS.md "Planar walls and the stress servo".
//
// A wall is the plane x_axis = position; `side` says where the grains are:
//   side lo: grains on the +axis side (the wall is the lower face of the sample), inward normal +e_axis
//   side hi: grains on the -axis side (upper face), inward normal -e_axis
// The inward normal n points from the wall into the sample (from the wall to the grain), which is
// the ContactGeometry convention "n from j (wall) to i (grain)".
//
// Sign convention of every wall force figure: the force the wall exerts ON THE GRAINS; its normal
// component F_n = F . n_inward is positive when the wall compresses the sample.
#include <string>
#include <vector>

#include "core/vec3.hpp"

namespace kdem {

enum class WallSide { lo, hi };
enum class WallMode { fixed, translate, servo };

// Stress/force control: u_n = G (F_target - F_n) along the inward normal (PHYSICS.md eq. 2),
// |u_n| <= max_speed. Exactly one of `force` and `stress` is given (expressions, boundary/expression.hpp);
// with `stress` the target force is stress x area, area from the `area` expression or, when empty,
// the wall's current face area (opposite walls' positions on the two other axes, else the box).
struct ServoSpec {
  std::string force;   // expression, N
  std::string stress;  // expression, Pa
  std::string area;    // expression, m^2 (optional, only with stress)
  bool gain_auto = true;
  real gain = 0;              // m/(N s), when !gain_auto
  real alpha = 0.5;           // gain = "auto": G = alpha / (K dt), K = sum of normal contact stiffnesses
  real max_speed = 0;         // m/s; 0 = unlimited (not allowed with gain = "auto")
  bool feed_forward = false;  // u_n += (dF_target/dt) / K
  // Where the scene gave each expression, "file:line:col: wall[k].servo.stress" (the reader sets
  // them; error messages name that line). Empty: derived from the wall's `where`.
  std::string force_at, stress_at, area_at;
};

// How a wall moves (the part a [[phase]] may change).
struct WallMotion {
  WallMode mode = WallMode::fixed;
  Vec3 velocity{0, 0, 0};  // translate: the wall's velocity (its component along the axis moves the
                           // plane; tangential components slide the wall under the grains)
  ServoSpec servo;
};

struct WallSpec {
  std::string name;  // unique; used in thermo columns and expressions (letters, digits, _)
  int axis = 0;      // 0 = x, 1 = y, 2 = z
  WallSide side = WallSide::lo;
  real position = 0;  // initial plane position (m)
  int material = 0;   // index into the scene's materials
  WallMotion motion;
  std::string where;  // "file:line:col: wall[k]" style prefix for error messages
};

// The largest number of walls one wall stage handles (the kernel keeps them in registers).
constexpr int max_walls = 16;

// One wall as the kernel sees it.
struct WallGeom {
  int axis = 0;
  real sign = 1;  // +1 side lo, -1 side hi: inward normal = sign e_axis
  real position = 0;
  Vec3 velocity{0, 0, 0};
  int hist_col = 0;  // first aux column of this wall's per-grain history
};

// Axis names as scenes spell them.
inline const char* axis_name(int axis) { return axis == 0 ? "x" : (axis == 1 ? "y" : "z"); }

}  // namespace kdem
