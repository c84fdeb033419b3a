// Fault injection through the kdem binary (KDEM_EXE), label "faults": a full disk (a file size
// limit, RLIMIT_FSIZE), two runs into one output folder, restarts that are refused or that
// continue their own folder, a run that blows up in a periodic box, crafted checkpoints and
// grain files, and kill -9 at random moments followed by restarts: each ends in a documented
// exit status with a message and loses nothing that was written before.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/kdem_config.hpp"
#include "io/checkpoint.hpp"
#include "tests/support/io_test_support.hpp"
#include "tests/support/scene_texts.hpp"
#if KDEM_HAVE_HDF5
#include "io/hdf5_io.hpp"
#endif

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif

using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;
namespace test = kdem::test;

namespace {

// A small periodic gas with every output: thermo rows every 10 steps, checkpoints every 30,
// series frames every 10 (tests/support/scene_texts.hpp).
std::string gas_scene(long steps, int count = 60) {
  return test::periodic_gas({steps, 5, "0.0065", "0.0", count}) + R"(
[output]
dir = "out"
checkpoint_every = 30
checkpoint_keep = 20
series_every = 10
)";
}

fs::path work;
void use_dir(const std::string& name, const std::string& text) {
  work = test::fresh_dir("kdem_test_faults_" + name);
  std::ofstream(work / "scene.toml") << text;
}

struct Run {
  int status = -1;  // exit status; 128 + N when killed by signal N
  std::string err;
};

// kdem ARGS -q in `work` with one thread; file_limit > 0: RLIMIT_FSIZE in bytes (what a full
// disk does to each file that grows past it). Blocks until it ends.
pid_t spawn(const std::vector<std::string>& args, long file_limit = 0) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  if (chdir(work.c_str()) != 0) _exit(126);
  setenv("OMP_NUM_THREADS", "1", 1);
  if (file_limit > 0) {
    struct rlimit rl {
      static_cast<rlim_t>(file_limit), static_cast<rlim_t>(file_limit)
    };
    setrlimit(RLIMIT_FSIZE, &rl);
  }
  const int out = ::open("stdout.txt", O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = ::open("stderr.txt", O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (out >= 0) dup2(out, 1);
  if (err >= 0) dup2(err, 2);
  std::vector<char*> argv;
  std::string exe = KDEM_EXE, quiet = "-q";
  argv.push_back(exe.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(quiet.data());
  argv.push_back(nullptr);
  execv(KDEM_EXE, argv.data());
  _exit(127);
}

Run finish(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  Run r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.err = test::slurp(work / "stderr.txt");
  return r;
}

Run run_kdem(const std::vector<std::string>& args, long file_limit = 0) { return finish(spawn(args, file_limit)); }

// AddressSanitizer reserves terabytes of address space at start-up: a kdem built with it cannot
// run under an address-space limit at all (scripts/sanitize.sh builds the tests and kdem so).
#if defined(__SANITIZE_ADDRESS__)
#define KDEM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define KDEM_TEST_ASAN 1
#endif
#endif

// kdem check scene.toml ARGS in `work` under an address-space limit of 2500 MiB (the same
// memory figure on any machine).
Run check_under_2500_mib(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    struct rlimit rl {
      2500ULL << 20, 2500ULL << 20
    };
    setrlimit(RLIMIT_AS, &rl);
    if (chdir(work.c_str()) != 0) _exit(126);
    setenv("OMP_NUM_THREADS", "1", 1);
    const int err = ::open("stderr.txt", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) dup2(err, 2);
    std::vector<std::string> all = {KDEM_EXE, "check", "scene.toml"};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(KDEM_EXE, argv.data());
    _exit(127);
  }
  return finish(pid);
}

std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Every file of a folder (recursively) with its bytes; the folder lock's note is left out.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != ".kdem.lock")
      out[fs::relative(e.path(), dir).string()] = test::slurp(e.path());
  return out;
}

}  // namespace

