// VTK output (io/vtk_output) parses back with VTK's own reader: grain files hold one point per
// grain with the documented arrays, wall files one quad per wall at the wall's plane, and the
// .pvd collections list every frame with its time.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "boundary/wall_stage.hpp"
#include "contact/bond_stage.hpp"
#include "io/build_simulation.hpp"
#include "io/number_format.hpp"
#include "io/scene_reader.hpp"
#include "io/vtk_output.hpp"
#include "tests/support/io_test_support.hpp"
#include "tests/support/vtk_read.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

namespace {

const std::string walls_scene = R"(
[run]
dt = 2.0e-6
steps = 100
thermo_every = 10

[domain]
box = [[-0.001, 0.011], [-0.001, 0.011], [-0.001, 0.011]]
periodic = [false, false, false]
gravity = [0.0, 0.0, -9.81]
)" + test::glass_material() + test::hooke_contact("1.0e4", "2857.0", "200.0", "100.0") +
                                R"(

[grains]
generate = { count = 27, radius = { distribution = "uniform", min = 0.95e-3, max = 1.05e-3 }, region = [[0.0, 0.0063], [0.0, 0.0063], [0.0, 0.0063]], method = "lattice", spacing = 2.1e-3 }
material = "glass"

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
translate = [0.0, 0.0, -0.01]
[[wall]]
name = "xlo"
axis = "x"
side = "lo"
position = 0.0
)";

// 27 grains on a 3x3x3 periodic simple-cubic lattice (spacing 2 mm, R = 0.98 mm: gaps 0.04 mm),
// bonded at the start with install_gap = -0.1 mm: exactly the 27 * 6 / 2 = 81 nearest-neighbour
// pairs, a third of them across a periodic boundary. Random velocities break some of them.
const std::string bonds_scene = test::bonded_lattice(400, 7, "0.006", "0.006", "0.006", 27);

using test::slurp;
vtkSmartPointer<vtkPolyData> read(const fs::path& p) { return test::read_polydata(p); }

}  // namespace

TEST_CASE("VTK grains and walls parse back with vtkXMLPolyDataReader", "[io][vtk]") {
  const fs::path d = test::fresh_dir("kdem_test_vtk");
  Scene scene = read_scene_text(walls_scene, "walls.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  VtkWriter vtk(d.string(), *sim);
  vtk.write(*sim);
  sim->run(50);
  vtk.write(*sim);

  for (const char* f : {"grains_0.vtp", "grains_50.vtp", "walls_0.vtp", "walls_50.vtp", "grains.pvd", "walls.pvd"}) {
    INFO(f);
    CHECK(fs::exists(d / "vtk" / f));
  }
  CHECK_FALSE(fs::exists(d / "vtk" / "grains_50.vtp.tmp"));

  auto g = read(d / "vtk" / "grains_50.vtp");
  REQUIRE(g->GetNumberOfPoints() == 27);
  CHECK(g->GetNumberOfVerts() == 27);
  for (const char* a : {"radius", "velocity", "angular_velocity", "force", "torque", "tag", "material"}) {
    INFO(a);
    REQUIRE(g->GetPointData()->GetArray(a) != nullptr);
  }
  CHECK(g->GetPointData()->GetArray("velocity")->GetNumberOfComponents() == 3);
  // Values are the simulation's: grain positions and radii.
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().x);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().radius);
  double p[3];
  g->GetPoint(5, p);
  CHECK(p[0] == hx(5, 0));
  CHECK(p[2] == hx(5, 2));
  CHECK(g->GetPointData()->GetArray("radius")->GetTuple1(5) == hr(5));
  // Walls: one quad per wall, in the wall's plane, spanning the box (or the walls) across it.
  auto w = read(d / "vtk" / "walls_50.vtp");
  REQUIRE(w->GetNumberOfPolys() == 3);
  REQUIRE(w->GetNumberOfPoints() == 12);
  const WallStageBase* ws = sim->find_stage<WallStageBase>();
  REQUIRE(ws);
  const int zhi = ws->find("zhi");
  for (int c = 0; c < 4; ++c) {
    w->GetPoint(4 * zhi + c, p);
    CHECK(p[2] == Catch::Approx(ws->position(zhi)));
    CHECK(p[2] < 0.0063);  // the wall moved down
  }
  REQUIRE(w->GetCellData()->GetArray("normal_force") != nullptr);
  // The x wall spans z between the two z walls.
  const int xlo = ws->find("xlo");
  double zmin = 1, zmax = -1;
  for (int c = 0; c < 4; ++c) {
    w->GetPoint(4 * xlo + c, p);
    CHECK(p[0] == 0.0);
    zmin = std::min(zmin, p[2]);
    zmax = std::max(zmax, p[2]);
  }
  CHECK(zmin == 0.0);
  CHECK(zmax == Catch::Approx(ws->position(zhi)));

  const std::string pvd = slurp(d / "vtk" / "grains.pvd");
  CHECK_THAT(pvd, ContainsSubstring("file=\"grains_0.vtp\""));
  CHECK_THAT(pvd, ContainsSubstring("file=\"grains_50.vtp\""));
  CHECK_THAT(pvd, ContainsSubstring("timestep=\"" + format_double(sim->time()) + "\""));

  // A restarted writer continues the collection from its step, dropping later frames.
  VtkWriter resumed(d.string(), *sim, 0);
  const std::string pvd2 = slurp(d / "vtk" / "grains.pvd");
  CHECK_THAT(pvd2, ContainsSubstring("grains_50.vtp"));  // unchanged until the first write
  resumed.write(*sim);
  const std::string pvd3 = slurp(d / "vtk" / "grains.pvd");
  CHECK_THAT(pvd3, ContainsSubstring("grains_0.vtp"));
  CHECK_THAT(pvd3, ContainsSubstring("grains_50.vtp"));
}

