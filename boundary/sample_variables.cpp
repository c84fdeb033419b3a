#include "boundary/sample_variables.hpp"

#include "boundary/packing_measures.hpp"
#include "boundary/sample_strain.hpp"
#include "core/simulation.hpp"

namespace kdem {

const std::vector<std::string>& sample_variable_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = SampleStrain::column_names();
    for (const char* v : {"grain_volume", "porosity", "void_ratio"}) n.push_back(v);
    return n;
  }();
  return names;
}

void fill_sample_variables(const Simulation& sim, ExpressionVariables& vars) {
  if (auto* strain = sim.find_measure<SampleStrain>()) {
    ThermoValues row;
    strain->values(sim, row);
    for (const auto& kv : row) vars.set(kv.first, kv.second);
  }
  const PackingFigures p = PackingMeasures::volume_figures(sim);
  vars.set("grain_volume", p.grain_volume);
  vars.set("porosity", p.porosity);
  vars.set("void_ratio", p.void_ratio);
}

}  // namespace kdem
