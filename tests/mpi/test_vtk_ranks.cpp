// VTK output under MPI (run on 1, 2 and 4 ranks): grains and bonds go through VTK's parallel
// writer (<kind>_<step>.pvtp naming one piece per rank), and the whole read back with
// vtkXMLPPolyDataReader holds every grain once and every intact bond once (a bond between two
// ranks' grains, or across a periodic boundary, is drawn by one rank only), whatever the rank
// count. 6 x 6 x 3 grains on a periodic simple-cubic lattice: 3 nearest-neighbour bonds per
// grain at the start (324), fewer after random agitation broke some.
// Cell volumes (series field cell_volume, VTK point data) on the same lattice through RunOutputs:
// at step 0 every cell is the lattice's cube (2 mm)^3, read back from the .pvtp and from
// series.h5; after agitation every rank's volumes equal those of one complete periodic
// tessellation of all grains (gathered on rank 0) and sum to the box. Every VTK file is renamed
// into place: no temporary directory or file is left in DIR/vtk.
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

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "boundary/laguerre_tessellation.hpp"
#include "contact/bond_stage.hpp"
#include "core/kdem_config.hpp"
#include "io/build_simulation.hpp"
#include "io/cell_volume.hpp"
#include "io/checkpoint.hpp"
#include "io/run_outputs.hpp"
#include "io/scene_reader.hpp"
#include "io/vtk_output.hpp"
#include "tests/support/io_test_support.hpp"
#include "tests/support/vtk_read.hpp"

using namespace kdem;
namespace fs = std::filesystem;

// The ranks share one output folder per rank count, in the build tree (tests/mpi/CMakeLists.txt),
// so that two builds testing at the same time never share it (each rank is a process of its
// own, so the per-process scratch of tests/support/scratch.hpp cannot serve).
#ifndef KDEM_TEST_BINARY_DIR
#error "KDEM_TEST_BINARY_DIR (the test's build folder) must be defined by tests/mpi/CMakeLists.txt"
#endif

namespace {

const std::string scene_text = test::bonded_lattice(120, 9, "0.012", "0.012", "0.006", 108);

using test::slurp;
vtkSmartPointer<vtkPolyData> read_any(const fs::path& p) {
  return test::read_polydata(p, p.extension() == ".pvtp" ? Comm::world().size() : -1);
}

}  // namespace

