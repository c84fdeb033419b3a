// A [[phase]] changing friction and rolling resistance ([[phase.material]], [[phase.friction]];
// io/scene_phase_contact.hpp, the refilled tables of contact/material_tables.hpp):
//  - grain-wall, friction 0 -> mu: a sphere sliding freely on a slope meets the Coulomb limit
//    |F_t| = mu F_n from the first step of the frictional phase, then sticks (F_t = -m g sin theta);
//  - grain-wall: a sphere on a slope tan(theta) = 0.15 held at rest by friction 1 and rolling
//    resistance mu_r = 0.3, then a phase sets friction 0.02 and mu_r = 0: it slides and spins up
//    with the closed forms a = g (sin theta - mu cos theta), dw/dt = 5 mu g cos theta / (2 r)
//    (slipping while mu < (2/7) tan theta);
//  - grain-grain: in a granular gas, friction set by phases gives bit for bit the run with the
//    scene's own friction, and a change acts from the phase boundary on;
//  - a pair override set by a phase ([[phase.friction]]) acts like the material's value;
//  - bad phase keys are refused naming the key.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/phase.hpp"
#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;
using Catch::Matchers::ContainsSubstring;

namespace {

constexpr double r = 0.001, rho = 2500.0, kn = 1.0e4, g0 = 9.81, dt = 1e-5;
const double mass = 4.0 / 3.0 * M_PI * r * r * r * rho;

std::string scene_path(const char* name) {
  const auto dir = test::scratch_path(name);
  std::filesystem::create_directories(dir / "out");
  return (dir / "scene.toml").string();
}

struct GrainState {
  std::vector<double> x, v, w;  // 3 per grain, in tag order
  std::vector<double> radius;
};

GrainState state_of(Simulation& sim) {
  const auto& p = sim.particles();
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.w);
  auto rad = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.radius);
  auto tag = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.tag);
  GrainState s;
  const int n = p.n_local;
  s.x.resize(3 * n);
  s.v.resize(3 * n);
  s.w.resize(3 * n);
  s.radius.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto t = static_cast<std::size_t>(tag(i));
    REQUIRE(t < static_cast<std::size_t>(n));
    for (int d = 0; d < 3; ++d) {
      s.x[3 * t + d] = x(i, d);
      s.v[3 * t + d] = v(i, d);
      s.w[3 * t + d] = w(i, d);
    }
    s.radius[t] = rad(i);
  }
  return s;
}

// Runs every phase of the scene; `at_boundary` receives the state when phase 0 ends.
GrainState run_phases(const std::string& text, const char* name, GrainState* at_boundary = nullptr) {
  const Scene scene = read_scene_text(text, scene_path(name));
  auto sim = build_simulation(scene);
  PhaseRunner runner(*sim, sim->find_stage<WallStageBase>(), scene.phases);
  sim->setup();
  while (runner.before_step()) {
    sim->step();
    if (runner.after_step() && runner.records().size() == 1 && at_boundary) *at_boundary = state_of(*sim);
  }
  return state_of(*sim);
}

// One sphere on the floor z = 0 of a slope tilted by theta about y (descending along +x).
std::string slope_scene(double theta, const std::string& phases) {
  const double delta = mass * g0 * std::cos(theta) / kn;
  std::ostringstream t;
  t.precision(17);
  t << "[run]\ndt = " << dt << "\nsteps = 100000\n"
    << "[domain]\nbox = [[-0.01, 0.01], [-0.01, 0.01], [0.0, 0.01]]\nperiodic = [true, true, false]\n"
    << "gravity = [" << g0 * std::sin(theta) << ", 0.0, " << -g0 * std::cos(theta) << "]\n"
    << "[[material]]\nname = \"glass\"\ndensity = " << rho << "\nfriction = 1.0\nrolling_friction = 0.3\n"
    << "rolling_damping = 0.5\n"
    << "[[material]]\nname = \"steel\"\ndensity = 7800.0\nfriction = 1.0\nrolling_friction = 0.3\nrolling_damping = 0.5\n"
    << "[contact]\nlaw = \"hooke\"\nkn = " << kn << "\nkt = 2857.0\ngamma_n = 3000.0\n"
    << "[grains]\nmaterial = \"glass\"\npositions = [[0.0, 0.0, " << r - delta << "]]\nradii = [" << r << "]\n"
    << "[[wall]]\nname = \"floor\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.0\nmaterial = \"steel\"\n"
    << phases;
  return t.str();
}

