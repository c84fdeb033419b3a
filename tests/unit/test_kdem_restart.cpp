// End to end with the kdem binary (KDEM_EXE): `kdem run SCENE --restart FILE` continues a run
// with the same thermo rows and the same final checkpoint, byte for byte; a run killed with
// SIGKILL at random moments always leaves a newest complete checkpoint that restarts (never a
// partial file; every VTK file under its final name is whole); unusable checkpoints exit with
// status 2 and a message. Also the progress line of long runs on stderr (and none with
// --quiet), with the same fork/kill machinery.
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

#include "core/kdem_config.hpp"
#include "io/checkpoint.hpp"
#include "tests/support/io_test_support.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif

using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;
namespace test = kdem::test;

namespace {

// A dense, agitated, fully periodic gas with frequent checkpoints (tests/support/scene_texts.hpp).
const std::string scene = test::periodic_gas({240, 5, "0.0065", "0.0", 120}) + R"(
[output]
dir = "out"
checkpoint_every = 60
checkpoint_keep = 10
)";

// 64 bonded grains (4 x 4 x 4 lattice, every nearest-neighbour pair bonded at the start) between
// two z walls under servo control: consolidation at 2 kPa, then a fast stress ramp that breaks
// bonds; random initial velocities break some in tension from the start. With `membrane`, a
// membrane at 2 kPa on x and y (retessellated every 3 steps, so restarts fall between updates).
std::string bonded_scene(bool membrane) {
  std::string s = test::bonded_block(400, 20, "0.0", "3.0e4") + R"(
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.0084

[[phase]]
name = "consolidate"
steps = 150
[[phase.wall]]
name = ["zlo", "zhi"]
servo = { stress = 2.0e3, gain = "auto", max_speed = 0.05 }

[[phase]]
name = "ramp"
steps = 250
[[phase.wall]]
name = ["zlo", "zhi"]
servo = { stress = "2e3 + 4e7 * phase_time", gain = "auto", max_speed = 0.05 }

[output]
dir = "out"
checkpoint_every = 50
checkpoint_keep = 10
)";
  if (membrane)
    s += R"(
[membrane]
container = "auto"
pressure = [2.0e3, 2.0e3, "none"]
update_every = 3
)";
  return s;
}

fs::path work;
void use_dir(const std::string& name, const std::string& text = scene) {
  work = test::fresh_dir("kdem_test_restart_" + name);
  std::ofstream(work / "scene.toml") << text;
}

using test::slurp;
using Result = test::KdemResult;
Result run_kdem(const std::string& args) { return test::run_kdem(KDEM_EXE, work, args); }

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

using test::require_same_datasets;

// Rows of a bond_events.csv (step first) with step > after.
std::vector<std::string> event_rows_after(const fs::path& csv, long after) {
  std::vector<std::string> out;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line))
    if (std::stol(line.substr(0, line.find(','))) > after) out.push_back(line);
  return out;
}

// Column `name` of a thermo.csv as numbers, by row.
std::vector<double> column(const fs::path& csv, const std::string& name) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  int idx = -1, k = 0;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ','); ++k)
    if (h == name) idx = k;
  std::vector<double> out;
  if (idx < 0) return out;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string v;
    for (int c = 0; c <= idx; ++c) std::getline(ls, v, ',');
    out.push_back(std::stod(v));
  }
  return out;
}

// 2N straight vs N + restart + N through kdem: same thermo rows after N, same bond events, and
// every dataset of the final checkpoint (grains, contact and bond pair states, wall/servo and
// membrane state, phase runner) identical byte for byte. Bonds must break after N.
void bonded_restart_case(const std::string& name, bool membrane) {
  use_dir(name, bonded_scene(membrane));
  REQUIRE(run_kdem("run scene.toml --out straight").status == 0);
  const auto broken = column(work / "straight/thermo.csv", "bonds_broken");
  const auto steps = column(work / "straight/thermo.csv", "step");
  REQUIRE(broken.size() == steps.size());
  auto broken_at = [&](double step) {
    for (std::size_t k = 0; k < steps.size(); ++k)
      if (steps[k] == step) return broken[k];
    FAIL("no thermo row at step " << step);
    return 0.0;
  };
  INFO("bonds broken at steps 200, 300, 400: " << broken_at(200) << ", " << broken_at(300) << ", " << broken_at(400));
  CHECK(broken_at(300) > broken_at(200));  // bonds break after the first restart points...
  CHECK(broken_at(400) > broken_at(300));  // ...and after the last
  CHECK(column(work / "straight/thermo.csv", "bonds_intact").back() > 0);
  // 200, 250: between two membrane updates (update_every = 3); 300: at an update step
  for (long at : {200L, 250L, 300L}) {
    const std::string out = "re" + std::to_string(at);
    const Result r =
        run_kdem("run scene.toml --out " + out + " --restart straight/checkpoint-" + std::to_string(at) + ".h5");
    INFO(r.err);
    REQUIRE(r.status == 0);
    // (the restart writes a row at its first step, which need not be a thermo step: rows after it)
    const auto a = rows_from(work / "straight/thermo.csv", at + 1), b = rows_from(work / out / "thermo.csv", at + 1);
    CHECK(a.size() >= 5);
    CHECK(a == b);
    require_same_datasets(work / "straight/checkpoint-400.h5", work / out / "checkpoint-400.h5");
    // The bond events after the restart point are the same rows.
    CHECK(event_rows_after(work / out / "bond_events.csv", at) ==
          event_rows_after(work / "straight/bond_events.csv", at));
  }
  // The checkpoint holds bond state that changed (bonds broke between 200 and 400).
  const auto d200 = kdem::hdf5_dataset_bytes((work / "straight/checkpoint-200.h5").string());
  const auto d400 = kdem::hdf5_dataset_bytes((work / "straight/checkpoint-400.h5").string());
  bool bond_changed = false;
  for (const auto& [path, bytes] : d400)
    for (const auto& [p2, b2] : d200)
      if (path == p2 && path.find("pair_state_") != std::string::npos && bytes != b2) bond_changed = true;
  CHECK(bond_changed);
}

}  // namespace

