// VTK output under MPI (run on 1, 2 and 4 ranks): grains and bonds go through VTK's parallel
// writer (<kind>_<step>.pvtp naming one piece per rank), and the whole read back with
// vtkXMLPPolyDataReader holds every grain once and every intact bond once (a bond between two
// ranks' grains, or across a periodic boundary, is drawn by one rank only), whatever the rank
// count. 6 x 6 x 3 grains on a periodic simple-cubic lattice: 3 nearest-neighbour bonds per
// grain at the start (324), fewer after random agitation broke some.
#include <catch2/catch_test_macros.hpp>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLPPolyDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "contact/bond_stage.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "io/vtk_output.hpp"

using namespace kdem;
namespace fs = std::filesystem;

namespace {

const char* scene_text = R"(
[run]
dt = "auto"
dt_safety = 0.2
steps = 120
thermo_every = 50
seed = 9

[domain]
box = [[0.0, 0.012], [0.0, 0.012], [0.0, 0.006]]
periodic = [true, true, true]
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
gamma_n = 0.0
gamma_t = 0.0

[bond]
law = "parallel"
normal_stiffness = 1.0e10
shear_stiffness = 1.0e10
tensile_strength = 1.0e5
shear_strength = 1.0e5
install_gap = -1.0e-4
install = "start"

[grains]
generate = { count = 108, radius = 0.98e-3, region = "box", method = "lattice", spacing = 2.0e-3, velocity_rms = 0.5 }
material = "glass"
)";

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

vtkSmartPointer<vtkPolyData> read_any(const fs::path& p) {
  if (p.extension() == ".pvtp") {
    vtkNew<vtkXMLPPolyDataReader> r;
    r->SetFileName(p.string().c_str());
    r->Update();
    REQUIRE(r->GetErrorCode() == 0);
    REQUIRE(r->GetNumberOfPieces() == Comm::world().size());
    return vtkSmartPointer<vtkPolyData>(r->GetOutput());
  }
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(p.string().c_str());
  r->Update();
  REQUIRE(r->GetErrorCode() == 0);
  return vtkSmartPointer<vtkPolyData>(r->GetOutput());
}

}  // namespace

TEST_CASE("VTK grains and bonds on several ranks: every grain and bond once", "[mpi][vtk][bond]") {
  const Comm world = Comm::world();
  const fs::path d = fs::temp_directory_path() / ("kdem_test_vtk_ranks_np" + std::to_string(world.size()));
  if (world.is_root()) {
    fs::remove_all(d);
    fs::create_directories(d / "out");  // the scene's [output] dir (bond_events.csv)
  }
  world.barrier();
  Scene scene = read_scene_text(scene_text, (d / "bonds.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  BondedStage* bonded = sim->find_stage<BondedStage>();
  REQUIRE(bonded);
  VtkWriter vtk(d.string(), *sim);
  vtk.write(*sim);
  const std::int64_t intact0 = bonded->bond_counts(*sim).intact;
  sim->run(120);
  vtk.write(*sim);
  const std::int64_t intact1 = bonded->bond_counts(*sim).intact;
  CHECK(intact0 == 324);
  CHECK(intact1 < intact0);
  CHECK(intact1 > 0);
  world.barrier();
  if (!world.is_root()) return;

  const std::string ext = world.size() > 1 ? ".pvtp" : ".vtp";
  for (long step : {0L, 120L}) {
    INFO("step " << step << " on " << world.size() << " ranks");
    auto g = read_any(d / "vtk" / ("grains_" + std::to_string(step) + ext));
    REQUIRE(g->GetNumberOfPoints() == 108);
    std::set<long> tags;
    for (vtkIdType i = 0; i < 108; ++i) tags.insert(static_cast<long>(g->GetPointData()->GetArray("tag")->GetTuple1(i)));
    CHECK(tags.size() == 108);

    auto b = read_any(d / "vtk" / ("bonds_" + std::to_string(step) + ext));
    CHECK(b->GetNumberOfLines() == (step == 0 ? intact0 : intact1));
    std::set<std::pair<long, long>> pairs;
    vtkNew<vtkIdList> ids;
    b->GetLines()->InitTraversal();
    for (vtkIdType c = 0; b->GetLines()->GetNextCell(ids); ++c) {
      const long ti = static_cast<long>(b->GetCellData()->GetArray("tag_i")->GetTuple1(c));
      const long tj = static_cast<long>(b->GetCellData()->GetArray("tag_j")->GetTuple1(c));
      CHECK(pairs.insert({ti, tj}).second);
      double p0[3], p1[3];
      b->GetPoint(ids->GetId(0), p0);
      b->GetPoint(ids->GetId(1), p1);
      const double len = std::sqrt((p0[0] - p1[0]) * (p0[0] - p1[0]) + (p0[1] - p1[1]) * (p0[1] - p1[1]) +
                                   (p0[2] - p1[2]) * (p0[2] - p1[2]));
      CHECK(len < 2.2e-3);  // the two grains (or an image), never across the box
    }
    CHECK(static_cast<std::int64_t>(pairs.size()) == b->GetNumberOfLines());
  }
  const std::string pvd = slurp(d / "vtk" / "bonds.pvd");
  CHECK(pvd.find("bonds_120" + ext) != std::string::npos);
}
