// Strain-controlled cyclic axial loading (docs/api.md, "Example drivers").
//   kdem_example_cyclic_loading SCENE OUT.csv [CYCLES] [AMPLITUDE] [PERIOD_S]
// Runs the scene's [[phase]]s (consolidation), then drives the wall named "top" so that the
// axial strain (top - bottom distance from its value at the end of the phases) follows
// AMPLITUDE * sin(2 pi t / PERIOD_S) for CYCLES cycles; the wall named "bottom" stays where it
// is, the other walls keep the motion the last phase gave them (servos at the confining stress).
// Writes one row per 20 steps: t, the prescribed strain, the axial strain from the cycles'
// start, mean_stress (p) and deviator_stress (q).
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

// The value of a thermo column (a thermo row is computed on the spot: cheap for a small sample).
double column(kdem::Simulation& sim, const std::string& name) {
  for (const auto& [key, value] : sim.thermo_values())
    if (key == name) return value;
  throw kdem::InputError("the scene has no thermo column " + name);
}

int run(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s SCENE OUT.csv [CYCLES] [AMPLITUDE] [PERIOD_S]\n", argv[0]);
    return 2;
  }
  const int cycles = argc > 3 ? std::atoi(argv[3]) : 3;
  const double amplitude = argc > 4 ? std::atof(argv[4]) : 0.002;
  const double period = argc > 5 ? std::atof(argv[5]) : 0.2;
  kdem::Scene scene = kdem::read_scene(argv[1]);
  auto sim = kdem::build_simulation(scene);
  auto* walls = sim->find_stage<kdem::WallStageBase>();
  const int top = walls ? walls->find("top") : -1, bottom = walls ? walls->find("bottom") : -1;
  if (top < 0 || bottom < 0) throw kdem::InputError(std::string(argv[1]) + ": needs walls named top and bottom");

  // 1. The scene's phases, as `kdem run` runs them.
  kdem::PhaseRunner phases(*sim, walls, scene.phases);
  sim->setup();
  while (phases.before_step()) {
    sim->step();
    phases.after_step();
  }

  // 2. Cyclic loading: the top wall's velocity is set before every step from the strain path
  // eps(t) = A sin(w t): h(t) = h0 (1 - eps(t)), so v_top = -h0 A w cos(w t) (the bottom stays).
  const double h0 = walls->position(top) - walls->position(bottom);
  const double w = 2 * M_PI / period, dt = sim->dt(), t0 = sim->time();
  const long steps = std::lround(cycles * period / dt);
  std::FILE* out = std::fopen(argv[2], "w");
  if (!out) throw kdem::InputError(std::string(argv[2]) + ": cannot write");
  std::fprintf(out, "time,prescribed_strain,axial_strain,mean_stress,deviator_stress\n");
  // axial_strain s counts from the run's first length L0: from the cycles' start length
  // h0 = L0 (1 - s0) the strain is (s - s0) / (1 - s0).
  const double strain0 = column(*sim, "axial_strain");
  walls->set_motion(bottom, kdem::WallMotion{}, "cyclic_loading");  // fixed from here on
  kdem::WallMotion m;
  m.mode = kdem::WallMode::translate;
  for (long s = 0; s < steps; ++s) {
    const double t_mid = sim->time() - t0 + 0.5 * dt;  // the drift of this step spans [t, t + dt]
    m.velocity = {0, 0, -h0 * amplitude * w * std::cos(w * t_mid)};
    walls->set_motion(top, m, "cyclic_loading");
    sim->step();
    if ((s + 1) % 20 == 0 || s + 1 == steps) {
      const double t = sim->time() - t0;
      std::fprintf(out, "%.9g,%.9g,%.9g,%.9g,%.9g\n", t, amplitude * std::sin(w * t),
                   (column(*sim, "axial_strain") - strain0) / (1 - strain0), column(*sim, "mean_stress"),
                   column(*sim, "deviator_stress"));
    }
  }
  std::fclose(out);
  std::printf("%d cycles of %.3g strain, %ld steps after %ld steps of phases: %s\n", cycles, amplitude, steps,
              sim->current_step() - steps, argv[2]);
  return 0;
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
