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
#include <filesystem>
#include <cmath>
#include <map>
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
  double worst = 0;    // max |balance - balance_0| over the rows
  double scale = 0;    // max over rows of E_kin + E_elastic + |W_external|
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
      out.scale = std::max(out.scale, r.at("kinetic_energy") + r.at("energy_elastic") + std::abs(r.at("work_external")));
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
  INFO("balance error " << a.worst / e0 << ", dashpot " << a.last.at("energy_dissipated_dashpot") / e0
                        << ", friction " << a.last.at("energy_dissipated_friction") / e0);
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

// KNOWN OPEN ISSUE (reported, [!mayfail]: it reports and does not fail the suite). The Coulomb
// limit of LAMMPS gran/hooke/history, which HookeLaw reproduces exactly (test_peer_lammps),
// scales spring + dashpot and stores the spring consistent with the limited total:
// k_t s = -(F_t + m* gamma_t v_t). At a contact's first steps mu |F_n| ~ 0 while the dashpot
// m* gamma_t |v_t| is not, so the stored spring points against the motion with the energy
// (m* gamma_t |v_t|)^2 / (2 k_t): created in one step (here 0.99 E_kin0; the audit, which now
// closes every limited step exactly, shows it as slip "dissipation" of -1.02 E_kin0), dissipated
// by the dashpot during the contact, and what is left when the contact ends (0.18 E_kin0) is
// dropped with the history, uncounted. A passive limit (LIGGGHTS: the limit on the spring
// force alone, no dashpot while sliding) would leave LAMMPS' law: a decision for the law's owner.
TEST_CASE("energy audit: Hooke tangential dashpot at the Coulomb limit (sliding impact)", "[!mayfail]") {
  std::string text = two_grains;
  const std::string key = "gamma_t = 0.0 ";
  text.replace(text.find(key), key.size(), "gamma_t = 4.0e4 ");
  const AuditRun a = run_audit(text, 7500, 20);
  const double e0 = a.first.at("kinetic_energy");
  REQUIRE(e0 > 0);
  INFO("balance error " << a.worst / e0 << ", dashpot " << a.last.at("energy_dissipated_dashpot") / e0
                        << ", friction " << a.last.at("energy_dissipated_friction") / e0 << ", kinetic "
                        << a.last.at("kinetic_energy") / e0);
  CHECK(a.last.at("contacts") == 0);
  // The dashpot cannot dissipate more than the grains lost (measured: 1.20 E_kin0 of dashpot for
  // 0.31 E_kin0 lost, the difference being the spring the limit created).
  CHECK(a.last.at("energy_dissipated_dashpot") < 1.01 * (e0 - a.last.at("kinetic_energy")));
  CHECK(a.last.at("energy_dissipated_dashpot") > 0.05 * e0);
  CHECK(a.worst < 0.01 * e0);
  CHECK(std::abs(a.last.at("energy_balance_error")) < 0.01);
}

// Walls use the grain pairs' law (contact/law_dispatch.hpp): hertz-mindlin with restitution
// coefficients is the damped law against a wall too (walls were undamped: e = 1). Normal
// impact: an oblique one meets the open issue above (the damped Mindlin limit stores
// F_s = F_t + gamma_t v_t the same way: slip "dissipation" -0.13 E_kin0, balance 4.9 %).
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
