#pragma once
// Per-grain radical (Laguerre) Voronoi cell volumes: the series field "cell_volume" and the
// VTK grains' point data "cell_volume" (docs/output.md, "Cell volumes"). Computed only when a
// written frame asks for them, with boundary/laguerre_tessellation (the same cells as
// `kdem voronoi` and the membrane's first tessellation).
//
// Container (cell_volume_container, the same on every rank), per axis d:
//   - periodic axis: the domain box; the cells are the periodic tessellation's (ghost images,
//     or every grain's 3^k periodic images in the fallback below), so they tile the box;
//   - an axis the membrane holds (membrane stage enabled, pressure kind not none): the
//     membrane's own container, the scene's membrane box (or, with container = "auto", nothing)
//     grown to enclose every grain sphere (as MembraneStage::update builds it);
//   - otherwise: the innermost wall on each side of the axis (lo: the largest lo-side wall
//     position, hi: the smallest hi-side one), a side without a wall the domain box; grown to
//     enclose every grain centre (a centre outside its container would have no cell).
// The cells fill the container: with no periodic axis the volumes sum to its volume.
//
// MPI: each rank tessellates its owned grains with its ghosts as neighbours. A cell whose
// certificate ball (boundary/laguerre_cell.hpp: no grain beyond it can cut the cell; radius from
// the cell and every rank's largest grain) leaves the region in which this rank knows every
// grain (boundary/grain_gather.hpp: its sub-domain + the ghost width less half the skin, on inner
// faces and periodic axes) is uncertified: the grains of all ranks inside the uncertified cells'
// balls (with their periodic images) are gathered and exactly those cells are recomputed with
// them (one exchange of the balls, one of the grains inside them; no rank receives the whole
// set). So every volume is that of the complete tessellation; recomputed() says how many cells
// needed the gathered grains (the series records it per frame), gathered() how many grains came.
#include <array>
#include <vector>

#include "boundary/laguerre_tessellation.hpp"
#include "core/simulation.hpp"

namespace kdem {

struct CellVolumeContainer {
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};
  std::array<bool, 3> periodic{false, false, false};
  real volume() const { return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]); }
};

// The container of the rule above for the current state. Collective (grain extents).
CellVolumeContainer cell_volume_container(const Simulation& sim);

class CellVolumes {
 public:
  // Cell volume of every owned grain [0, n_local), in owned order. Collective.
  const std::vector<double>& compute(const Simulation& sim);
  // As compute(), but reuses the last result when it was computed at the same step (the series
  // and the VTK grains of one step share one tessellation). Collective.
  const std::vector<double>& at_step(const Simulation& sim);
  const std::vector<double>& volumes() const { return volumes_; }
  const CellVolumeContainer& container() const { return container_; }
  // Cells (all ranks) of the last compute() recomputed with the gathered point set.
  long recomputed() const { return recomputed_; }
  // Grains (and images) gathered for them (all ranks) in the last compute().
  long gathered() const { return gathered_; }

 private:
  LaguerreTessellator local_, global_;
  Tessellation cells_, cells_global_;
  std::vector<double> volumes_;
  CellVolumeContainer container_;
  long recomputed_ = 0, gathered_ = 0;
  long step_ = -1;
};

}  // namespace kdem
