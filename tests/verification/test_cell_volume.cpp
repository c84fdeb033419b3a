// Per-grain cell volumes (io/cell_volume, the series field "cell_volume") against Voro++'s
// container_poly (radical tessellation; an independent code, test-only oracle) for the same
// grains in the same container, grain by grain, and the closed form of a tiling: the volumes
// sum to the container's volume. The containers of the documented rule: the domain box (no
// walls, no periodic axis), a fully periodic box (the periodic images close the cells; cells
// that reach beyond the ghost layer are recomputed with the gathered set), walls on z with
// periodic x and y (the z extent is the walls'), and a membrane on x and y (its container: the
// grains' sphere extent) with walls on z. Then end to end: a run with
// series_fields = ["tag", "cell_volume"] writes the same volumes into DIR/series.h5.
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <voro++/voro++.hh>

#include "core/kdem_config.hpp"
#include "io/build_simulation.hpp"
#include "io/cell_volume.hpp"
#include "io/checkpoint.hpp"
#include "io/run_outputs.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/io_test_support.hpp"

using namespace kdem;
namespace fs = std::filesystem;

namespace {

// 150 polydisperse grains (radius 0.3..0.7 mm, a 2.3:1 ratio, so the radical planes are far
// from the bisectors) in an 8 mm box. `extra` adds walls, periodic flags, output.
std::string scene_text(const std::string& periodic, const std::string& extra) {
  return R"(
[run]
dt = "auto"
steps = 20
thermo_every = 10
seed = 17

[domain]
box = [[0.0, 0.008], [0.0, 0.008], [0.0, 0.008]]
periodic = )" +
         periodic + R"(
gravity = [0.0, 0.0, 0.0]

)" + test::glass_material() +
         test::hooke_contact("1.0e4", "2857.0", "50.0", "20.0") + R"(
[grains]
material = "glass"

[grains.generate]
count = 150
radius = { distribution = "uniform", min = 0.3e-3, max = 0.7e-3 }
region = [[0.0005, 0.0075], [0.0005, 0.0075], [0.0005, 0.0075]]
method = "random-loose"
velocity_rms = 0.05
)" + extra;
}

struct Grains {
  std::vector<long> tag;
  std::vector<double> x, y, z, r;
};

Grains owned(const Simulation& sim) {
  const Particles& p = sim.particles();
  const int n = p.n_local;
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  Grains g;
  for (int i = 0; i < n; ++i) {
    g.tag.push_back(static_cast<long>(ht(i)));
    g.x.push_back(hx(i, 0));
    g.y.push_back(hx(i, 1));
    g.z.push_back(hx(i, 2));
    g.r.push_back(hr(i));
  }
  return g;
}

// Voro++'s radical cell volume of every grain (index = row of g).
std::vector<double> voro_volumes(const Grains& g, const CellVolumeContainer& c) {
  const int n = static_cast<int>(g.tag.size());
  voro::container_poly con(c.lo[0], c.hi[0], c.lo[1], c.hi[1], c.lo[2], c.hi[2], 4, 4, 4, c.periodic[0], c.periodic[1],
                           c.periodic[2], 8);
  for (int i = 0; i < n; ++i) con.put(i, g.x[i], g.y[i], g.z[i], g.r[i]);
  std::vector<double> v(n, -1.0);
  voro::c_loop_all cl(con);
  voro::voronoicell cell;
  if (cl.start()) do {
      if (con.compute_cell(cell, cl)) v[cl.pid()] = cell.volume();
    } while (cl.inc());
  return v;
}

// Volumes vs Voro++ (relative 1e-9 of the mean cell) and their sum vs the container.
void check_against_voro(const Simulation& sim, CellVolumes& cells, const CellVolumeContainer& expected) {
  const std::vector<double>& v = cells.compute(sim);
  const CellVolumeContainer& c = cells.container();
  for (int d = 0; d < 3; ++d) {
    CHECK(c.periodic[d] == expected.periodic[d]);
    CHECK(std::abs(c.lo[d] - expected.lo[d]) < 1e-15);
    CHECK(std::abs(c.hi[d] - expected.hi[d]) < 1e-15);
  }
  const Grains g = owned(sim);
  REQUIRE(v.size() == g.tag.size());
  const std::vector<double> ref = voro_volumes(g, c);
  const double mean = c.volume() / static_cast<double>(v.size());
  double sum = 0, worst = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    INFO("grain " << g.tag[i]);
    REQUIRE(ref[i] > 0);
    sum += v[i];
    worst = std::max(worst, std::abs(v[i] - ref[i]) / mean);
  }
  INFO("cells recomputed with the gathered set: " << cells.recomputed() << "; worst |V - V_voro++| / V_mean = " << worst
                                                  << "; sum / container = " << sum / c.volume());
  CHECK(worst < 1e-9);
  CHECK(std::abs(sum / c.volume() - 1) < 1e-12);
}

// The scene (periodic flags, extra sections) after 20 steps, against Voro++ in `expected`.
long check_scene(const std::string& periodic, const std::string& extra, const CellVolumeContainer& expected) {
  Scene scene = read_scene_text(scene_text(periodic, extra), "cells.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  sim->run(20);
  CellVolumes cells;
  check_against_voro(*sim, cells, expected);
  return cells.recomputed();
}

// A floor and a lid inside the 8 mm box.
const char* z_walls = R"(
[[wall]]
name = "floor"
axis = "z"
side = "lo"
position = 0.0002
[[wall]]
name = "lid"
axis = "z"
side = "hi"
position = 0.0078
)";

