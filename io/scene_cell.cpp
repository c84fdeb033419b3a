#include "io/scene_cell.hpp"

#include <cmath>

#include "core/error.hpp"
#include "io/number_format.hpp"
#include "io/scene_membrane.hpp"  // membrane_reader::at / fail / number

namespace kdem {

namespace {

using membrane_reader::at;
using membrane_reader::fail;

// A number (kept as its exact text) or a non-empty expression string.
std::string expression_or_number(const std::string& file, const toml::node& n, const std::string& key,
                                 double* constant) {
  if (auto* s = n.as_string()) {
    if (s->get().find_first_not_of(" \t") == std::string::npos) fail(file, n, key, "empty expression");
    return s->get();
  }
  const double v = membrane_reader::number(file, n, key);
  if (constant) *constant = v;
  return format_double(v);
}

CellAxisSpec read_axis(const std::string& file, const toml::node& n, const std::string& key) {
  CellAxisSpec a;
  a.where = at(file, n) + ": " + key;
  if (auto* word = n.as_string(); word && word->get() == "fixed") return a;
  const toml::table* t = n.as_table();
  if (!t)
    fail(file, n, key,
         "expected a table: { strain_rate = RATE } or { stress = TARGET, max_strain_rate = RATE }, or \"fixed\"");
  for (auto&& kv : *t) {
    const std::string k(kv.first.str());
    if (k != "strain_rate" && k != "stress" && k != "max_strain_rate" && k != "gain" && k != "alpha")
      fail(file, kv.second, key + "." + k, "unknown key; allowed: strain_rate, stress, max_strain_rate, gain, alpha");
  }
  const toml::node* rate = t->get("strain_rate");
  const toml::node* stress = t->get("stress");
  if ((rate != nullptr) == (stress != nullptr))
    fail(file, n, key, "give exactly one of strain_rate (prescribed) and stress (servo)");
  if (rate) {
    a.mode = CellControl::strain_rate;
    a.rate_at = at(file, *rate) + ": " + key + ".strain_rate";
    a.strain_rate = expression_or_number(file, *rate, key + ".strain_rate", nullptr);
    for (const char* k : {"max_strain_rate", "gain", "alpha"})
      if (const toml::node* e = t->get(k))
        fail(file, *e, key + "." + k, "only with stress (a servo); a strain_rate axis has no servo");
    return a;
  }
  a.mode = CellControl::stress;
  a.stress_at = at(file, *stress) + ": " + key + ".stress";
  double target = NAN;
  a.stress = expression_or_number(file, *stress, key + ".stress", &target);
  if (!std::isnan(target) && !(target > 0))
    fail(file, *stress, key + ".stress",
         "the target stress must be > 0 (Pa, compression positive: the cell's grains cannot hold a tension), got " +
             format_double(target));
  const toml::node* mr = t->get("max_strain_rate");
  if (!mr) fail(file, n, key + ".max_strain_rate", "required with stress (1/s, > 0: the servo's rate limit)");
  a.max_rate_at = at(file, *mr) + ": " + key + ".max_strain_rate";
  a.max_strain_rate = membrane_reader::number(file, *mr, key + ".max_strain_rate");
  if (!(a.max_strain_rate > 0))
    fail(file, *mr, key + ".max_strain_rate", "must be > 0 (1/s), got " + format_double(a.max_strain_rate));
  if (const toml::node* g = t->get("gain")) {
    if (auto* s = g->as_string()) {
      if (s->get() != "auto") fail(file, *g, key + ".gain", "expected \"auto\" or a number > 0 (1/(Pa s))");
    } else {
      a.gain_auto = false;
      a.gain = membrane_reader::number(file, *g, key + ".gain");
      if (!(a.gain > 0)) fail(file, *g, key + ".gain", "must be > 0 (1/(Pa s)), got " + format_double(a.gain));
    }
  }
  if (const toml::node* al = t->get("alpha")) {
    if (!a.gain_auto) fail(file, *al, key + ".alpha", "only with gain = \"auto\"");
    a.alpha = membrane_reader::number(file, *al, key + ".alpha");
    if (!(a.alpha > 0 && a.alpha <= 1))
      fail(file, *al, key + ".alpha", "must lie in (0, 1], got " + format_double(a.alpha));
  }
  return a;
}

void check_periodic(const std::string& file, const toml::node& n, const std::string& key, const Scene& scene, int d,
                    const CellAxisSpec& a) {
  if (a.mode == CellControl::fixed || scene.domain.periodic[d]) return;
  const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
  fail(file, n, key, std::string("the axis ") + name +
                         " is not periodic (domain.periodic): only a periodic axis of the cell can deform");
}

}  // namespace

void read_periodic_cell(const toml::table& root, Scene& scene, const std::string& file) {
  const toml::node* node = root.get("periodic_cell");
  if (!node) return;
  const toml::table* t = node->as_table();
  if (!t) fail(file, *node, "periodic_cell", "expected a table [periodic_cell]");
  PeriodicCellSettings s;
  s.where = at(file, *node) + ": periodic_cell";
  for (auto&& kv : *t) {
    const std::string k(kv.first.str());
    if (k != "x" && k != "y" && k != "z") fail(file, kv.second, "periodic_cell." + k, "unknown key; allowed: x, y, z");
  }
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
    const toml::node* a = t->get(name);
    if (!a) continue;
    s.axis[d] = read_axis(file, *a, std::string("periodic_cell.") + name);
    check_periodic(file, *a, std::string("periodic_cell.") + name, scene, d, s.axis[d]);
    any = any || s.axis[d].mode != CellControl::fixed;
  }
  if (!any) fail(file, *node, "periodic_cell", "no axis is controlled: give x, y or z");
  scene.periodic_cell = s;
}

PeriodicCellChange read_phase_periodic_cell(const std::string& file, const toml::node& n, const std::string& key,
                                            const Scene& scene) {
  const toml::table* t = n.as_table();
  if (!t) fail(file, n, key, "expected a table: periodic_cell = { z = { strain_rate = RATE }, ... }");
  if (!scene.periodic_cell) fail(file, n, key, "the scene has no [periodic_cell] section");
  PeriodicCellChange c;
  c.where = at(file, n) + ": " + key;
  for (auto&& kv : *t) {
    const std::string k(kv.first.str());
    if (k != "x" && k != "y" && k != "z") fail(file, kv.second, key + "." + k, "unknown key; allowed: x, y, z");
  }
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
    const toml::node* a = t->get(name);
    if (!a) continue;
    c.axis[d] = read_axis(file, *a, key + "." + name);
    check_periodic(file, *a, key + "." + name, scene, d, *c.axis[d]);
    any = true;
  }
  if (!any) fail(file, n, key, "no axis given: give x, y or z");
  return c;
}

}  // namespace kdem
