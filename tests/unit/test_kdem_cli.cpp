// End to end: run the built `kdem` binary (KDEM_EXE) on tiny scenes and check the command-line
// contract of docs/scenes.md: exit codes 0/2/3, thermo.csv header and rows, summary.json keys,
// --set, --out, check, --help, --version.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include "tests/support/scratch.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif
#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree (for the shipped scenes)"
#endif

using Catch::Matchers::ContainsSubstring;
using Catch::Matchers::EndsWith;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

// Each test case has its own directory: ctest runs the cases as separate processes, maybe
// side by side.
fs::path work;
void use_dir(const std::string& name) { work = kdem::test::fresh_dir("kdem_test_cli_" + name); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Result {
  int status;
  std::string out, err;
};

// Runs kdem with `args` in `work`, capturing stdout and stderr.
Result run_kdem(const std::string& args) {
  const std::string cmd = "cd '" + work.string() + "' && OMP_NUM_THREADS=1 '" + std::string(KDEM_EXE) + "' " + args +
                          " > stdout.txt 2> stderr.txt";
  const int raw = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(work / "stdout.txt");
  r.err = slurp(work / "stderr.txt");
  return r;
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

const char* scene_text = R"([run]
dt = "auto"
dt_safety = 0.05
steps = 300
thermo_every = 40
seed = 3

[domain]
box = [[-0.05, 0.05], [-0.05, 0.05], [-0.05, 0.05]]

[[material]]
name = "glass"
density = 2500.0
friction = 0.5

[contact]
law = "hooke"
kn = 1.0e6
kt = 2.0e5

[grains]
positions = [[-0.0102, 0.0, 0.0], [0.0102, 0.0, 0.0]]
radii = [0.01, 0.01]
velocities = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]

[output]
dir = "results"
)";

void write_scene(const std::string& name, const std::string& text) {
  fs::create_directories(work / "scenes");
  std::ofstream(work / "scenes" / name) << text;
}

}  // namespace

TEST_CASE("kdem run: exit 0, thermo.csv and summary.json", "[io][cli]") {
  use_dir("run");
  write_scene("two.toml", scene_text);
  const Result r = run_kdem("run scenes/two.toml --quiet");
  INFO(r.err);
  REQUIRE(r.status == 0);
  // [output] dir is relative to the scene file.
  const fs::path out = work / "scenes" / "results";
  REQUIRE(fs::exists(out / "thermo.csv"));
  CHECK_FALSE(fs::exists(out / "thermo.csv.tmp"));
  const auto rows = lines(slurp(out / "thermo.csv"));
  REQUIRE(rows.size() == 1 + 9);  // header, step 0, every 40 steps to 280, and the final step 300
  CHECK_THAT(rows[0], StartsWith("step,time,kinetic_energy,contacts"));
  CHECK_THAT(rows[0], ContainsSubstring("max_overlap"));
  CHECK_THAT(rows[1], StartsWith("0,0,"));
  CHECK_THAT(rows[2], StartsWith("40,"));
  CHECK_THAT(rows[9], StartsWith("300,"));
  // Kinetic energy at step 0: 2 x 1/2 m v^2 with m = 2500 x 4/3 pi 0.01^3.
  const double ke0 = std::stod(rows[1].substr(rows[1].find(',', 2) + 1));
  CHECK(ke0 == Catch::Approx(2500.0 * 4.0 / 3.0 * M_PI * 1e-6).epsilon(1e-12));
  const std::string j = slurp(out / "summary.json");
  for (const char* key :
       {"\"kdem_version\"", "\"backend\"", "\"threads\": 1", "\"ranks\": 1", "\"grains\": 2", "\"steps\": 300",
        "\"wall_seconds\"", "\"particle_steps_per_second\"", "\"peak_memory_bytes\"", "\"stages\"", "\"critical_dt\"",
        "\"dt\"", "\"final\"", "\"rebuilds\"", "\"status\": \"completed\""})
    CHECK_THAT(j, ContainsSubstring(key));
  CHECK(r.err.empty());  // --quiet: no progress line
}