TEST_CASE("a full disk (file size limit): exit 2 naming the file, every row written so far kept", "[faults][disk]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("disk_full", gas_scene(600));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "ref"}).status == 0);
  const auto reference = lines(work / "ref/thermo.csv");
  // The series outgrows the limit first (frames of 60 grains, every 10 steps).
  for (long limit : {60000L, 150000L}) {
    const std::string out = "limited" + std::to_string(limit);
    const Run r = run_kdem({"run", "scene.toml", "--out", out}, limit);
    INFO("file limit " << limit << " bytes: " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring("no space left"));
    CHECK_THAT(r.err, ContainsSubstring(out + "/"));
    // thermo.csv under its final name, every row a row of the uninterrupted run
    REQUIRE(fs::exists(work / out / "thermo.csv"));
    const auto kept = lines(work / out / "thermo.csv");
    CHECK(kept.size() >= 3);
    REQUIRE(kept.size() <= reference.size());
    for (std::size_t k = 0; k < kept.size(); ++k) CHECK(kept[k] == reference[k]);
    const std::string summary = test::slurp(work / out / "summary.json");
    CHECK_THAT(summary, ContainsSubstring("\"status\": \"output_error\""));
    // The file that did not fit is not left half written (checkpoint or series frame .tmp).
    for (const auto& e : fs::recursive_directory_iterator(work / out)) {
      INFO(e.path());
      CHECK(e.path().extension() != ".tmp");
    }
  }
  // thermo.csv itself reaches the limit (a row every step): the file ends with a whole row.
  const Run r = run_kdem({"run", "scene.toml", "--out", "rows", "--set", "run.thermo_every=1", "--set",
                          "output.series_every=0", "--set", "output.checkpoint_every=0"},
                         9000);
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("rows/thermo.csv.tmp: no space left"));
  const std::string text = test::slurp(work / "rows/thermo.csv");
  REQUIRE(!text.empty());
  CHECK(text.back() == '\n');
  const auto kept = lines(work / "rows/thermo.csv");
  CHECK(kept.size() > 10);
  const auto header = lines(work / "ref/thermo.csv").front();
  CHECK(kept.front() == header);
}

TEST_CASE("a full tmpfs as the output folder: exit 2, rows kept, no partial summary", "[faults][disk]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("tmpfs", gas_scene(600));
  fs::create_directories(work / "small");
  const std::string mount = "mount -t tmpfs -o size=1m tmpfs " + (work / "small").string() + " 2>/dev/null";
  if (geteuid() != 0 || std::system(mount.c_str()) != 0) SKIP("cannot mount a tmpfs here (needs root): not injected");
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "ref"}).status == 0);
  const Run r = run_kdem({"run", "scene.toml", "--out", "small/out"});
  const auto kept = lines(work / "small/out/thermo.csv");
  const bool partial_summary = fs::exists(work / "small/out/summary.json.tmp");
  const std::string umount = "umount " + (work / "small").string();
  REQUIRE(std::system(umount.c_str()) == 0);
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("no space left for the output (No space left on device)"));
  const auto reference = lines(work / "ref/thermo.csv");
  CHECK(kept.size() >= 3);
  REQUIRE(kept.size() < reference.size());
  for (std::size_t k = 0; k < kept.size(); ++k) CHECK(kept[k] == reference[k]);
  CHECK_FALSE(partial_summary);
}

TEST_CASE("two runs into one output folder: the second exits 2 naming the first and changes nothing",
          "[faults][lock]") {
  use_dir("lock", gas_scene(4000, 120) + "\n");
  const pid_t first = spawn(
      {"run", "scene.toml", "--out", "out", "--set", "output.series_every=0", "--set", "output.checkpoint_every=0"});
  // Wait until the first run is writing rows.
  const auto t0 = std::chrono::steady_clock::now();
  while (lines(work / "out/thermo.csv.tmp").size() < 3 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  REQUIRE(lines(work / "out/thermo.csv.tmp").size() >= 3);
  fs::create_directories(work / "second");
  const fs::path keep = work;
  work = keep / "second";
  const Run second = run_kdem({"run", "../scene.toml", "--out", "../out"});
  work = keep;
  INFO(second.err);
  CHECK(second.status == 2);
  CHECK_THAT(second.err, ContainsSubstring("is in use by another kdem run (pid " + std::to_string(first)));
  const Run r = finish(first);
  INFO(r.err);
  CHECK(r.status == 0);
  CHECK(lines(work / "out/thermo.csv").size() == 402);  // header + step 0 + every 10 steps
}

TEST_CASE("a refused restart into the run's own folder changes nothing", "[faults][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("refused", gas_scene(120));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out"}).status == 0);
  const auto before = snapshot(work / "out");
  REQUIRE(before.count("thermo.csv"));
  REQUIRE(before.count("summary.json"));
  const Run r = run_kdem({"run", "scene.toml", "--out", "out", "--restart", "out", "--set",
                          "domain.box=[[0.0, 0.007], [0.0, 0.0065], [0.0, 0.0065]]"});
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("box or periodicity differs"));
  CHECK(snapshot(work / "out") == before);
}