TEST_CASE("VTK grains and bonds on several ranks: every grain and bond once", "[mpi][vtk][bond]") {
  const Comm world = Comm::world();
  const fs::path d = fs::path(KDEM_TEST_BINARY_DIR) / ("vtk_ranks_np" + std::to_string(world.size()));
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
    for (vtkIdType i = 0; i < 108; ++i)
      tags.insert(static_cast<long>(g->GetPointData()->GetArray("tag")->GetTuple1(i)));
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

// VTK's parallel writer writes no piece for a rank whose part is empty (a rank that owns no
// grains, a scene whose bonds are not installed yet) and names none in the .pvtp; kdem's writer
// must not count one piece per rank (that stops the run: "0 pieces for 2 ranks", exit 2).
// Grains only in the lowest 5 mm of a 40 mm box cut along z: every rank but the first is empty.
TEST_CASE("VTK on several ranks: ranks without grains, a scene without bonds yet", "[mpi][vtk][bond]") {
  const Comm world = Comm::world();
  const fs::path d = fs::path(KDEM_TEST_BINARY_DIR) / ("vtk_empty_ranks_np" + std::to_string(world.size()));
  if (world.is_root()) {
    fs::remove_all(d);
    fs::create_directories(d / "out");
  }
  world.barrier();
  const std::string text = R"([run]
dt = "auto"
steps = 10
[domain]
box = [[0.0, 0.01], [0.0, 0.01], [0.0, 0.04]]
grid = [1, 1, 0]
[[material]]
name = "rock"
density = 2600.0
youngs_modulus = 5.0e10
poisson_ratio = 0.25
friction = 0.4
[contact]
law = "hooke"
kn = 1.0e5
kt = 2.5e4
[bond]
normal_stiffness = 1.0e11
shear_stiffness = 1.0e11
tensile_strength = 1.0e6
shear_strength = 1.0e6
install = "none"
[grains]
positions = [[0.003, 0.003, 0.002], [0.005, 0.003, 0.002], [0.003, 0.005, 0.002], [0.005, 0.005, 0.002]]
radii = [0.001, 0.001, 0.001, 0.001]
[output]
dir = "out"
)";
  Scene scene = read_scene_text(text, (d / "empty.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  VtkWriter vtk(d.string(), *sim);
  vtk.write(*sim);  // threw InputError on 2 and 4 ranks before
  sim->run(10);
  vtk.write(*sim);
  world.barrier();
  if (!world.is_root()) return;
  const std::string ext = world.size() > 1 ? ".pvtp" : ".vtp";
  const int with_grains = 1;  // the lowest slab's rank; the others own no grain
  for (long step : {0L, 10L}) {
    INFO("step " << step << " on " << world.size() << " ranks");
    auto g =
        test::read_polydata(d / "vtk" / ("grains_" + std::to_string(step) + ext), world.size() > 1 ? with_grains : -1);
    CHECK(g->GetNumberOfPoints() == 4);
    auto b = test::read_polydata(d / "vtk" / ("bonds_" + std::to_string(step) + ext), world.size() > 1 ? 0 : -1);
    CHECK(b->GetNumberOfLines() == 0);
  }
  for (const auto& e : fs::directory_iterator(d / "vtk")) CHECK(e.path().filename().string().rfind(".tmp", 0) != 0);
}

#if KDEM_HAVE_MPI && KDEM_HAVE_HDF5
namespace {

// Every rank's owned (tag, x, y, z, r, value) rows, on rank 0 (empty elsewhere).
std::vector<std::array<double, 6>> gather_rows(const Simulation& sim, const std::vector<double>& value) {
  const Particles& p = sim.particles();
  const int n = p.n_local;
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::vector<double> mine;
  for (int i = 0; i < n; ++i)
    mine.insert(mine.end(), {static_cast<double>(ht(i)), hx(i, 0), hx(i, 1), hx(i, 2), hr(i), value[i]});
  const Comm world = Comm::world();
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(world.size()), displs(world.size(), 0);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world.handle());
  int total = 0;
  for (int r = 0; r < world.size(); ++r) {
    displs[r] = total;
    total += counts[r];
  }
  std::vector<double> all(world.is_root() ? total : 0);
  MPI_Gatherv(mine.data(), count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, world.handle());
  std::vector<std::array<double, 6>> rows(all.size() / 6);
  for (std::size_t k = 0; k < rows.size(); ++k)
    for (int c = 0; c < 6; ++c) rows[k][c] = all[6 * k + c];
  return rows;
}

// One complete tessellation of all grains with their 26 periodic images (periodic box lo..hi).
std::map<long, double> reference_volumes(const std::vector<std::array<double, 6>>& rows, const std::array<real, 3>& lo,
                                         const std::array<real, 3>& hi) {
  const int n = static_cast<int>(rows.size());
  TessellationInput in;
  in.x = VecView("ref_x", 27 * n);
  in.radius = RealView("ref_r", 27 * n);
  auto hx = Kokkos::create_mirror_view(in.x);
  auto hr = Kokkos::create_mirror_view(in.radius);
  int q = 0;
  for (int s = 0; s < 27; ++s) {  // s = 13: no shift; the cells are computed for copy 0 below
    const int sh[3] = {s % 3 - 1, (s / 3) % 3 - 1, s / 9 - 1};
    for (int i = 0; i < n; ++i, ++q) {
      for (int d = 0; d < 3; ++d) hx(q, d) = rows[i][1 + d] + sh[d] * (hi[d] - lo[d]);
      hr(q) = rows[i][4];
    }
  }
  Kokkos::deep_copy(in.x, hx);
  Kokkos::deep_copy(in.radius, hr);
  in.n_points = 27 * n;
  in.cells = IntView("ref_cells", n);
  auto hc = Kokkos::create_mirror_view(in.cells);
  for (int i = 0; i < n; ++i) hc(i) = 13 * n + i;
  Kokkos::deep_copy(in.cells, hc);
  in.n_cells = n;
  for (int d = 0; d < 3; ++d) {
    in.lo[d] = lo[d] - (hi[d] - lo[d]);
    in.hi[d] = hi[d] + (hi[d] - lo[d]);
  }
  LaguerreTessellator tess;
  Tessellation t;
  tess.compute(in, TessellationOptions{}, t);
  auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), t.volume);
  std::map<long, double> out;
  for (int i = 0; i < n; ++i) out[static_cast<long>(rows[i][0])] = vol(i);
  return out;
}

}  // namespace