// A [[phase]] still running when run.steps is reached ends at the last step, in summary.json and
// on the phase line (not at end_step 0, end_time 0).
TEST_CASE("kdem run: a phase cut by run.steps ends at the last step", "[io][cli]") {
  use_dir("phase_cut");
  write_scene("two.toml", std::string(scene_text) + R"(
[[phase]]
name = "first"
steps = 100

[[phase]]
name = "second"
steps = 1000
)");
  const Result r = run_kdem("run scenes/two.toml --set run.steps=250");
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.err, ContainsSubstring("kdem: phase first: steps 0 to 100 (ended by steps)"));
  CHECK_THAT(r.err, ContainsSubstring("kdem: phase second: steps 100 to 250 (run.steps reached)"));
  const std::string j = slurp(work / "scenes" / "results" / "summary.json");
  const auto second = j.find("\"name\": \"second\"");
  REQUIRE(second != std::string::npos);
  const std::string rec = j.substr(second, j.find('}', second) - second);
  CHECK_THAT(rec, ContainsSubstring("\"start_step\": 100"));
  CHECK_THAT(rec, ContainsSubstring("\"end_step\": 250"));
  CHECK_THAT(rec, ContainsSubstring("\"ended_by\": \"run.steps\""));
  CHECK_THAT(rec, !ContainsSubstring("\"end_time\": 0,"));
}

// A [[group]]'s velocity holds from the start: the step-0 row (after the initial forces) shows
// the prescribed velocity of a "fixed" grain, not the grain source's, as the rows from step 1 on.
TEST_CASE("kdem run: a group's prescribed velocity holds in the step-0 row", "[io][cli]") {
  use_dir("group_step0");
  write_scene("two.toml", std::string(scene_text) + R"(
[[group]]
name = "held"
ids = [1]
velocity = "fixed"
)");
  const Result r = run_kdem("run scenes/two.toml -q --set run.steps=2 --set run.thermo_every=1");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto rows = lines(slurp(work / "scenes" / "results" / "thermo.csv"));
  REQUIRE(rows.size() == 4);
  auto ke = [&](int k) {
    std::stringstream ls(rows[k]);
    std::string v;
    for (int c = 0; c < 3; ++c) std::getline(ls, v, ',');
    return std::stod(v);
  };
  // Grain 0 alone moves (1 m/s, m = 2500 x 4/3 pi 0.01^3), in every row from step 0 on.
  const double m = 2500.0 * 4.0 / 3.0 * M_PI * 1e-6;
  CHECK(ke(1) == Catch::Approx(0.5 * m).epsilon(1e-12));
  CHECK(ke(2) == Catch::Approx(0.5 * m).epsilon(1e-9));
}

TEST_CASE("kdem run: --out (relative to the cwd) and --set", "[io][cli]") {
  use_dir("out_set");
  write_scene("two.toml", scene_text);
  const Result r = run_kdem("run scenes/two.toml -q --out here --set run.steps=80 --set=run.thermo_every=20");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto rows = lines(slurp(work / "here" / "thermo.csv"));
  CHECK(rows.size() == 1 + 5);  // 0, 20, 40, 60, 80
  CHECK(fs::exists(work / "here" / "summary.json"));
  CHECK_FALSE(fs::exists(work / "scenes" / "results"));
}

