// EPSD rolling and twisting resistance (contact/contact_law.hpp EpsdRolling) against closed forms,
// a sphere of radius r on a floor wall (R* = r, F_n = m g cos theta at rest):
//  - spinning on a frictionless floor at the torque limit mu_r r m g: I dw/dt = -mu_r r m g,
//    w = w0 - (5 mu_r g / (2 r)) t;
//  - rolling without slip (friction 0.5): (I + m r^2) dw/dt = -mu_r r m g, w = w0 - (5 mu_r g / (7 r)) t;
//  - on a slope of angle theta (gravity tilted): at rest for tan theta < mu_r; for tan theta > mu_r
//    it rolls with a = (5/7) g (sin theta - mu_r cos theta);
//  - twisting: spinning about the normal, I dw/dt = -mu_tw a m g with a = sqrt(delta r);
//  - a scene without rolling_friction / twisting_friction compiles no rolling part (law name).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

constexpr double r = 0.001, rho = 2500.0, kn = 1.0e4, g0 = 9.81;
const double mass = 4.0 / 3.0 * M_PI * r * r * r * rho;

std::string scene_path() {
  const auto dir = test::scratch_path("rolling");
  std::filesystem::create_directories(dir / "out");
  return (dir / "scene.toml").string();
}

// One grain resting on the floor z = 0 at its equilibrium overlap under gravity g0 tilted by
// theta about y (the slope descends along +x), with velocity v (x) and angular velocity w.
std::string floor_scene(double theta, double friction, double mu_r, double v, const double w[3],
                        const std::string& extra_material = "", bool audit = false) {
  const double gx = g0 * std::sin(theta), gz = -g0 * std::cos(theta);
  const double delta = mass * g0 * std::cos(theta) / kn;
  std::ostringstream t;
  t.precision(17);
  t << "[run]\ndt = 1.0e-5\nsteps = 1\n"
    << (audit ? "energy_audit = true\n" : "")
    << "[domain]\nbox = [[-0.01, 0.01], [-0.01, 0.01], [0.0, 0.01]]\nperiodic = [true, true, false]\n"
    << "gravity = [" << gx << ", 0.0, " << gz << "]\n"
    << "[[material]]\nname = \"m\"\ndensity = " << rho << "\nfriction = " << friction << "\nrolling_friction = " << mu_r
    << "\n"
    << extra_material << "[contact]\nlaw = \"hooke\"\nkn = " << kn << "\nkt = 2857.0\ngamma_n = 3000.0\n"
    << "[grains]\nmaterial = \"m\"\npositions = [[0.0, 0.0, " << r - delta << "]]\nradii = [" << r << "]\n"
    << "velocities = [[" << v << ", 0.0, 0.0]]\nangular_velocities = [[" << w[0] << ", " << w[1] << ", " << w[2]
    << "]]\n[[wall]]\nname = \"floor\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.0\n";
  return t.str();
}

struct State {
  double x, vx, wx, wy, wz;
};

State run(const std::string& text, long steps) {
  const Scene scene = read_scene_text(text, scene_path());
  auto sim = build_simulation(scene);
  for (long s = 0; s < steps; ++s) sim->step();
  const auto& p = sim->particles();
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.w);
  return State{x(0, 0), v(0, 0), w(0, 0), w(0, 1), w(0, 2)};
}

}  // namespace

TEST_CASE("rolling resistance: spinning on a frictionless floor, w = w0 - 5 mu_r g t / (2 r)") {
  const double mu_r = 0.1, w0 = 100.0, dt = 1e-5;
  const long steps = 2000;  // t = 0.02 s: w falls to ~51 rad/s
  const double w[3] = {0, w0, 0};
  const State s = run(floor_scene(0, 0.0, mu_r, 0.0, w), steps);
  const double expect = w0 - 5 * mu_r * g0 / (2 * r) * steps * dt;
  INFO("w " << s.wy << ", closed form " << expect);
  CHECK(w0 - s.wy == Approx(w0 - expect).epsilon(0.005));
  CHECK(std::abs(s.vx) < 1e-9);  // frictionless: no tangential force
}

TEST_CASE("rolling resistance: rolling without slip decelerates as w = w0 - 5 mu_r g t / (7 r)") {
  const double mu_r = 0.1, w0 = 100.0, dt = 1e-5;
  const long steps = 4000;  // t = 0.04 s: w falls to ~72 rad/s
  const double w[3] = {0, w0, 0};
  const State s = run(floor_scene(0, 0.5, mu_r, w0 * r, w), steps);
  const double expect = w0 - 5 * mu_r * g0 / (7 * r) * steps * dt;
  INFO("w " << s.wy << ", v / r " << s.vx / r << ", closed form " << expect);
  CHECK(w0 - s.wy == Approx(w0 - expect).epsilon(0.01));
  CHECK(s.vx / r == Approx(s.wy).epsilon(0.005));  // still rolling
}