// The slope: held for `hold` steps, then `slide` steps after the phase's change.
void check_slope(const std::string& change) {
  const double th = std::atan(0.15), mu = 0.02;
  const long hold = 3000, slide = 4000, settle = 1000;
  const std::string phases = "[[phase]]\nname = \"hold\"\nsteps = " + std::to_string(hold) +
                             "\n[[phase]]\nname = \"slide\"\nsteps = " + std::to_string(settle) + "\n" + change +
                             "[[phase]]\nname = \"measure\"\nsteps = " + std::to_string(slide - settle) + "\n";
  GrainState held, mid;
  const std::string text = slope_scene(th, phases);
  const GrainState end = run_phases(text, "phase_slope", &held);
  INFO("held: x " << held.x[0] << ", v " << held.v[0]);
  // At rest on the slope (friction 1 > tan theta, mu_r = 0.3 > tan theta).
  CHECK(std::abs(held.x[0]) < 2e-7);
  CHECK(std::abs(held.v[0]) < 1e-5);
  // The same scene without the last phase gives the state `settle` steps into the slide.
  const std::string text_mid = slope_scene(th, phases.substr(0, phases.find("[[phase]]\nname = \"measure\"")));
  mid = run_phases(text_mid, "phase_slope_mid");
  const double t_meas = (slide - settle) * dt;
  const double a = g0 * (std::sin(th) - mu * std::cos(th));
  const double alpha = 5 * mu * g0 * std::cos(th) / (2 * r);
  const double a_run = (end.v[0] - mid.v[0]) / t_meas, alpha_run = (end.w[1] - mid.w[1]) / t_meas;
  INFO("a " << a_run << " vs " << a << ", dw/dt " << alpha_run << " vs " << alpha);
  CHECK(a_run == Approx(a).epsilon(1e-4));
  CHECK(alpha_run == Approx(alpha).epsilon(1e-4));
  CHECK(end.v[0] - r * end.w[1] > 0.01);  // still slipping
  WARN("slope after the change: a " << a_run << " vs " << a << ", dw/dt " << alpha_run << " vs " << alpha);
}

// 216 grains on a simple cubic lattice of a periodic box, random velocities (Hooke, no
// tangential dashpot, no gravity): a granular gas whose grains collide a few times in the run.
std::string gas_scene(const std::string& friction, const std::string& grains, const std::string& phases) {
  std::ostringstream t;
  t << "[run]\ndt = 2.0e-6\nsteps = 100000\nseed = 5\n"
    << "[domain]\nbox = [[0.0, 0.012], [0.0, 0.012], [0.0, 0.012]]\nperiodic = true\n"
    << "[[material]]\nname = \"glass\"\ndensity = 2500.0\nfriction = " << friction << "\n"
    << "[contact]\nlaw = \"hooke\"\nkn = 1000.0\nkt = 285.7\ngamma_n = 500.0\n"
    << "[grains]\nmaterial = \"glass\"\n"
    << grains << phases;
  return t.str();
}

