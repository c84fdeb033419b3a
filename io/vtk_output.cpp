#include "io/vtk_output.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "boundary/membrane_stage.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/bond_book.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/bond_events.hpp"
#include "io/number_format.hpp"
#include "io/output_file.hpp"

#if KDEM_HAVE_VTK
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLPPolyDataWriter.h>
#include <vtkXMLPolyDataWriter.h>
#if KDEM_HAVE_MPI && __has_include(<vtkMPIController.h>)
#include <vtkMPIController.h>
#define KDEM_VTK_MPI 1
#else
#define KDEM_VTK_MPI 0
#endif
#endif

namespace kdem {

struct VtkWriter::Layer {
  std::string kind;
  VtkLayer fill;
  bool distributed = false;
  std::vector<std::pair<double, std::string>> frames;  // (time, file name relative to DIR/vtk)
};

bool VtkWriter::grains_mesh(const Simulation& sim, VtkMesh& mesh) {
  const Particles& p = sim.particles();
  const int n = p.n_local;
  const auto sub = std::make_pair(0, n);
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, sub, Kokkos::ALL));
  mesh.points.resize(static_cast<std::size_t>(n) * 3);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) mesh.points[static_cast<std::size_t>(i) * 3 + d] = x(i, d);
  mesh.verts.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) mesh.verts[static_cast<std::size_t>(i)] = {i};
  auto vec = [&](const char* name, const VecView& view) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(view, sub, Kokkos::ALL));
    VtkMesh::Array a{name, 3, std::vector<double>(static_cast<std::size_t>(n) * 3)};
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) a.values[static_cast<std::size_t>(i) * 3 + d] = h(i, d);
    mesh.point_data.push_back(std::move(a));
  };
  {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.radius, sub));
    mesh.point_data.push_back({"radius", 1, std::vector<double>(h.data(), h.data() + n)});
  }
  vec("velocity", p.v);
  vec("angular_velocity", p.w);
  vec("force", p.f);
  vec("torque", p.torque);
  {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.material, sub));
    mesh.point_data.push_back({"material", 1, std::vector<double>(h.data(), h.data() + n)});
  }
  {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, sub));
    mesh.point_ids.emplace_back("tag", std::vector<std::int64_t>(h.data(), h.data() + n));
  }
  if (sim.find_stage<BondBook>()) {
    const std::vector<std::int32_t> c = intact_bonds_per_grain(sim);
    mesh.point_data.push_back({"bond_count", 1, std::vector<double>(c.begin(), c.end())});
  }
  if (p.aux_columns() > 0) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
    const auto& af = p.aux_fields();
    for (std::size_t k = 0; k < af.size(); ++k) {
      const int first = af[k].second, count = (k + 1 < af.size() ? af[k + 1].second : p.aux_columns()) - first;
      VtkMesh::Array a{af[k].first, count, std::vector<double>(static_cast<std::size_t>(n) * count)};
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < count; ++c) a.values[static_cast<std::size_t>(i) * count + c] = h(i, first + c);
      mesh.point_data.push_back(std::move(a));
    }
  }
  return true;
}