TEST_CASE("kdem run --restart: servo walls and breaking bonds, bit for bit", "[io][restart][bond][walls]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  bonded_restart_case("bonds", false);
}

TEST_CASE("kdem run --restart: servo walls, breaking bonds and a membrane, bit for bit",
          "[io][restart][bond][walls][membrane]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  bonded_restart_case("membrane", true);
  // The membrane acted: its thermo columns are non-zero after the restart point.
  const auto faces = column(work / "straight/thermo.csv", "membrane_faces");
  REQUIRE_FALSE(faces.empty());
  CHECK(faces.back() > 0);
}

// A membrane pressure that is an expression of time restarts bit for bit: the walls' variables
// (whose `time` after a restart is that of the restart's set-up, 0) do not override the
// membrane's own time, step, dt, phase_time and phase_step (if they did, the first step after
// the restart would apply p(0) and the rows would differ from then on, 2 % in a wall force).
TEST_CASE("kdem run --restart: a membrane pressure expression of time, bit for bit", "[io][restart][membrane]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  std::string text = bonded_scene(true);
  const std::string from = "pressure = [2.0e3, 2.0e3, \"none\"]";
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(),
               "pressure = [\"2.0e3 + 4.0e7 * time\", \"2.0e3 + 10 * phase_step\", \"none\"]");
  use_dir("membrane_expression", text);
  REQUIRE(run_kdem("run scene.toml --out straight --set run.steps=220 --set run.thermo_every=1").status == 0);
  for (long at : {100L, 200L}) {  // in the first phase, in the second (phase_step restarts there)
    const std::string out = "re" + std::to_string(at);
    const Result r = run_kdem("run scene.toml --out " + out +
                              " --set run.steps=220 --set run.thermo_every=1 --restart straight/checkpoint-" +
                              std::to_string(at) + ".h5");
    INFO(r.err);
    REQUIRE(r.status == 0);
    const auto a = rows_from(work / "straight/thermo.csv", at), b = rows_from(work / out / "thermo.csv", at);
    REQUIRE(a.size() == static_cast<std::size_t>(221 - at));
    CHECK(a == b);
  }
  // The pressure did change with time: the x membrane force at the end is well above 2 kPa's.
  const auto fx = column(work / "straight/thermo.csv", "membrane_xhi_force");
  REQUIRE(fx.size() > 2);
  CHECK(fx.back() > 1.2 * fx[1]);
}

TEST_CASE("kdem run with vtk_every: one .pvd per layer (grains, walls, bonds, membrane)", "[io][vtk][cli]") {
  use_dir("vtk_layers", bonded_scene(true));
  const Result r = run_kdem(
      "run scene.toml --out v --set run.steps=100 --set phase[0].steps=50 --set phase[1].steps=50"
      " --set output.checkpoint_every=0 --set output.vtk_every=50");
  INFO(r.err);
  REQUIRE(r.status == 0);
#if KDEM_HAVE_VTK
  for (const char* kind : {"grains", "walls", "bonds", "membrane"}) {
    INFO(kind);
    const std::string pvd = slurp(work / "v/vtk" / (std::string(kind) + ".pvd"));
    for (int step : {0, 50, 100}) {
      const std::string file = std::string(kind) + "_" + std::to_string(step) + ".vtp";
      CHECK_THAT(pvd, ContainsSubstring("file=\"" + file + "\""));
      CHECK(fs::file_size(work / "v/vtk" / file) > 0);
    }
  }
#endif
}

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

