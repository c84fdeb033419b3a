// Force chains in the VTK output (the layer "contacts", docs/output.md "VTK files"), read back
// with vtkXMLPolyDataReader: two grains at rest at a known overlap delta under a Hooke law give
// one line from grain i's centre (the smaller tag) to grain j's, with cell data normal_force =
// k_n delta, tangential_force 0, overlap delta, bonded 0, sliding 0, tag_i < tag_j; the grains'
// point data "stress" (9 components) is k_n delta (R - delta / 2) / V n (x) n.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkPointData.h>

#include <cmath>
#include <memory>

#include "io/contact_frame.hpp"
#include "io/contact_vtk.hpp"
#include "io/vtk_output.hpp"
#include "tests/support/hooke_stage.hpp"
#include "tests/support/scratch.hpp"
#include "tests/support/vtk_read.hpp"

using namespace kdem;

TEST_CASE("force chains: one line per contact with its normal force, read back by VTK", "[contacts][vtk]") {
  const double kn = 1.0e5, Ri = 0.8e-3, Rj = 1.0e-3, r = 1.79e-3, delta = Ri + Rj - r;
  const double n[3] = {1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};
  DomainSettings ds;
  ds.lo = {-0.01, -0.01, -0.01};
  ds.hi = {0.01, 0.01, 0.01};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 1e-7;
  Simulation sim(ds, rs);
  GrainSet g;
  g.resize(2);
  g.x = {0.0, r * n[0]};
  g.y = {0.0, r * n[1]};
  g.z = {0.0, r * n[2]};
  g.radius = {Rj, Ri};
  g.tag = {5, 3};
  load_grains(sim.particles(), g, {2500.0});
  sim.add_stage(test::hooke_stage(kn, 2e4, 0.0, 0.0, 0.5));
  sim.setup();

  const auto dir = test::fresh_dir("contact_vtk");
  auto frame = std::make_shared<ContactFrame>();
  {
    VtkWriter vtk(dir.string(), sim);
    vtk.add_layer(
        "contacts", [frame](const Simulation& s, VtkMesh& m) { return contacts_mesh(s, *frame, m); }, true);
    vtk.add_layer(
        "grains",
        [frame](const Simulation& s, VtkMesh& m) {
          VtkWriter::grains_mesh(s, m);
          m.point_data.push_back({"stress", 9, frame->grain_stress(s)});
          return true;
        },
        true);
    vtk.write(sim);
  }
  auto pd = test::read_polydata(dir / "vtk" / "contacts_0.vtp");
  REQUIRE(pd->GetNumberOfLines() == 1);
  vtkNew<vtkIdList> ids;
  pd->GetLines()->InitTraversal();
  REQUIRE(pd->GetLines()->GetNextCell(ids));
  double a[3], b[3];
  pd->GetPoint(ids->GetId(0), a);
  pd->GetPoint(ids->GetId(1), b);
  for (int d = 0; d < 3; ++d) {
    CHECK(a[d] == Catch::Approx(r * n[d]).epsilon(1e-14));  // grain i = tag 3
    CHECK(std::abs(b[d]) < 1e-15);                          // grain j = tag 5 at the origin
  }
  vtkCellData* cd = pd->GetCellData();
  CHECK(cd->GetArray("normal_force")->GetTuple1(0) == Catch::Approx(kn * delta).epsilon(1e-9));
  CHECK(std::abs(cd->GetArray("tangential_force")->GetTuple1(0)) < 1e-12 * kn * delta);
  CHECK(cd->GetArray("overlap")->GetTuple1(0) == Catch::Approx(delta).epsilon(1e-9));
  CHECK(cd->GetArray("tag_i")->GetTuple1(0) == 3);
  CHECK(cd->GetArray("tag_j")->GetTuple1(0) == 5);
  CHECK(cd->GetArray("bonded")->GetTuple1(0) == 0);
  CHECK(cd->GetArray("sliding")->GetTuple1(0) == 0);

  auto gr = test::read_polydata(dir / "vtk" / "grains_0.vtp");
  vtkDataArray* st = gr->GetPointData()->GetArray("stress");
  REQUIRE(st);
  REQUIRE(st->GetNumberOfComponents() == 9);
  vtkDataArray* tags = gr->GetPointData()->GetArray("tag");
  for (vtkIdType p = 0; p < gr->GetNumberOfPoints(); ++p) {
    const double R = tags->GetTuple1(p) == 3 ? Ri : Rj;
    const double scale = kn * delta * (R - 0.5 * delta) / (4.0 / 3.0 * M_PI * R * R * R);
    for (int e = 0; e < 9; ++e)
      CHECK(st->GetComponent(p, e) == Catch::Approx(scale * n[e / 3] * n[e % 3]).epsilon(1e-9));
  }
}
