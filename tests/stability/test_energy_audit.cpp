// Energy audit ([run] energy_audit = true): E_kin + E_elastic + E_dissipated - W_external stays
// constant to 1 % of the energy in play through impacts with dashpots and friction, a sphere
// dropped on a wall under gravity, a wall pushing a grain, local damping and a bonded pair.
// The dissipated energies come from the dashpot and slip terms themselves (contact/energy_audit.hpp),
// not from the balance: each case also requires that every dissipation channel it exercises
// carries a sizeable share (> 5 %) of the energy, so leaving one out, or getting it wrong by more
// than a fifth, breaks the 1 % bound.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;

namespace {

using Row = std::map<std::string, double>;

Row row_of(Simulation& sim) {
  Row r;
  for (const auto& [k, v] : sim.thermo_values()) r[k] = v;
  return r;
}

struct AuditRun {
  Row first, last;
  double worst = 0;  // max |balance - balance_0| over the rows
  double scale = 0;  // max over rows of E_kin + E_elastic + |W_external|
  double max_elastic = 0;
};

// A scene path in this process's scratch folder, with out/ in it (bonded scenes write
// out/bond_events.csv).
std::string scene_path() {
  const auto dir = test::scratch_path("energy-audit");
  std::filesystem::create_directories(dir / "out");
  return (dir / "scene.toml").string();
}

AuditRun run_audit(const std::string& text, long steps, int every) {
  const Scene scene = read_scene_text(text, scene_path());
  auto sim = build_simulation(scene);
  AuditRun out;
  out.first = row_of(*sim);
  for (long s = 0; s < steps; ++s) {
    sim->step();
    if ((s + 1) % every == 0 || s + 1 == steps) {
      const Row r = row_of(*sim);
      out.worst = std::max(out.worst, std::abs(r.at("energy_balance") - out.first.at("energy_balance")));
      out.scale =
          std::max(out.scale, r.at("kinetic_energy") + r.at("energy_elastic") + std::abs(r.at("work_external")));
      out.max_elastic = std::max(out.max_elastic, r.at("energy_elastic"));
      out.last = r;
    }
  }
  return out;
}

const char* two_grains = R"(
[run]
dt = "auto"
dt_safety = 0.02
steps = 1
energy_audit = true

[domain]
box = [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "m"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.1

[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 6000.0    # 1/s: ~7 % of critical damping 2 sqrt(kn / m*) = 8.8e4 1/s
gamma_t = 0.0       # (a tangential dashpot at the Coulomb limit: the case after this one)

[grains]
material = "m"
positions = [[-0.00102, 0.0, 0.0], [0.00102, 0.0004, 0.0]]
radii = [0.001, 0.001]
velocities = [[0.5, 0.0, 0.0], [-0.5, -0.6, 0.0]]
angular_velocities = [[0.0, 0.0, 400.0], [0.0, 0.0, 0.0]]
)";

}  // namespace

TEST_CASE("energy audit: two Hooke grains, oblique impact with dashpots and friction") {
  const AuditRun a = run_audit(two_grains, 7500, 20);
  const double e0 = a.first.at("kinetic_energy");
  REQUIRE(e0 > 0);
  INFO("balance error " << a.worst / e0 << ", dashpot " << a.last.at("energy_dissipated_dashpot") / e0 << ", friction "
                        << a.last.at("energy_dissipated_friction") / e0);
  CHECK(a.last.at("energy_elastic_contact") == 0);  // separated again
  CHECK(a.last.at("contacts") == 0);
  CHECK(a.max_elastic > 0.05 * e0);
  CHECK(a.last.at("energy_dissipated_dashpot") > 0.05 * e0);
  CHECK(a.last.at("energy_dissipated_friction") > 0.05 * e0);
  CHECK(a.worst < 0.01 * e0);
  CHECK(std::abs(a.last.at("energy_balance_error")) < 0.01);
}

TEST_CASE("energy audit: sphere dropped on a wall under gravity, with dashpot, friction and spin") {
  const std::string text = R"(
[run]
dt = "auto"
dt_safety = 0.02
steps = 1
energy_audit = true

[domain]
box = [[-0.02, 0.02], [-0.02, 0.02], [0.0, 0.04]]
gravity = [0.0, 0.0, -200.0]   # strong, so that its work is a large share within the run

[[material]]
name = "m"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.1

[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 4000.0    # 1/s: ~6 % of critical 2 sqrt(kn / m) = 6.2e4 1/s
gamma_t = 0.0

[grains]
material = "m"
positions = [[0.0, 0.0, 0.0015]]
radii = [0.001]
velocities = [[0.4, 0.0, -0.5]]
angular_velocities = [[0.0, -300.0, 0.0]]   # spin against the motion: the contact point slides

[[wall]]
name = "floor"
axis = "z"
side = "lo"
position = 0.0
)";
  const AuditRun a = run_audit(text, 15000, 50);
  // Energy in play: the initial kinetic energy plus the work gravity did.
  const double e = a.scale;
  REQUIRE(e > 0);
  INFO("balance error " << a.worst / e << ", work_gravity " << a.last.at("work_gravity") / e << ", dashpot "
                        << a.last.at("energy_dissipated_wall_dashpot") / e << ", friction "
                        << a.last.at("energy_dissipated_wall_friction") / e);
  CHECK(a.last.at("work_gravity") > 0.05 * e);
  CHECK(a.last.at("work_walls") == 0);  // a fixed wall does no work
  CHECK(a.last.at("energy_dissipated_wall_dashpot") > 0.05 * e);
  CHECK(a.last.at("energy_dissipated_wall_friction") > 0.05 * e);
  CHECK(a.worst < 0.01 * e);
}

TEST_CASE("energy audit: a moving wall's work, local damping") {
  // A wall moving at 0.2 m/s pushes a grain resting at it; local damping takes energy out.
  const std::string text = R"(
[run]
dt = "auto"
dt_safety = 0.05
steps = 1
energy_audit = true

[domain]
box = [[-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.02]]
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
gamma_n = 20.0
gamma_t = 20.0

[damping]
local = 0.2

[grains]
material = "m"
positions = [[0.0011, 0.0, 0.0]]
radii = [0.001]

[[wall]]
name = "pusher"
axis = "x"
side = "lo"
position = 0.0
translate = [0.2, 0.0, 0.0]
)";
  const AuditRun a = run_audit(text, 3000, 20);
  const double e = a.scale;
  REQUIRE(e > 0);
  INFO("balance error " << a.worst / e << ", work_walls " << a.last.at("work_walls") / e << ", numerical "
                        << a.last.at("energy_dissipated_numerical") / e);
  CHECK(a.last.at("work_walls") > 0.05 * e);
  CHECK(a.last.at("energy_dissipated_numerical") > 0.05 * e);
  CHECK(a.worst < 0.01 * e);
}