TEST_CASE("kdem: exit 2 for bad input and usage, with kdem: error: on stderr", "[io][cli]") {
  use_dir("exit2");
  write_scene("two.toml", scene_text);
  std::string bad = scene_text;
  bad.replace(bad.find("kn = 1.0e6"), 10, "kn = -3");
  write_scene("bad.toml", bad);
  Result r = run_kdem("run scenes/bad.toml");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, StartsWith("kdem: error: scenes/bad.toml:18:6: contact.kn: expected a positive number, got -3"));
  CHECK_FALSE(fs::exists(work / "scenes" / "results"));
  r = run_kdem("check scenes/bad.toml");
  CHECK(r.status == 2);
  r = run_kdem("run scenes/two.toml --set run.dt=1.0");  // above the critical step: exit 3 (SCENES.md)
  CHECK(r.status == 3);
  CHECK_THAT(r.err, ContainsSubstring("run.dt: 1 s is above the critical time step"));
  CHECK_THAT(r.err, ContainsSubstring("run.force_dt = true"));
  r = run_kdem("run scenes/missing.toml");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, StartsWith("kdem: error: scenes/missing.toml: cannot open scene file"));
  r = run_kdem("run scenes/two.toml -q --restart x.h5");  // no such checkpoint
  CHECK(r.status == 2);
  CHECK_THAT(r.err, StartsWith("kdem: error: "));
  CHECK_THAT(r.err, ContainsSubstring("x.h5"));
  for (const char* usage : {"", "frobnicate x.toml", "run", "run a.toml b.toml", "run scenes/two.toml --bogus",
                            "run scenes/two.toml --out", "run scenes/two.toml --threads zero"}) {
    INFO("kdem " << usage);
    r = run_kdem(usage);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, StartsWith("kdem: error: "));
  }
  // The usage and the unknown-command message name every command and option (voronoi and
  // --restart included).
  r = run_kdem("frobnicate x.toml");
  CHECK_THAT(r.err, ContainsSubstring("(commands: run, check, voronoi)"));
  CHECK_THAT(r.err, ContainsSubstring("kdem voronoi GRAINS.csv"));
  CHECK_THAT(r.err, ContainsSubstring("[--restart FILE]"));
}

TEST_CASE("kdem run / check: output.progress_columns names thermo columns", "[io][cli][progress]") {
  use_dir("progress_columns");
  std::string bad = scene_text;
  bad.replace(bad.find("dir = \"results\""), 15,
              "dir = \"results\"\nprogress_columns = [\"kinetic_energy\", \"max_overlap_ratios\"]");
  write_scene("bad.toml", bad);
  for (const char* cmd : {"run", "check"}) {
    const Result r = run_kdem(std::string(cmd) + " scenes/bad.toml");
    INFO(cmd << ": " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err,
               StartsWith("kdem: error: scenes/bad.toml:28:39: output.progress_columns[1]: unknown thermo column "
                          "\"max_overlap_ratios\"; columns: step, time, kinetic_energy, contacts,"));
    CHECK_FALSE(fs::exists(work / "scenes" / "results"));  // bad input: nothing written
  }
  write_scene("two.toml", scene_text);
  Result r = run_kdem("run scenes/two.toml --set output.progress_columns=[1]");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("output.progress_columns[0]: expected a string, got 1"));
  r = run_kdem("run scenes/two.toml --set output.progress_interval=0");
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("output.progress_interval: expected a positive number, got 0"));
  r = run_kdem(
      "run scenes/two.toml --set 'output.progress_columns=[\"contacts\", \"max_overlap\"]' --set output.progress_interval=0.5");
  INFO(r.err);
  CHECK(r.status == 0);
  // With [[phase]] the phase runner's `phase` column is a thermo column too.
  write_scene("phases.toml", std::string(scene_text) + "\n[[phase]]\nname = \"only\"\nsteps = 20\n");
  r = run_kdem("run scenes/phases.toml --quiet --set 'output.progress_columns=[\"phase\"]'");
  INFO(r.err);
  CHECK(r.status == 0);
  std::ifstream thermo(work / "scenes" / "results" / "thermo.csv");
  std::string header;
  std::getline(thermo, header);
  CHECK_THAT(header, EndsWith(",phase"));
}

