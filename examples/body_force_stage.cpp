// A stage of one's own: a custom body force (docs/api.md, "Example drivers").
//   kdem_example_body_force_stage
// Builds a scene in code (one grain, no contacts), adds a user Stage that pulls every grain
// towards a centre c with F = -m w^2 (x - c) (a harmonic trap), steps two periods and compares
// the grain's motion with the closed form x(t) = c + (x0 - c) cos(w t): prints the period
// measured from the velocity's sign changes and the largest position error.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "core/simulation.hpp"
#include "core/stage.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

namespace example {

// The force stage: adds to the forces of the owned grains, in one labelled kernel; no state, so
// nothing to checkpoint (a stage with state overrides save_state / load_state, core/stage.hpp).
class HarmonicTrap final : public kdem::Stage {
 public:
  HarmonicTrap(kdem::Vec3 centre, double omega) : centre_(centre), omega_(omega) {}
  std::string name() const override { return "example:harmonic_trap"; }
  void apply(kdem::Simulation& sim) override {
    auto& p = sim.particles();
    const auto x = p.x, f = p.f;
    const auto mass = p.mass;
    const kdem::Vec3 c = centre_;
    const kdem::real k = omega_ * omega_;
    Kokkos::parallel_for(
        "example::harmonic_trap", Kokkos::RangePolicy<kdem::ExecSpace>(0, p.n_local),
        KOKKOS_LAMBDA(const int i) { kdem::add_to(f, i, -k * mass(i) * (kdem::load(x, i) - c)); });
  }

 private:
  kdem::Vec3 centre_;
  double omega_;
};

}  // namespace example

namespace {

const char* scene_text = R"(
[run]
dt = "auto"
steps = 1
[domain]
box = [[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]]
periodic = [false, false, false]
gravity = [0.0, 0.0, 0.0]
[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 6.3e10
poisson_ratio = 0.2
friction = 0.5
[contact]
law = "hooke"
kn = 1.0e6
kt = 2.857e5
[grains]
material = "glass"
positions = [[0.3, 0.0, 0.0]]
radii = [0.01]
)";

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  const double period = 0.1, omega = 2 * M_PI / period, x0 = 0.3;
  auto sim = kdem::build_simulation(kdem::read_scene_text(scene_text, "body_force_stage.toml"));
  sim->add_stage(std::make_unique<example::HarmonicTrap>(kdem::Vec3{0, 0, 0}, omega));
  sim->setup();
  const auto& p = sim->particles();
  auto x = Kokkos::create_mirror_view(p.x);
  auto v = Kokkos::create_mirror_view(p.v);
  double last_v = 0, first_turn = -1, last_turn = -1, worst = 0;
  int turns = 0;
  const long steps = std::lround(2 * period / sim->dt());
  for (long s = 0; s < steps; ++s) {
    sim->step();
    Kokkos::deep_copy(x, p.x);  // host copies for the comparison (an example, not a kernel)
    Kokkos::deep_copy(v, p.v);
    worst = std::max(worst, std::abs(x(0, 0) - x0 * std::cos(omega * sim->time())));
    if (s > 0 && (v(0, 0) > 0) != (last_v > 0)) {  // a turning point, interpolated in time
      const double t = sim->time() - sim->dt() * v(0, 0) / (v(0, 0) - last_v);
      if (first_turn < 0) first_turn = t;
      last_turn = t;
      ++turns;
    }
    last_v = v(0, 0);
  }
  const double measured = turns > 1 ? 2 * (last_turn - first_turn) / (turns - 1) : 0;
  std::printf("harmonic trap: period %.6g s (closed form %.6g s, relative error %.2e), largest position error %.2e m\n",
              measured, period, std::abs(measured - period) / period, worst);
  return std::abs(measured - period) < 1e-3 * period && worst < 1e-3 * x0 ? 0 : 3;
}