TEST_CASE("cell volumes on several ranks: lattice cubes in .pvtp and series, complete tessellation", "[mpi][vtk][io]") {
  const Comm world = Comm::world();
  const fs::path d = fs::path(KDEM_TEST_BINARY_DIR) / ("vtk_cells_np" + std::to_string(world.size()));
  if (world.is_root()) fs::remove_all(d);
  world.barrier();
  const std::string output = "\n[output]\ndir = \"" + d.string() +
                             "\"\nvtk_every = 40\nseries_every = 40\nseries_fields = [\"tag\", \"cell_volume\"]\n";
  Scene scene = read_scene_text(scene_text + output, (d / "cells.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  const double cube = 2e-3 * 2e-3 * 2e-3, box = 0.012 * 0.012 * 0.006;
  long recomputed0 = 0;
  {
    RunOutputs out(scene, *sim);
    out.start(*sim);  // step 0: the exact lattice
    CellVolumes cells;
    const std::vector<double>& v0 = cells.compute(*sim);
    recomputed0 = cells.recomputed();
    double worst = 0;
    for (double v : v0) worst = std::max(worst, std::abs(v - cube) / cube);
    CHECK(world.max(worst) < 1e-12);
    for (int k = 0; k < 40; ++k) {
      sim->step();
      out.after_step(*sim);
    }
    out.finish(*sim);
  }
  // Cells that the ghost layer cannot certify exist (the cube's certificate radius, 2 sqrt(3)
  // mm, exceeds the ghost width) and went through the gathered-set path.
  CHECK(recomputed0 > 0);

  CellVolumes cells;
  const std::vector<double> v = cells.compute(*sim);
  double sum = 0;
  for (double x : v) sum += x;
  sum = world.sum(sum);
  CHECK(std::abs(sum / box - 1) < 1e-12);
  const auto rows = gather_rows(*sim, v);
  if (!world.is_root()) return;
  REQUIRE(rows.size() == 108);
  const auto ref = reference_volumes(rows, {0, 0, 0}, {0.012, 0.012, 0.006});
  double worst = 0;
  for (const auto& r : rows) worst = std::max(worst, std::abs(r[5] - ref.at(static_cast<long>(r[0]))) / cube);
  INFO("worst |V - V_complete| / V_cube = " << worst << " on " << world.size() << " ranks");
  CHECK(worst < 1e-12);

  // The step-0 frame as files: the .pvtp (or .vtp) and the series hold 108 cubes.
  const std::string ext = world.size() > 1 ? ".pvtp" : ".vtp";
  auto g = read_any(d / "vtk" / ("grains_0" + ext));
  REQUIRE(g->GetNumberOfPoints() == 108);
  vtkDataArray* cv = g->GetPointData()->GetArray("cell_volume");
  REQUIRE(cv);
  for (vtkIdType i = 0; i < 108; ++i) CHECK(std::abs(cv->GetTuple1(i) - cube) < 1e-12 * cube);
  auto g40 = read_any(d / "vtk" / ("grains_40" + ext));
  REQUIRE(g40->GetNumberOfPoints() == 108);
  const auto s0 = test::bytes_as<double>(test::hdf5_datasets(d / "series.h5").at("frames/000000000000/cell_volume"));
  REQUIRE(s0.size() == 108);
  for (double x : s0) CHECK(std::abs(x - cube) < 1e-12 * cube);
  // Nothing but final names in DIR/vtk (pieces, .pvtp, .pvd), no temporary directory or file.
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(d / "vtk")) names.insert(e.path().filename().string());
  for (const auto& name : names) {
    INFO(name);
    CHECK(name.find(".tmp") == std::string::npos);
    CHECK(!fs::is_directory(d / "vtk" / name));
  }
  if (world.size() > 1)
    for (int r = 0; r < world.size(); ++r) CHECK(names.count("grains_40_" + std::to_string(r) + ".vtp") == 1);
  CHECK(names.count("grains_40" + ext) == 1);
  CHECK(slurp(d / "vtk" / "grains.pvd").find("grains_40" + ext) != std::string::npos);
}
#endif
