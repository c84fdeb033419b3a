#pragma once
// The motion keys of a [[group]] (io/scene_reader.cpp) and of a [[phase.group]]
// (io/scene_walls.cpp): velocity, displacement, angular_velocity (docs/scenes.md "[[group]]").
// Header-only (inline; toml++ is private to the io sources that include it).
//
//   velocity = "fixed"                               zero velocity and spin
//   velocity = [vx, vy, vz]                          numbers (m/s): every component held
//   velocity = ["1e-3 * sin(2*_pi*500*time)", 0, "free"]
//   displacement = ["1e-6 * (1 - cos(...))", 0, 0]   numbers or expressions (m), or "free"
//   angular_velocity = [wx, wy, wz]                  numbers (rad/s), held
// Errors: InputError "FILE:LINE:COL: group[k].velocity[d]: ...". Expressions are parsed when the
// simulation is built (boundary/group_drive.hpp).
#include <string>

#include "io/toml_access.hpp"

#include "boundary/group_drive.hpp"

namespace kdem {

namespace group_motion_reader {

// [a, b, c] of numbers, expressions or "free"; true when every entry is a number.
inline bool components(const TomlAccess& in, const toml::node& n, const std::string& key, GroupDrive& drive) {
  const toml::array* a = n.as_array();
  if (!a || a->size() != 3)
    in.fail(&n, key,
            std::string("expected an array of 3 entries (x, y, z): numbers, expressions of time or \"free\", got ") +
                in.describe(n));
  bool numbers = true;
  for (int d = 0; d < 3; ++d) {
    const toml::node& e = *a->get(static_cast<std::size_t>(d));
    const std::string k = key + "[" + std::to_string(d) + "]";
    DriveComponent& c = drive.axis[d];
    c.where = in.where(&e) + ": " + k;
    if (const auto* s = e.as_string()) {
      numbers = false;
      if (s->get() == "free") {
        c.kind = DriveComponent::Kind::free;
      } else {
        c.kind = DriveComponent::Kind::expression;
        c.expression = in.expression(e, k);
      }
    } else if (e.is_number()) {
      c.kind = DriveComponent::Kind::number;
      c.value = in.number(e, k);
    } else {
      in.fail(&e, k, "expected a number, an expression of time or \"free\", got " + in.describe(e));
    }
  }
  return numbers;
}

}  // namespace group_motion_reader

// Reads the motion keys of table t (dotted key prefix p) into g.
inline void read_group_motion(const TomlAccess& in, const toml::table& t, const std::string& p, GroupMotionSpec& g) {
  const toml::node* v = t.get("velocity");
  const toml::node* u = t.get("displacement");
  if (v && u) in.fail(u, p + ".displacement", "not with velocity (give one of the two)");
  if (v) {
    if (v->is_string()) {
      if (in.string(*v, p + ".velocity") != "fixed")
        in.fail(
            v, p + ".velocity",
            "expected [vx, vy, vz] (numbers, expressions of time or \"free\") or \"fixed\", got " + in.describe(*v));
      g.fixed = true;
    } else {
      GroupDrive drive;
      if (group_motion_reader::components(in, *v, p + ".velocity", drive))
        g.velocity = Vec3{drive.axis[0].value, drive.axis[1].value, drive.axis[2].value};
      else
        g.drive = drive;
    }
  }
  if (u) {
    GroupDrive drive;
    drive.displacement = true;
    group_motion_reader::components(in, *u, p + ".displacement", drive);
    g.drive = drive;
  }
  if (const toml::node* w = t.get("angular_velocity")) {
    if (g.fixed) in.fail(w, p + ".angular_velocity", "a \"fixed\" group has zero spin already");
    g.angular_velocity = in.vec3(*w, p + ".angular_velocity");
  }
}

}  // namespace kdem
