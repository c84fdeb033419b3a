// [[wall]] and [[phase]] in scene files (io/scene_walls.cpp) and the kdem command with walls:
// parsing, error messages naming file:line and key, and a checkpoint restart in the middle of a
// servo ramp that reproduces the uninterrupted run's thermo rows exactly.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_floating_point.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif
#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree"
#endif

namespace {

const char* base = R"(
[run]
dt = 1e-6
steps = 10
[domain]
box = [[0.0, 0.01], [0.0, 0.01], [0.0, 0.02]]
[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 7e10
poisson_ratio = 0.25
friction = 0.3
[contact]
law = "hooke"
kn = 1e4
kt = 2e3
gamma_n = 0.0
gamma_t = 0.0
[grains]
positions = [[0.005, 0.005, 0.005]]
radii = [0.001]
)";

Scene read(const std::string& extra) { return read_scene_text(std::string(base) + extra, "test.toml"); }

void fails(const std::string& extra, const std::string& needle) {
  try {
    read(extra);
    FAIL("no error for: " << extra);
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK_THAT(std::string(e.what()), ContainsSubstring(needle));
  }
}

}  // namespace

TEST_CASE("scene walls and phases are read into the Scene", "[unit][walls][io]") {
  const Scene s = read(R"(
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.02
servo = { stress = "200e3 * time", area = "1e-4", gain = "auto", alpha = 0.7, max_speed = 0.1, feed_forward = true }
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
translate = [0.01, 0.0, 0.0]
[[phase]]
name = "a"
steps = 100
until = "zhi_stress > 1e3"
check_every = 5
gravity = [0.0, 0.0, -9.81]
remove_grains = [[0.0, 0.01], [0.0, 0.01], [0.015, 0.02]]
[[phase.wall]]
name = ["zhi", "zlo"]
fixed = true
[[phase.wall]]
name = "zhi"
position = 0.019
)");
  REQUIRE(s.walls.size() == 2);
  CHECK(s.walls[0].axis == 2);
  CHECK(s.walls[0].side == WallSide::hi);
  CHECK(s.walls[0].motion.mode == WallMode::servo);
  CHECK(s.walls[0].motion.servo.stress == "200e3 * time");
  CHECK(s.walls[0].motion.servo.alpha == 0.7);
  CHECK(s.walls[0].motion.servo.feed_forward);
  CHECK(s.walls[1].motion.mode == WallMode::translate);
  CHECK(s.walls[1].motion.velocity.x == 0.01);
  CHECK_THAT(s.walls[0].where, ContainsSubstring("test.toml:"));
  REQUIRE(s.phases.size() == 1);
  CHECK(s.phases[0].check_every == 5);
  CHECK(s.phases[0].remove_grains);
  CHECK(s.phases[0].remove_lo[2] == 0.015);
  REQUIRE(s.phases[0].walls.size() == 3);
  CHECK(s.phases[0].walls[2].position.value() == 0.019);
  CHECK_FALSE(s.phases[0].walls[2].set_motion);
}

TEST_CASE("scene wall and phase errors name the file, line and key", "[unit][walls][io]") {
  fails("[[wall]]\nname = \"a\"\naxis = \"w\"\nside = \"lo\"\nposition = 0.0\n", "test.toml:24:8: wall[0].axis");
  fails("[[wall]]\nname = \"a\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.5\n", "wall[0].position: must lie inside");
  fails("[[wall]]\nname = \"a\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.0\ncolour = 1\n",
        "wall[0].colour: unknown key");
  fails("[[wall]]\nname = \"a\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.0\nservo = { stress = \"1\" }\n",
        "wall[0].servo.max_speed: required");
  fails(
      "[[wall]]\nname = \"a\"\naxis = \"z\"\nside = \"lo\"\nposition = 0.0\nservo = { stress = \"1\", gain = 0.1, alpha = 0.3 }\n",
      "alpha: only with gain = \"auto\"");
  fails("[[phase]]\nsteps = 10\ninstall_bonds = true\n", "phase[0].install_bonds: the scene has no [bond] section");
  fails("[[phase]]\nsteps = 10\ninstall_bonds = 1\n", "phase[0].install_bonds");
  fails("[[phase]]\nsteps = 10\nbond = { install = true }\n", "phase[0].bond: unknown key; allowed: name, steps");
  fails("[[phase]]\nsteps = 10\n[[phase.wall]]\nname = \"nope\"\nfixed = true\n", "no [[wall]] is named \"nope\"");
  fails("[[phase]]\nsteps = 0\n", "phase[0].steps");
}