TEST_CASE("kdem run --restart: rolling and twisting history, bit for bit", "[io][restart][rolling]") {
  // The EPSD rolling part adds 6 history values per contact (and per grain-wall pair): they travel
  // in the same pair state and aux columns as the tangential history.
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("rolling");
  const std::string roll =
      " --set material[0].rolling_friction=0.3 --set material[0].twisting_friction=0.2"
      " --set material[0].rolling_damping=0.2";
  REQUIRE(run_kdem("run scene.toml --out straight" + roll).status == 0);
  REQUIRE(run_kdem("run scene.toml --out first --set run.steps=120" + roll).status == 0);
  const Result r = run_kdem("run scene.toml --out second --restart first/checkpoint-120.h5" + roll);
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto a = rows_from(work / "straight/thermo.csv", 120), b = rows_from(work / "second/thermo.csv", 120);
  REQUIRE(a.size() == 13);
  CHECK(a == b);
  require_same_datasets(work / "straight/checkpoint-240.h5", work / "second/checkpoint-240.h5");
  // The rolling runs differ from the plain one (the part acted).
  REQUIRE(run_kdem("run scene.toml --out plain").status == 0);
  CHECK(rows_from(work / "plain/thermo.csv", 120) != a);
}

TEST_CASE("SIGKILL at random moments: the newest complete checkpoint always restarts", "[io][restart][kill]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("kill");
  // Frequent checkpoints, so that kills land during writes too.
  const auto t0 = std::chrono::steady_clock::now();
  // With VTK, a frame every 2 steps too: every VTK file with its final name must be whole.
  const std::string vtk_every = KDEM_HAVE_VTK ? "output.vtk_every=2" : "output.vtk_every=0";
  REQUIRE(run_kdem("run scene.toml --out ref --set output.checkpoint_every=4 --set output.checkpoint_keep=3 --set " +
                   vtk_every)
              .status == 0);
  const auto run_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
  const auto reference = rows_from(work / "ref/thermo.csv", 0);
  // Kill moments spread over the whole run (start-up included), whatever the machine's speed.
  std::mt19937 rng(1234);
  std::uniform_int_distribution<long> delay_ms(5, std::max<long>(50, static_cast<long>(run_ms * 0.95)));
  int restarted = 0, with_partial = 0, vtk_files = 0;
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
            "output.checkpoint_every=4", "--set", "output.checkpoint_keep=3", "--set", vtk_every.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    // Every file with a checkpoint's final name is whole; a leftover .tmp is never chosen.
    std::error_code ec;
    if (fs::is_directory(out, ec))
      for (const auto& e : fs::directory_iterator(out)) {
        const std::string f = e.path().filename().string();
        if (f.rfind("checkpoint-", 0) != 0) continue;
        if (f.size() > 4 && f.compare(f.size() - 4, 4, ".tmp") == 0) {
          ++with_partial;
          continue;
        }
        INFO("trial " << trial << ": " << f);
        CHECK_NOTHROW(kdem::inspect_checkpoint(e.path().string()));
      }
    // VTK: each .vtp / .pvd under its final name is a complete XML file (written under a
    // temporary name and renamed), and every frame a .pvd lists exists.
    if (fs::is_directory(out / "vtk", ec))
      for (const auto& e : fs::directory_iterator(out / "vtk")) {
        const std::string f = e.path().filename().string(), ext = e.path().extension().string();
        if (ext != ".vtp" && ext != ".pvd") continue;
        ++vtk_files;
        const std::string text = test::slurp(e.path());
        INFO("trial " << trial << ": " << f << " (" << text.size() << " bytes)");
        CHECK(text.size() >= 12);
        CHECK(text.find("</VTKFile>", text.size() >= 12 ? text.size() - 12 : 0) != std::string::npos);
        if (ext == ".pvd")
          for (std::size_t at = text.find("file=\""); at != std::string::npos; at = text.find("file=\"", at + 1)) {
            const std::string frame = text.substr(at + 6, text.find('"', at + 6) - at - 6);
            CHECK(fs::exists(out / "vtk" / frame));
          }
      }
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
  // How often a kill left a partial checkpoint behind (informative: depends on timing).
  WARN("kills that left a checkpoint-*.tmp: " << with_partial << " of 6; run took " << run_ms << " ms; " << vtk_files
                                              << " complete VTK files checked");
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
#ifdef KDEM_PYTHON3
  // Edited with h5py: another format version, a missing dataset, flipped bytes inside a
  // checksummed dataset's data. Each is refused by the kdem command, exit 2, naming the file.
  if (std::string(KDEM_PYTHON3).empty()) return;  // no python3 with h5py: the cases above only
  auto edited = [&](const std::string& name, const std::string& code) {
    fs::copy_file(work / "a/checkpoint-60.h5", work / name, fs::copy_options::overwrite_existing);
    std::ofstream(work / "edit.py") << "import h5py, numpy\nf = h5py.File('" + (work / name).string() + "', 'r+')\n" +
                                           code;
    REQUIRE(std::system((std::string(KDEM_PYTHON3) + " " + (work / "edit.py").string()).c_str()) == 0);
    return run_kdem("run scene.toml --out b --restart " + name);
  };
  {
    const Result r = edited("version.h5", "f.attrs['format_version'] = 7\nf.close()\n");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("version.h5") && ContainsSubstring("format version 7"));
  }
  {
    const Result r = edited("kversion.h5", "f.attrs['kdem_version'] = numpy.bytes_(b'0.0.1')\nf.close()\n");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("kdem 0.0.1"));
  }
  {
    const Result r = edited("nohist.h5", "del f['grains/w']\nf.close()\n");
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("nohist.h5") && ContainsSubstring("grains/w' is missing"));
  }
  {
    // The file offset of grains/x's first chunk; overwrite 64 bytes of it afterwards.
    const Result r0 = edited("flipped.h5",
                             "d = f['grains/x']\n"
                             "off = d.id.get_chunk_info(0).byte_offset if d.chunks else d.id.get_offset()\n"
                             "f.close()\n"
                             "g = open('" +
                                 (work / "flipped.h5").string() +
                                 "', 'r+b')\n"
                                 "g.seek(off + 16)\ng.write(bytes(range(7, 71)))\ng.close()\n");
    CHECK(r0.status == 2);
    CHECK_THAT(r0.err, ContainsSubstring("flipped.h5"));
    CHECK_THAT(r0.err, !ContainsSubstring("Segmentation") && !ContainsSubstring("terminate"));
  }
