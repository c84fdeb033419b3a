// Extreme cases at library level (the scene reader refuses most of them up front):
//  - coincident centres at run time: two grains on the same centre either stop the run through
//    the overlap limit (NumericalError naming both tags) or, with the limit off, are pushed
//    apart along the deterministic +z normal with the stored energy k_n (2R)^2 / 2;
//  - bonds far stiffer than contacts: the bond's critical step governs the time-step check;
//  - a [[phase]] dt above the critical step is refused, naming the phase;
//  - Hooke critical step with the reduced mass: stable at 0.5 / 0.9 / 1.0 x for a contact that
//    stays closed (bonded pair at the bond limit), and the energy error of one two-grain impact
//    at dt_safety 0.2 / 0.1 / 0.05 (docs/robustness.md "Time step").
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <sstream>
#include <string>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/hooke_stage.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;
using Catch::Matchers::ContainsSubstring;

namespace {

// A scene path in this process's scratch folder (tests/support/scratch.hpp), with out/ in it
// (bonded scenes write out/bond_events.csv).
std::string scene_file() {
  const auto dir = test::scratch_path("extreme");
  std::filesystem::create_directories(dir / "out");
  return (dir / "s.toml").string();
}

std::unique_ptr<Simulation> coincident_pair(real overlap_limit) {
  DomainSettings ds;
  ds.lo = {-0.01, -0.01, -0.01};
  ds.hi = {0.01, 0.01, 0.01};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 1e-6;
  rs.overlap_limit = overlap_limit;
  auto sim = std::make_unique<Simulation>(ds, rs);
  GrainSet g;
  g.resize(2);
  g.x = {0.001, 0.001};
  g.y = {-0.002, -0.002};
  g.z = {0.0005, 0.0005};
  g.radius = {0.001, 0.001};
  g.tag = {7, 3};
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(1e2, 0, 0, 0, 0));
  return sim;
}

std::string two_grain_scene(const std::string& extra_run, const std::string& extra) {
  return R"(
[run]
steps = 10
)" + extra_run +
         R"(

[domain]
box = [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "m"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.3

[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 0.0
gamma_t = 0.0

[grains]
material = "m"
positions = [[-0.00102, 0.0, 0.0], [0.00102, 0.0, 0.0]]
radii = [0.001, 0.001]
velocities = [[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]]
)" + extra;
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

double grain_mass() { return 2500.0 * 4.0 / 3.0 * M_PI * 1e-9; }

}  // namespace

TEST_CASE("coincident centres at run time: the overlap limit stops the run naming both tags") {
  auto sim = coincident_pair(0.5);
  try {
    sim->run(20);
    FAIL("no NumericalError");
  } catch (const NumericalError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("grains tag 3 and tag 7 overlap by"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("overlap limit 0.5"));
  }
}

TEST_CASE("coincident centres at run time, limit off: pushed apart along +z, energy k (2R)^2 / 2") {
  auto sim = coincident_pair(0);
  sim->run(1000);
  auto* pair = sim->find_stage<PairStage<HookeLaw>>();
  REQUIRE(pair != nullptr);
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().x);
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().v);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().tag);
  REQUIRE(sim->particles().n_local == 2);
  const int a = tag(0) == 3 ? 0 : 1, b = 1 - a;  // a = the smaller tag: pushed to +z
  CHECK(x(a, 2) > x(b, 2) + 0.002);              // separated
  CHECK(x(a, 0) == 0.001);                       // along z only
  CHECK(x(b, 1) == -0.002);
  CHECK(v(a, 2) + v(b, 2) == Approx(0).margin(1e-12));  // momentum
  const double stored = 0.5 * 1e2 * 0.002 * 0.002;
  CHECK(sim->kinetic_energy() == Approx(stored).epsilon(0.01));
}

