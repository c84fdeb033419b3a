#pragma once
// Scene files (TOML, docs/scenes.md): read, apply --set overrides, validate, and produce the
// plain-data Scene (io/scene.hpp). Every error is an InputError whose message starts with
// "FILE:LINE:COLUMN: dotted.key: " (or "--set key=value: dotted.key: " for an override).
#include <string>
#include <vector>

#include "io/scene.hpp"

namespace kdem {

// overrides: "dotted.key=value" strings (the --set arguments); the value is parsed as a TOML
// value (a bare word that is not valid TOML is taken as a string). Array elements are
// addressed as material[0].density or material.0.density.
Scene read_scene(const std::string& path, const std::vector<std::string>& overrides = {});

// The same from text in memory; `path` names it in messages and anchors relative paths.
Scene read_scene_text(const std::string& text, const std::string& path, const std::vector<std::string>& overrides = {});

// Largest initial overlap accepted in explicit or file grains, as a fraction of the smaller
// radius (larger overlaps are almost always unit errors or duplicated rows).
constexpr real max_initial_overlap_ratio = 0.5;

}  // namespace kdem