#endif
}

#ifdef KDEM_SOURCE_DIR
TEST_CASE("kdem run --restart with six servo walls and phases: bit for bit", "[io][restart][walls]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("walls");
  const std::string scene_path = std::string(KDEM_SOURCE_DIR) + "/scenes/walls/gain_sweep.toml";
  const std::string o = scene_path +
                        " --set run.steps=400 --set phase[0].steps=200 --set run.thermo_every=20"
                        " --set output.checkpoint_every=100";
  REQUIRE(run_kdem("run " + o + " --out straight").status == 0);
  for (long at : {200L, 300L}) {  // at the phase boundary and inside the servo ramp
    const std::string out = "re" + std::to_string(at);
    const Result r =
        run_kdem("run " + o + " --out " + out + " --restart straight/checkpoint-" + std::to_string(at) + ".h5");
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(rows_from(work / out / "thermo.csv", at) == rows_from(work / "straight/thermo.csv", at));
    require_same_datasets(work / "straight/checkpoint-400.h5", work / out / "checkpoint-400.h5");
  }
}
#endif

namespace {
// Start kdem with stderr to a file; poll the file until `want` appears or `seconds` pass; kill.
// Returns (stderr text, true if the process was still running when killed).
std::pair<std::string, bool> run_and_watch(const std::vector<std::string>& args, const std::string& want,
                                           double seconds) {
  const fs::path err = work / "progress_err.txt";
  fs::remove(err);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    setenv("OMP_NUM_THREADS", "1", 1);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (fd >= 0) dup2(fd, 2);
    if (devnull >= 0) dup2(devnull, 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(KDEM_EXE));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (chdir(work.c_str()) != 0) _exit(126);
    execv(KDEM_EXE, argv.data());
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::string text;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    text = slurp(err);
    if (!want.empty() && text.find(want) != std::string::npos) break;
  }
  int st = 0;
  const bool running = waitpid(pid, &st, WNOHANG) == 0;
  kill(pid, SIGKILL);
  waitpid(pid, &st, 0);
  return {slurp(err), running};
}
}  // namespace

TEST_CASE("kdem run: a progress line with ETA on stderr for long runs, none with --quiet", "[cli][progress]") {
  use_dir("progress");
  // A run far longer than the test waits: it is killed once the line appeared.
  const std::vector<std::string> args = {"run",   "scene.toml",          "--out", "p",
                                         "--set", "run.steps=100000000", "--set", "output.checkpoint_every=0"};
  {
    const auto [err, running] = run_and_watch(args, "ETA", 25.0);
    INFO(err);
    CHECK(running);
    CHECK_THAT(err, ContainsSubstring("kdem: step ") && ContainsSubstring("/100000000 (") &&
                        ContainsSubstring("grain-steps/s") && ContainsSubstring("ETA "));
  }
  {
    auto quiet = args;
    quiet.push_back("--quiet");
    const auto [err, running] = run_and_watch(quiet, "", 3.5);  // longer than the 2 s delay
    INFO(err);
    CHECK(running);
    CHECK(err.empty());
  }
}
