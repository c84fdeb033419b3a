#pragma once
// [[wall]] and [[phase]] sections of a scene (docs/scenes.md "Walls and the stress servo",
// "Multi-phase runs"), read by the main reader
// (io/scene_reader.cpp) after [[material]] and [grains] are read. toml++ is header-only and
// private to the io sources that include this header.
#include <string>

#include "io/toml_access.hpp"

#include "io/scene.hpp"

namespace kdem {

// Fill scene.walls and scene.phases from the root table (absent sections: nothing). Every error
// is an InputError "FILE:LINE:COL: wall[k].key: ..." (FILE = in.file()).
void read_walls_and_phases(const TomlAccess& in, const toml::table& root, Scene& scene);

}  // namespace kdem