TEST_CASE("kdem run: the summary names the exit reason, the grains at the end and every file", "[io][cli]") {
  use_dir("report");
  write_scene("two.toml", scene_text);
  const Result r = run_kdem("run scenes/two.toml --quiet");
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, StartsWith("kdem: ended: run.steps reached (300 steps)\nkdem: 2 grains at the end; 300 steps in "));
  const fs::path out = work / "scenes" / "results";
  CHECK_THAT(r.out, ContainsSubstring("kdem: wrote scenes/results/\n"));
  CHECK_THAT(r.out, ContainsSubstring("  thermo.csv               9 rows, " +
                                      std::to_string(fs::file_size(out / "thermo.csv")) + " B\n"));
  CHECK_THAT(r.out, ContainsSubstring(" KiB (" + std::to_string(fs::file_size(out / "summary.json")) + " bytes)\n"));
  CHECK_THAT(r.out, ContainsSubstring("  summary.json             "));
  const std::string j = slurp(out / "summary.json");
  CHECK_THAT(j, ContainsSubstring("\"grains_final\": 2"));
  CHECK_THAT(j, ContainsSubstring("\"end_reason\": \"run.steps reached (300 steps)\""));
  // The files written before summary.json (it cannot list itself).
  const std::string files =
      j.substr(j.find("\"files\": ["), j.find(']', j.find("\"files\": [")) - j.find("\"files\": ["));
  CHECK_THAT(files, ContainsSubstring("\"path\": \"thermo.csv\",\n      \"bytes\": " +
                                      std::to_string(fs::file_size(out / "thermo.csv")) + "\n"));
  CHECK_THAT(files, !ContainsSubstring("summary.json"));
}

TEST_CASE("kdem run: exit 3 on a numerical failure keeps the rows before it", "[io][cli]") {
  use_dir("exit3");
  std::string text = scene_text;
  // The grains fly apart and leave the (non-periodic) box.
  text.replace(text.find("velocities = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]"), 48,
               "velocities = [[-50.0, 0.0, 0.0], [50.0, 0.0, 0.0]]");
  write_scene("lost.toml", text);
  const Result r = run_kdem("run scenes/lost.toml -q --set run.steps=100000");
  CHECK(r.status == 3);
  CHECK_THAT(r.err, StartsWith("kdem: error: "));
  const fs::path out = work / "scenes" / "results";
  REQUIRE(fs::exists(out / "thermo.csv"));
  CHECK(lines(slurp(out / "thermo.csv")).size() >= 2);
  CHECK_THAT(slurp(out / "summary.json"), ContainsSubstring("\"status\": \"numerical_error\""));
}

TEST_CASE("kdem check, --help, --version", "[io][cli]") {
  use_dir("check");
  write_scene("two.toml", scene_text);
  Result r = run_kdem("check scenes/two.toml --set run.steps=10");
  INFO(r.err);
  CHECK(r.status == 0);
  for (const char* what :
       {"grains:              2", "critical time step:", "dt:", "estimated memory:", "stages:", "scene OK"})
    CHECK_THAT(r.out, ContainsSubstring(what));
  CHECK_THAT(r.out, ContainsSubstring("/ (thermo.csv, summary.json)\n"));
  // The output line names every file the run will write, not only thermo.csv and summary.json.
  r = run_kdem("check scenes/two.toml --set output.checkpoint_every=5 --set output.series_every=2");
  CHECK_THAT(r.out,
             ContainsSubstring("/ (thermo.csv, summary.json, checkpoint-<step>.h5 every 5 steps (newest 3 kept), "
                               "series.h5 every 2 steps)\n"));
  CHECK_FALSE(fs::exists(work / "scenes" / "results"));  // check writes nothing
  r = run_kdem("--help");
  CHECK(r.status == 0);
  CHECK_THAT(r.out, ContainsSubstring("kdem run SCENE.toml"));
  CHECK_THAT(r.out, ContainsSubstring("exit status"));
  CHECK_THAT(r.out, ContainsSubstring("  voronoi GRAINS.csv"));
  r = run_kdem("--version");
  CHECK(r.status == 0);
  CHECK_THAT(r.out, StartsWith("kdem "));
  fs::remove_all(work);
}

TEST_CASE("every shipped scene passes kdem check", "[io][cli][scenes]") {
  // Catches scenes that drift from the schema (renamed keys, new required ones).
  use_dir("scenes");
  const fs::path root = fs::path(KDEM_SOURCE_DIR) / "scenes";
  REQUIRE(fs::exists(root / "default.toml"));
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".toml") continue;
    if (e.path().string().find("/out/") != std::string::npos) continue;
    INFO(e.path().string());
    const Result r = run_kdem("check '" + e.path().string() + "'");
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK_THAT(r.out, ContainsSubstring("scene OK"));
    ++n;
  }
  CHECK(n >= 3);
}