bool VtkWriter::walls_mesh(const Simulation& sim, VtkMesh& mesh) {
  const WallStageBase* walls = sim.find_stage<WallStageBase>();
  if (!walls || walls->wall_count() == 0) return false;
  const auto& box = sim.domain().settings();
  // The extent of a face along axis b: between the walls of axis b where both exist, else the box.
  auto range = [&](int b, real& lo, real& hi) {
    lo = box.lo[b];
    hi = box.hi[b];
    for (int k = 0; k < walls->wall_count(); ++k) {
      if (walls->spec(k).axis != b) continue;
      if (walls->spec(k).side == WallSide::lo)
        lo = walls->position(k);
      else
        hi = walls->position(k);
    }
  };
  VtkMesh::Array index{"wall_index", 1, {}}, position{"position", 1, {}}, velocity{"velocity", 3, {}},
      force{"normal_force", 1, {}}, stress{"stress", 1, {}};
  for (int k = 0; k < walls->wall_count(); ++k) {
    const int a = walls->spec(k).axis, b = (a + 1) % 3, c = (a + 2) % 3;
    real blo, bhi, clo, chi;
    range(b, blo, bhi);
    range(c, clo, chi);
    const std::int64_t first = static_cast<std::int64_t>(mesh.point_count());
    const real corners[4][2] = {{blo, clo}, {bhi, clo}, {bhi, chi}, {blo, chi}};
    for (const auto& cc : corners) {
      double pt[3];
      pt[a] = walls->position(k);
      pt[b] = cc[0];
      pt[c] = cc[1];
      mesh.points.insert(mesh.points.end(), pt, pt + 3);
    }
    mesh.polys.push_back({first, first + 1, first + 2, first + 3});
    index.values.push_back(k);
    position.values.push_back(walls->position(k));
    const Vec3 u = walls->velocity(k);
    velocity.values.insert(velocity.values.end(), {u.x, u.y, u.z});
    force.values.push_back(walls->normal_force(k));
    stress.values.push_back(walls->stress(k));
  }
  mesh.cell_data = {index, position, velocity, force, stress};
  return true;
}

bool VtkWriter::bonds_mesh(const Simulation& sim, VtkMesh& mesh) {
  const BondBook* book = sim.find_stage<BondBook>();
  if (!book) return false;
  const Particles& p = sim.particles();
  const NeighborList& list = sim.neighbors();
  const PairState& bonds = book->bond_state();
  VtkMesh::Array normal_force{"normal_force", 1, {}}, normal_stress{"normal_stress", 1, {}},
      shear_force{"shear_force", 3, {}}, sigma_max{"sigma_max", 1, {}}, tau_max{"tau_max", 1, {}}, r0{"r0", 1, {}},
      length{"length", 1, {}};
  std::vector<std::int64_t> tag_i, tag_j;
  // Between rebuilds the bond state is keyed to the list (entry k = pair k); it always is after
  // a step. Anything else (a bag of entries just after a restore) has no geometry to draw.
  if (bonds.entries() == list.n_pairs && list.n_pairs > 0) {
    const int nt = p.n_total();
    const auto all = std::make_pair(0, nt);
    auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, all, Kokkos::ALL));
    auto radius = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.radius, all));
    auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, all));
    const auto pairs = std::make_pair(0, list.n_pairs);
    auto rows = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.pair_row, pairs));
    auto nbrs = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.neighbors, pairs));
    auto st = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(bonds.values, pairs, Kokkos::ALL));
    const BondParams bp = book->bond_params();
    for (int k = 0; k < list.n_pairs; ++k) {
      if (st(k, ParallelBond::intact) == real(0)) continue;
      const int i = rows(k), j = nbrs(k);
      // A pair with a ghost is listed by both owners (and twice on one rank across a periodic
      // boundary): the row with the smaller tag draws it, as the bond stage counts it.
      if (j >= p.n_local && !(tag(i) < tag(j))) continue;
      real s[ParallelBond::state_size];
      for (int e = 0; e < ParallelBond::state_size; ++e) s[e] = st(k, e);
      const Vec3 xi{x(i, 0), x(i, 1), x(i, 2)}, xj{x(j, 0), x(j, 1), x(j, 2)};
      const real r = norm(xi - xj);
      const BondResult res = ParallelBond::stresses(bp, r, radius(i), radius(j), s);
      const real rb = bp.lambda * math::min(radius(i), radius(j));
      const real area = math::pi * rb * rb;
      const std::int64_t first = static_cast<std::int64_t>(mesh.point_count());
      mesh.points.insert(mesh.points.end(), {xi.x, xi.y, xi.z, xj.x, xj.y, xj.z});
      mesh.lines.push_back({first, first + 1});
      normal_stress.values.push_back(bp.kn * (s[ParallelBond::r0] - r));
      normal_force.values.push_back(bp.kn * area * (s[ParallelBond::r0] - r));
      shear_force.values.insert(shear_force.values.end(),
                                {s[ParallelBond::fs], s[ParallelBond::fs + 1], s[ParallelBond::fs + 2]});
      sigma_max.values.push_back(res.sigma_max);
      tau_max.values.push_back(res.tau_max);
      r0.values.push_back(s[ParallelBond::r0]);
      length.values.push_back(r);
      // Canonical orientation of the state: a = the smaller tag.
      tag_i.push_back(std::min<std::int64_t>(tag(i), tag(j)));
      tag_j.push_back(std::max<std::int64_t>(tag(i), tag(j)));
    }
  }
  mesh.cell_data = {normal_force, normal_stress, shear_force, sigma_max, tau_max, r0, length};
  mesh.cell_ids = {{"tag_i", std::move(tag_i)}, {"tag_j", std::move(tag_j)}};
  return true;  // a file every frame, empty when every bond broke (the series stays complete)
}

