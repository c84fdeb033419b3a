// Membrane faces as VTK polygons (the seed's Fig. 2): the "membrane" layer that
// io/vtk_output adds for MembraneStage::vtk_polygons parses back with vtkXMLPolyDataReader, and
// each polygon's area and normal computed from its corners equal the face's area and normal;
// summed per side, a (n . e_s) from the corners equals the projected membrane area that the
// force path (MembraneStage::projected_area, from the update's own tessellation) reports.
#include <catch2/catch_test_macros.hpp>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataReader.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "boundary/membrane_stage.hpp"
#include "contact/contact_factory.hpp"
#include "core/simulation.hpp"
#include "io/vtk_output.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
namespace fs = std::filesystem;

namespace {

// A shaken FCC block (lattice constant a, radii 0.85..1 x the touching radius).
std::unique_ptr<Simulation> membrane_block(MembraneStage** membrane) {
  const real a = 0.2;
  const int m = 5;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<real> u(0, 1);
  const real base[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const real r0 = a / (2 * std::sqrt(2.0));
  GrainSet g;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        for (auto& b : base) {
          g.x.push_back((i + b[0] + 0.25) * a + 0.02 * a * (u(rng) - 0.5));
          g.y.push_back((j + b[1] + 0.25) * a + 0.02 * a * (u(rng) - 0.5));
          g.z.push_back((k + b[2] + 0.25) * a + 0.02 * a * (u(rng) - 0.5));
          g.radius.push_back(r0 * (0.85 + 0.15 * u(rng)));
        }
  const std::size_t n = g.x.size();
  for (auto* v : {&g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz}) v->assign(n, 0);
  g.material.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) g.tag.push_back(static_cast<tag_t>(i));
  const real L = m * a;
  DomainSettings dom;
  dom.lo = {-0.5 * L, -0.5 * L, -0.5 * L};
  dom.hi = {1.5 * L, 1.5 * L, 1.5 * L};
  MaterialList mats(1);
  mats[0].name = "rock";
  mats[0].density = 2500;
  mats[0].youngs_modulus = 5e9;
  mats[0].poisson_ratio = 0.25;
  mats[0].friction = 0.5;
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 4e7;
  c.kt = c.kn * 2 / 7;
  RunSettings run;
  run.dt = 1e-5;
  auto sim = std::make_unique<Simulation>(dom, run);
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(make_pair_stage(c, mats));
  MembraneSettings s;
  s.container_auto = true;
  const real p[3] = {100e3, 150e3, 200e3};
  for (int d = 0; d < 3; ++d) {
    s.pressure[d].kind = MembranePressure::Kind::value;
    s.pressure[d].value = p[d];
  }
  s.reach = {1.25 * a, 1.25 * a, 1.25 * a};
  s.update_every = 1;
  auto mem = make_membrane_stage(s);
  *membrane = mem.get();
  sim->add_stage(std::move(mem));
  return sim;
}

}  // namespace

