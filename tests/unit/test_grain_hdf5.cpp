// HDF5 grain files ([grains] file = "*.h5", io/grain_hdf5.hpp): a kdem series' last frame gives
// back the simulation's grains bit for bit, a plain file with root datasets reads as the same
// grains from CSV do, and every malformed file is refused naming the file and the dataset.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "core/domain.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/grain_hdf5.hpp"
#include "io/grain_sources.hpp"
#include "io/scene_reader.hpp"
#include "io/series.hpp"
#include "tests/support/io_test_support.hpp"
#if KDEM_HAVE_HDF5
#include "io/hdf5_io.hpp"
#endif

using namespace kdem;
using namespace kdem::test;
using Catch::Matchers::ContainsSubstring;

#if KDEM_HAVE_HDF5
namespace {

fs::path work_dir(const std::string& name) { return fresh_dir("kdem_test_grain_hdf5_" + name); }

// The [grains] section of periodic_gas() replaced by a grain file.
std::string gas_from_file(const std::string& file) {
  std::string text = periodic_gas(GasScene{});
  const auto at = text.find("\n[grains]");
  REQUIRE(at != std::string::npos);
  return text.substr(0, at) + "\n[grains]\nmaterial = \"glass\"\nfile = \"" + file + "\"\n";
}

struct Datasets {
  std::map<std::string, std::vector<double>> reals;  // name -> values (cols given below)
  std::map<std::string, int> cols;
  std::map<std::string, std::vector<std::int64_t>> ints;
};

void write_file(const fs::path& path, const Datasets& d) {
  h5::File f = h5::File::create(path.string(), Comm::self());
  for (const auto& [name, v] : d.reals)
    h5::write_replicated(f, f.id(), name, v, d.cols.count(name) ? d.cols.at(name) : 0);
  for (const auto& [name, v] : d.ints) h5::write_replicated(f, f.id(), name, v);
  f.close();
}

std::string read_error(const fs::path& path) {
  try {
    (void)read_grain_hdf5(path.string(), MaterialList(2), 0);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("series frames of a deforming periodic cell carry the frame's box", "[io][series][hdf5][cell]") {
  const fs::path d = work_dir("series_cell_box");
  const std::string text = periodic_gas(GasScene{}) + "\n[periodic_cell]\nz = { strain_rate = -0.5 }\n";
  auto sim = build_simulation(read_scene_text(text, (d / "gas.toml").string()));
  sim->setup();
  const DomainSettings first = sim->domain().settings();
  {
    SeriesWriter series(d.string(), {"tag", "position"}, sim->comm());
    series.write(*sim);
    sim->run(100);
    series.write(*sim);
    series.finish();
  }
  const DomainSettings& now = sim->domain().settings();
  REQUIRE(now.hi[2] - now.lo[2] < first.hi[2] - first.lo[2]);  // the box shrank along z
  h5::File f = h5::File::open_read((d / "series.h5").string());
  h5::Id f0 = h5::open_group(f, f.id(), "frames/000000000000");
  h5::Id f1 = h5::open_group(f, f.id(), "frames/000000000100");
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    CHECK(h5::read_attribute_double(f, f0.get(), std::string("box_lo_") + axes[a]) == first.lo[a]);
    CHECK(h5::read_attribute_double(f, f0.get(), std::string("box_hi_") + axes[a]) == first.hi[a]);
    CHECK(h5::read_attribute_double(f, f1.get(), std::string("box_lo_") + axes[a]) == now.lo[a]);
    CHECK(h5::read_attribute_double(f, f1.get(), std::string("box_hi_") + axes[a]) == now.hi[a]);
  }
}

TEST_CASE("series frames of a fixed box carry no box attributes", "[io][series][hdf5][cell]") {
  const fs::path d = work_dir("series_fixed_box");
  auto sim = build_simulation(read_scene_text(periodic_gas(GasScene{}), (d / "gas.toml").string()));
  sim->setup();
  {
    SeriesWriter series(d.string(), {"tag"}, sim->comm());
    series.write(*sim);
    series.finish();
  }
  h5::File f = h5::File::open_read((d / "series.h5").string());
  h5::Id f0 = h5::open_group(f, f.id(), "frames/000000000000");
  CHECK_FALSE(h5::has_attribute(f0.get(), "box_lo_x"));
}

TEST_CASE("HDF5 grain file: a series' last frame restores the grains bit for bit", "[io][grains][hdf5]") {
  const fs::path d = work_dir("grain_hdf5_series");
  const Scene scene = read_scene_text(periodic_gas(GasScene{}), (d / "gas.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  {
    SeriesWriter series(d.string(), {"tag", "position", "velocity", "angular_velocity", "radius", "material"},
                        sim->comm());
    series.write(*sim);
    sim->run(40);  // grains moved, spun and wrapped: the last frame differs from the first
    series.write(*sim);
    series.finish();
  }
  const Scene again = read_scene_text(gas_from_file("series.h5"), (d / "again.toml").string());
  CHECK_THAT(again.grains_source, ContainsSubstring("series frame 40 of"));
  const GrainSet& g = again.grains;
  const Particles& p = sim->particles();
  REQUIRE(g.size() == static_cast<std::size_t>(p.n_local));
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
  auto w = Kokkos::create_mirror_view_and_copy(HostSpace(), p.w);
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
  auto t = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::map<tag_t, int> row;
  for (int i = 0; i < p.n_local; ++i) row[t(i)] = i;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const int i = row.at(g.tag[k]);
    // Grains wrap into the periodic box at rebuilds only: a centre just outside it in the frame
    // comes back wrapped by the box side (the grain check of every grain source does that).
    const double side = 0.0065;
    for (const auto& [got, c] : {std::pair<double, int>{g.x[k], 0}, {g.y[k], 1}, {g.z[k], 2}}) {
      const double frame = x(i, c);
      if (frame >= 0 && frame < side)
        CHECK(got == frame);
      else
        CHECK(std::abs(got - (frame < 0 ? frame + side : frame - side)) < 1e-18);
    }
    CHECK(g.vx[k] == v(i, 0));
    CHECK(g.vz[k] == v(i, 2));
    CHECK(g.wy[k] == w(i, 1));
    CHECK(g.radius[k] == r(i));
  }
  // The run built from the file starts where the first one stands: the same kinetic energy.
  auto from_file = build_simulation(again);
  from_file->setup();
  // (Summed in another grain order: equal to round-off.)
  CHECK(std::abs(from_file->kinetic_energy() - sim->kinetic_energy()) < 1e-14 * sim->kinetic_energy());
  // A series without positions cannot give grains.
  {
    const fs::path d2 = work_dir("grain_hdf5_series_no_position");
    SeriesWriter series(d2.string(), {"tag", "radius"}, sim->comm());
    series.write(*sim);
    series.finish();
    const std::string e = read_error(d2 / "series.h5");
    CHECK_THAT(e, ContainsSubstring("the series has no 'position' field"));
  }
}

TEST_CASE("HDF5 grain file: root datasets read as the same grains from CSV", "[io][grains][hdf5]") {
  const fs::path d = work_dir("grain_hdf5_root");
  {
    std::ofstream csv(d / "g.csv");
    csv << "x,y,z,radius,vx,vy,vz,wx,wy,wz,material,tag\n"
           "0.001,0.002,0.003,0.0005,1.5,0,-2,0,30,0,1,7\n"
           "0.004,0.0025,0.003,0.00045,0,0,0,0,0,0,0,3\n";
  }
  const MaterialList materials(2);
  const GrainSet c = read_grain_csv((d / "g.csv").string(), materials, 0);
  Datasets whole;
  whole.reals["position"] = {0.001, 0.002, 0.003, 0.004, 0.0025, 0.003};
  whole.cols["position"] = 3;
  whole.reals["radius"] = {0.0005, 0.00045};
  whole.reals["velocity"] = {1.5, 0, -2, 0, 0, 0};
  whole.cols["velocity"] = 3;
  whole.reals["wx"] = {0, 0};
  whole.reals["wy"] = {30, 0};
  whole.reals["wz"] = {0, 0};
  whole.ints["material"] = {1, 0};
  whole.ints["tag"] = {7, 3};
  write_file(d / "g.h5", whole);
  const GrainFileHdf5 h = read_grain_hdf5((d / "g.h5").string(), materials, 0);
  const GrainSet& g = h.grains;
  REQUIRE(g.size() == 2);
  CHECK(g.x == c.x);
  CHECK(g.y == c.y);
  CHECK(g.z == c.z);
  CHECK(g.radius == c.radius);
  CHECK(g.vx == c.vx);
  CHECK(g.vz == c.vz);
  CHECK(g.wy == c.wy);
  CHECK(g.material == c.material);
  CHECK(g.tag == c.tag);

  // Split coordinates, no optional columns: zero velocities, the default material, row tags.
  Datasets split;
  split.reals["x"] = {0.001, 0.004};
  split.reals["y"] = {0.002, 0.0025};
  split.reals["z"] = {0.003, 0.003};
  split.reals["radius"] = {0.0005, 0.00045};
  write_file(d / "split.h5", split);
  const GrainSet s = read_grain_hdf5((d / "split.h5").string(), materials, 1).grains;
  CHECK(s.x == c.x);
  CHECK(s.vx == std::vector<real>{0, 0});
  CHECK(s.material == std::vector<int>{1, 1});
  CHECK(s.tag == std::vector<tag_t>{0, 1});

  // Through a scene: a grain with a bad value is named by its row.
  Datasets neg = split;
  neg.reals["radius"] = {0.0005, -0.00045};
  write_file(d / "neg.h5", neg);
  try {
    (void)read_scene_text(gas_from_file("neg.h5"), (d / "neg.toml").string());
    FAIL("no InputError");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("neg.h5: row 1"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("radius must be positive"));
  }
}

TEST_CASE("HDF5 grain file: malformed files are refused naming the dataset", "[io][grains][hdf5]") {
  const fs::path d = work_dir("grain_hdf5_bad");
  Datasets base;
  base.reals["position"] = {0.001, 0.002, 0.003, 0.004, 0.0025, 0.003};
  base.cols["position"] = 3;
  base.reals["radius"] = {0.0005, 0.00045};
  auto refused = [&](const char* name, Datasets data, const std::string& expected) {
    INFO(name);
    write_file(d / name, data);
    CHECK_THAT(read_error(d / name), ContainsSubstring(expected));
  };
  Datasets a = base;
  a.reals["colour"] = {1, 2};
  refused("unknown.h5", a, "unknown dataset 'colour'");
  Datasets b = base;
  b.reals.erase("radius");
  refused("no_radius.h5", b, "dataset 'radius' is missing");
  Datasets c = base;
  c.reals["radius"] = {0.0005};
  refused("short_radius.h5", c, "dataset 'radius' has 1 rows, expected 2");
  Datasets e = base;
  e.cols["position"] = 2;
  refused("flat_position.h5", e, "'position' must have shape (grains, 3)");
  Datasets f = base;
  f.ints["material"] = {0, 5};
  refused("material.h5", f, "row 1: material index 5 is out of range (there are 2 materials)");
  Datasets g = base;
  g.reals["x"] = {0, 0};
  refused("both.h5", g, "gives both 'position' and 'x'/'y'/'z'");
  Datasets h;
  h.reals["radius"] = {0.0005, 0.00045};
  refused("no_position.h5", h, "no grain positions");
  Datasets i = base;
  i.reals["tag"] = {0.5, 1.5};
  refused("real_tags.h5", i, "'tag' must be a 1-D array of integer tags");
  CHECK_THAT(read_error(d / "missing.h5"), ContainsSubstring("not an HDF5 file"));
}

#else
TEST_CASE("HDF5 grain file: refused when built without HDF5", "[io][grains][hdf5]") {
  try {
    (void)read_grain_hdf5("g.h5", MaterialList(1), 0);
    FAIL("no InputError");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()), ContainsSubstring("built without it"));
  }
}
#endif
