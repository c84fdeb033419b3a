#pragma once
// Scene (plain data) -> a ready-to-run Simulation: grains loaded, groups marked, the pair
// stage for the scene's law and (when asked for) the damping stage added, and the time step
// fixed: dt = "auto" becomes dt_safety x the critical step; an explicit dt above the critical
// step is an InputError (exit 2) unless run.force_dt = true.
#include <memory>
#include <string>
#include <vector>

#include "contact/contact_factory.hpp"
#include "core/simulation.hpp"
#include "io/scene.hpp"

namespace kdem {

// Derived figures, for `kdem check`, logs and summary.json.
struct BuildReport {
  TimeStepEstimate critical;  // critical time step and its basis
  real dt = 0;                // the step the run uses
  bool dt_auto = false;
  bool dt_above_critical = false;  // only possible with force_dt
  real radius_min = 0, radius_max = 0, mass_min = 0, mass_max = 0;
  long grains = 0;
  std::vector<std::string> notes;  // warnings worth printing (forced dt, ...)
};

// Critical-step figures from the grains alone (no Simulation needed).
BuildReport time_step_report(const Scene& scene);

std::unique_ptr<Simulation> build_simulation(const Scene& scene, BuildReport* report);
inline std::unique_ptr<Simulation> build_simulation(const Scene& scene) { return build_simulation(scene, nullptr); }

}  // namespace kdem
