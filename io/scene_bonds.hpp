#pragma once
// The [bond] section of a scene (docs/scenes.md; PHYSICS.md "Parallel bond"):
//
//   [bond]
//   law = "parallel"              # the only law
//   normal_stiffness = 1.0e13     # kb_n, Pa/m
//   shear_stiffness = 1.0e13      # kb_s, Pa/m
//   tensile_strength = 2.0e6      # sigma_c, Pa
//   shear_strength = 2.0e6        # tau_c, Pa
//   compressive_strength = 1e8    # optional (absent: no compressive limit)
//   radius_multiplier = 1.0       # lambda (default 1)
//   install_gap = 0.0             # bond pairs with overlap > install_gap (< 0: gaps up to |d|)
//   install = "start"             # "start" (default) or "none" (a later [[phase]] installs)
//   install_group = "core"        # optional: only pairs whose two grains are in this [[group]]
//
// Included by io/scene_reader.cpp only. It is a template over the reader (a TomlAccess,
// io/toml_access.hpp) so that it uses the shared typed accessors and messages
// (file:line:column: bond.key: ..., --set origins) without including toml++ itself; that is
// why there is no scene_bonds.cpp.
#include <string>

#include "contact/bond_settings.hpp"
#include "io/scene.hpp"

namespace kdem {

template <class Reader, class Section>
void read_bond_section(const Reader& rd, const Section& sec, Scene& s) {
  rd.check_keys(sec, {"law", "normal_stiffness", "shear_stiffness", "tensile_strength", "shear_strength",
                      "compressive_strength", "radius_multiplier", "install_gap", "install", "install_group"});
  const std::string p = sec.path;
  BondSettings b;
  if (const auto* n = rd.get(sec, "law")) rd.choice(*n, p + ".law", {"parallel"});
  auto required_positive = [&](const char* key, const char* what) {
    const auto* n = rd.get(sec, key);
    if (!n) rd.fail_missing(sec, key, std::string("required key missing (") + what + ")");
    s.locations[p + "." + key] = rd.where(n);
    return rd.positive(*n, p + "." + key);
  };
  b.normal_stiffness = required_positive("normal_stiffness", "normal stiffness per area kb_n, Pa/m");
  b.shear_stiffness = required_positive("shear_stiffness", "shear stiffness per area kb_s, Pa/m");
  b.tensile_strength = required_positive("tensile_strength", "tensile strength sigma_c, Pa");
  b.shear_strength = required_positive("shear_strength", "shear strength tau_c, Pa");
  if (const auto* n = rd.get(sec, "compressive_strength"))
    b.compressive_strength = rd.positive(*n, p + ".compressive_strength");
  if (const auto* n = rd.get(sec, "radius_multiplier")) b.radius_multiplier = rd.positive(*n, p + ".radius_multiplier");
  if (const auto* n = rd.get(sec, "install_gap")) {
    b.install_gap = rd.number(*n, p + ".install_gap");
    s.locations[p + ".install_gap"] = rd.where(n);
  }
  if (const auto* n = rd.get(sec, "install"))
    b.install = rd.choice(*n, p + ".install", {"start", "none"}) == "none" ? BondInstallAt::none : BondInstallAt::start;
  if (const auto* n = rd.get(sec, "install_group")) {
    b.install_group = rd.string(*n, p + ".install_group");
    s.locations[p + ".install_group"] = rd.where(n);
  }
  s.locations[p] = rd.where(sec.tbl);
  s.bond = b;
}

}  // namespace kdem