TEST_CASE("restart overrides of the time step or of what sets it are refused, not ignored", "[faults][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("overrides", gas_scene(60));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out"}).status == 0);
  const auto before = snapshot(work / "out");
  for (const std::string set : {"run.dt=1e-9", "contact.kn=2e10", "domain.gravity=[0.0, 0.0, -9.81]"}) {
    const Run r = run_kdem({"run", "scene.toml", "--out", "out", "--restart", "out/checkpoint-30.h5", "--set", set});
    INFO(set << ": " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring(set.rfind("domain", 0) == 0 ? "the checkpoint was written with gravity"
                                                                    : "the checkpoint was written with dt = "));
  }
  CHECK(snapshot(work / "out") == before);
  // What a restart honours: a longer run and other output settings.
  const Run r = run_kdem({"run", "scene.toml", "--out", "longer", "--restart", "out", "--set", "run.steps=90", "--set",
                          "run.thermo_every=5"});
  INFO(r.err);
  CHECK(r.status == 0);
  CHECK(lines(work / "longer/thermo.csv").back().rfind("90,", 0) == 0);
}

TEST_CASE("a restart into the run's own folder leaves it as one uninterrupted run does", "[faults][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("own_folder", gas_scene(240));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "straight"}).status == 0);
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out", "--set", "run.steps=150"}).status == 0);
  // The docs' example: restart from the folder's newest checkpoint (step 150) into itself.
  const Run r = run_kdem({"run", "scene.toml", "--out", "out", "--restart", "out"});
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(lines(work / "out/thermo.csv") == lines(work / "straight/thermo.csv"));
  test::require_same_datasets(work / "straight/series.h5", work / "out/series.h5");
  test::require_same_datasets(work / "straight/checkpoint-240.h5", work / "out/checkpoint-240.h5");
}

TEST_CASE("a restart from another run's checkpoint is announced and does not mix the series", "[faults][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("identity", gas_scene(60));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out"}).status == 0);  // run A: checkpoints 30, 60
  // Run B, same scene text, into the same folder: no checkpoint of its own.
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out", "--set", "run.steps=20", "--set", "output.checkpoint_every=0"})
              .status == 0);
  const Run r = run_kdem({"run", "scene.toml", "--out", "out", "--restart", "out/checkpoint-30.h5"});
  INFO(r.err);
  CHECK(r.status == 0);
  CHECK_THAT(r.err, ContainsSubstring("out was last written by run "));
  CHECK_THAT(r.err, ContainsSubstring("the series was written by another run than the checkpoint's"));
  // The series holds run A's frames from the restart step on, none of run B's.
  for (const auto& [path, bytes] : test::hdf5_datasets(work / "out/series.h5")) {
    INFO(path);
    CHECK(std::stol(path.substr(path.find('/') + 1, 12)) >= 30);
  }
  CHECK(fs::exists(work / "out/series.h5.other-run"));
}

TEST_CASE("a runaway grain in a periodic box stops the run with exit 3, no hang", "[faults][numerics]") {
  // Gravity of 1e250 m/s^2: positions of ~1e240 m after a step (finite, far outside the box).
  std::string text = test::periodic_gas({50, 5, "0.0065", "-1.0e250", 30});
  text.replace(text.find("dt = \"auto\""), 11, "dt = 1.0e-6");
  use_dir("runaway", text);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = spawn({"run", "scene.toml", "--out", "out"});
  int st = 0;
  while (waitpid(pid, &st, WNOHANG) == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (waitpid(pid, &st, WNOHANG) == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &st, 0);
    FAIL("kdem did not stop within 30 s");
  }
  const std::string err = test::slurp(work / "stderr.txt");
  INFO(err);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 3);
  CHECK_THAT(err, ContainsSubstring("ran away along periodic z"));
}

#if KDEM_HAVE_HDF5
namespace {
// Rewrite one dataset or attribute of a copy of a checkpoint.
void set_tags(const fs::path& file, const std::vector<std::int64_t>& tags) {
  const kdem::Comm self = kdem::Comm::self();
  kdem::h5::File f = kdem::h5::File::open_write(file.string(), self);
  kdem::h5::remove(f, f.id(), "grains/tag");
  kdem::h5::write_rows<std::int64_t>(f, f.id(), "grains/tag", tags.data(), static_cast<std::int64_t>(tags.size()), 0,
                                     kdem::h5::Filter::checksum);
  f.close();
}
}  // namespace