double spin_energy(const GrainState& s) {
  double e = 0;
  for (std::size_t i = 0; i < s.radius.size(); ++i) {
    const double m = 4.0 / 3.0 * M_PI * std::pow(s.radius[i], 3) * 2500.0, I = 0.4 * m * s.radius[i] * s.radius[i];
    for (int d = 0; d < 3; ++d) e += 0.5 * I * s.w[3 * i + d] * s.w[3 * i + d];
  }
  return e;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

TEST_CASE("phase: a sphere held on a slope slides when a phase lowers the grain-wall friction",
          "[verification][phase][friction]") {
  SECTION("by the materials") {
    check_slope("[[phase.material]]\nname = [\"glass\", \"steel\"]\nfriction = 0.02\nrolling_friction = 0.0\n");
  }
  SECTION("by a pair override (the wall's material with the grains')") {
    check_slope(
        "[[phase.material]]\nname = [\"glass\", \"steel\"]\nrolling_friction = 0.0\n"
        "[[phase.friction]]\nmaterials = [\"glass\", \"steel\"]\nvalue = 0.02\n");
  }
}

TEST_CASE("phase: friction 0 -> mu changes the grain-wall sliding limit exactly at the phase boundary",
          "[verification][phase][friction]") {
  // The sphere on a slope tan(theta) = 0.3 slides freely in phase "frictionless" (mu = 0: no
  // tangential force at all, a = g sin theta); phase "frictional" sets mu = 0.5 > tan(theta):
  // from its first step the wall's tangential force is the Coulomb limit mu F_n while the contact
  // slips, the sphere decelerates, the contact sticks and the sphere comes to rest held by the
  // static force m g sin(theta) < mu F_n (rolling resistance mu_r = 0.5 > tan(theta) stops the
  // rolling).
  const double th = std::atan(0.3), mu = 0.5;
  const long n0 = 2000, n1 = 30000;
  std::string text = slope_scene(th, "[[phase]]\nname = \"frictionless\"\nsteps = " + std::to_string(n0) +
                                         "\n[[phase]]\nname = \"frictional\"\nsteps = " + std::to_string(n1) +
                                         "\n[[phase.material]]\nname = [\"glass\", \"steel\"]\nfriction = 0.5\n");
  // The scene's materials frictionless, rolling resistance 0.5, a tangential dashpot.
  for (std::size_t at = text.find("friction = 1.0"); at != std::string::npos; at = text.find("friction = 1.0"))
    text.replace(at, 14, "friction = 0.0");
  for (std::size_t at = text.find("rolling_friction = 0.3"); at != std::string::npos;
       at = text.find("rolling_friction = 0.3"))
    text.replace(at, 22, "rolling_friction = 0.5");
  text.replace(text.find("gamma_n = 3000.0"), 16, "gamma_n = 3000.0\ngamma_t = 3000.0");
  const Scene scene = read_scene_text(text, scene_path("phase_boundary"));
  auto sim = build_simulation(scene);
  WallStageBase* walls = sim->find_stage<WallStageBase>();
  REQUIRE(walls);
  PhaseRunner runner(*sim, walls, scene.phases);
  sim->setup();
  const double sin_t = std::sin(th);
  long step = 0, first_stick = -1;
  double worst_free = 0, worst_coulomb = 0, v_boundary = 0, fx_last_free = 1, fx_first = 0, fn_first = 0;
  long slipping_steps = 0;
  while (runner.before_step()) {
    const bool frictional = runner.current_name() == "frictional";
    sim->step();
    ++step;
    const Vec3 f = walls->force(0);
    const GrainState g = state_of(*sim);
    const double slip = g.v[0] - r * g.w[1];
    if (!frictional) {
      worst_free = std::max(worst_free, std::abs(f.x));
      fx_last_free = f.x;
      v_boundary = g.v[0];
    } else {
      if (step == n0 + 1) {
        fx_first = f.x;
        fn_first = f.z;
      }
      // Slipping: the tangential force is the Coulomb limit, against the motion.
      if (slip > 1e-4) {
        ++slipping_steps;
        worst_coulomb = std::max(worst_coulomb, std::abs(-f.x / (mu * f.z) - 1));
      } else if (first_stick < 0) {
        first_stick = step;
      }
    }
    runner.after_step();
  }
  REQUIRE(step == n0 + n1);
  const GrainState end = state_of(*sim);
  const Vec3 f_end = walls->force(0);
  const double weight_t = mass * g0 * sin_t;
  INFO("v at the boundary " << v_boundary << " (g sin theta t = " << g0 * sin_t * n0 * dt
                            << "); first frictional step: Fx " << fx_first << ", mu Fn " << mu * fn_first
                            << "; slipping steps " << slipping_steps << ", largest |Ft / (mu Fn) - 1| " << worst_coulomb
                            << "; stuck from step " << first_stick << "; end: v " << end.v[0] << ", Fx " << f_end.x
                            << " (-m g sin theta " << -weight_t << "), mu Fn " << mu * f_end.z);
  // Phase "frictionless": not the least tangential force; the sphere slides at a = g sin theta.
  CHECK(worst_free == 0.0);
  CHECK(fx_last_free == 0.0);
  CHECK(v_boundary == Approx(g0 * sin_t * n0 * dt).epsilon(1e-10));
  // The first step of phase "frictional" is at the limit already (the spring saturates at once).
  CHECK(fx_first < 0);
  CHECK(-fx_first == Approx(mu * fn_first).epsilon(1e-12));
  CHECK(slipping_steps > 100);
  CHECK(worst_coulomb < 1e-12);
  // Then the contact sticks: the sphere at rest, the static force below the limit.
  // Slipping ends when the Coulomb deceleration g (mu cos theta - sin theta) has stopped the
  // sphere (its spin stays small: the rolling resistance, mu_r = mu, balances the friction torque).
  const double t_stop = v_boundary / (g0 * (mu * std::cos(th) - sin_t));
  CHECK(first_stick == Approx(n0 + t_stop / dt).epsilon(0.01));
  CHECK(std::abs(end.v[0]) < 1e-6);
  CHECK(f_end.x == Approx(-weight_t).epsilon(1e-3));
  CHECK(-f_end.x < 0.7 * mu * f_end.z);
  WARN("friction 0 -> 0.5 at step " << n0 << ": Fx = 0 before; |Ft| / (mu Fn) - 1 <= " << worst_coulomb << " over "
                                    << slipping_steps << " slipping steps; stuck from step " << first_stick
                                    << " (Coulomb: " << n0 + v_boundary / (g0 * (mu * std::cos(th) - sin_t)) / dt << ")"
                                    << ", Fx / (m g sin theta) = " << -f_end.x / weight_t);
}

TEST_CASE("phase: grain-grain friction set by phases equals the scene's own, and acts from the boundary on",
          "[verification][phase][friction]") {
  // A granular gas; at step 0 no two grains touch, so the first forces do not depend on friction.
  //  a: scene friction 0; phase "frictional" sets 0.5 after n0 steps;
  //  b: scene friction 0.5; phase "frictionless" sets 0, phase "frictional" 0.5 again;
  //  c: scene friction 0, no change.
  // a and b are the same run bit for bit (a phase's table is the one the scene's mixing gives,
  // and a change back restores it); a and c agree bit for bit up to the boundary and differ after.
  const long n0 = 1000, n1 = 3000;
  const std::string gen =
      "[grains.generate]\ncount = 216\nradius = 0.0005\nmethod = \"lattice\"\nspacing = 0.002\nvelocity_rms = 0.5\n";
  auto phases = [&](const std::string& first, const std::string& second) {
    return "[[phase]]\nname = \"frictionless\"\nsteps = " + std::to_string(n0) + "\n" + first +
           "[[phase]]\nname = \"frictional\"\nsteps = " + std::to_string(n1) + "\n" + second;
  };
  const std::string to_half = "[[phase.material]]\nname = \"glass\"\nfriction = 0.5\n";
  const std::string to_zero = "[[phase.material]]\nname = \"glass\"\nfriction = 0.0\n";
  GrainState at_a, at_b, at_c;
  const GrainState a = run_phases(gas_scene("0.0", gen, phases("", to_half)), "phase_gas_a", &at_a);
  const GrainState b = run_phases(gas_scene("0.5", gen, phases(to_zero, to_half)), "phase_gas_b", &at_b);
  const GrainState c = run_phases(gas_scene("0.0", gen, phases("", "")), "phase_gas_c", &at_c);
  INFO("spin energy at the boundary " << spin_energy(at_a) << ", at the end " << spin_energy(a) << " / "
                                      << spin_energy(b) << " / " << spin_energy(c));
  CHECK(spin_energy(at_a) == 0.0);  // frictionless: no torque at all
  CHECK(at_a.x == at_b.x);
  CHECK(at_a.x == at_c.x);
  CHECK(at_a.v == at_c.v);
  CHECK(a.x == b.x);
  CHECK(a.v == b.v);
  CHECK(a.w == b.w);
  CHECK(spin_energy(a) > 0);
  CHECK(spin_energy(c) == 0.0);
  const double dx_c = max_difference(a.x, c.x), dw_c = max_difference(a.w, c.w);
  INFO("frictional vs frictionless continuation: dx " << dx_c << " m, dw " << dw_c << " rad/s");
  CHECK(dw_c > 1.0);  // the friction mattered
  CHECK(dx_c > 1e-6);
}

TEST_CASE("phase: bad contact changes are refused naming the key", "[io][phase][friction]") {
  const std::string base = slope_scene(0.0, "");
  auto error = [&](const std::string& phase) {
    try {
      read_scene_text(base + "[[phase]]\nsteps = 10\n" + phase, "s.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(
      error("[[phase.material]]\nname = \"sand\"\nfriction = 0.1\n"),
      ContainsSubstring("phase[0].material[0].name: no material named \"sand\" (defined: \"glass\", \"steel\")"));
  CHECK_THAT(error("[[phase.material]]\nname = \"glass\"\nfriction = -0.1\n"),
             ContainsSubstring("phase[0].material[0].friction: expected a number >= 0, got -0.1"));
  CHECK_THAT(error("[[phase.material]]\nname = \"glass\"\nrolling_damping = 2\n"),
             ContainsSubstring("phase[0].material[0].rolling_damping: expected a number in [0, 1], got 2"));
  CHECK_THAT(error("[[phase.material]]\nname = \"glass\"\n"),
             ContainsSubstring("phase[0].material[0]: give at least one of"));
  CHECK_THAT(error("[[phase.material]]\nname = \"glass\"\ndensity = 3\n"),
             ContainsSubstring("phase[0].material[0].density: unknown key"));
  // Above the scene's largest mu_r (0.3) and 1 / sqrt(1.25 kappa_r) = 0.596 (kappa_r = 2.25) the
  // rolling spring would lower the critical time step.
  CHECK_THAT(error("[[phase.material]]\nname = \"glass\"\nrolling_friction = 0.7\n"),
             ContainsSubstring("phase[0].material[0].rolling_friction: at most 0.596"));
  CHECK(error("[[phase.material]]\nname = \"glass\"\nrolling_friction = 0.59\n").empty());
  CHECK_THAT(error("[[phase.friction]]\nmaterials = [\"glass\"]\nvalue = 0.1\n"),
             ContainsSubstring("phase[0].friction[0].materials: expected two material names"));
  // Rolling resistance needs a law compiled with it.
  const std::string no_rolling = gas_scene("0.3", "[grains.generate]\ncount = 8\nradius = 0.0005\n", "");
  try {
    read_scene_text(
        no_rolling + "[[phase]]\nsteps = 10\n[[phase.material]]\nname = \"glass\"\nrolling_friction = 0.1\n", "s.toml");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()),
               ContainsSubstring("phase[0].material[0].rolling_friction: the scene's materials have "
                                 "no rolling_friction"));
  }
}
