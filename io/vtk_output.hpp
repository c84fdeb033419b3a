#pragma once
// VTK XML output for ParaView ([output] vtk_every), through VTK's own writers
// (vtkXMLPolyDataWriter; vtkXMLPPolyDataWriter with a vtkMPIController under MPI).
//
//   DIR/vtk/grains_<step>.vtp     owned grains as points (+ one vertex cell each) with point data
//                                 radius, velocity, angular_velocity, force, torque, tag,
//                                 material and every aux field (e.g. wall:<name> history)
//                                 Under MPI: DIR/vtk/grains_<step>.pvtp + grains_<step>_<rank>.vtp
//   DIR/vtk/walls_<step>.vtp      planar walls as quads (cell data: wall index, position,
//                                 velocity, normal force, stress), written by rank 0
//   DIR/vtk/grains.pvd, walls.pvd collections (time = simulated time) so ParaView opens each
//                                 series at once
//
// Extension point: any later feature adds a layer (add_layer) that fills a VtkMesh per frame
// -- membrane faces as polygons, bonds as lines -- and gets DIR/vtk/<kind>_<step>.vtp and
// <kind>.pvd without touching this file's VTK code.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/comm.hpp"

namespace kdem {

class Simulation;

// A frame's geometry in plain arrays (no VTK types in kdem headers).
struct VtkMesh {
  struct Array {
    std::string name;
    int components = 1;
    std::vector<double> values;  // n * components
  };
  std::vector<double> points;                   // x0, y0, z0, x1, ...
  std::vector<std::vector<std::int64_t>> verts;  // vertex cells (point indices)
  std::vector<std::vector<std::int64_t>> lines;  // polylines (bonds: 2 points each)
  std::vector<std::vector<std::int64_t>> polys;  // polygons (walls: quads; membrane faces)
  std::vector<Array> point_data, cell_data;      // cell data: verts, then lines, then polys
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> point_ids;  // int64 point data (tag)
  std::size_t point_count() const { return points.size() / 3; }
};

// Fill the mesh for the current frame. Distributed layers fill this rank's part; replicated
// layers (every rank holds the same state, e.g. walls) are asked on rank 0 only.
// Return false to write no file this frame.
using VtkLayer = std::function<bool(const Simulation&, VtkMesh&)>;

class VtkWriter {
 public:
  // Creates DIR/vtk. With resume_step >= 0 (a restart) the existing .pvd collections are
  // continued: their frames after resume_step are dropped. Adds the "grains" layer, and the
  // "walls" layer when the simulation has a wall stage.
  VtkWriter(const std::string& dir, const Simulation& sim, long resume_step = -1);
  ~VtkWriter();
  VtkWriter(const VtkWriter&) = delete;
  VtkWriter& operator=(const VtkWriter&) = delete;

  void add_layer(const std::string& kind, VtkLayer layer, bool distributed);
  // Write every layer's file for the current step and update the collections. Collective.
  void write(const Simulation& sim);
  long frames() const { return frames_; }

  // The grains as a mesh (this rank's owned grains).
  static bool grains_mesh(const Simulation& sim, VtkMesh& mesh);
  // The walls of the wall stage as quads (false when there is none).
  static bool walls_mesh(const Simulation& sim, VtkMesh& mesh);

 private:
  struct Layer;
  std::string dir_;
  std::vector<std::unique_ptr<Layer>> layers_;
  Comm comm_;
  long frames_ = 0;
};

}  // namespace kdem