TEST_CASE("crafted checkpoints are refused like any other grain source", "[faults][checkpoint]") {
  use_dir("crafted", gas_scene(60));
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "out"}).status == 0);
  const fs::path good = work / "out/checkpoint-60.h5";
  const auto n = static_cast<std::size_t>(kdem::inspect_checkpoint(good.string()).grains);
  std::vector<std::int64_t> tags(n);
  for (std::size_t i = 0; i < n; ++i) tags[i] = static_cast<std::int64_t>(i);
  struct Case {
    std::string name, expect;
    std::function<void(const fs::path&)> damage;
  };
  const std::vector<Case> cases = {
      {"duplicate", "tag 3 is already used by grain 3",
       [&](const fs::path& p) {
         auto t = tags;
         t[7] = 3;
         set_tags(p, t);
       }},
      {"negative", "tag must be non-negative",
       [&](const fs::path& p) {
         auto t = tags;
         t[5] = -4;
         set_tags(p, t);
       }},
      {"nan_time", "inconsistent header",
       [&](const fs::path& p) {
         kdem::h5::File f = kdem::h5::File::open_write(p.string(), kdem::Comm::self());
         kdem::h5::write_attribute(f, f.id(), "time", std::nan(""));
         f.close();
       }},
      {"huge", "grains needs about",
       [&](const fs::path& p) {
         kdem::h5::File f = kdem::h5::File::open_write(p.string(), kdem::Comm::self());
         kdem::h5::Id g = kdem::h5::open_group(f, f.id(), "grains");
         kdem::h5::write_attribute(f, g, "count", static_cast<std::int64_t>(1000000000));
         g.reset();
         f.close();
       }},
  };
  for (const auto& c : cases) {
    const fs::path bad = work / (c.name + ".h5");
    fs::copy_file(good, bad, fs::copy_options::overwrite_existing);
    c.damage(bad);
    const Run r = run_kdem({"run", "scene.toml", "--out", "re_" + c.name, "--restart", bad.filename().string()});
    INFO(c.name << ": " << r.err);
    CHECK(r.status == 2);
    CHECK_THAT(r.err, ContainsSubstring(c.expect));
  }
}

TEST_CASE("an HDF5 grain file declaring 2e9 rows (sparse) exits 2 with the memory it would need", "[faults][memory]") {
#ifdef KDEM_TEST_ASAN
  SKIP("built with AddressSanitizer: an address-space limit cannot be injected");
#endif
  use_dir("sparse", "");
  {
    const kdem::Comm self = kdem::Comm::self();
    kdem::h5::File f = kdem::h5::File::create((work / "sparse.h5").string(), self);
    const hsize_t dims[2] = {2000000000ULL, 3}, chunk[2] = {1024, 3};
    kdem::h5::Id space(H5Screate_simple(2, dims, nullptr), H5Sclose);
    kdem::h5::Id plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(plist, 2, chunk);
    kdem::h5::Id d(H5Dcreate2(f.id(), "position", H5T_IEEE_F64LE, space, H5P_DEFAULT, plist, H5P_DEFAULT), H5Dclose);
    const hsize_t rdims[1] = {2000000000ULL}, rchunk[1] = {1024};
    kdem::h5::Id rspace(H5Screate_simple(1, rdims, nullptr), H5Sclose);
    kdem::h5::Id rplist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(rplist, 1, rchunk);
    kdem::h5::Id rd(H5Dcreate2(f.id(), "radius", H5T_IEEE_F64LE, rspace, H5P_DEFAULT, rplist, H5P_DEFAULT), H5Dclose);
    d.reset();
    rd.reset();
    f.close();
  }
  std::string text = gas_scene(10);
  text.replace(text.find("[grains.generate]"), std::string("[grains.generate]").size(), "[unused]");
  text = text.substr(0, text.find("[unused]"));
  text = text.substr(0, text.find("[grains]")) + "[grains]\nmaterial = \"glass\"\nfile = \"sparse.h5\"\n";
  std::ofstream(work / "scene.toml") << text;
  const Run r = check_under_2500_mib({});
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("sparse.h5: dataset 'position' needs about 44.7 GiB of memory, only"));
}
#endif

