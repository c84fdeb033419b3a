// User columns of thermo.csv ([[output.column]]) and [variables] through the kdem binary: a
// servo-loaded sample in six walls whose user columns equal their closed forms from the other
// columns at every row; `--set variables.NAME=VALUE` changes the servo force and the length of
// a phase (its `until` reads a variable); a restart from a checkpoint writes the same rows,
// user columns included, byte for byte. A membrane scene without walls whose pressures read a
// variable runs exactly as with the number written in their place.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/kdem_config.hpp"
#include "tests/support/scratch.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif
#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree"
#endif

using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

namespace {

// 27 grains on a jittered lattice in six walls, loaded by a force servo whose target is a
// [variables] expression; phase "load" ends when phase_step reaches `stop_steps`, then "hold".
const char* scene_text = R"(
[run]
dt = 5.0e-6
steps = 2000
thermo_every = 20
seed = 3

[domain]
box = [[-0.003, 0.01], [-0.003, 0.01], [-0.003, 0.01]]
periodic = [false, false, false]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.3

[contact]
law = "hooke"
kn = 1.0e4
kt = 2857.0
gamma_n = 200.0
gamma_t = 100.0

[damping]
local = 0.3

[grains]
generate = { count = 27, radius = { distribution = "uniform", min = 0.95e-3, max = 1.05e-3 }, region = [[0.0, 0.0063], [0.0, 0.0063], [0.0, 0.0063]], method = "lattice", spacing = 2.1e-3 }
material = "glass"

[variables]
p_conf = 2.0e3
face = 4.0e-5
f_conf = "p_conf * face"
p_ref = 1.0e3
stop_steps = 300

[[wall]]
name = "xlo"
axis = "x"
side = "lo"
position = 0.0
[[wall]]
name = "xhi"
axis = "x"
side = "hi"
position = 0.0063
[[wall]]
name = "ylo"
axis = "y"
side = "lo"
position = 0.0
[[wall]]
name = "yhi"
axis = "y"
side = "hi"
position = 0.0063
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.0063

[[phase]]
name = "load"
steps = 1000
until = "phase_step >= stop_steps"
check_every = 20
[[phase.wall]]
name = ["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]
servo = { force = "f_conf", gain = "auto", max_speed = 0.5 }

[[phase]]
name = "hold"
steps = 200
[[phase.wall]]
name = ["xlo", "xhi", "ylo", "yhi", "zlo", "zhi"]
fixed = true

[[output.column]]
name = "p_check"
expression = "(stress_xx + stress_yy + stress_zz) / 3"
[[output.column]]
name = "p_kpa"
expression = "mean_stress / p_ref"
[[output.column]]
name = "q_kpa"
expression = "deviator_stress / p_ref"
[[output.column]]
name = "eta"
expression = "q_kpa / p_kpa"
[[output.column]]
name = "target_ratio"
expression = "zhi_target / f_conf"

[output]
dir = "out"
checkpoint_every = 100
checkpoint_keep = 10
)";

fs::path work = kdem::test::scratch_path("kdem_test_user_columns");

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

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::map<std::string, std::size_t> index;
  double at(std::size_t r, const std::string& col) const {
    INFO("column " << col);
    REQUIRE(index.count(col));
    return rows[r][index.at(col)];
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

Table read_csv(const fs::path& p) {
  Table t;
  std::stringstream ss(slurp(p));
  std::string line;
  std::getline(ss, line);
  t.header = split(line);
  for (std::size_t k = 0; k < t.header.size(); ++k) t.index[t.header[k]] = k;
  while (std::getline(ss, line)) {
    std::vector<double> row;
    for (const std::string& c : split(line)) row.push_back(std::strtod(c.c_str(), nullptr));
    REQUIRE(row.size() == t.header.size());
    t.rows.push_back(row);
  }
  return t;
}

void write_scene() {
  fs::remove_all(work);
  fs::create_directories(work);
  std::ofstream(work / "cols.toml") << scene_text;
}

// The first row of phase 1 ("hold"): the step at which "load" ended.
double load_end_step(const Table& t) {
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.at(r, "phase") == 1) return t.at(r - 1, "step");
  FAIL("phase 1 never began");
  return -1;
}

}  // namespace

