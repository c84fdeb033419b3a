// End to end with the kdem binary (KDEM_EXE): `kdem run SCENE --restart FILE` continues a run
// with the same thermo rows and the same final checkpoint, byte for byte; a run killed with
// SIGKILL at random moments always leaves a newest complete checkpoint that restarts (never a
// partial file); unusable checkpoints exit with status 2 and a message.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "io/checkpoint.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif

using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

namespace {

const char* scene = R"(
[run]
dt = "auto"
dt_safety = 0.1
steps = 240
thermo_every = 10
seed = 5

[domain]
box = [[0.0, 0.0065], [0.0, 0.0065], [0.0, 0.0065]]
periodic = [true, true, true]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 6.3e10
poisson_ratio = 0.2
friction = 0.3

[contact]
law = "hooke"
kn = 2.0e4
kt = 5.714e3
gamma_n = 2.5e4
gamma_t = 1.0e3

[grains]
material = "glass"

[grains.generate]
count = 120
radius = { distribution = "uniform", min = 0.4e-3, max = 0.6e-3 }
region = "box"
method = "random-loose"
velocity_rms = 3.0

[output]
dir = "out"
checkpoint_every = 60
checkpoint_keep = 10
)";

fs::path work;
void use_dir(const std::string& name) {
  work = fs::temp_directory_path() / ("kdem_test_restart_" + name);
  fs::remove_all(work);
  fs::create_directories(work);
  std::ofstream(work / "scene.toml") << scene;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Result {
  int status;
  std::string err;
};
Result run_kdem(const std::string& args) {
  const std::string cmd = "cd " + work.string() + " && OMP_NUM_THREADS=1 " KDEM_EXE " " + args + " -q >stdout.txt 2>stderr.txt";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(work / "stderr.txt")};
}

// Thermo rows (header excluded) with step >= from.
std::vector<std::string> rows_from(const fs::path& csv, long from) {
  std::vector<std::string> out;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (std::stol(line.substr(0, line.find(','))) >= from) out.push_back(line);
  return out;
}

void require_same_datasets(const fs::path& a, const fs::path& b) {
  const auto da = kdem::hdf5_dataset_bytes(a.string()), db = kdem::hdf5_dataset_bytes(b.string());
  REQUIRE(da.size() == db.size());
  for (std::size_t k = 0; k < da.size(); ++k) {
    INFO("dataset " << da[k].first);
    REQUIRE(da[k].first == db[k].first);
    CHECK(da[k].second == db[k].second);
  }
}

}  // namespace

TEST_CASE("kdem run --restart: same thermo rows and final checkpoint as the uninterrupted run", "[io][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("bitwise");
  REQUIRE(run_kdem("run scene.toml --out straight").status == 0);
  REQUIRE(run_kdem("run scene.toml --out first --set run.steps=120").status == 0);
  const Result r = run_kdem("run scene.toml --out second --restart first/checkpoint-120.h5");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto a = rows_from(work / "straight/thermo.csv", 120), b = rows_from(work / "second/thermo.csv", 120);
  REQUIRE(a.size() == 13);
  REQUIRE(a == b);
  require_same_datasets(work / "straight/checkpoint-240.h5", work / "second/checkpoint-240.h5");
  // The same restart through the directory (its newest checkpoint).
  REQUIRE(run_kdem("run scene.toml --out third --restart first").status == 0);
  CHECK(rows_from(work / "third/thermo.csv", 120) == a);
}

TEST_CASE("SIGKILL at random moments: the newest complete checkpoint always restarts", "[io][restart][kill]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("kill");
  // Frequent checkpoints, so that kills land during writes too.
  REQUIRE(run_kdem("run scene.toml --out ref --set output.checkpoint_every=4 --set output.checkpoint_keep=3").status == 0);
  const auto reference = rows_from(work / "ref/thermo.csv", 0);
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> delay_ms(5, 400);
  int restarted = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const fs::path out = work / ("killed" + std::to_string(trial));
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      setenv("OMP_NUM_THREADS", "1", 1);
      const std::string scene_path = (work / "scene.toml").string(), out_s = out.string();
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) {
        dup2(devnull, 1);
        dup2(devnull, 2);
      }
      execl(KDEM_EXE, KDEM_EXE, "run", scene_path.c_str(), "--out", out_s.c_str(), "-q", "--set",
            "output.checkpoint_every=4", "--set", "output.checkpoint_keep=3", static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    const std::string latest = kdem::latest_checkpoint(out.string());
    INFO("trial " << trial << ", newest checkpoint '" << latest << "'");
    if (latest.empty()) continue;  // killed before the first checkpoint
    CHECK(latest.find(".tmp") == std::string::npos);
    // It is complete and readable...
    const kdem::CheckpointInfo info = kdem::inspect_checkpoint(latest);
    // ...and restarts to the same rows as the run that was never killed.
    // (the same checkpoint steps as the reference: a checkpoint's rebuild is part of the run)
    const Result r = run_kdem("run scene.toml --out " + out.string() + "/re --restart " + out.string() +
                              " --set output.checkpoint_every=4 --set output.checkpoint_keep=3");
    INFO(r.err);
    REQUIRE(r.status == 0);
    // (the restart also writes a row at its first step, which need not be a thermo step)
    CHECK(rows_from(out / "re/thermo.csv", info.step + 1) == rows_from(work / "ref/thermo.csv", info.step + 1));
    ++restarted;
  }
  CHECK(restarted >= 1);
  CHECK(reference.size() == 25);
}

TEST_CASE("kdem run --restart with an unusable checkpoint exits 2 with a message", "[io][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("bad");
  REQUIRE(run_kdem("run scene.toml --out a --set run.steps=60").status == 0);
  {
    const Result r = run_kdem("run scene.toml --out b --restart a/nothing.h5");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("no such file"));
  }
  {
    fs::create_directories(work / "empty");
    const Result r = run_kdem("run scene.toml --out b --restart empty");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("no complete checkpoint"));
  }
  {
    fs::copy_file(work / "a/checkpoint-60.h5", work / "cut.h5");
    fs::resize_file(work / "cut.h5", fs::file_size(work / "cut.h5") / 2);
    const Result r = run_kdem("run scene.toml --out b --restart cut.h5");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("cut.h5"));
  }
  {
    const Result r = run_kdem("run scene.toml --out b --restart a/thermo.csv");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("not an HDF5 file"));
  }
  {
    const Result r = run_kdem("run scene.toml --out b --set contact.law=hooke-no-history --restart a/checkpoint-60.h5");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("stages"));
  }
}

#ifdef KDEM_SOURCE_DIR
TEST_CASE("kdem run --restart with six servo walls and phases: bit for bit", "[io][restart][walls]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("walls");
  const std::string scene_path = std::string(KDEM_SOURCE_DIR) + "/scenes/walls/gain_sweep.toml";
  const std::string o = scene_path + " --set run.steps=400 --set phase[0].steps=200 --set run.thermo_every=20"
                                     " --set output.checkpoint_every=100";
  REQUIRE(run_kdem("run " + o + " --out straight").status == 0);
  for (long at : {200L, 300L}) {  // at the phase boundary and inside the servo ramp
    const std::string out = "re" + std::to_string(at);
    const Result r = run_kdem("run " + o + " --out " + out + " --restart straight/checkpoint-" + std::to_string(at) + ".h5");
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(rows_from(work / out / "thermo.csv", at) == rows_from(work / "straight/thermo.csv", at));
    require_same_datasets(work / "straight/checkpoint-400.h5", work / out / "checkpoint-400.h5");
  }
}
#endif