TEST_CASE("ten million grains under a 2.5 GB memory limit exit 2 with both figures", "[faults][memory]") {
#ifdef KDEM_TEST_ASAN
  SKIP("built with AddressSanitizer: an address-space limit cannot be injected");
#endif
  use_dir("ten_million", gas_scene(10));
  const Run r = check_under_2500_mib(
      {"--set", "grains.generate.count=10000000", "--set", "domain.box=[[0.0, 0.2], [0.0, 0.2], [0.0, 0.2]]"});
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK_THAT(r.err, ContainsSubstring("count = 10000000: the grains and their simulation state needs about 3.2 GiB of "
                                      "memory, only"));
  CHECK_THAT(r.err, ContainsSubstring("is available"));
}

// Every file under dir/vtk with its bytes (the VTK frames and .pvd collections).
std::map<std::string, std::string> vtk_files(const fs::path& dir) {
  return fs::is_directory(dir / "vtk") ? snapshot(dir / "vtk") : std::map<std::string, std::string>{};
}

// The steps of the frames of a series file, in order.
std::vector<long> series_steps(const fs::path& file) {
  std::vector<long> out;
  for (const auto& [path, bytes] : test::hdf5_datasets(file))
    if (path.size() > 19 && path.compare(path.size() - 4, 4, "/tag") == 0) out.push_back(std::stol(path.substr(7, 12)));
  return out;
}

TEST_CASE("the last step gets every output, once; a run continued from it ends as a longer one", "[faults][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  // A closed box (walls, bonds) and the periodic gas; VTK frames every 20 steps when built with VTK.
  const std::string walls = test::bonded_block(150, 5, "-9.81", "3.0e3") + R"(
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
[output]
dir = "out"
checkpoint_every = 30
checkpoint_keep = 20
series_every = 10
series_fields = ["tag", "position", "velocity", "radius", "contacts", "stress"]
)";
  for (const bool periodic : {false, true}) {
    INFO((periodic ? "periodic gas" : "closed box"));
    use_dir(periodic ? "last_step_gas" : "last_step_walls",
            (periodic ? gas_scene(150) : walls) + (KDEM_HAVE_VTK ? "vtk_every = 20\n" : ""));
    REQUIRE(run_kdem({"run", "scene.toml", "--out", "straight"}).status == 0);
    // Ends off every interval (95): its last frames and checkpoint are written at 95.
    REQUIRE(run_kdem({"run", "scene.toml", "--out", "out", "--set", "run.steps=95"}).status == 0);
    CHECK(fs::exists(work / "out/checkpoint-95.h5"));
    CHECK(series_steps(work / "out/series.h5") == std::vector<long>{0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 95});
    if (KDEM_HAVE_VTK) {
      CHECK(fs::exists(work / "out/vtk/grains_95.vtp"));
      CHECK_THAT(test::slurp(work / "out/vtk/grains.pvd"), ContainsSubstring("grains_95.vtp"));
    }
    // Ends on the intervals (90): each output once.
    REQUIRE(run_kdem({"run", "scene.toml", "--out", "on", "--set", "run.steps=90"}).status == 0);
    CHECK(series_steps(work / "on/series.h5") == std::vector<long>{0, 10, 20, 30, 40, 50, 60, 70, 80, 90});
    // Continued from the last checkpoint (95) to 150 in its own folder: the frame of step 95 is
    // off the intervals and dropped; everything else as the uninterrupted run.
    const Run r = run_kdem({"run", "scene.toml", "--out", "out", "--restart", "out"});
    INFO(r.err);
    REQUIRE(r.status == 0);
    CHECK(lines(work / "out/thermo.csv") == lines(work / "straight/thermo.csv"));
    CHECK(test::hdf5_datasets(work / "out/series.h5") == test::hdf5_datasets(work / "straight/series.h5"));
    CHECK(vtk_files(work / "out") == vtk_files(work / "straight"));
    test::require_same_datasets(work / "straight/checkpoint-150.h5", work / "out/checkpoint-150.h5");
  }
}

