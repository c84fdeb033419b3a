#pragma once
// The sample measures that wall target expressions may read (docs/walls.md): every column of
// boundary/sample_strain.hpp and grain_volume, porosity and void_ratio of
// boundary/packing_measures.hpp. Filled only while some wall expression reads one of them
// (WallStageBase::read_sample_variables), from the grains and walls of that moment.
#include <string>
#include <vector>

#include "boundary/expression.hpp"

namespace kdem {

class Simulation;

const std::vector<std::string>& sample_variable_names();
// Set those variables from the simulation's measures (collective: one reduction over the grains).
void fill_sample_variables(const Simulation& sim, ExpressionVariables& vars);

}  // namespace kdem