namespace {

std::string collection_text(const std::vector<std::pair<double, std::string>>& frames) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n"
     << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
     << "  <Collection>\n";
  for (const auto& [t, file] : frames)
    os << "    <DataSet timestep=\"" << format_double(t) << "\" part=\"0\" file=\"" << file << "\"/>\n";
  os << "  </Collection>\n</VTKFile>\n";
  return os.str();
}

// Frames of an existing collection written by collection_text (restart), with their steps.
std::vector<std::pair<double, std::string>> read_collection(const std::string& path, const std::string& kind,
                                                            long up_to_step) {
  std::vector<std::pair<double, std::string>> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    const auto ts = line.find("timestep=\""), fs = line.find("file=\"");
    if (ts == std::string::npos || fs == std::string::npos) continue;
    const double t = std::strtod(line.c_str() + ts + 10, nullptr);
    const std::string file = line.substr(fs + 6, line.find('"', fs + 6) - fs - 6);
    const std::string pre = kind + "_";
    if (file.compare(0, pre.size(), pre) != 0) continue;
    const long step = std::strtol(file.c_str() + pre.size(), nullptr, 10);
    if (step <= up_to_step) out.emplace_back(t, file);
  }
  return out;
}

#if KDEM_HAVE_VTK
vtkSmartPointer<vtkPolyData> to_polydata(const VtkMesh& m) {
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  const vtkIdType np = static_cast<vtkIdType>(m.point_count());
  pts->SetNumberOfPoints(np);
  for (vtkIdType i = 0; i < np; ++i) pts->SetPoint(i, &m.points[static_cast<std::size_t>(i) * 3]);
  pd->SetPoints(pts);
  auto cells = [](const std::vector<std::vector<std::int64_t>>& list) {
    vtkNew<vtkCellArray> ca;
    for (const auto& c : list) {
      std::vector<vtkIdType> ids(c.begin(), c.end());
      ca->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
    }
    return vtkSmartPointer<vtkCellArray>(ca.GetPointer());
  };
  if (!m.verts.empty()) pd->SetVerts(cells(m.verts));
  if (!m.lines.empty()) pd->SetLines(cells(m.lines));
  if (!m.polys.empty()) pd->SetPolys(cells(m.polys));
  auto add = [](vtkDataSetAttributes* attrs, const VtkMesh::Array& a) {
    vtkNew<vtkDoubleArray> arr;
    arr->SetName(a.name.c_str());
    arr->SetNumberOfComponents(a.components);
    const vtkIdType n = static_cast<vtkIdType>(a.values.size() / static_cast<std::size_t>(std::max(a.components, 1)));
    arr->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n * a.components; ++i) arr->SetValue(i, a.values[static_cast<std::size_t>(i)]);
    attrs->AddArray(arr);
  };
  for (const auto& a : m.point_data) add(pd->GetPointData(), a);
  for (const auto& a : m.cell_data) add(pd->GetCellData(), a);
  auto add_ids = [](vtkDataSetAttributes* attrs, const std::string& name, const std::vector<std::int64_t>& ids) {
    vtkNew<vtkTypeInt64Array> arr;
    arr->SetName(name.c_str());
    arr->SetNumberOfTuples(static_cast<vtkIdType>(ids.size()));
    for (std::size_t i = 0; i < ids.size(); ++i) arr->SetValue(static_cast<vtkIdType>(i), ids[i]);
    attrs->AddArray(arr);
  };
  for (const auto& [name, ids] : m.point_ids) add_ids(pd->GetPointData(), name, ids);
  for (const auto& [name, ids] : m.cell_ids) add_ids(pd->GetCellData(), name, ids);
  if (pd->GetPointData()->HasArray("radius")) pd->GetPointData()->SetActiveScalars("radius");
  return pd;
}

