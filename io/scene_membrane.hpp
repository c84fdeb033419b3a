#pragma once
// [membrane] section of a scene (docs/scenes.md; SCENES.md): called by the main reader (io/scene_reader.cpp) after [grains], and by the [[phase]] reader
// (io/scene_walls.cpp, read_phase_membrane). Header-only (inline; toml++ is header-only and
// private to the io sources that include it).
//
//   [membrane]
//   container = [[0.0, 0.01], [0.0, 0.01], [0.0, 0.02]]   # or "auto" (the grains' bounding box)
//   pressure = [100e3, 100e3, "none"]   # Pa per axis: number, "none", or an expression of
//                                       # time, step, dt, phase_time, phase_step
//   reach = [1.0e-3, 1.0e-3, 1.0e-3]    # optional (default: every grain takes part)
//   update_every = 10                   # optional (default 10; 1 = every step)
//   enabled = true                      # optional (false: off until a phase turns it on)
// Errors: InputError "FILE:LINE:COL: membrane.key: ...".
//
// In a phase (io/scene_walls.cpp calls read_phase_membrane):
//   [[phase]]
//   membrane = { pressure = [100e3, 100e3, "none"], enabled = true }   # both optional, >= 1
// pressure replaces all three axes' pressures (same forms as above; expressions then see
// phase_time / phase_step of this phase); enabled turns the whole membrane on or off.
#include <array>
#include <cmath>
#include <string>

#include "io/toml_access.hpp"

#include "boundary/membrane_settings.hpp"
#include "core/error.hpp"
#include "io/scene.hpp"

namespace kdem {

namespace membrane_reader {

inline const toml::array& triple(const TomlAccess& in, const toml::node& n, const std::string& key) {
  const auto* a = n.as_array();
  if (!a || a->size() != 3) in.fail(&n, key, "expected an array of 3 entries (x, y, z)");
  return *a;
}

// pressure = [px, py, pz]: a number in Pa, "none", or an expression. true when some axis has one.
inline bool pressures(const TomlAccess& in, const toml::node& p, const std::string& key,
                      std::array<MembranePressure, 3>& out) {
  const toml::array& a = triple(in, p, key);
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    const toml::node& e = *a.get(static_cast<std::size_t>(d));
    const std::string k = key + "[" + std::to_string(d) + "]";
    MembranePressure& mp = out[d];
    mp = MembranePressure();
    if (auto* str = e.as_string()) {
      if (str->get() == "none") {
        mp.kind = MembranePressure::Kind::none;
      } else {
        mp.kind = MembranePressure::Kind::expression;
        mp.expression = in.expression(e, k);
      }
    } else {
      mp.kind = MembranePressure::Kind::value;
      mp.value = in.number(e, k);
    }
    any = any || mp.kind != MembranePressure::Kind::none;
  }
  return any;
}

}  // namespace membrane_reader

// phase[k].membrane = { pressure = [...], enabled = true/false } (key = "phase[k].membrane").
inline MembraneChange read_phase_membrane(const TomlAccess& in, const toml::node& n, const std::string& key) {
  const toml::table* t = n.as_table();
  if (!t) in.fail(&n, key, "expected a table: membrane = { pressure = [px, py, pz], enabled = true }");
  MembraneChange c;
  c.where = in.where(&n) + ": " + key;
  in.check_keys({t, key}, {"pressure", "enabled"});
  if (const toml::node* p = t->get("pressure")) {
    std::array<MembranePressure, 3> ps;
    membrane_reader::pressures(in, *p, key + ".pressure", ps);
    c.pressure = ps;
  }
  if (const toml::node* e = t->get("enabled")) c.enabled = in.boolean(*e, key + ".enabled");
  if (!c.pressure && !c.enabled) in.fail(&n, key, "give pressure, enabled or both");
  return c;
}

// Fills scene.membrane when the root table has [membrane] (absent: no membrane, no stage).
inline void read_membrane(const TomlAccess& in, const toml::table& root, Scene& scene) {
  const toml::node* node = root.get("membrane");
  if (!node) return;
  const toml::table* t = node->as_table();
  if (!t) in.fail(node, "membrane", "expected a table [membrane]");
  MembraneSettings s;
  s.where = in.where(node) + ": membrane";
  const TomlSection sec{t, "membrane"};
  in.check_keys(sec, {"container", "pressure", "reach", "update_every", "enabled"});
  const toml::node* c = t->get("container");
  if (!c) in.fail_missing(sec, "container", "required key missing ([[x0, x1], [y0, y1], [z0, z1]] or \"auto\")");
  if (auto* str = c->as_string()) {
    if (str->get() != "auto") in.fail(c, "membrane.container", "expected [[x0, x1], [y0, y1], [z0, z1]] or \"auto\"");
    s.container_auto = true;
  } else {
    const toml::array& a = membrane_reader::triple(in, *c, "membrane.container");
    for (int d = 0; d < 3; ++d) {
      const std::string key = "membrane.container[" + std::to_string(d) + "]";
      const auto* p = a.get(static_cast<std::size_t>(d))->as_array();
      if (!p || p->size() != 2) in.fail(a.get(static_cast<std::size_t>(d)), key, "expected [lo, hi]");
      s.lo[d] = in.number(*p->get(0), key + "[0]");
      s.hi[d] = in.number(*p->get(1), key + "[1]");
      if (!(s.hi[d] > s.lo[d])) in.fail(p, key, "expected lo < hi");
    }
  }
  const toml::node* p = t->get("pressure");
  if (!p)
    in.fail_missing(sec, "pressure", "required key missing ([px, py, pz]; a number in Pa, \"none\", or an expression)");
  if (!membrane_reader::pressures(in, *p, "membrane.pressure", s.pressure))
    in.fail(p, "membrane.pressure", "every axis is \"none\": remove [membrane] instead");
  if (const toml::node* r = t->get("reach")) {
    if (r->as_array()) {
      const toml::array& a = membrane_reader::triple(in, *r, "membrane.reach");
      for (int d = 0; d < 3; ++d) {
        const std::string key = "membrane.reach[" + std::to_string(d) + "]";
        s.reach[d] = in.number(*a.get(static_cast<std::size_t>(d)), key);
        if (!(s.reach[d] > 0)) in.fail(a.get(static_cast<std::size_t>(d)), key, "expected a positive distance");
      }
    } else {
      const double v = in.number(*r, "membrane.reach");
      if (!(v > 0)) in.fail(r, "membrane.reach", "expected a positive distance");
      s.reach = {v, v, v};
    }
  }
  if (const toml::node* u = t->get("update_every")) {
    const auto* i = u->as_integer();
    if (!i || i->get() < 1) in.fail(u, "membrane.update_every", "expected an integer >= 1");
    s.update_every = static_cast<int>(i->get());
  }
  if (const toml::node* e = t->get("enabled")) s.enabled = in.boolean(*e, "membrane.enabled");
  scene.membrane = s;
}

}  // namespace kdem