TEST_CASE("kill -9 at random moments, then restarts: every run ends as the uninterrupted one", "[faults][kill]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  const char* env = std::getenv("KDEM_KILL_TRIALS");
  const int trials = env ? std::atoi(env) : 50;
  // VTK frames too (when built with VTK), on steps that are not checkpoint steps.
  use_dir("kill_loop", gas_scene(900, 40) + (KDEM_HAVE_VTK ? "vtk_every = 100\n" : ""));
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "ref"}).status == 0);
  const long run_ms = static_cast<long>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count());
  const auto ref_thermo = lines(work / "ref/thermo.csv");
  REQUIRE(ref_thermo.size() == 92);
  const auto ref_frames = test::hdf5_datasets(work / "ref/series.h5");
  REQUIRE(ref_frames.size() == 91 * 4);  // frames 0, 10, ..., 900 of 4 fields
  const auto ref_vtk = vtk_files(work / "ref");
  std::mt19937 rng(2612);
  std::uniform_int_distribution<long> delay_ms(1, std::max<long>(20, run_ms));
  int killed = 0, restarts = 0, fresh = 0;
  std::vector<std::string> failed_reruns;  // a rerun that did not end with exit 0
  for (int trial = 0; trial < trials; ++trial) {
    const std::string out = "k" + std::to_string(trial);
    const pid_t pid = spawn({"run", "scene.toml", "--out", out});
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(pid, SIGKILL);
    Run r = finish(pid);
    if (r.status == 128 + SIGKILL) ++killed;
    // Continue as a user would: from the folder's newest checkpoint, or anew without one.
    for (int attempt = 0; r.status != 0 && attempt < 3; ++attempt) {
      if (attempt > 0)
        failed_reruns.push_back("trial " + std::to_string(trial) + ": exit " + std::to_string(r.status) + ": " + r.err);
      if (kdem::latest_checkpoint((work / out).string()).empty()) {
        r = run_kdem({"run", "scene.toml", "--out", out});
        ++fresh;
      } else {
        r = run_kdem({"run", "scene.toml", "--out", out, "--restart", out});
        ++restarts;
      }
    }
    INFO("trial " << trial << ": " << r.err);
    REQUIRE(r.status == 0);
    CHECK(r.err.find("set aside") == std::string::npos);  // nothing of the killed run is lost
    CHECK(lines(work / out / "thermo.csv") == ref_thermo);
    CHECK(test::hdf5_datasets(work / out / "series.h5") == ref_frames);
    CHECK(vtk_files(work / out) == ref_vtk);
    CHECK_FALSE(fs::exists(work / out / "series.h5.frames"));
    test::require_same_datasets(work / "ref/checkpoint-900.h5", work / out / "checkpoint-900.h5");
  }
  WARN(trials << " trials: " << killed << " killed while running, " << restarts << " restarts, " << fresh
              << " fresh reruns (no checkpoint yet); uninterrupted run " << run_ms << " ms");
  for (const auto& f : failed_reruns) WARN(f);
  CHECK(failed_reruns.empty());  // one rerun after a kill is enough
}

TEST_CASE("kill -9 while the finished series is assembled: a restart loses no frame", "[faults][kill]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  // 601 frames, so that removing the frames folder after series.h5 is in place takes a while;
  // each attempt kills the run as soon as series.h5 appears (between the assembly and the
  // exit), then restarts it from its last checkpoint: series.h5 must hold every frame.
  std::string text = gas_scene(600, 40);
  text.replace(text.find("series_every = 10"), 17, "series_every = 1");
  use_dir("kill_assembly", text);
  REQUIRE(run_kdem({"run", "scene.toml", "--out", "ref"}).status == 0);
  const auto ref_frames = test::hdf5_datasets(work / "ref/series.h5");
  REQUIRE(ref_frames.size() == 601 * 4);
  int landed = 0;  // kills that hit the window after series.h5 appeared
  for (int attempt = 0; attempt < 8 && landed < 3; ++attempt) {
    const std::string out = "a" + std::to_string(attempt);
    const pid_t pid = spawn({"run", "scene.toml", "--out", out});
    const fs::path series = work / out / "series.h5";
    int status = 0;
    while (!fs::exists(series) && waitpid(pid, &status, WNOHANG) == 0)
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    kill(pid, SIGKILL);
    const Run r = finish(pid);
    if (r.status != 128 + SIGKILL) continue;  // it had ended already
    ++landed;
    INFO("attempt " << attempt);
    const Run again = run_kdem({"run", "scene.toml", "--out", out, "--restart", out});
    REQUIRE(again.status == 0);
    CHECK(test::hdf5_datasets(series) == ref_frames);
    CHECK_FALSE(fs::exists(work / out / "series.h5.frames"));
    CHECK_FALSE(fs::exists(work / out / "series.h5.frames.done"));
  }
  CHECK(landed > 0);
}
