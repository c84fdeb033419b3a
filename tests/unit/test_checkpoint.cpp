// Checkpoints through the library (io/checkpoint): bit-for-bit restart of a periodic Hooke
// scene with contact history, round trip of every dataset, keep-K pruning, and every way a
// checkpoint can be unusable (truncated, corrupted, mismatched) -> kdem::InputError with a
// message, never a crash.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "contact/bond_stage.hpp"
#include "core/error.hpp"
#include "core/pair_state.hpp"
#include "io/bond_events.hpp"
#include "io/build_simulation.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "io/series.hpp"
#include "tests/support/io_test_support.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

namespace {

// A dense, agitated, fully periodic gas: many collisions, grains wrap across every face, and
// the Hooke law keeps tangential history (tests/support/scene_texts.hpp).
const std::string scene_text = test::periodic_gas({200, 11, "0.0065", "-9.81", 120});

// Bonded grains between two z walls under servo control (walls: stage state and per-grain aux
// history; bonds: a second pair state, bond counts in the stage state).
const std::string bonded_walls_text = test::bonded_block(100, 10, "-9.81", "3.0e3") + R"(
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0
servo = { stress = 2.0e3, gain = "auto", max_speed = 0.05 }
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.0084
servo = { stress = 2.0e3, gain = "auto", max_speed = 0.05 }
)";

using test::bytes_as;
using test::require_same_datasets;

fs::path work_dir(const std::string& name) { return test::fresh_dir("kdem_test_checkpoint_" + name); }

Scene make_scene(const std::vector<std::string>& sets = {}) { return read_scene_text(scene_text, "gas.toml", sets); }

std::string thermo_line(Simulation& sim) {
  std::ostringstream os;
  os.precision(17);
  for (const auto& [name, v] : sim.thermo_values()) os << name << "=" << v << " ";
  return os.str();
}

bool has_history(const Simulation& sim) {
  for (const auto& s : sim.stages())
    for (PairState* ps : s->pair_states()) {
      auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), ps->values);
      for (std::size_t k = 0; k < h.span(); ++k)
        if (h.data()[k] != 0) return true;
    }
  return false;
}

#ifndef KDEM_PYTHON3
#define KDEM_PYTHON3 ""
#endif
// Edit a checkpoint with h5py (Debian's python3-h5py): the corruptions a user could make.
void python(const std::string& code) {
  if (std::string(KDEM_PYTHON3).empty()) SKIP("no python3 with h5py");
  const fs::path script = test::scratch_path("kdem_test_checkpoint_edit.py");
  std::ofstream(script) << code;
  REQUIRE(std::system((std::string(KDEM_PYTHON3) + " " + script.string()).c_str()) == 0);
}

}  // namespace

TEST_CASE("restart is bit for bit: 2N straight vs N + restart + N (periodic Hooke, history)", "[io][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("bitwise");
  const long N = 60;
  Scene scene = make_scene();
  std::vector<std::string> straight_rows, restart_rows;
  {
    auto sim = build_simulation(scene);
    sim->setup();
    for (long k = 0; k < N; ++k) sim->step();
    sim->rebuild_now();  // the checkpoint's rebuild: part of both runs' sequence
    write_checkpoint((d / "a_60.h5").string(), *sim, scene);
    REQUIRE(has_history(*sim));
    for (long k = 0; k < N; ++k) {
      sim->step();
      straight_rows.push_back(thermo_line(*sim));
    }
    sim->rebuild_now();
    write_checkpoint((d / "a_120.h5").string(), *sim, scene);
  }
  {
    auto sim = build_simulation(scene);
    const CheckpointInfo info = read_checkpoint((d / "a_60.h5").string(), *sim, scene);
    CHECK(info.step == N);
    CHECK(info.notes.empty());
    CHECK(sim->current_step() == N);
    for (long k = 0; k < N; ++k) {
      sim->step();
      restart_rows.push_back(thermo_line(*sim));
    }
    sim->rebuild_now();
    write_checkpoint((d / "b_120.h5").string(), *sim, scene);
  }
  REQUIRE(straight_rows.size() == restart_rows.size());
  for (std::size_t k = 0; k < straight_rows.size(); ++k) {
    INFO("step " << N + 1 + static_cast<long>(k));
    REQUIRE(straight_rows[k] == restart_rows[k]);
  }
  require_same_datasets((d / "a_120.h5").string(), (d / "b_120.h5").string());
}

