#pragma once
// VTK XML output for ParaView ([output] vtk_every), through VTK's own writers
// (vtkXMLPolyDataWriter; vtkXMLPPolyDataWriter with a vtkMPIController under MPI).
//
//   DIR/vtk/grains_<step>.vtp     owned grains as points (+ one vertex cell each) with point data
//                                 radius, velocity, angular_velocity, force, torque, tag,
//                                 material and every aux field (e.g. wall:<name> history)
//                                 Under MPI: DIR/vtk/grains_<step>.pvtp + grains_<step>_<rank>.vtp
//                                 (written into DIR/vtk/.tmp_<kind>_<step>/, then renamed into
//                                 DIR/vtk, pieces first: every file is atomic, as the .vtp and .pvd)
//   DIR/vtk/walls_<step>.vtp      planar walls as quads (cell data: wall index, position,
//                                 velocity, normal force, stress), written by rank 0
//   DIR/vtk/bonds_<step>.vtp      intact parallel bonds as line cells from one grain's centre to
//                                 the other's (the periodic image where the pair straddles a
//                                 periodic boundary), with cell data tag_i, tag_j (int64),
//                                 normal_force, normal_stress (> 0 compression), shear_force
//                                 (vector), sigma_max, tau_max, r0, length. Each bond once over
//                                 all ranks; .pvtp + pieces under MPI like the grains.
//   DIR/vtk/membrane_<step>.vtp   membrane faces as polygons (MembraneStage::vtk_polygons through
//                                 add_polygon_layer below), .pvtp + pieces under MPI
//   DIR/vtk/<kind>.pvd            one collection per layer (time = simulated time), so ParaView
//                                 opens each series at once
//
// ---- API for other features (e.g. membrane faces as polygons) --------------------------------
// A layer is a function that fills a plain VtkMesh (no VTK types) for the current frame:
//   mesh.points      x0, y0, z0, x1, ...                 (points may be shared between cells)
//   mesh.verts / mesh.lines / mesh.polys   cells as lists of point indices; a polygon is one
//                    std::vector of its n >= 3 corner indices in order (any n)
//   mesh.cell_data   {name, components, values}: one tuple per cell, in the order verts, then
//                    lines, then polys (VTK's own order); values.size() = cells * components
//   mesh.point_data  {name, components, values}: one tuple per point
//   mesh.point_ids / mesh.cell_ids   int64 arrays (tags) per point / per cell
// and is registered with VtkWriter::add_layer(kind, fill, distributed): the writer then makes
// DIR/vtk/<kind>_<step>.vtp (.pvtp + pieces under MPI when distributed) and <kind>.pvd.
// distributed = true: every rank fills its own part (e.g. the faces of its owned grains);
// false: the state is replicated and only rank 0 is asked. Return false: no file this frame.
//
// Stages below io (boundary/, contact/) cannot include this header. For them the writer looks
// for a const member with std types only and, when the stage is in the simulation, adds the
// layer itself (add_polygon_layer below; the membrane is wired in VtkWriter's constructor):
//   bool vtk_polygons(const Simulation& sim, std::vector<double>& points,
//                     std::vector<std::vector<std::int64_t>>& polygons,
//                     std::vector<std::pair<std::string, std::vector<double>>>& cell_fields) const;
// points as above; polygons: corner indices; cell_fields: (name, values) with
// values.size() = polygons.size() * components (components = values.size() / polygons.size()).
// Fill this rank's part only (distributed); return false for no file this frame. So
// MembraneStage::vtk_polygons(...) gives DIR/vtk/membrane_<step>.vtp and membrane.pvd with no
// change in io/.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/comm.hpp"
#include "core/simulation.hpp"