void write_vtp(const std::string& path, vtkPolyData* pd) {
  const std::string tmp = temporary_name(path);
  vtkNew<vtkXMLPolyDataWriter> w;
  w->SetFileName(tmp.c_str());
  w->SetInputData(pd);
  w->SetDataModeToAppended();
  w->SetCompressorTypeToZLib();
  if (w->Write() != 1) throw InputError("cannot write " + tmp + " (VTK writer failed)");
  commit_temporary(path);
}

#if KDEM_VTK_MPI
vtkMPIController* mpi_controller() {
  // One controller over MPI_COMM_WORLD, initialised externally (kdem or the test owns MPI).
  static vtkMPIController* c = [] {
    vtkMPIController* ctrl = vtkMPIController::New();
    ctrl->Initialize(nullptr, nullptr, 1);
    return ctrl;
  }();
  return c;
}
#endif
#endif

}  // namespace

VtkWriter::VtkWriter(const std::string& dir, const Simulation& sim, long resume_step)
    : dir_(dir + "/vtk"), comm_(sim.comm()), resume_step_(resume_step) {
#if !KDEM_HAVE_VTK
  (void)resume_step;
  throw InputError(dir_ + ": [output] vtk_every needs VTK, and this kdem was built without it");
#else
  if (comm_.is_root()) make_output_dir(dir_);
  comm_.barrier();  // the directory exists before any rank writes into it
  add_layer("grains", &VtkWriter::grains_mesh, true);
  if (sim.find_stage<WallStageBase>()) add_layer("walls", &VtkWriter::walls_mesh, false);
  if (sim.find_stage<BondBook>()) add_layer("bonds", &VtkWriter::bonds_mesh, true);
  add_polygon_layer<MembraneStage>(*this, sim, "membrane");  // once the stage has vtk_polygons
#endif
}

VtkWriter::~VtkWriter() = default;

bool VtkWriter::has_layer(const std::string& kind) const {
  for (const auto& l : layers_)
    if (l->kind == kind) return true;
  return false;
}

void VtkWriter::add_layer(const std::string& kind, VtkLayer layer, bool distributed) {
  for (auto& l : layers_)
    if (l->kind == kind) {
      l->fill = std::move(layer);
      l->distributed = distributed;
      return;
    }
  auto l = std::make_unique<Layer>();
  l->kind = kind;
  l->fill = std::move(layer);
  l->distributed = distributed;
  // A restart continues the layer's collection up to its step (later frames are redone).
  if (resume_step_ >= 0) l->frames = read_collection(dir_ + "/" + kind + ".pvd", kind, resume_step_);
  layers_.push_back(std::move(l));
}

