#include "io/scene_cell.hpp"

#include <cmath>

#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

CellAxisSpec read_axis(const TomlAccess& in, const toml::node& n, const std::string& key) {
  CellAxisSpec a;
  a.where = in.where(&n) + ": " + key;
  if (auto* word = n.as_string(); word && word->get() == "fixed") return a;
  const toml::table* t = n.as_table();
  if (!t)
    in.fail(&n, key,
            "expected a table: { strain_rate = RATE } or { stress = TARGET, max_strain_rate = RATE }, or \"fixed\"");
  in.check_keys({t, key}, {"strain_rate", "stress", "max_strain_rate", "gain", "alpha"});
  const toml::node* rate = t->get("strain_rate");
  const toml::node* stress = t->get("stress");
  if ((rate != nullptr) == (stress != nullptr))
    in.fail(&n, key, "give exactly one of strain_rate (prescribed) and stress (servo)");
  if (rate) {
    a.mode = CellControl::strain_rate;
    a.rate_at = in.where(rate) + ": " + key + ".strain_rate";
    a.strain_rate = in.expression(*rate, key + ".strain_rate", nullptr);
    for (const char* k : {"max_strain_rate", "gain", "alpha"})
      if (const toml::node* e = t->get(k))
        in.fail(e, key + "." + k, "only with stress (a servo); a strain_rate axis has no servo");
    return a;
  }
  a.mode = CellControl::stress;
  a.stress_at = in.where(stress) + ": " + key + ".stress";
  double target = NAN;
  a.stress = in.expression(*stress, key + ".stress", &target);
  if (!std::isnan(target) && !(target > 0))
    in.fail(stress, key + ".stress",
            "the target stress must be > 0 (Pa, compression positive: the cell's grains cannot hold a tension), got " +
                format_double(target));
  const toml::node* mr = t->get("max_strain_rate");
  if (!mr) in.fail(&n, key + ".max_strain_rate", "required with stress (1/s, > 0: the servo's rate limit)");
  a.max_rate_at = in.where(mr) + ": " + key + ".max_strain_rate";
  a.max_strain_rate = in.number(*mr, key + ".max_strain_rate");
  if (!(a.max_strain_rate > 0))
    in.fail(mr, key + ".max_strain_rate", "must be > 0 (1/s), got " + format_double(a.max_strain_rate));
  if (const toml::node* g = t->get("gain")) {
    if (auto* s = g->as_string()) {
      if (s->get() != "auto") in.fail(g, key + ".gain", "expected \"auto\" or a number > 0 (1/(Pa s))");
    } else {
      a.gain_auto = false;
      a.gain = in.number(*g, key + ".gain");
      if (!(a.gain > 0)) in.fail(g, key + ".gain", "must be > 0 (1/(Pa s)), got " + format_double(a.gain));
    }
  }
  if (const toml::node* al = t->get("alpha")) {
    if (!a.gain_auto) in.fail(al, key + ".alpha", "only with gain = \"auto\"");
    a.alpha = in.number(*al, key + ".alpha");
    if (!(a.alpha > 0 && a.alpha <= 1))
      in.fail(al, key + ".alpha", "must lie in (0, 1], got " + format_double(a.alpha));
  }
  return a;
}

void check_periodic(const TomlAccess& in, const toml::node& n, const std::string& key, const Scene& scene, int d,
                    const CellAxisSpec& a) {
  if (a.mode == CellControl::fixed || scene.domain.periodic[d]) return;
  const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
  in.fail(&n, key,
          std::string("the axis ") + name +
              " is not periodic (domain.periodic): only a periodic axis of the cell can deform");
}

}  // namespace

void read_periodic_cell(const TomlAccess& in, const toml::table& root, Scene& scene) {
  const toml::node* node = root.get("periodic_cell");
  if (!node) return;
  const toml::table* t = node->as_table();
  if (!t) in.fail(node, "periodic_cell", "expected a table [periodic_cell]");
  PeriodicCellSettings s;
  s.where = in.where(node) + ": periodic_cell";
  in.check_keys({t, "periodic_cell"}, {"x", "y", "z"});
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
    const toml::node* a = t->get(name);
    if (!a) continue;
    s.axis[d] = read_axis(in, *a, std::string("periodic_cell.") + name);
    check_periodic(in, *a, std::string("periodic_cell.") + name, scene, d, s.axis[d]);
    any = any || s.axis[d].mode != CellControl::fixed;
  }
  if (!any) in.fail(node, "periodic_cell", "no axis is controlled: give x, y or z");
  scene.periodic_cell = s;
}

PeriodicCellChange read_phase_periodic_cell(const TomlAccess& in, const toml::node& n, const std::string& key,
                                            const Scene& scene) {
  const toml::table* t = n.as_table();
  if (!t) in.fail(&n, key, "expected a table: periodic_cell = { z = { strain_rate = RATE }, ... }");
  if (!scene.periodic_cell) in.fail(&n, key, "the scene has no [periodic_cell] section");
  PeriodicCellChange c;
  c.where = in.where(&n) + ": " + key;
  in.check_keys({t, key}, {"x", "y", "z"});
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    const char* name = d == 0 ? "x" : (d == 1 ? "y" : "z");
    const toml::node* a = t->get(name);
    if (!a) continue;
    c.axis[d] = read_axis(in, *a, key + "." + name);
    check_periodic(in, *a, key + "." + name, scene, d, *c.axis[d]);
    any = true;
  }
  if (!any) in.fail(&n, key, "no axis given: give x, y or z");
  return c;
}

}  // namespace kdem