TEST_CASE("membrane faces as VTK polygons: areas and normals from the corners") {
  MembraneStage* membrane = nullptr;
  auto sim = membrane_block(&membrane);
  sim->setup();
  sim->run(3);
  const fs::path d = test::scratch_path("kdem_test_membrane_vtk");  // VtkWriter creates it
  VtkWriter vtk(d.string(), *sim);
  REQUIRE(vtk.has_layer("membrane"));
  vtk.write(*sim);
  const fs::path file = d / "vtk" / "membrane_3.vtp";
  REQUIRE(fs::exists(file));
  REQUIRE(fs::exists(d / "vtk" / "membrane.pvd"));

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(file.string().c_str());
  reader->Update();
  REQUIRE(reader->GetErrorCode() == 0);
  vtkPolyData* pd = reader->GetOutput();
  const vtkIdType n_poly = pd->GetNumberOfPolys();
  CHECK(n_poly == membrane->faces());
  REQUIRE(n_poly > 100);
  vtkDataArray* area = pd->GetCellData()->GetArray("area");
  vtkDataArray* normal = pd->GetCellData()->GetArray("normal");
  vtkDataArray* side = pd->GetCellData()->GetArray("side");
  vtkDataArray* pressure = pd->GetCellData()->GetArray("pressure");
  vtkDataArray* force = pd->GetCellData()->GetArray("force");
  REQUIRE(area);
  REQUIRE(normal);
  REQUIRE(side);
  REQUIRE(pressure);
  REQUIRE(force);
  REQUIRE(normal->GetNumberOfComponents() == 3);
  REQUIRE(force->GetNumberOfComponents() == 3);

  double mean = 0;
  for (vtkIdType c = 0; c < n_poly; ++c) mean += area->GetTuple1(c) / n_poly;
  std::array<double, 6> projected{0, 0, 0, 0, 0, 0};
  std::array<double, 3> net{0, 0, 0};
  double worst_area = 0, worst_normal = 0;
  int bad_side = 0;
  vtkNew<vtkIdList> ids;
  pd->GetPolys()->InitTraversal();
  for (vtkIdType c = 0; c < n_poly; ++c) {
    REQUIRE(pd->GetPolys()->GetNextCell(ids));
    const vtkIdType m = ids->GetNumberOfIds();
    REQUIRE(m >= 3);
    // Newell's vector of the corners: 2 a n (counter-clockwise about the outward normal).
    double v[3] = {0, 0, 0};
    for (vtkIdType q = 0; q < m; ++q) {
      double p0[3], p1[3];
      pd->GetPoint(ids->GetId(q), p0);
      pd->GetPoint(ids->GetId((q + 1) % m), p1);
      v[0] += (p0[1] - p1[1]) * (p0[2] + p1[2]);
      v[1] += (p0[2] - p1[2]) * (p0[0] + p1[0]);
      v[2] += (p0[0] - p1[0]) * (p0[1] + p1[1]);
    }
    const double a = 0.5 * std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double af = area->GetTuple1(c);
    worst_area = std::max(worst_area, std::abs(a - af) / std::max(af, 1e-6 * mean));
    if (af > 1e-6 * mean)
      for (int k = 0; k < 3; ++k)
        worst_normal = std::max(worst_normal, std::abs(0.5 * v[k] / a - normal->GetComponent(c, k)));
    const int s = static_cast<int>(side->GetTuple1(c));
    if (s < 0 || s > 5) {
      ++bad_side;
      continue;
    }
    // The face normal points from the grain towards an imaginary grain beyond side s.
    const double out = (s % 2 ? 1.0 : -1.0) * normal->GetComponent(c, s / 2);
    if (!(out > 0)) ++bad_side;
    projected[s] += (s % 2 ? 1.0 : -1.0) * 0.5 * v[s / 2];
    for (int k = 0; k < 3; ++k) net[k] += -pressure->GetTuple1(c) * 0.5 * v[k];
    for (int k = 0; k < 3; ++k) {
      const double fk = -pressure->GetTuple1(c) * af * normal->GetComponent(c, k);
      CHECK(std::abs(force->GetComponent(c, k) - fk) <= 1e-12 * std::abs(fk) + 1e-300);
    }
  }
  double worst_side = 0;
  for (int s = 0; s < 6; ++s)
    worst_side =
        std::max(worst_side, std::abs(projected[s] - membrane->projected_area(s)) / membrane->projected_area(s));
  const Vec3 fnet = membrane->net_force();
  std::printf(
      "membrane VTK: %lld polygons, worst |area(corners) - area| / area %.3e, normal %.3e, projected area per "
      "side vs the force path %.3e, net force from the polygons (%.3g, %.3g, %.3g) N vs stage (%.3g, %.3g, %.3g)\n",
      static_cast<long long>(n_poly), worst_area, worst_normal, worst_side, net[0], net[1], net[2], fnet.x, fnet.y,
      fnet.z);
  CHECK(worst_area < 1e-9);
  CHECK(worst_normal < 1e-9);
  CHECK(bad_side == 0);
  CHECK(worst_side < 1e-9);
  const double scale = 100e3 * membrane->projected_area(0);
  CHECK(std::abs(net[0] - fnet.x) < 1e-9 * scale);
  CHECK(std::abs(net[1] - fnet.y) < 1e-9 * scale);
  CHECK(std::abs(net[2] - fnet.z) < 1e-9 * scale);
  fs::remove_all(d);
}