TEST_CASE("bonds far stiffer than contacts: the bond's critical step governs the check") {
  const std::string bond = R"(
[bond]
law = "parallel"
install_gap = -1.0e-4
normal_stiffness = 1.0e14
shear_stiffness = 1.0e14
tensile_strength = 1.0e9
shear_strength = 1.0e9
)";
  const Scene plain = read_scene_text(two_grain_scene("", ""), scene_file());
  const Scene bonded = read_scene_text(two_grain_scene("", bond), scene_file());
  const BuildReport rp = time_step_report(plain);
  const BuildReport rb = time_step_report(bonded);
  // Contact: 2 sqrt(m* / k_n), m* = m / 2.
  CHECK(rp.critical.critical_dt == Approx(2 * std::sqrt(0.5 * grain_mass() / 1e4)));
  // Bond (kb_n = kb_s, lambda = 1): the shear mode with rotation governs, omega^2 = 7 kb_s A / m
  // (7 kb_s pi R^2 = 2.2e9 N/m): ~ 300 x shorter.
  const double kb = 7 * 1e14 * M_PI * 1e-6;
  CHECK(rb.critical.critical_dt == Approx(2 * std::sqrt(grain_mass() / kb)));
  CHECK(rb.critical.critical_dt < 0.01 * rp.critical.critical_dt);
  CHECK_THAT(rb.critical.basis, ContainsSubstring("bond"));
  // An explicit dt fine for the contact but above the bond limit: refused (exit 3), naming the bond.
  const std::string dt = "dt = " + num(0.1 * rp.critical.critical_dt);
  try {
    (void)time_step_report(read_scene_text(two_grain_scene(dt, bond), scene_file()));
    FAIL("no NumericalError");
  } catch (const NumericalError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("is above the critical time step"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("bond shear with rotation: 2 sqrt(m_min / (7 kb_s A))"));
  }
  // At 0.9 x the bond limit the stiff bonded pair vibrates stably (bounded energy) ...
  auto run_at = [&](double frac, long steps) {
    Scene s = read_scene_text(
        two_grain_scene("dt = " + num(frac * rb.critical.critical_dt) + "\nforce_dt = true", bond), scene_file());
    auto sim = build_simulation(s);
    const double k0 = sim->kinetic_energy();
    double kmax = k0;
    for (long n = 0; n < steps; ++n) {
      sim->step();
      kmax = std::max(kmax, sim->kinetic_energy());
    }
    return kmax / k0;
  };
  CHECK(run_at(0.5, 2000) < 1.5);
  CHECK(run_at(0.9, 2000) < 1.5);
  // ... and at 2 x (forced) it does not: the kinetic energy explodes or the guard stops it.
  bool unstable = false;
  try {
    unstable = !(run_at(2.0, 300) < 10);
  } catch (const NumericalError&) {
    unstable = true;
  }
  CHECK(unstable);
}

TEST_CASE("a [[phase]] dt above the critical step is refused, naming the phase") {
  const Scene s0 = read_scene_text(two_grain_scene("", ""), scene_file());
  const double crit = time_step_report(s0).critical.critical_dt;
  const std::string phases = "\n[[phase]]\nname = \"fast\"\nsteps = 5\ndt = " + num(2 * crit) + "\n";
  try {
    (void)time_step_report(read_scene_text(two_grain_scene("", phases), scene_file()));
    FAIL("no NumericalError");
  } catch (const NumericalError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("phase[0].dt"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("(phase \"fast\") is above the critical time step"));
  }
  // Forced: accepted, with a note.
  const BuildReport r = time_step_report(read_scene_text(two_grain_scene("force_dt = true", phases), scene_file()));
  CHECK(r.dt_above_critical);
  // Below the limit: fine.
  const std::string ok = "\n[[phase]]\nname = \"slow\"\nsteps = 5\ndt = " + num(0.5 * crit) + "\n";
  CHECK_FALSE(time_step_report(read_scene_text(two_grain_scene("", ok), scene_file())).dt_above_critical);
}

TEST_CASE("Hooke critical step (reduced mass): impact energy error at dt_safety 0.2 / 0.1 / 0.05") {
  // Undamped head-on impact; the error depends on where the contact starts between steps, so
  // several starting gaps are tried and the worst is taken (velocity Verlet: ~ (omega dt)^2).
  auto worst = [](double safety) {
    double w = 0;
    for (int k = 0; k < 8; ++k) {
      const double gap = 1e-6 * (1 + k * 0.37);
      std::string text = two_grain_scene("dt = \"auto\"\ndt_safety = " + num(safety), "");
      const std::string p = "positions = [[-0.00102, 0.0, 0.0], [0.00102, 0.0, 0.0]]";
      text.replace(text.find(p), p.size(), "positions = [[" + num(-0.001 - gap) + ", 0.0, 0.0], [0.001, 0.0, 0.0]]");
      auto sim = build_simulation(read_scene_text(text, scene_file()));
      const double k0 = sim->kinetic_energy();
      const long steps = static_cast<long>(40 / safety);
      sim->run(steps);
      w = std::max(w, std::abs(sim->kinetic_energy() / k0 - 1));
    }
    return w;
  };
  const double e02 = worst(0.2), e01 = worst(0.1), e005 = worst(0.05);
  INFO("worst |KE after / before - 1|: 0.2 -> " << e02 << ", 0.1 -> " << e01 << ", 0.05 -> " << e005);
  CHECK(e02 < 0.04);
  CHECK(e01 < 0.012);
  CHECK(e005 < 0.004);
  CHECK(e005 < e02);
}