TEST_CASE("VTK layers: an extension point for later geometry (lines, polygons)", "[io][vtk]") {
  const fs::path d = test::fresh_dir("kdem_test_vtk_layer");
  Scene scene = read_scene_text(walls_scene, "walls.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  VtkWriter vtk(d.string(), *sim);
  vtk.add_layer(
      "bonds",
      [](const Simulation&, VtkMesh& m) {
        m.points = {0, 0, 0, 1, 0, 0, 1, 1, 0};
        m.lines = {{0, 1}, {1, 2}};
        m.cell_data.push_back({"strength", 1, {1.0, 2.0}});
        return true;
      },
      true);
  vtk.write(*sim);
  auto b = read(d / "vtk" / "bonds_0.vtp");
  CHECK(b->GetNumberOfLines() == 2);
  CHECK(b->GetCellData()->GetArray("strength")->GetTuple1(1) == 2.0);
  CHECK(fs::exists(d / "vtk" / "bonds.pvd"));
}

TEST_CASE("VTK bonds: one line per intact bond between the two grains, fields read back", "[io][vtk][bond]") {
  const fs::path d = test::fresh_dir("kdem_test_vtk_bonds");
  fs::create_directories(d / "out");  // the scene's [output] dir (bond_events.csv)
  Scene scene = read_scene_text(bonds_scene, (d / "bonds.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  BondedStage* bonded = sim->find_stage<BondedStage>();
  REQUIRE(bonded);
  const BondParams bp = bonded->bond_params();
  VtkWriter vtk(d.string(), *sim);
  REQUIRE(vtk.has_layer("bonds"));
  vtk.write(*sim);
  const double L = 0.006;
  // Grain positions by tag (for the independent check of the line ends).
  auto positions = [&] {
    std::map<std::int64_t, std::array<double, 3>> at;
    const auto& p = sim->particles();
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
    for (int i = 0; i < p.n_local; ++i) at[ht(i)] = {hx(i, 0), hx(i, 1), hx(i, 2)};
    return at;
  };
  // Every line: ends at the two tagged grains (one end possibly a periodic image), length and
  // normal stress consistent with the read-back points, each pair once.
  auto check_lines = [&](vtkPolyData* b, const std::map<std::int64_t, std::array<double, 3>>& at) {
    auto* ti = b->GetCellData()->GetArray("tag_i");
    auto* tj = b->GetCellData()->GetArray("tag_j");
    REQUIRE(ti);
    REQUIRE(tj);
    for (const char* a : {"normal_force", "normal_stress", "shear_force", "sigma_max", "tau_max", "r0", "length"}) {
      INFO(a);
      REQUIRE(b->GetCellData()->GetArray(a) != nullptr);
    }
    CHECK(b->GetCellData()->GetArray("shear_force")->GetNumberOfComponents() == 3);
    std::set<std::pair<std::int64_t, std::int64_t>> seen;
    int across = 0;
    vtkCellArray* lines = b->GetLines();
    lines->InitTraversal();
    vtkNew<vtkIdList> ids;
    for (vtkIdType c = 0; lines->GetNextCell(ids); ++c) {
      REQUIRE(ids->GetNumberOfIds() == 2);
      const auto a = static_cast<std::int64_t>(ti->GetTuple1(c)), bb = static_cast<std::int64_t>(tj->GetTuple1(c));
      CHECK(a < bb);
      CHECK(seen.insert({a, bb}).second);
      double p0[3], p1[3];
      b->GetPoint(ids->GetId(0), p0);
      b->GetPoint(ids->GetId(1), p1);
      // Each end is one of the two grains, or its image shifted by whole periods.
      bool image = false;
      for (const double* q : {p0, p1}) {
        const bool is_a = [&] {
          for (int k = 0; k < 3; ++k) {
            const double s = (q[k] - at.at(a)[k]) / L;
            if (std::abs(s - std::round(s)) > 1e-9) return false;
          }
          return true;
        }();
        const auto& g = at.at(is_a ? a : bb);
        for (int k = 0; k < 3; ++k) {
          const double s = (q[k] - g[k]) / L;
          CHECK(std::abs(s - std::round(s)) < 1e-9);
          if (std::round(s) != 0) image = true;
        }
      }
      across += image ? 1 : 0;
      const double len = std::sqrt((p0[0] - p1[0]) * (p0[0] - p1[0]) + (p0[1] - p1[1]) * (p0[1] - p1[1]) +
                                   (p0[2] - p1[2]) * (p0[2] - p1[2]));
      CHECK(len < 2.2e-3);  // never a line across the box
      CHECK(b->GetCellData()->GetArray("length")->GetTuple1(c) == Catch::Approx(len).epsilon(1e-12));
      const double r0 = b->GetCellData()->GetArray("r0")->GetTuple1(c);
      CHECK(b->GetCellData()->GetArray("normal_stress")->GetTuple1(c) ==
            Catch::Approx(bp.kn * (r0 - len)).margin(1e-6 * bp.kn * 1e-4));
      const double rb = bp.lambda * 0.98e-3;
      CHECK(b->GetCellData()->GetArray("normal_force")->GetTuple1(c) ==
            Catch::Approx(bp.kn * M_PI * rb * rb * (r0 - len)).margin(1e-6 * bp.kn * M_PI * rb * rb * 1e-4));
    }
    return across;
  };

  auto b0 = read(d / "vtk" / "bonds_0.vtp");
  REQUIRE(b0->GetNumberOfLines() == 81);
  REQUIRE(b0->GetNumberOfPoints() == 162);
  CHECK(check_lines(b0, positions()) == 27);  // the 3 x 9 bonds through the periodic faces
  for (vtkIdType c = 0; c < 81; ++c) CHECK(b0->GetCellData()->GetArray("r0")->GetTuple1(c) == Catch::Approx(2.0e-3));

  sim->run(300);
  vtk.write(*sim);
  const BondCounts counts = bonded->bond_counts(*sim);
  INFO("intact " << counts.intact << ", broken " << counts.broken_total());
  CHECK(counts.broken_total() > 0);  // the scene breaks some...
  CHECK(counts.intact > 0);          // ...but not all
  auto b1 = read(d / "vtk" / "bonds_300.vtp");
  CHECK(b1->GetNumberOfLines() == counts.intact);
  check_lines(b1, positions());
  const std::string pvd = slurp(d / "vtk" / "bonds.pvd");
  CHECK_THAT(pvd, ContainsSubstring("file=\"bonds_0.vtp\""));
  CHECK_THAT(pvd, ContainsSubstring("file=\"bonds_300.vtp\""));
  // A restarted writer (from step 0) continues bonds.pvd too: frames after 0 are redone.
  VtkWriter resumed(d.string(), *sim, 0);
  REQUIRE(resumed.has_layer("bonds"));
  resumed.write(*sim);
  const std::string pvd2 = slurp(d / "vtk" / "bonds.pvd");
  CHECK_THAT(pvd2, ContainsSubstring("file=\"bonds_0.vtp\""));
  CHECK(pvd2.find("bonds_300.vtp") == pvd2.rfind("bonds_300.vtp"));  // once, not twice
}

namespace {
// A stage below io that offers its surface as plain polygons (the membrane's route to VTK).
struct SurfaceStage final : Stage {
  std::string name() const override { return "surface"; }
  void apply(Simulation&) override {}
  bool vtk_polygons(const Simulation& sim, std::vector<double>& points,
                    std::vector<std::vector<std::int64_t>>& polygons,
                    std::vector<std::pair<std::string, std::vector<double>>>& cell_fields) const {
    // A pentagon and a triangle sharing two corners.
    points = {0, 0, 0, 1, 0, 0, 1.5, 1, 0, 0.5, 1.5, 0, -0.5, 1, 0, 2, 0, 0};
    polygons = {{0, 1, 2, 3, 4}, {1, 5, 2}};
    cell_fields = {{"pressure", {1.0e5, 2.0e5}},
                   {"normal", {0, 0, 1, 0, 0, -1}},
                   {"step", {double(sim.current_step()), double(sim.current_step())}}};
    return true;
  }
};
struct NoSurfaceStage final : Stage {
  std::string name() const override { return "plain"; }
  void apply(Simulation&) override {}
};
}  // namespace

TEST_CASE("VTK polygon layers from a stage's vtk_polygons (membrane faces)", "[io][vtk]") {
  const fs::path d = test::fresh_dir("kdem_test_vtk_polygons");
  Scene scene = read_scene_text(walls_scene, "walls.toml");
  auto sim = build_simulation(scene);
  sim->add_stage(std::make_unique<SurfaceStage>());
  sim->add_stage(std::make_unique<NoSurfaceStage>());
  sim->setup();
  VtkWriter vtk(d.string(), *sim);
  CHECK_FALSE(vtk.has_layer("membrane"));  // the scene has no membrane stage
  CHECK(add_polygon_layer<SurfaceStage>(vtk, *sim, "surface"));
  CHECK_FALSE(add_polygon_layer<NoSurfaceStage>(vtk, *sim, "plain"));  // no vtk_polygons member
  sim->run(10);
  vtk.write(*sim);
  auto s = read(d / "vtk" / "surface_10.vtp");
  REQUIRE(s->GetNumberOfPolys() == 2);
  REQUIRE(s->GetNumberOfPoints() == 6);
  vtkNew<vtkIdList> ids;
  s->GetPolys()->InitTraversal();
  s->GetPolys()->GetNextCell(ids);
  CHECK(ids->GetNumberOfIds() == 5);
  s->GetPolys()->GetNextCell(ids);
  CHECK(ids->GetNumberOfIds() == 3);
  CHECK(ids->GetId(1) == 5);
  CHECK(s->GetCellData()->GetArray("pressure")->GetTuple1(1) == 2.0e5);
  REQUIRE(s->GetCellData()->GetArray("normal")->GetNumberOfComponents() == 3);
  CHECK(s->GetCellData()->GetArray("normal")->GetComponent(1, 2) == -1.0);
  CHECK(s->GetCellData()->GetArray("step")->GetTuple1(0) == 10.0);
  CHECK(fs::exists(d / "vtk" / "surface.pvd"));
  CHECK_FALSE(fs::exists(d / "vtk" / "plain_10.vtp"));
}