TEST_CASE("energy audit: an undamped bonded pair keeps E_kin + E_bond") {
  const std::string text = R"(
[run]
dt = "auto"
dt_safety = 0.05
steps = 1
energy_audit = true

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

[bond]
law = "parallel"
install_gap = -1.0e-5
normal_stiffness = 1.0e10
shear_stiffness = 4.0e9
tensile_strength = 1.0e9
shear_strength = 1.0e9

[grains]
material = "m"
positions = [[-0.001, 0.0, 0.0], [0.001, 0.0, 0.0]]
radii = [0.001, 0.001]
velocities = [[0.01, 0.003, 0.0], [-0.01, -0.003, 0.002]]
angular_velocities = [[0.0, 0.0, 5.0], [3.0, 0.0, 0.0]]
)";
  const AuditRun a = run_audit(text, 2000, 10);
  const double e0 = a.first.at("kinetic_energy");
  REQUIRE(e0 > 0);
  INFO("balance error " << a.worst / e0 << ", max elastic " << a.max_elastic / e0);
  CHECK(a.max_elastic > 0.2 * e0);
  CHECK(a.last.at("energy_dissipated_bond_break") == 0);
  CHECK(a.worst < 0.01 * e0);
}

// A tangential dashpot at the Coulomb limit. With the passive limit (the default) the force
// sits at mu |F_n| along the trial force, the stored spring never holds more than the work put
// into it and the dashpot only dissipates: the audit closes and the dashpot dissipates no more
// than the grains lost. tangential_limit = "lammps" (LAMMPS gran/hooke/history's legacy
// rescaling, k_t s = -(F_t + m* gamma_t v_t)) stores a spring against the motion with up to
// (m* gamma_t |v_t|)^2 / (2 k_t) at a contact's first steps: the audit shows it as a negative
// slip share (about -1 E_kin0 here), and the energy left in that spring when the contact ends is
// dropped with the history, so its balance does not close.
TEST_CASE("energy audit: Hooke tangential dashpot at the Coulomb limit (sliding impact)") {
  std::string text = two_grains;
  const std::string key = "gamma_t = 0.0 ";
  text.replace(text.find(key), key.size(), "gamma_t = 4.0e4 ");
  SECTION("passive (default)") {
    const AuditRun a = run_audit(text, 7500, 20);
    const double e0 = a.first.at("kinetic_energy");
    REQUIRE(e0 > 0);
    INFO("balance error " << a.worst / e0 << ", dashpot " << a.last.at("energy_dissipated_dashpot") / e0
                          << ", friction " << a.last.at("energy_dissipated_friction") / e0 << ", kinetic "
                          << a.last.at("kinetic_energy") / e0);
    CHECK(a.last.at("contacts") == 0);
    CHECK(a.last.at("energy_dissipated_dashpot") < 1.01 * (e0 - a.last.at("kinetic_energy")));
    CHECK(a.last.at("energy_dissipated_dashpot") > 0.05 * e0);
    CHECK(a.last.at("energy_dissipated_friction") > 0.05 * e0);
    CHECK(a.worst < 0.01 * e0);
    CHECK(std::abs(a.last.at("energy_balance_error")) < 0.01);
  }
  SECTION("tangential_limit = lammps: the legacy limit creates energy, the audit shows it") {
    const std::string law = "law = \"hooke\"\n";
    text.replace(text.find(law), law.size(), law + "tangential_limit = \"lammps\"\n");
    const AuditRun a = run_audit(text, 7500, 20);
    const double e0 = a.first.at("kinetic_energy");
    INFO("balance error " << a.worst / e0 << ", friction " << a.last.at("energy_dissipated_friction") / e0);
    CHECK(a.last.at("energy_dissipated_friction") < -0.5 * e0);
    CHECK(a.worst > 0.05 * e0);
  }
}