namespace {

fs::path work = test::scratch_path("kdem_test_wall_scene");

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int run_kdem(const std::string& args) {
  const std::string cmd = "cd '" + work.string() + "' && OMP_NUM_THREADS=1 '" + std::string(KDEM_EXE) + "' " + args +
                          " > stdout.txt 2> stderr.txt";
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

std::map<std::string, std::string> rows_by_step(const fs::path& csv) {
  std::map<std::string, std::string> out;
  std::stringstream ss(slurp(csv));
  std::string line;
  std::getline(ss, line);  // header
  while (std::getline(ss, line)) out[line.substr(0, line.find(','))] = line;
  return out;
}

}  // namespace

TEST_CASE("kdem with walls: check, run, and a restart mid-ramp reproduces the thermo rows", "[unit][walls][cli]") {
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path scene = fs::path(KDEM_SOURCE_DIR) / "scenes" / "walls" / "gain_sweep.toml";
  std::string text = slurp(scene);
  // Shorter: 2000 + 3000 steps, a checkpoint every 1000.
  text.replace(text.find("steps = 6000"), 12, "steps = 2000");
  text.replace(text.find("steps = 20000"), 13, "steps = 3000");
  text.replace(text.find("dir = \"out/gain_sweep\""), 22, "dir = \"out\"\ncheckpoint_every = 1000");
  { std::ofstream(work / "walls.toml") << text; }
  REQUIRE(run_kdem("check walls.toml") == 0);
  CHECK_THAT(slurp(work / "stdout.txt"), ContainsSubstring("walls:hooke"));
  CHECK_THAT(slurp(work / "stdout.txt"), ContainsSubstring("phases:"));
  if (!KDEM_HAVE_HDF5) {
    REQUIRE(run_kdem("run walls.toml --out full --set output.checkpoint_every=0") == 0);
    SKIP("built without HDF5: no checkpoints");
  }
  REQUIRE(run_kdem("run walls.toml --out full") == 0);
  // Step 3000 lies inside the ramp phase (servo with gain auto, feed-forward memory, phase clock).
  REQUIRE(run_kdem("run walls.toml --out part --restart full/checkpoint-3000.h5") == 0);
  const auto a = rows_by_step(work / "full" / "thermo.csv");
  const auto b = rows_by_step(work / "part" / "thermo.csv");
  REQUIRE(b.size() > 10);
  int compared = 0;
  for (const auto& [step, row] : b) {
    REQUIRE(a.count(step));
    CHECK(a.at(step) == row);
    ++compared;
  }
  CHECK(compared == static_cast<int>(b.size()));
}

TEST_CASE("kdem: a restart before or after a phase's friction change reproduces the thermo rows",
          "[unit][walls][cli][phase]") {
  // A sphere sliding down a frictionless slope (tan theta = 0.3); phase "stick" sets friction
  // 0.5 on the grain and the floor at step 1000. Restarts from step 500 (the change still ahead)
  // and 1500 (the change re-applied from the phase index) give the uninterrupted run's rows.
  fs::create_directories(work);
  const char* text = R"(
[run]
dt = 1.0e-5
steps = 3000
thermo_every = 100
[domain]
box = [[-0.01, 0.01], [-0.01, 0.01], [0.0, 0.01]]
periodic = [true, true, false]
gravity = [2.8183, 0.0, -9.3958]
[[material]]
name = "glass"
density = 2500.0
friction = 0.0
rolling_friction = 0.5
rolling_damping = 0.5
[[material]]
name = "steel"
density = 7800.0
friction = 0.0
[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 3000.0
gamma_t = 3000.0
[grains]
material = "glass"
positions = [[0.0, 0.0, 0.00099999016]]
radii = [0.001]
[[wall]]
name = "floor"
axis = "z"
side = "lo"
position = 0.0
material = "steel"
[[phase]]
name = "slide"
steps = 1000
[[phase]]
name = "stick"
steps = 2000
[[phase.material]]
name = ["glass", "steel"]
friction = 0.5
[output]
dir = "out"
checkpoint_every = 500
checkpoint_keep = 10
)";
  { std::ofstream(work / "friction_phase.toml") << text; }
  REQUIRE(run_kdem("check friction_phase.toml") == 0);
  if (!KDEM_HAVE_HDF5) SKIP("built without HDF5: no checkpoints");
  REQUIRE(run_kdem("run friction_phase.toml --out full") == 0);
  const auto a = rows_by_step(work / "full" / "thermo.csv");
  // The change acts: the floor's tangential force is 0 while frictionless, not after.
  const std::string header =
      slurp(work / "full" / "thermo.csv").substr(0, slurp(work / "full" / "thermo.csv").find('\n'));
  std::vector<std::string> cols;
  for (std::stringstream hs(header); hs.good();) {
    std::string c;
    std::getline(hs, c, ',');
    cols.push_back(c);
  }
  const auto col = std::find(cols.begin(), cols.end(), "floor_force_x") - cols.begin();
  REQUIRE(col < static_cast<long>(cols.size()));
  auto value = [&](const std::string& row) {
    std::stringstream rs(row);
    std::string v;
    for (long k = 0; k <= col; ++k) std::getline(rs, v, ',');
    return std::stod(v);
  };
  REQUIRE(a.count("900"));
  REQUIRE(a.count("1100"));
  CHECK(value(a.at("900")) == 0.0);
  CHECK(value(a.at("1100")) < 0.0);
  for (const char* from : {"500", "1500"}) {
    INFO("restart from step " << from);
    const std::string out = std::string("part") + from;
    REQUIRE(run_kdem("run friction_phase.toml --out " + out + " --restart full/checkpoint-" + from + ".h5") == 0);
    const auto b = rows_by_step(work / out / "thermo.csv");
    REQUIRE(b.size() >= 15);
    for (const auto& [step, row] : b) {
      REQUIRE(a.count(step));
      CHECK(a.at(step) == row);
    }
  }
}

TEST_CASE("kdem: a phase with install_bonds installs parallel bonds at the phase start", "[unit][walls][cli][bond]") {
  // Two grains (R = 1 cm) touching; A fixed, B pulled along +x at v = 1 mm/s, dt = 1e-6 s.
  // [bond] install = "none": no bond in phase "free" (50 steps, B moves 50 nm away); phase
  // "bonded" installs the bond at the distance of its start (install_gap = -1 um covers the gap),
  // so sigma = kb_n v dt n after n steps of that phase and it breaks in tension at
  // n = ceil(sigma_c / (kb_n v dt)) = ceil(2.0555e6 / 1e4) = 206, i.e. at step 50 + 206 = 256.
  fs::create_directories(work);
  const char* text = R"(
[run]
dt = 1.0e-6
steps = 400
thermo_every = 1
[domain]
box = [[-0.05, 0.05], [-0.05, 0.05], [-0.05, 0.05]]
[[material]]
name = "rock"
density = 2500.0
friction = 0.5
[contact]
law = "hooke"
kn = 1.0e5
kt = 2.857e4
[bond]
normal_stiffness = 1.0e13
shear_stiffness = 1.0e13
tensile_strength = 2.0555e6
shear_strength = 5.0e6
install_gap = -1.0e-6
install = "none"
[grains]
material = "rock"
positions = [[-0.01, 0.0, 0.0], [0.01, 0.0, 0.0]]
radii = [0.01, 0.01]
[[group]]
name = "A"
ids = [0]
velocity = "fixed"
[[group]]
name = "B"
ids = [1]
velocity = [0.001, 0.0, 0.0]
[[phase]]
name = "free"
steps = 50
[[phase]]
name = "bonded"
steps = 350
install_bonds = true
)";
  { std::ofstream(work / "phase_bond.toml") << text; }
  REQUIRE(run_kdem("run phase_bond.toml --out phase_bond") == 0);
  CHECK_THAT(slurp(work / "stderr.txt"),
             ContainsSubstring("kdem: phase bonded: steps 50 to 400 (ended by steps, 1 bonds installed)"));
  const auto rows = rows_by_step(work / "phase_bond" / "thermo.csv");
  auto intact = [&](const std::string& step) {  // bonds_intact is column 8 (after max_overlap_ratio)
    std::stringstream ss(rows.at(step));
    std::string v;
    for (int c = 0; c < 8; ++c) std::getline(ss, v, ',');
    return v;
  };
  CHECK(slurp(work / "phase_bond" / "thermo.csv").find("bonds_intact") != std::string::npos);
  CHECK(intact("0") == "0");
  CHECK(intact("50") == "0");
  CHECK(intact("51") == "1");
  CHECK(intact("255") == "1");
  CHECK(intact("256") == "0");
  const std::string events = slurp(work / "phase_bond" / "bond_events.csv");
  CHECK_THAT(events, ContainsSubstring("\n256,"));
  CHECK_THAT(events, ContainsSubstring(",0,1,tension,"));
}

