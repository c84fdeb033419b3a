// A stop rule of one's own (docs/api.md, "Example drivers").
//   kdem_example_stop_rule SCENE [TOLERANCE] [CHECKS]
// Runs the scene's first [[phase]] without its `until` and ends it by a rule an expression
// cannot state, because it needs the history of the checks: the sample is consolidated when,
// at CHECKS consecutive checks 100 steps apart, the mean wall stress is within TOLERANCE
// (relative) of its value at the previous check and the unbalanced-force ratio is below 0.05.
// Prints the step where the rule held and the figures of that check.
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "boundary/phase.hpp"
#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

namespace {

double column(kdem::Simulation& sim, const std::string& name) {
  for (const auto& [key, value] : sim.thermo_values())
    if (key == name) return value;
  throw kdem::InputError("the scene has no thermo column " + name);
}

int run(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENE [TOLERANCE] [CHECKS]\n", argv[0]);
    return 2;
  }
  const double tolerance = argc > 2 ? std::atof(argv[2]) : 0.002;
  const int needed = argc > 3 ? std::atoi(argv[3]) : 5;
  kdem::Scene scene = kdem::read_scene(argv[1]);
  if (scene.phases.empty()) throw kdem::InputError(std::string(argv[1]) + ": needs a [[phase]]");
  scene.phases.resize(1);
  scene.phases[0].until.clear();  // this driver decides when the phase ends
  auto sim = kdem::build_simulation(scene);
  kdem::PhaseRunner phases(*sim, sim->find_stage<kdem::WallStageBase>(), scene.phases);
  sim->setup();

  double previous = 0;
  int held = 0;  // consecutive checks at which the rule held
  while (phases.before_step()) {
    sim->step();
    const bool phase_over = phases.after_step();  // the phase's step cap
    if (sim->current_step() % 100 != 0) {
      if (phase_over) break;
      continue;
    }
    const double stress = column(*sim, "mean_wall_stress");
    const double ufr = column(*sim, "unbalanced_force_ratio");
    const bool steady = previous != 0 && std::abs(stress - previous) <= tolerance * std::abs(previous);
    held = steady && ufr < 0.05 ? held + 1 : 0;
    previous = stress;
    if (held == needed) {
      std::printf("consolidated at step %ld: mean_wall_stress %.6g Pa, unbalanced_force_ratio %.3g\n",
                  sim->current_step(), stress, ufr);
      return 0;
    }
    if (phase_over) break;
  }
  std::printf("not consolidated within %ld steps\n", sim->current_step());
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  try {
    return run(argc, argv);
  } catch (const kdem::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kdem::InputError::exit_code;
  }
}