// Oblique impacts at 5 .. 85 degrees from the normal (grains starting 0.1 um apart along the
// normal, the relative velocity 1 m/s at that angle to it), with dashpots and sliding, for every
// law with a tangential dashpot (passive limit) and the undamped hertz-mindlin, grain on grain
// and grain on a wall: no impact ends with more energy than it started with, and the audit
// closes within 1 %.
TEST_CASE("energy audit: oblique impacts 5-85 degrees never gain energy, every damped law") {
  struct Law {
    const char* name;
    const char* contact;
    const char* restitution;
    double balance;  // bound on the audit's balance error / E_kin0
  };
  // hertz (gran/hertz/history) stores a shear displacement whose spring k_t sqrt(delta R*)
  // changes with the overlap, hertz-mindlin a shear force with k_s = 8 G* a: the laws keep the
  // force on loading and scale it with the stiffness on unloading, and the audit counts what
  // that takes (without it hertz closed to 3.2 % only, at 35 degrees).
  const Law laws[] = {
      {"hooke", "law = \"hooke\"\nkn = 1.0e4\nkt = 8000.0\ngamma_n = 6000.0\ngamma_t = 4.0e4\n", "", 0.01},
      {"hertz", "law = \"hertz\"\nkn = 1.4e8\nkt = 1.0e8\ngamma_n = 8.0e7\ngamma_t = 5.0e8\n", "", 0.01},
      {"hertz-mindlin", "law = \"hertz-mindlin\"\n", "restitution = 0.5\n", 0.01},
      {"hertz-mindlin-undamped", "law = \"hertz-mindlin\"\n", "", 0.01},
      // EPSD rolling and twisting resistance (both grains spin about the normal, 300 rad/s):
      // the rolling and twisting springs, dashpots and limits, the Hertzian one with its
      // stiffness rescale on unloading.
      {"hooke-rolling", "law = \"hooke\"\nkn = 1.0e4\nkt = 8000.0\ngamma_n = 6000.0\ngamma_t = 4.0e4\n",
       "rolling_friction = 0.3\nrolling_damping = 0.4\ntwisting_friction = 0.3\ntwisting_damping = 0.4\n", 0.01},
      {"hertz-mindlin-rolling", "law = \"hertz-mindlin\"\n",
       "restitution = 0.5\nrolling_friction = 0.3\nrolling_damping = 0.4\ntwisting_friction = 0.3\n"
       "twisting_damping = 0.4\n",
       0.01}};
  for (const Law& law : laws)
    for (bool wall : {false, true})
      for (int deg = 5; deg <= 85; deg += 10) {
        const double th = deg * M_PI / 180, v = 1.0;
        const double vn = v * std::cos(th), vt = v * std::sin(th);
        std::ostringstream t;
        t.precision(17);
        t << "[run]\ndt = \"auto\"\ndt_safety = 0.05\nsteps = 1\nenergy_audit = true\n"
          << "[domain]\nbox = [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]]\ngravity = [0.0, 0.0, 0.0]\n"
          << "periodic = [false, true, true]\n"
          << "[[material]]\nname = \"m\"\ndensity = 2500.0\nyoungs_modulus = 7.0e8\npoisson_ratio = 0.25\n"
          << "friction = 0.3\n"
          << law.restitution << "[contact]\n"
          << law.contact << "[grains]\nmaterial = \"m\"\n";
        const bool spin = std::string(law.name).find("rolling") != std::string::npos;
        if (wall)
          t << "positions = [[-0.0089998, 0.0, 0.0]]\nradii = [0.001]\nvelocities = [[" << -vn << ", " << vt
            << ", 0.0]]\n"
            << (spin ? "angular_velocities = [[300.0, 0.0, 0.0]]\n" : "")
            << "[[wall]]\nname = \"w\"\naxis = \"x\"\nside = \"lo\"\nposition = -0.01\n";
        else
          t << "positions = [[-0.0010001, 0.0, 0.0], [0.0010001, 0.0, 0.0]]\nradii = [0.001, 0.001]\n"
            << "velocities = [[" << vn / 2 << ", " << vt / 2 << ", 0.0], [" << -vn / 2 << ", " << -vt / 2 << ", 0.0]]\n"
            << (spin ? "angular_velocities = [[300.0, 0.0, 0.0], [-300.0, 0.0, 0.0]]\n" : "");
        const Scene scene = read_scene_text(t.str(), scene_path());
        auto sim = build_simulation(scene);
        const Row first = row_of(*sim);
        const double e0 = first.at("kinetic_energy");
        const std::string contacts = wall ? "w_contacts" : "contacts";
        double worst = 0;
        bool touched = false, released = false;
        for (long s = 0; s < 400000 && !released; ++s) {
          sim->step();
          if ((s + 1) % 5 != 0) continue;
          const Row r = row_of(*sim);
          worst = std::max(worst, std::abs(r.at("energy_balance") - first.at("energy_balance")));
          if (r.at(contacts) > 0) touched = true;
          if (touched && r.at(contacts) == 0) {
            released = true;
            INFO(law.name << (wall ? " on a wall" : " grain-grain") << ", " << deg << " degrees: kinetic after "
                          << r.at("kinetic_energy") / e0 << ", balance error " << worst / e0);
            CHECK(r.at("kinetic_energy") <= e0);
            CHECK(worst < law.balance * e0);
          }
        }
        INFO(law.name << (wall ? " on a wall" : " grain-grain") << ", " << deg << " degrees");
        CHECK(released);
      }
}