TEST_CASE("checkpoint round trip: every dataset survives write -> read -> write", "[io][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("roundtrip");
  Scene scene = make_scene();
  auto sim = build_simulation(scene);
  sim->setup();
  sim->run(40);
  sim->rebuild_now();
  write_checkpoint((d / "one.h5").string(), *sim, scene);
  auto again = build_simulation(scene);
  read_checkpoint((d / "one.h5").string(), *again, scene);
  write_checkpoint((d / "two.h5").string(), *again, scene);
  require_same_datasets((d / "one.h5").string(), (d / "two.h5").string());
  // What the round trip covers: all grain fields, the history, the scene text.
  std::vector<std::string> names;
  for (const auto& [n, bytes] : hdf5_dataset_bytes((d / "one.h5").string())) names.push_back(n);
  for (const char* want :
       {"grains/x", "grains/v", "grains/w", "grains/f", "grains/torque", "grains/radius", "grains/mass",
        "grains/inertia", "grains/material", "grains/tag", "grains/group_mask", "stages/0/pair_state_0/keys",
        "stages/0/pair_state_0/values", "scene_text", "domain/box", "domain/periodic", "domain/gravity"}) {
    INFO(want);
    CHECK(std::find(names.begin(), names.end(), want) != names.end());
  }
  const CheckpointInfo info = inspect_checkpoint((d / "one.h5").string());
  CHECK(info.step == 40);
  CHECK(info.grains == 120);
  CHECK(info.scene_text == scene_text);
  CHECK(info.stages == std::vector<std::string>{"pair:hooke"});
}

