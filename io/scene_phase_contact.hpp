#pragma once
// Contact changes of a [[phase]] (docs/walls.md "[[phase]]: multi-phase runs"): new material
// friction, rolling and twisting resistance, and pair friction overrides (grain-grain or
// grain-wall):
//
//   [[phase.material]]
//   name = "glass"             # a material or a list of materials
//   friction = 0.5             # any of: friction, rolling_friction, rolling_damping,
//   rolling_friction = 0.1     #         twisting_friction, twisting_damping
//
//   [[phase.friction]]         # as [[contact.friction]]: this pair's coefficient from now on
//   materials = ["glass", "wall_steel"]
//   value = 0.2
//
// Changes accumulate over the phases in scene order; each phase with a change records the
// whole resulting material list and contact settings (PhaseSpec::tables), so applying the
// phases begun so far in order (a restart) gives the same tables. Included by
// io/scene_walls.cpp only (toml++ is private to the scene reader's sources).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "boundary/phase.hpp"
#include "contact/material_table.hpp"
#include "io/number_format.hpp"
#include "io/scene.hpp"
#include "io/toml_access.hpp"

namespace kdem {

// The largest rolling_friction a phase may set: the scene's critical time step
// (contact/contact_factory.cpp rolling_limit) is that of its own materials, so a phase may not
// raise mu_r above both the scene's largest value and 1 / sqrt(1.25 kappa_r), where the rolling
// spring starts to govern it.
inline real phase_rolling_friction_limit(const PairTableSettings& scene) {
  real mu_r = 0;
  for (const Material& m : scene.materials) mu_r = std::max(mu_r, m.rolling_friction);
  return std::max(mu_r, static_cast<real>(1.0 / std::sqrt(1.25 * scene.contact.rolling_stiffness_factor)));
}

// `scene` holds the scene's own settings, `state` those in force after the phases read so far
// (the scene's at first).
inline void read_phase_contact(const TomlAccess& rd, const toml::table& t, const std::string& p,
                               const PairTableSettings& scene, PairTableSettings& state, PhaseSpec& ph) {
  const auto* mn = t.get("material");
  const auto* fn = t.get("friction");
  if (!mn && !fn) return;
  const bool rolling_law = rolling_given(scene.materials);
  const real mu_r_limit = phase_rolling_friction_limit(scene);
  if (mn) {
    const auto* arr = mn->as_array();
    if (!arr || !arr->is_array_of_tables())
      rd.fail(mn, p + ".material", "expected an array of tables: write each change as [[phase.material]]");
    for (std::size_t j = 0; j < arr->size(); ++j) {
      const auto& mt = *arr->get(j)->as_table();
      const std::string mp = p + ".material[" + std::to_string(j) + "]";
      rd.check_keys({&mt, mp}, {"name", "friction", "rolling_friction", "rolling_damping", "twisting_friction",
                                "twisting_damping"});
      const auto* nm = mt.get("name");
      if (!nm) rd.fail(&mt, mp + ".name", "required key missing (a material name or a list of names)");
      std::vector<int> mats;
      if (const auto* na = nm->as_array()) {
        for (std::size_t q = 0; q < na->size(); ++q)
          mats.push_back(rd.material(*na->get(q), mp + ".name[" + std::to_string(q) + "]", scene.materials));
      } else {
        mats.push_back(rd.material(*nm, mp + ".name", scene.materials));
      }
      bool any = false;
      auto value = [&](const char* key, bool unit_range, bool needs_rolling) -> std::optional<real> {
        const auto* v = mt.get(key);
        if (!v) return std::nullopt;
        any = true;
        const double x = rd.number(*v, mp + "." + key);
        if (unit_range ? !(x >= 0 && x <= 1) : !(x >= 0))
          rd.fail(v, mp + "." + key,
                  std::string(unit_range ? "expected a number in [0, 1], got " : "expected a number >= 0, got ") +
                      rd.describe(*v));
        if (needs_rolling && x > 0 && !rolling_law)
          rd.fail(
              v, mp + "." + key,
              "the scene's materials have no rolling_friction or twisting_friction, so its law runs without rolling "
              "resistance; give a [[material]] rolling_friction > 0 for a phase to change it");
        return x;
      };
      const auto mu = value("friction", false, false);
      const auto mr = value("rolling_friction", false, true);
      if (mr && *mr > mu_r_limit)
        rd.fail(mt.get("rolling_friction"), mp + ".rolling_friction",
                "at most " + format_double(mu_r_limit) +
                    " (above the scene's largest rolling_friction the rolling spring would lower the critical "
                    "time step, which is that of the scene's materials); give a [[material]] this rolling_friction");
      const auto er = value("rolling_damping", true, true);
      const auto mtw = value("twisting_friction", false, true);
      const auto etw = value("twisting_damping", true, true);
      if (!any)
        rd.fail(
            &mt, mp,
            "give at least one of friction, rolling_friction, rolling_damping, twisting_friction, twisting_damping");
      for (int m : mats) {
        Material& x = state.materials[static_cast<std::size_t>(m)];
        if (mu) x.friction = *mu;
        if (mr) x.rolling_friction = *mr;
        if (er) x.rolling_damping = *er;
        if (mtw) x.twisting_friction = *mtw;
        if (etw) x.twisting_damping = *etw;
      }
    }
  }
  if (fn) {
    const auto* arr = fn->as_array();
    if (!arr || !arr->is_array_of_tables())
      rd.fail(fn, p + ".friction",
              "expected an array of tables: [[phase.friction]] materials = [\"a\", \"b\"], value = 0.3");
    for (std::size_t j = 0; j < arr->size(); ++j) {
      const auto& ft = *arr->get(j)->as_table();
      const std::string fp = p + ".friction[" + std::to_string(j) + "]";
      rd.check_keys({&ft, fp}, {"materials", "value"});
      const auto* ms = ft.get("materials");
      const auto* ma = ms ? ms->as_array() : nullptr;
      if (!ma || ma->size() != 2)
        rd.fail(ms ? ms : &ft, fp + ".materials", "expected two material names [\"a\", \"b\"]");
      const int a = rd.material(*ma->get(0), fp + ".materials[0]", scene.materials);
      const int b = rd.material(*ma->get(1), fp + ".materials[1]", scene.materials);
      const auto* v = ft.get("value");
      if (!v) rd.fail(&ft, fp + ".value", "required key missing (friction coefficient)");
      const double x = rd.number(*v, fp + ".value");
      if (!(x >= 0)) rd.fail(v, fp + ".value", "expected a number >= 0, got " + rd.describe(*v));
      // The last override naming a pair wins (contact/material_table.hpp pair_friction).
      state.contact.friction_overrides.push_back(FrictionOverride{a, b, static_cast<real>(x)});
    }
  }
  try {  // the law's own checks (contact/material_table.hpp), as for the scene's values
    validate_contact(state.contact, state.materials);
  } catch (const InputError& e) {
    rd.fail(&t, p, e.what());
  }
  ph.tables = state;
}

}  // namespace kdem