// Walls use the grain pairs' law (contact/law_dispatch.hpp): hertz-mindlin with restitution
// coefficients is the damped law against a wall too (walls were undamped: e = 1). Normal
// impact (oblique ones: the case above).
TEST_CASE("energy audit: hertz-mindlin restitution against a wall (damped law, balance)") {
  const std::string text = R"(
[run]
dt = "auto"
dt_safety = 0.05
steps = 1
energy_audit = true

[domain]
box = [[-0.02, 0.02], [-0.02, 0.02], [0.0, 0.04]]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "m"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.1
restitution = 0.5

[contact]
law = "hertz-mindlin"

[grains]
material = "m"
positions = [[0.0, 0.0, 0.00102]]
radii = [0.001]
velocities = [[0.0, 0.0, -0.5]]

[[wall]]
name = "floor"
axis = "z"
side = "lo"
position = 0.0
)";
  const AuditRun a = run_audit(text, 3000, 10);
  const double e0 = a.first.at("kinetic_energy");
  REQUIRE(e0 > 0);
  const Scene scene = read_scene_text(text, scene_path());
  auto sim = build_simulation(scene);
  for (int s = 0; s < 3000; ++s) sim->step();
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim->particles().v);
  const double e = v(0, 2) / 0.5;
  INFO("rebound ratio " << e << ", balance error " << a.worst / e0 << ", wall dashpot "
                        << a.last.at("energy_dissipated_wall_dashpot") / e0);
  CHECK(v(0, 2) > 0);  // rebounded
  // The pair law's restitution (0.499986 between two grains, docs/verification.md) holds for
  // any m*, R*, so for a wall too.
  CHECK(std::abs(e - 0.5) < 0.0025);
  CHECK(a.last.at("energy_dissipated_wall_dashpot") > 0.05 * e0);
  CHECK(a.worst < 0.01 * e0);
}

TEST_CASE("energy audit: off by default, no audited stage and no energy columns") {
  std::string text = two_grains;
  text.replace(text.find("energy_audit = true"), 19, "");
  const Scene scene = read_scene_text(text, scene_path());
  auto sim = build_simulation(scene);
  CHECK(sim->find_stage<PairStage<HookeLaw, false, false>>() != nullptr);
  CHECK(sim->find_stage<PairStage<HookeLaw, false, true>>() == nullptr);
  for (const auto& c : sim->thermo_columns()) CHECK_FALSE(c.rfind("energy_", 0) == 0);
  const Scene on = read_scene_text(two_grains, scene_path());
  auto audited = build_simulation(on);
  CHECK(audited->find_stage<PairStage<HookeLaw, false, true>>() != nullptr);
}