TEST_CASE("checkpoint round trip with servo walls and bonds: stage state, aux, bond state", "[io][checkpoint][bond]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("roundtrip_bonds");
  fs::create_directories(d / "out");  // the scene's [output] dir (bond_events.csv)
  const Scene scene = read_scene_text(bonded_walls_text, (d / "bonded.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  sim->run(60);
  prepare_checkpoint(*sim);  // rebuild + publish the bond events of the last steps
  write_checkpoint((d / "one.h5").string(), *sim, scene);
  auto again = build_simulation(scene);
  read_checkpoint((d / "one.h5").string(), *again, scene);
  write_checkpoint((d / "two.h5").string(), *again, scene);
  require_same_datasets((d / "one.h5").string(), (d / "two.h5").string());
  std::map<std::string, std::vector<unsigned char>> data;
  for (auto& [n, bytes] : hdf5_dataset_bytes((d / "one.h5").string())) data[n] = bytes;
  std::string all;
  for (const auto& [n, b] : data) all += n + " ";
  INFO(all);
  // Grain fields hold the simulation's values (not only the same bytes twice).
  {
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().x);
    const auto x = bytes_as<double>(data.at("grains/x"));
    REQUIRE(x.size() == 64 * 3);
    for (int i = 0; i < 64; ++i)
      for (int c = 0; c < 3; ++c) CHECK(x[static_cast<std::size_t>(i) * 3 + c] == hx(i, c));
  }
  // Per-grain aux (wall history), the walls' own state, two pair states (contacts, bonds).
  bool aux = false, wall_state = false, bond_values = false;
  for (const auto& [n, b] : data) {
    aux = aux || n.rfind("grains/aux/", 0) == 0;
    wall_state = wall_state || (n.rfind("stages/", 0) == 0 && n.find("/state/") != std::string::npos);
    if (n.find("pair_state_1/values") != std::string::npos) {
      // Bond entries: 9 reals each, the intact flag first; every bond of the lattice (144) was
      // installed and the stored ones are intact or hold a contact's value.
      const auto v = bytes_as<double>(b);
      REQUIRE(v.size() % 9 == 0);
      long intact = 0;
      for (std::size_t k = 0; k < v.size(); k += 9) intact += v[k] == 1.0;
      BondedStage* bs = sim->find_stage<BondedStage>();
      REQUIRE(bs);
      CHECK(intact == bs->bond_counts(*sim).intact);
      bond_values = true;
    }
  }
  CHECK(aux);
  CHECK(wall_state);
  CHECK(bond_values);
  // The restored simulation continues as the original does (same next step).
  sim->step();
  again->step();
  CHECK(thermo_line(*sim) == thermo_line(*again));
}

TEST_CASE("time series: every field reads back with the simulation's values", "[io][series]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("series");
  fs::create_directories(d / "out");
  const Scene scene = read_scene_text(bonded_walls_text, (d / "bonded.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  {
    SeriesWriter series(d.string(), series_field_names(), sim->comm());
    series.write(*sim);
    sim->run(40);
    series.write(*sim);
    series.finish();
  }
  CHECK_FALSE(fs::exists(d / "series.h5.tmp"));
  CHECK_FALSE(fs::exists(d / "series.h5.frames"));
  std::map<std::string, std::vector<unsigned char>> data;
  for (auto& [n, bytes] : hdf5_dataset_bytes((d / "series.h5").string())) data[n] = bytes;
  std::string all;
  for (const auto& [n, b] : data) all += n + " ";
  INFO(all);
  const std::string f = "frames/000000000040/";
  const Particles& p = sim->particles();
  const int n = p.n_local;
  REQUIRE(n == 64);
  auto vec = [&](const char* name, const VecView& view) {
    INFO(name);
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), view);
    const auto v = bytes_as<double>(data.at(f + name));
    REQUIRE(v.size() == static_cast<std::size_t>(n) * 3);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) CHECK(v[static_cast<std::size_t>(i) * 3 + c] == h(i, c));
  };
  auto scal = [&](const char* name, const RealView& view) {
    INFO(name);
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), view);
    const auto v = bytes_as<double>(data.at(f + name));
    REQUIRE(v.size() == static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) CHECK(v[static_cast<std::size_t>(i)] == h(i));
  };
  vec("position", p.x);
  vec("velocity", p.v);
  vec("angular_velocity", p.w);
  vec("force", p.f);
  vec("torque", p.torque);
  scal("radius", p.radius);
  scal("mass", p.mass);
  scal("inertia", p.inertia);
  {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
    const auto v = bytes_as<std::int64_t>(data.at(f + "tag"));
    for (int i = 0; i < n; ++i) CHECK(v[static_cast<std::size_t>(i)] == h(i));
    auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), p.material);
    const auto vm = bytes_as<std::int32_t>(data.at(f + "material"));
    for (int i = 0; i < n; ++i) CHECK(vm[static_cast<std::size_t>(i)] == m(i));
    auto g = Kokkos::create_mirror_view_and_copy(HostSpace(), p.group_mask);
    const auto vg = bytes_as<std::uint32_t>(data.at(f + "group_mask"));
    for (int i = 0; i < n; ++i) CHECK(vg[static_cast<std::size_t>(i)] == g(i));
  }
  // Bond counts: at step 0 the lattice's 144 bonds, each counted at both grains (2 x 144);
  // a grain inside the 4 x 4 x 4 lattice has 6, a corner grain 3. Later: twice the intact count.
  {
    const auto c0 = bytes_as<std::int32_t>(data.at("frames/000000000000/bond_count"));
    long sum = 0;
    int six = 0, three = 0;
    for (auto c : c0) {
      sum += c;
      six += c == 6;
      three += c == 3;
    }
    CHECK(sum == 2 * 144);
    CHECK(six == 8);    // the 2 x 2 x 2 inner grains
    CHECK(three == 8);  // the corners
    const auto c1 = bytes_as<std::int32_t>(data.at(f + "bond_count"));
    long sum1 = 0;
    for (auto c : c1) sum1 += c;
    BondedStage* bs = sim->find_stage<BondedStage>();
    REQUIRE(bs);
    CHECK(sum1 == 2 * bs->bond_counts(*sim).intact);
    const auto mine = intact_bonds_per_grain(*sim);
    CHECK(std::vector<std::int32_t>(mine.begin(), mine.end()) == c1);
    // Contacts: every intact bond is a bonded contact record, each once (i < j).
    const auto bonded = bytes_as<std::uint8_t>(data.at(f + "contacts/bonded"));
    const auto ti = bytes_as<std::int64_t>(data.at(f + "contacts/tag_i"));
    const auto tj = bytes_as<std::int64_t>(data.at(f + "contacts/tag_j"));
    REQUIRE(ti.size() == bonded.size());
    long nb = 0;
    for (std::size_t k = 0; k < ti.size(); ++k) {
      nb += bonded[k];
      CHECK(ti[k] < tj[k]);
      if (k > 0) CHECK(std::make_pair(ti[k - 1], tj[k - 1]) < std::make_pair(ti[k], tj[k]));
    }
    CHECK(nb == bs->bond_counts(*sim).intact);
    CHECK(bytes_as<double>(data.at(f + "contacts/point")).size() == 3 * ti.size());
    CHECK(bytes_as<double>(data.at(f + "stress")).size() == static_cast<std::size_t>(n) * 9);
  }
  // Aux: the walls' per-grain history, by name.
  bool aux = false;
  for (const auto& [name, b] : data) aux = aux || name.rfind(f + "aux/", 0) == 0;
  CHECK(aux);
}