CellVolumeContainer box(std::array<real, 3> lo, std::array<real, 3> hi, std::array<bool, 3> periodic) {
  CellVolumeContainer c;
  c.lo = lo;
  c.hi = hi;
  c.periodic = periodic;
  return c;
}

}  // namespace

TEST_CASE("cell volumes: domain box, no walls, no periodic axis", "[io][cell_volume]") {
  // One rank, no periodic axis: every grain is known, nothing is recomputed.
  CHECK(check_scene("[false, false, false]", "", box({0, 0, 0}, {0.008, 0.008, 0.008}, {false, false, false})) == 0);
}

TEST_CASE("cell volumes: fully periodic box (the cells tile the period)", "[io][cell_volume]") {
  check_scene("[true, true, true]", "", box({0, 0, 0}, {0.008, 0.008, 0.008}, {true, true, true}));
}

TEST_CASE("cell volumes: walls on z, periodic x and y", "[io][cell_volume]") {
  check_scene("[true, true, false]", z_walls, box({0, 0, 0.0002}, {0.008, 0.008, 0.0078}, {true, true, false}));
}

TEST_CASE("cell volumes: membrane on x and y (its container), walls on z", "[io][cell_volume][membrane]") {
  // container = "auto": on the membrane's axes the container is the grains' sphere extent, as
  // the membrane stage's own tessellation; z is closed by the walls.
  const std::string extra = std::string(z_walls) + R"(
[membrane]
container = "auto"
pressure = [1.0e3, 1.0e3, "none"]
update_every = 5
)";
  Scene scene = read_scene_text(scene_text("[false, false, false]", extra), "cells_membrane.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  sim->run(20);
  const Grains g = owned(*sim);
  CellVolumeContainer expected = box({1, 1, 0.0002}, {-1, -1, 0.0078}, {false, false, false});
  for (std::size_t i = 0; i < g.tag.size(); ++i) {
    expected.lo[0] = std::min(expected.lo[0], g.x[i] - g.r[i]);
    expected.hi[0] = std::max(expected.hi[0], g.x[i] + g.r[i]);
    expected.lo[1] = std::min(expected.lo[1], g.y[i] - g.r[i]);
    expected.hi[1] = std::max(expected.hi[1], g.y[i] + g.r[i]);
  }
  CellVolumes cells;
  check_against_voro(*sim, cells, expected);
}

#if KDEM_HAVE_HDF5
TEST_CASE("cell volumes in the HDF5 series match Voro++", "[io][cell_volume][series]") {
  const fs::path d = test::fresh_dir("kdem_test_cell_volume_series");
  const std::string output =
      "\n[output]\ndir = \"" + d.string() + "\"\nseries_every = 10\nseries_fields = [\"tag\", \"cell_volume\"]\n";
  Scene scene = read_scene_text(scene_text("[false, false, false]", output), "cells_series.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  {
    RunOutputs out(scene, *sim);
    out.start(*sim);
    for (int k = 0; k < 20; ++k) {
      sim->step();
      out.after_step(*sim);
    }
    out.finish(*sim);
  }
  const auto by_name = test::hdf5_datasets(d / "series.h5");
  for (const char* frame : {"000000000000", "000000000010", "000000000020"})
    REQUIRE(by_name.count(std::string("frames/") + frame + "/cell_volume") == 1);
  auto doubles = [&](const std::string& name) { return test::bytes_as<double>(by_name.at(name)); };
  auto ints = [&](const std::string& name) { return test::bytes_as<std::int64_t>(by_name.at(name)); };
  const std::vector<double> vol = doubles("frames/000000000020/cell_volume");
  const std::vector<std::int64_t> tags = ints("frames/000000000020/tag");
  const std::vector<double> box = doubles("frames/000000000020/cell_volume_container");
  REQUIRE(box.size() == 6);
  REQUIRE(vol.size() == 150);
  REQUIRE(tags.size() == 150);
  CellVolumeContainer c;
  for (int k = 0; k < 3; ++k) {
    c.lo[k] = box[k];
    c.hi[k] = box[3 + k];
  }
  CHECK(c.volume() == 0.008 * 0.008 * 0.008);
  // The run's final state is that of step 20: Voro++ on its grains, matched by tag.
  const Grains g = owned(*sim);
  const std::vector<double> ref = voro_volumes(g, c);
  std::map<long, double> ref_by_tag;
  for (std::size_t i = 0; i < g.tag.size(); ++i) ref_by_tag[g.tag[i]] = ref[i];
  double sum = 0, worst = 0;
  for (std::size_t i = 0; i < vol.size(); ++i) {
    sum += vol[i];
    worst = std::max(worst, std::abs(vol[i] - ref_by_tag.at(static_cast<long>(tags[i]))) / (c.volume() / 150));
  }
  INFO("worst |V - V_voro++| / V_mean = " << worst);
  CHECK(worst < 1e-9);
  CHECK(std::abs(sum / c.volume() - 1) < 1e-12);
  fs::remove_all(d);
}
#endif