TEST_CASE("rolling resistance: a sphere on a slope stays for tan(theta) < mu_r, rolls for larger") {
  const double mu_r = 0.1, dt = 1e-5;
  const long steps = 5000;  // 0.05 s
  const double w[3] = {0, 0, 0};
  SECTION("tan theta = 0.08: at rest") {
    // Free rolling would reach x = 7e-4 m, v = 0.028 m/s; the rolling spring's elastic
    // deflection is ~4e-8 m (its oscillation damped by rolling_damping).
    const State s = run(floor_scene(std::atan(0.08), 1.0, mu_r, 0.0, w, "rolling_damping = 0.5\n"), steps);
    INFO("x " << s.x << ", v " << s.vx);
    CHECK(std::abs(s.x) < 2e-7);
    CHECK(std::abs(s.vx) < 1e-5);
  }
  SECTION("tan theta = 0.15: rolls with a = (5/7) g (sin - mu_r cos)") {
    // (the acceleration from steps 2500 to 5000: after the rolling spring has reached its limit)
    const double th = std::atan(0.15);
    const State s0 = run(floor_scene(th, 1.0, mu_r, 0.0, w), steps / 2);
    const State s = run(floor_scene(th, 1.0, mu_r, 0.0, w), steps);
    const double a = 5.0 / 7.0 * g0 * (std::sin(th) - mu_r * std::cos(th));
    const double a_run = (s.vx - s0.vx) / (steps / 2 * dt);
    INFO("a " << a_run << ", closed form " << a << ", v " << s.vx);
    CHECK(a_run == Approx(a).epsilon(0.005));
    CHECK(s.vx / r == Approx(s.wy).epsilon(0.01));
  }
  SECTION("without rolling resistance the same slope rolls at (5/7) g sin theta") {
    const double th = std::atan(0.08);
    const State s = run(floor_scene(th, 1.0, 0.0, 0.0, w), steps);
    CHECK(s.vx == Approx(5.0 / 7.0 * g0 * std::sin(th) * steps * dt).epsilon(0.01));
  }
}

TEST_CASE("twisting resistance: spin about the normal stops at I dw/dt = -mu_tw a m g") {
  // Torque limit 9.9e-11 N m, I = 4.2e-12 kg m^2: 23.6 rad/s^2; the elastic phase (k_tw =
  // kn a^2 / 2) lasts 4e-4 s of the 0.1 s.
  const double mu_tw = 0.3, w0 = 5.0, dt = 1e-5;
  const long steps = 10000;
  const double w[3] = {0, 0, w0};
  const State s = run(floor_scene(0, 0.5, 0.0, 0.0, w, "twisting_friction = 0.3\n"), steps);
  const double delta = mass * g0 / kn, a = std::sqrt(delta * r);
  const double I = 0.4 * mass * r * r;
  const double expect = w0 - mu_tw * a * mass * g0 / I * steps * dt;
  INFO("w_z " << s.wz << ", closed form " << expect);
  REQUIRE(expect > 0.2 * w0);
  CHECK(w0 - s.wz == Approx(w0 - expect).epsilon(0.01));
}

TEST_CASE("rolling resistance: only scenes that give it compile it") {
  const double w[3] = {0, 0, 0};
  {
    const Scene scene = read_scene_text(floor_scene(0, 0.5, 0.0, 0.0, w), scene_path());
    auto sim = build_simulation(scene);
    bool found = false;
    for (const auto& st : sim->stages()) found = found || st->name() == "pair:hooke";
    CHECK(found);
  }
  {
    const Scene scene = read_scene_text(floor_scene(0, 0.5, 0.1, 0.0, w), scene_path());
    auto sim = build_simulation(scene);
    bool found = false;
    for (const auto& st : sim->stages()) found = found || st->name() == "pair:hooke-rolling";
    CHECK(found);
  }
}

TEST_CASE("rolling resistance: the energy audit closes on a rolling, decelerating sphere") {
  // Rolling at the torque limit: the kinetic energy goes into rolling slip (the wall friction
  // column); the balance closes to 1 % of the initial kinetic energy.
  const double w[3] = {0, 100.0, 0};
  const Scene scene =
      read_scene_text(floor_scene(0, 0.5, 0.1, 100.0 * r, w, "rolling_damping = 0.3\n", true), scene_path());
  auto sim = build_simulation(scene);
  auto row = [&] {
    std::map<std::string, double> m;
    for (const auto& [k, v] : sim->thermo_values()) m[k] = v;
    return m;
  };
  const auto first = row();
  const double e0 = first.at("kinetic_energy");
  double worst = 0;
  std::map<std::string, double> last;
  for (int s = 0; s < 4000; ++s) {
    sim->step();
    if ((s + 1) % 100) continue;
    last = row();
    worst = std::max(worst, std::abs(last.at("energy_balance") - first.at("energy_balance")));
  }
  INFO("kinetic " << last.at("kinetic_energy") / e0 << ", wall friction "
                  << last.at("energy_dissipated_wall_friction") / e0 << ", balance error " << worst / e0);
  CHECK(last.at("kinetic_energy") < 0.7 * e0);
  CHECK(last.at("energy_dissipated_wall_friction") > 0.25 * e0);
  CHECK(worst < 0.01 * e0);
}
