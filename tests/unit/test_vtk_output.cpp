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

#include <filesystem>
#include <fstream>
#include <sstream>

#include "boundary/wall_stage.hpp"
#include "io/build_simulation.hpp"
#include "io/number_format.hpp"
#include "io/scene_reader.hpp"
#include "io/vtk_output.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;

namespace {

const char* walls_scene = R"(
[run]
dt = 2.0e-6
steps = 100
thermo_every = 10

[domain]
box = [[-0.001, 0.011], [-0.001, 0.011], [-0.001, 0.011]]
periodic = [false, false, false]
gravity = [0.0, 0.0, -9.81]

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

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

vtkSmartPointer<vtkPolyData> read(const fs::path& p) {
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(p.string().c_str());
  r->Update();
  REQUIRE(r->GetErrorCode() == 0);
  return vtkSmartPointer<vtkPolyData>(r->GetOutput());
}

}  // namespace

TEST_CASE("VTK grains and walls parse back with vtkXMLPolyDataReader", "[io][vtk]") {
  const fs::path d = fs::temp_directory_path() / "kdem_test_vtk";
  fs::remove_all(d);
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
  const fs::path d = fs::temp_directory_path() / "kdem_test_vtk_layer";
  fs::remove_all(d);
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