namespace kdem {

// A frame's geometry in plain arrays (no VTK types in kdem headers).
struct VtkMesh {
  struct Array {
    std::string name;
    int components = 1;
    std::vector<double> values;  // n * components
  };
  std::vector<double> points;                                                // x0, y0, z0, x1, ...
  std::vector<std::vector<std::int64_t>> verts;                              // vertex cells (point indices)
  std::vector<std::vector<std::int64_t>> lines;                              // polylines (bonds: 2 points each)
  std::vector<std::vector<std::int64_t>> polys;                              // polygons (walls: quads; membrane faces)
  std::vector<Array> point_data, cell_data;                                  // cell data: verts, then lines, then polys
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> point_ids;  // int64 point data (tag)
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> cell_ids;   // int64 cell data (tags)
  std::size_t cell_count() const { return verts.size() + lines.size() + polys.size(); }
  std::size_t point_count() const { return points.size() / 3; }
};

// Fill the mesh for the current frame. Distributed layers fill this rank's part; replicated
// layers (every rank holds the same state, e.g. walls) are asked on rank 0 only.
// Return false to write no file this frame.
using VtkLayer = std::function<bool(const Simulation&, VtkMesh&)>;

class VtkWriter {
 public:
  // Creates DIR/vtk. With resume_step >= 0 (a restart) the existing .pvd collections are
  // continued: their frames after resume_step are dropped. Adds the "grains" layer, the
  // "walls" layer when the simulation has a wall stage, "bonds" when the pair stage has bonds,
  // and "membrane" when the membrane stage provides vtk_polygons (see above).
  VtkWriter(const std::string& dir, const Simulation& sim, long resume_step = -1);
  ~VtkWriter();
  VtkWriter(const VtkWriter&) = delete;
  VtkWriter& operator=(const VtkWriter&) = delete;

  // Layers are written in the order added; a kind already present is replaced.
  void add_layer(const std::string& kind, VtkLayer layer, bool distributed);
  bool has_layer(const std::string& kind) const;
  // Write every layer's file for the current step and update the collections. Collective.
  void write(const Simulation& sim);
  long frames() const { return frames_; }

  // The grains as a mesh (this rank's owned grains).
  static bool grains_mesh(const Simulation& sim, VtkMesh& mesh);
  // The walls of the wall stage as quads (false when there is none).
  static bool walls_mesh(const Simulation& sim, VtkMesh& mesh);
  // This rank's intact bonds as lines (each bond on one rank only; false without bonds).
  static bool bonds_mesh(const Simulation& sim, VtkMesh& mesh);

 private:
  struct Layer;
  std::string dir_;
  std::vector<std::unique_ptr<Layer>> layers_;
  Comm comm_;
  long resume_step_ = -1;
  long frames_ = 0;
};

// The plain-array polygon layer of a stage type S with a vtk_polygons member (see the top).
// Adds layer `kind` when the simulation has such a stage and S has the member; else nothing.
namespace vtk_detail {
template <class S>
auto polygons_of(const S& s, const Simulation& sim, VtkMesh& m, int)
    -> decltype(s.vtk_polygons(sim, m.points, m.polys,
                               std::declval<std::vector<std::pair<std::string, std::vector<double>>>&>()),
                bool()) {
  std::vector<std::pair<std::string, std::vector<double>>> fields;
  if (!s.vtk_polygons(sim, m.points, m.polys, fields)) return false;
  const std::size_t cells = m.polys.size();
  for (auto& [name, values] : fields) {
    const int comps = cells > 0 ? static_cast<int>(values.size() / cells) : 1;
    m.cell_data.push_back({name, comps > 0 ? comps : 1, std::move(values)});
  }
  return true;
}
template <class S>
bool polygons_of(const S&, const Simulation&, VtkMesh&, long) {
  return false;
}
template <class S>
constexpr auto has_polygons(int)
    -> decltype(std::declval<const S&>().vtk_polygons(
                    std::declval<const Simulation&>(), std::declval<std::vector<double>&>(),
                    std::declval<std::vector<std::vector<std::int64_t>>&>(),
                    std::declval<std::vector<std::pair<std::string, std::vector<double>>>&>()),
                true) {
  return true;
}
template <class S>
constexpr bool has_polygons(long) {
  return false;
}
}  // namespace vtk_detail

template <class S>
bool add_polygon_layer(VtkWriter& vtk, const Simulation& sim, const std::string& kind) {
  if constexpr (vtk_detail::has_polygons<S>(0)) {
    const S* stage = sim.find_stage<S>();
    if (!stage) return false;
    vtk.add_layer(
        kind,
        [](const Simulation& s, VtkMesh& m) {
          const S* st = s.find_stage<S>();
          return st && vtk_detail::polygons_of(*st, s, m, 0);
        },
        true);
    return true;
  } else {
    (void)vtk;
    (void)sim;
    (void)kind;
    return false;
  }
}

}  // namespace kdem