TEST_CASE("user columns equal their closed forms from the other columns at every row", "[unit][variables][cli]") {
  write_scene();
  REQUIRE(run_kdem("check cols.toml") == 0);
  const std::string check = slurp(work / "stdout.txt");
  CHECK_THAT(check,
             ContainsSubstring(
                 "variables:           f_conf = 0.08, face = 4e-05, p_conf = 2000, p_ref = 1000, stop_steps = 300"));
  CHECK_THAT(check, ContainsSubstring(",phase,p_check,p_kpa,q_kpa,eta,target_ratio\n"));
  REQUIRE(run_kdem("run cols.toml --out plain --set output.checkpoint_every=0 -q") == 0);
  const Table t = read_csv(work / "plain" / "thermo.csv");
  // The user columns are the last ones, after `phase`, in scene order.
  const std::vector<std::string> tail(t.header.end() - 6, t.header.end());
  CHECK(tail == std::vector<std::string>{"phase", "p_check", "p_kpa", "q_kpa", "eta", "target_ratio"});
  REQUIRE(t.rows.size() > 20);
  int loaded = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    INFO("step " << t.at(r, "step"));
    const double p = t.at(r, "mean_stress");
    const double sum = t.at(r, "stress_xx") + t.at(r, "stress_yy") + t.at(r, "stress_zz");
    CHECK(std::abs(t.at(r, "p_check") - p) <= 1e-14 * std::abs(sum) + 1e-300);
    CHECK(t.at(r, "p_kpa") == p / 1e3);
    CHECK(t.at(r, "q_kpa") == t.at(r, "deviator_stress") / 1e3);
    CHECK(t.at(r, "target_ratio") == t.at(r, "zhi_target") / (2.0e3 * 4.0e-5));
    if (p > 10.0) {
      // q / p from the user columns: the sample stage's stress ratio, to round-off.
      CHECK(std::abs(t.at(r, "eta") - t.at(r, "stress_ratio")) <= 1e-12 * std::abs(t.at(r, "stress_ratio")) + 1e-15);
      ++loaded;
    }
  }
  CHECK(loaded > 10);  // the servo loads the sample: most rows have a mean stress
  // While the force servo runs its target is the variable's value: f_conf = 2e3 * 4e-5 N.
  CHECK(t.at(1, "target_ratio") == 1.0);
  CHECK(t.at(1, "zhi_target") == 2.0e3 * 4.0e-5);
  CHECK(load_end_step(t) == 300);
  CHECK(t.rows.back()[t.index.at("step")] == 500);
}

TEST_CASE("an override of a variable (--set variables.NAME=VALUE) changes the expressions that read it",
          "[unit][variables][cli]") {
  write_scene();
  REQUIRE(run_kdem("run cols.toml --out base --set output.checkpoint_every=0 -q") == 0);
  REQUIRE(run_kdem("run cols.toml --out swept --set output.checkpoint_every=0 -q --set variables.p_conf=4e3 "
                   "--set variables.stop_steps=200") == 0);
  const Table a = read_csv(work / "base" / "thermo.csv");
  const Table b = read_csv(work / "swept" / "thermo.csv");
  // The servo target (f_conf = p_conf * face) doubles; the load phase ends at the new step.
  CHECK(a.at(1, "zhi_target") == 2.0e3 * 4.0e-5);
  CHECK(b.at(1, "zhi_target") == 4.0e3 * 4.0e-5);
  CHECK(b.at(1, "target_ratio") == 1.0);
  CHECK(load_end_step(a) == 300);
  CHECK(load_end_step(b) == 200);
  CHECK(b.rows.back()[b.index.at("step")] == 400);
  // The doubled force doubles the stress the walls hold: at step 200 (the sample has reached its
  // target) each mean wall stress is near its f_conf over the face area (~0.0062^2 m^2).
  double sa = 0, sb = 0;
  for (std::size_t r = 0; r < a.rows.size(); ++r)
    if (a.at(r, "step") == 200) sa = a.at(r, "mean_wall_stress");
  for (std::size_t r = 0; r < b.rows.size(); ++r)
    if (b.at(r, "step") == 200) sb = b.at(r, "mean_wall_stress");
  INFO("mean wall stress at step 200: " << sa << " (p_conf 2e3) and " << sb << " (p_conf 4e3)");
  CHECK(sa > 0.8 * 2.0e3);
  CHECK(sa < 1.3 * 2.0e3);
  CHECK(sb > 0.8 * 4.0e3);
  CHECK(sb < 1.3 * 4.0e3);
  // An expression as the value, and the error for a name the scene does not define.
  REQUIRE(run_kdem("check cols.toml --set 'variables.f_conf=p_conf * face / 2'") == 0);
  CHECK_THAT(slurp(work / "stdout.txt"), ContainsSubstring("f_conf = 0.04,"));
  CHECK(run_kdem("check cols.toml --set variables.p_cnof=4e3") == 2);
  CHECK_THAT(
      slurp(work / "stderr.txt"),
      ContainsSubstring("--set variables.p_cnof=4e3: variables.p_cnof: the scene defines no variable \"p_cnof\" (its "
                        "[variables]: f_conf, face, p_conf, p_ref, stop_steps)"));
}