TEST_CASE("kdem: a servo wall's target is in the thermo row at step 0", "[unit][walls][cli]") {
  // A constant stress target: the target force (stress x face area, 1e3 Pa x 1e-4 m^2) is the
  // same in every row, the first included (it read 0 there before the servo's first update).
  fs::create_directories(work);
  std::string text = std::string(base) + R"(
[[wall]]
name = "lid"
axis = "z"
side = "hi"
position = 0.0065
servo = { stress = 1.0e3, gain = "auto", max_speed = 0.01 }
)";
  text.replace(text.find("steps = 10"), 10, "steps = 20\nthermo_every = 10");
  { std::ofstream(work / "servo0.toml") << text; }
  REQUIRE(run_kdem("run servo0.toml --out servo0 -q") == 0);
  std::stringstream ss(slurp(work / "servo0" / "thermo.csv"));
  std::string header, line;
  std::getline(ss, header);
  int col = 0;
  for (std::size_t p = 0; p < header.find("lid_target"); ++p) col += header[p] == ',';
  std::vector<double> targets;
  while (std::getline(ss, line)) {
    std::stringstream ls(line);
    std::string v;
    for (int c = 0; c <= col; ++c) std::getline(ls, v, ',');
    targets.push_back(std::stod(v));
  }
  REQUIRE(targets.size() == 3);  // steps 0, 10, 20
  CHECK_THAT(targets[0], Catch::Matchers::WithinRel(0.1, 1e-12));
  CHECK(targets[0] == targets[1]);
  CHECK(targets[1] == targets[2]);
}
