#pragma once
// [periodic_cell] section of a scene (docs/scenes.md "Deforming periodic cell"), read by the main
// reader (io/scene_reader.cpp) after [domain]:
//   [periodic_cell]
//   x = { stress = 100e3, max_strain_rate = 0.5 }            # servo; gain = "auto", alpha = 0.5
//   y = { stress = "1e5 + 1e3 * time", max_strain_rate = 0.5, gain = 2e-6 }
//   z = { strain_rate = -0.01 }                              # 1/s, extension positive
// An axis not named stays fixed; "fixed" names one explicitly (and, in a [[phase]], stops it). Errors: InputError "FILE:LINE:COL: periodic_cell.x.key: ...".
#include <string>

#include "io/toml_access.hpp"

#include "io/scene.hpp"

namespace kdem {

// Fills scene.periodic_cell when the root table has [periodic_cell] (absent: none, no stage).
void read_periodic_cell(const TomlAccess& in, const toml::table& root, Scene& scene);

// [[phase]] periodic_cell = { x = ..., z = ... }: the same axis tables (or "fixed"); key is
// "phase[k].periodic_cell". Needs [periodic_cell] in the scene (read before the phases).
PeriodicCellChange read_phase_periodic_cell(const TomlAccess& in, const toml::node& n, const std::string& key,
                                            const Scene& scene);

}  // namespace kdem