TEST_CASE("a restart from a checkpoint writes the same user columns", "[unit][variables][cli][checkpoint]") {
  write_scene();
  if (!KDEM_HAVE_HDF5) SKIP("built without HDF5: no checkpoints");
  REQUIRE(run_kdem("run cols.toml --out full -q") == 0);
  // Step 200 lies inside "load" (servo running, until not yet true); 400 inside "hold".
  for (const char* step : {"200", "400"}) {
    INFO("restart at step " << step);
    fs::remove_all(work / "part");
    REQUIRE(run_kdem(std::string("run cols.toml --out part -q --restart full/checkpoint-") + step + ".h5") == 0);
    std::map<std::string, std::string> full;
    {
      std::stringstream ss(slurp(work / "full" / "thermo.csv"));
      std::string line;
      while (std::getline(ss, line)) full[line.substr(0, line.find(','))] = line;
    }
    std::stringstream ss(slurp(work / "part" / "thermo.csv"));
    std::string line;
    std::getline(ss, line);
    CHECK(line == full.at("step"));  // the same header, user columns included
    int compared = 0;
    while (std::getline(ss, line)) {
      const std::string step_of_row = line.substr(0, line.find(','));
      REQUIRE(full.count(step_of_row));
      CHECK(full.at(step_of_row) == line);
      ++compared;
    }
    CHECK(compared > 5);
  }
}

TEST_CASE("membrane pressures read [variables]: the same run as with the number", "[unit][variables][cli][membrane]") {
  fs::remove_all(work);
  fs::create_directories(work);
  // 1000 grains in a membrane alone (no walls: the membrane defines the variables itself).
  std::string text = slurp(fs::path(KDEM_SOURCE_DIR) / "scenes" / "membrane" / "isotropic_membrane.toml");
  const std::string numbers = "pressure = [100e3, 100e3, 100e3]";
  const auto at = text.find(numbers);
  REQUIRE(at != std::string::npos);
  std::ofstream(work / "numbers.toml") << text;
  text.replace(at, numbers.size(), "pressure = [\"p_cell\", \"p_cell\", \"p_cell\"]");
  text += "\n[variables]\np_cell = 100e3\n";
  std::ofstream(work / "variables.toml") << text;
  const std::string shorter = " -q --set run.steps=150 --set run.thermo_every=10";
  REQUIRE(run_kdem("run numbers.toml --out a" + shorter) == 0);
  REQUIRE(run_kdem("run variables.toml --out b" + shorter) == 0);
  REQUIRE(run_kdem("run variables.toml --out c --set variables.p_cell=200e3" + shorter) == 0);
  const std::string a = slurp(work / "a" / "thermo.csv");
  CHECK(a.size() > 1000);
  CHECK(slurp(work / "b" / "thermo.csv") == a);
  // Twice the pressure: twice the membrane force on each side at the first row.
  const Table ta = read_csv(work / "a" / "thermo.csv");
  const Table tc = read_csv(work / "c" / "thermo.csv");
  int sides = 0;
  for (const std::string& col : ta.header)
    if (col.rfind("membrane_", 0) == 0 && col.size() > 15 && col.compare(col.size() - 6, 6, "_force") == 0) {
      INFO(col);
      const double fa = ta.at(0, col), fc = tc.at(0, col);
      CHECK(fa != 0);
      CHECK(std::abs(fc - 2 * fa) <= 1e-12 * std::abs(fc));
      ++sides;
    }
  CHECK(sides == 6);
}