TEST_CASE("checkpoint schedule keeps the newest K and ignores .tmp files", "[io][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("keep");
  Scene scene = make_scene();
  auto sim = build_simulation(scene);
  sim->setup();
  CheckpointSchedule sched(d.string(), 5, 2);
  std::ofstream(d / "checkpoint-999.h5.tmp") << "partial";
  for (int k = 0; k < 20; ++k) {
    sim->step();
    if (sched.due(sim->current_step())) sched.write(*sim, scene);
  }
  CHECK(fs::exists(d / "checkpoint-15.h5"));
  CHECK(fs::exists(d / "checkpoint-20.h5"));
  CHECK_FALSE(fs::exists(d / "checkpoint-10.h5"));
  CHECK_FALSE(fs::exists(d / "checkpoint-5.h5"));
  CHECK_FALSE(fs::exists(d / "checkpoint-999.h5.tmp"));
  CHECK(latest_checkpoint(d.string()) == (d / "checkpoint-20.h5").string());
  std::ofstream(d / "checkpoint-25.h5.tmp") << "partial";  // a .tmp is never "the newest"
  CHECK(latest_checkpoint(d.string()) == (d / "checkpoint-20.h5").string());
}

TEST_CASE("unusable checkpoints are InputErrors with a clear message", "[io][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const fs::path d = work_dir("bad");
  Scene scene = make_scene();
  const std::string good = (d / "good.h5").string();
  {
    auto sim = build_simulation(scene);
    sim->setup();
    sim->run(30);
    sim->rebuild_now();
    write_checkpoint(good, *sim, scene);
  }
  auto restore = [&](const std::string& path, const Scene& sc) {
    auto sim = build_simulation(sc);
    read_checkpoint(path, *sim, sc);
  };
  auto copy = [&](const std::string& name) {
    const std::string p = (d / name).string();
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    return p;
  };
  const auto size = fs::file_size(good);

  SECTION("missing file") {
    CHECK_THROWS_WITH(restore((d / "nope.h5").string(), scene), ContainsSubstring("not an HDF5 file"));
  }
  SECTION("not HDF5 at all") {
    std::ofstream((d / "text.h5").string()) << "step,time\n1,2\n";
    CHECK_THROWS_AS(restore((d / "text.h5").string(), scene), InputError);
  }
  SECTION("truncated at several lengths") {
    for (double frac : {0.05, 0.3, 0.6, 0.9, 0.99}) {
      const std::string p = copy("trunc.h5");
      fs::resize_file(p, static_cast<std::uintmax_t>(static_cast<double>(size) * frac));
      INFO("kept " << frac << " of the file");
      CHECK_THROWS_AS(restore(p, scene), InputError);
    }
  }
  SECTION("corrupted bytes anywhere") {
    // One byte changed at offsets spread over the whole file, for two stage lists (the gas, and
    // the gas with one more stage): metadata is checksummed (superblock v2+, v2 object headers)
    // except what HDF5 1.8-format files leave unprotected (v1 B-tree chunk indexes, ...), every
    // dataset carries Fletcher32, and the content digest covers every value and attribute the
    // restart reads. So a corruption is either detected (InputError) or harmless (free space,
    // padding: the restored state is exactly the good one). An undetected change of the state
    // fails the test; a crash fails it too.
    for (const bool damping : {false, true}) {
      const Scene sc = damping ? read_scene_text(scene_text + "\n[damping]\nlocal = 0.1\n", "gas.toml") : scene;
      const std::string base = (d / (damping ? "good_damping.h5" : "good_gas.h5")).string();
      {
        auto sim = build_simulation(sc);
        sim->setup();
        sim->run(30);
        sim->rebuild_now();
        write_checkpoint(base, *sim, sc);
      }
      const std::string ref = (d / "ref_rewritten.h5").string();
      {
        auto sim = build_simulation(sc);
        read_checkpoint(base, *sim, sc);
        write_checkpoint(ref, *sim, sc);
      }
      const auto ref_data = hdf5_dataset_bytes(ref);
      const std::string bytes = test::slurp(base);
      const std::size_t n = bytes.size();
      int detected = 0, harmless = 0, tries = 0;
      const std::string p = (d / "corrupt.h5").string();
      for (std::size_t off = 0; off < n; off += n / 500 + 1) {
        std::string bad = bytes;
        bad[off] = static_cast<char>(bad[off] ^ (off % 2 ? 0x01 : 0xa5));  // one bit, or several
        std::ofstream(p, std::ios::binary | std::ios::trunc) << bad;
        ++tries;
        try {
          auto sim = build_simulation(sc);
          read_checkpoint(p, *sim, sc);
          const std::string again = (d / "corrupt_rewritten.h5").string();
          write_checkpoint(again, *sim, sc);
          INFO((damping ? "damping" : "gas") << ": corruption at byte " << off << " of " << n << " went undetected");
          REQUIRE(hdf5_dataset_bytes(again) == ref_data);
          ++harmless;
        } catch (const InputError&) {
          ++detected;
        }
      }
      INFO(detected << " detected, " << harmless << " harmless, of " << tries);
      CHECK(tries >= 490);
      CHECK(detected >= tries / 3);  // about half the file is headers and data; the rest is padding
    }
  }
  SECTION("wrong format version") {
    const std::string p = copy("version.h5");
    python("import h5py\nf = h5py.File('" + p + "', 'r+')\nf.attrs['format_version'] = 99\nf.close()\n");
    CHECK_THROWS_WITH(restore(p, scene), ContainsSubstring("format version 99"));
  }
  SECTION("wrong kdem version") {
    const std::string p = copy("kversion.h5");
    python("import h5py, numpy\nf = h5py.File('" + p +
           "', 'r+')\nf.attrs['kdem_version'] = numpy.bytes_(b'0.0.1')\nf.close()\n");
    CHECK_THROWS_WITH(restore(p, scene), ContainsSubstring("written by kdem 0.0.1"));
  }
  SECTION("missing dataset") {
    const std::string p = copy("missing.h5");
    python("import h5py\nf = h5py.File('" + p + "', 'r+')\ndel f['grains/v']\nf.close()\n");
    CHECK_THROWS_WITH(restore(p, scene), ContainsSubstring("grains/v' is missing"));
  }
  SECTION("grain count mismatch") {
    const std::string p = copy("count.h5");
    python("import h5py\nf = h5py.File('" + p + "', 'r+')\nf['grains'].attrs['count'] = 121\nf.close()\n");
    CHECK_THROWS_WITH(restore(p, scene), ContainsSubstring("121 grains"));
  }
  SECTION("incomplete file") {
    const std::string p = copy("incomplete.h5");
    python("import h5py\nf = h5py.File('" + p + "', 'r+')\ndel f.attrs['complete']\nf.close()\n");
    CHECK_THROWS_WITH(restore(p, scene), ContainsSubstring("incomplete checkpoint"));
  }
  SECTION("scene with other stages") {
    const Scene other = make_scene({"contact.law=\"hooke-no-history\""});
    CHECK_THROWS_WITH(restore(good, other), ContainsSubstring("stages"));
  }
  SECTION("scene with another box") {
    const Scene other = make_scene({"domain.box=[[0.0, 0.007], [0.0, 0.0065], [0.0, 0.0065]]"});
    CHECK_THROWS_WITH(restore(good, other), ContainsSubstring("box"));
  }
  SECTION("a compatible scene change is a note, not an error") {
    const Scene longer = read_scene_text(scene_text + "\n# longer run\n", "gas.toml", {"run.steps=400"});
    auto sim = build_simulation(longer);
    const CheckpointInfo info = read_checkpoint(good, *sim, longer);
    REQUIRE(info.notes.size() == 1);
    CHECK_THAT(info.notes[0], ContainsSubstring("scene text differs"));
  }
}
