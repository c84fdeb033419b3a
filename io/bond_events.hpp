#pragma once
// DIR/bond_events.csv (docs/output.md): one row per broken bond, in step order:
//   step,time,tag_i,tag_j,mode,sigma_max,tau_max
// (tag_i < tag_j; mode = tension | compression | shear | torsion; stresses in Pa, numbers in
// their shortest round-trip form). Rows go to bond_events.csv.tmp as the bonded pair stage
// publishes them (at thermo rows) and the file is renamed to bond_events.csv when the
// simulation that owns the stage is destroyed (the end of the run, also after a NumericalError).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace kdem {

class Simulation;

// Attach the writer to the simulation's bonded pair stage; does nothing when the scene has no
// bonds. The file is created at the first publication (the driver's first thermo row), on rank
// 0 only, so building a simulation for `kdem check` writes nothing.
void attach_bond_event_log(Simulation& sim, const std::string& dir);

// Intact bonds of each owned grain (this rank; n_local entries, local order): the series field
// "bond_count" and the grains' VTK point data. All zeros when the scene has no bonds.
std::vector<std::int32_t> intact_bonds_per_grain(const Simulation& sim);

}  // namespace kdem