void VtkWriter::write(const Simulation& sim) {
#if KDEM_HAVE_VTK
  const std::string step = std::to_string(sim.current_step());
  for (auto& l : layers_) {
    std::string file;
    if (l->distributed && comm_.parallel()) {
#if KDEM_VTK_MPI
      // Every rank writes its piece, rank 0 the .pvtp that names them (VTK's parallel writer).
      VtkMesh mesh;
      const bool filled = l->fill(sim, mesh);
      // No file when no rank has anything this frame (every rank decides the same).
      if (comm_.max(static_cast<std::int64_t>(filled ? 1 : 0)) == 0) continue;
      auto pd = to_polydata(mesh);
      // VTK's parallel writer writes no piece file for a rank whose part is empty (no points),
      // e.g. a rank that owns no grains, or no intact bonds: count the pieces to expect.
      const std::int64_t pieces_expected = comm_.sum(static_cast<std::int64_t>(mesh.point_count() > 0 ? 1 : 0));
      file = l->kind + "_" + step + ".pvtp";
      // Atomic as every output: VTK writes the .pvtp and the pieces (<kind>_<step>_<rank>.vtp,
      // named after the .pvtp, which refers to them by relative name) into a hidden temporary
      // directory; once every rank's writer has returned, rank 0 moves the pieces into DIR/vtk,
      // then the .pvtp (rename: atomic on one file system), then rewrites the .pvd. A killed run
      // leaves at most DIR/vtk/.tmp_<kind>_<step>/ and unreferenced pieces, never a final name
      // that ParaView would read half written.
      const std::string tmpdir = dir_ + "/.tmp_" + l->kind + "_" + step;
      std::string err;
      if (comm_.is_root()) {
        std::error_code ec;
        std::filesystem::remove_all(tmpdir, ec);
        std::filesystem::create_directories(tmpdir, ec);
        if (ec) err = "cannot create " + tmpdir + ": " + ec.message();
      }
      if (comm_.sum(err.empty() ? 0 : 1) > 0) throw InputError(err.empty() ? "cannot create " + tmpdir : err);
      vtkNew<vtkXMLPPolyDataWriter> w;
      w->SetController(mpi_controller());
      w->SetFileName((tmpdir + "/" + file).c_str());
      w->SetInputData(pd);
      w->SetNumberOfPieces(comm_.size());
      w->SetStartPiece(comm_.rank());
      w->SetEndPiece(comm_.rank());
      w->SetDataModeToAppended();
      w->SetCompressorTypeToZLib();
      const int ok = w->Write();
      // Also the point after which every rank's piece is complete on disk.
      if (comm_.sum(ok == 1 ? 0 : 1) > 0)
        throw InputError("cannot write " + dir_ + "/" + file + " (VTK writer failed)");
      if (comm_.is_root()) {
        std::error_code ec;
        std::vector<std::string> pieces;
        for (const auto& e : std::filesystem::directory_iterator(tmpdir, ec))
          if (e.path().filename().string() != file) pieces.push_back(e.path().filename().string());
        if (ec) err = "cannot list " + tmpdir + ": " + ec.message();
        if (pieces.size() != static_cast<std::size_t>(pieces_expected) && err.empty())
          err = tmpdir + ": " + std::to_string(pieces.size()) + " pieces for " + std::to_string(pieces_expected) +
                " ranks with data (of " + std::to_string(comm_.size()) + ")";
        for (const auto& piece : pieces)
          if (err.empty() && std::rename((tmpdir + "/" + piece).c_str(), (dir_ + "/" + piece).c_str()) != 0)
            err = "cannot rename " + tmpdir + "/" + piece + " to " + dir_ + "/" + piece;
        if (err.empty() && std::rename((tmpdir + "/" + file).c_str(), (dir_ + "/" + file).c_str()) != 0)
          err = "cannot rename " + tmpdir + "/" + file + " to " + dir_ + "/" + file;
        if (err.empty()) std::filesystem::remove(tmpdir, ec);
      }
      if (comm_.sum(err.empty() ? 0 : 1) > 0) throw InputError(err.empty() ? "cannot move " + tmpdir : err);
#else
      throw InputError("VTK output on several ranks needs VTK's ParallelMPI module");
#endif
    } else {
      std::int64_t written = 0;
      if (l->distributed || comm_.is_root()) {
        VtkMesh mesh;
        if (l->fill(sim, mesh)) {
          write_vtp(dir_ + "/" + l->kind + "_" + step + ".vtp", to_polydata(mesh));
          written = 1;
        }
      }
      // A replicated layer is written by rank 0, which decides for all (same state everywhere).
      if (comm_.parallel()) written = comm_.max(written);
      if (!written) continue;
      file = l->kind + "_" + step + ".vtp";
    }
    // Replace a frame of the same step (a restart redoing it), then rewrite the collection.
    const double t = sim.time();
    const std::string stem = l->kind + "_" + step + ".";
    while (!l->frames.empty() && l->frames.back().second.compare(0, stem.size(), stem) == 0) l->frames.pop_back();
    l->frames.emplace_back(t, file);
    if (comm_.is_root()) write_file_atomic(dir_ + "/" + l->kind + ".pvd", collection_text(l->frames));
  }
  ++frames_;
#else
  (void)sim;
#endif
}

}  // namespace kdem
