#pragma once
// Radical (Laguerre) tessellation of a set of grains inside a container box: one Kokkos work
// item per cell ("kdem::boundary::laguerre_cells"), each clipping the container by its
// neighbours' radical planes (boundary/laguerre_cell.hpp) from its own binned search.
//
// Neighbour search: the points (all of them: owned, ghosts, imaginary grains) are binned on a
// grid of about one point per bin over the container box and the points' bounding box (bins
// sorted by point index, so the result does not depend on thread timing). Cell i visits rings of
// bins around its own (Chebyshev distance k = 0, 1, 2, ...). Every cell is clipped in one global
// order of its candidates, increasing t (the distance of the radical plane from x_i) then index,
// whatever the order the search finds them in: after ring k - 1 every point within D_k (the
// distance from x_i to the nearest face of the visited block of bins that has bins beyond it) has
// been seen, and no unseen point has t below f(D_k) (laguerre_cell.hpp), so the waiting
// candidates with t < f(D_k) are clipped, in order. Before ring k >= 1 the search stops when
// D_k >= laguerre::search_bound(rho, R_i, R_max): the cell is then certified closed and the
// rest is clipped. The search radius thus grows per cell until the cell is certified, or the grid
// is exhausted (all points seen). Since a clip that does not cut changes nothing, the cell
// depends only on the point set, not on which superset of the cutting points was offered
// (the reuse between computes, TessellationOptions::reuse_skin, rests on that). A cell with more
// waiting candidates than its buffer holds keeps the smaller half and searches again for the
// others (sweeps over windows of t; rare: cells that reach far through empty space).
//
// Capacity: every cell is first computed with laguerre::CapacitySmall; cells that overflow are
// listed (atomically) and recomputed with CapacityLarge, then CapacityHuge; a cell that
// overflows even that is a NumericalError naming the point. Face lists (optional) go to one
// buffer: each cell reserves its block with one atomic add, and if the buffer was too small the
// whole pass is repeated with the exact size (never truncated). Within a cell the faces are in
// a deterministic order.
//
// The tessellation assumes its point set is complete. A caller that holds only part of the points
// (MPI) checks each cell's certificate ball, laguerre::search_bound(rho, R_i, R_max) around the
// grain, against the region it knows completely (boundary/grain_gather.hpp: find_uncertified).
#include <array>
#include <cstddef>
#include <limits>
#include <string>

#include "core/types.hpp"

namespace kdem {

struct TessellationInput {
  VecView x;         // point positions
  RealView radius;   // point radii
  int n_points = 0;  // points [0, n_points) take part as neighbours
  IntView cells;     // point index of each cell to compute; empty: cells are points [0, n_cells)
  int n_cells = 0;
  std::array<real, 3> lo{0, 0, 0}, hi{0, 0, 0};  // container box
  // Clipping of known cells by extra points (the membrane's second pass): only the points
  // [search_begin, n_points) are binned and searched; before the search, cell k is clipped by the
  // planes of the points seed_neighbor[seed_offset(k), seed_offset(k) + seed_count(k)) (entries
  // < 0 skipped), e.g. the real neighbours of its cell from an earlier tessellation. The caller
  // guarantees that the seeds and the searched points together include every point that can cut
  // the cell. With tight_check, a cell with a vertex outside the box tight_lo/tight_hi gets
  // status cell_outside (the caller recomputes it in full).
  int search_begin = 0;
  IntView seed_offset, seed_count, seed_neighbor;  // empty: no seeds
  bool tight_check = false;
  std::array<real, 3> tight_lo{0, 0, 0}, tight_hi{0, 0, 0};
  // With TessellationOptions::stop_when_interior: per cell k, the container sides of interest
  // (bit s: side s = 0..5, xlo..zhi); a cell stops as interior once it has no face on those
  // sides (0: at once). Empty: all six sides.
  IntView side_mask;
  // A caller that holds only part of the points (MPI): per cell k, the distance from its point
  // within which it knows every point (<= 0, or an empty view: everything known). A cell whose
  // search has covered that distance while its certificate bound search_bound(rho, R_i, R_max)
  // still exceeds it stops there with status cell_gave_up (rho, sides, volume and faces of the
  // cell clipped so far, which contains the cell of the known points): the caller's certificate
  // test (grain_gather.hpp: find_uncertified) flags it, as it would the full cell (rho is an
  // upper bound while a cell is clipped, so now and then a cell gives up whose final certificate
  // would just have stayed inside: flagged too, safe for callers that recompute or ignore
  // flagged cells). Saves searching the empty space beyond the known points (the ghosts at the
  // outer edge of the ghost layer). Cells that do not give up are computed bit for bit as without.
  RealView give_up;
};

struct TessellationOptions {
  enum class Faces { none, all, neighbours_from };
  Faces faces = Faces::none;
  int face_min_neighbour = 0;  // Faces::neighbours_from: only faces with neighbour index >= this
  real bin_size = 0;           // 0: automatic (about one point per bin)
  // Boundary detection only: stop a cell as soon as it has no container face left (clipping can
  // only remove faces, so it can never touch the container again). Such cells get status
  // cell_interior and no volume/area/faces; cells that touch the container are complete.
  bool stop_when_interior = false;
  // With stop_when_interior: before clipping, test each side of interest in its plane (the
  // cell's face on a side is the side's rectangle cut by one half-plane per neighbour; clipping
  // it by the half-planes of the points in the nearby bins towards the side gives a superset,
  // widened by 1e-9 of the side's size). A cell whose faces on all sides of interest are thus
  // shown empty gets cell_interior without 3D clipping (a fraction of the cost; the cells that
  // touch are computed exactly as without it). A cell whose power cell vanishes may then be
  // reported interior rather than empty.
  bool screen_sides = true;
  // With faces: also each returned face's polygon (absolute coordinates, in order,
  // counter-clockwise seen from outside the cell), e.g. for VTK output. Off: no cost.
  bool polygons = false;
  // Reuse between computes (> 0: on; the skin as a fraction of the largest radius; for a caller
  // that tessellates nearly the same points again and again, e.g. the membrane's first pass at
  // every step). Each cell computed by the search caches the points within its certificate
  // distance + skin (at reference positions kept by the tessellator); the next computes clip it
  // by those only, as long as that provably holds every point that can cut it (the grains moved
  // less than the skin allows: else that cell is searched again). The cells are bit for bit the
  // same as without reuse (every cell is clipped in the same global order, increasing plane
  // distance t then index, whatever the points searched: see the cell kernel), so results do not
  // depend on what was reused (restarts, ranks). A new epoch (reference = the current points,
  // caches dropped) starts when the point count changes or any point moved more than
  // reuse_restart x the skin. Only unseeded computes of all points (search_begin = 0) with no give_up distance
  // use it; the others are computed as without.
  real reuse_skin = 0;
  // With reuse_skin: the move, as a fraction of the skin, beyond which a new epoch starts. Small
  // values keep nearly every cache sufficient; up to 1, more cells find their cache short and
  // are searched again (tests use that).
  real reuse_restart = 0.2;
};

// Per-cell status bits.
// cell_screened: with cell_interior, decided by the planar side screen (no clipping done).
// cell_gave_up: the search stopped at TessellationInput::give_up (certificate leaves it).
enum CellStatus : int {
  cell_ok = 0,
  cell_empty = 1,
  cell_interior = 4,
  cell_outside = 8,
  cell_screened = 16,
  cell_gave_up = 32
};

struct Tessellation {
  // Per cell k (in the order of TessellationInput::cells):
  RealView volume{"kdem::laguerre::volume", 0};
  RealView area{"kdem::laguerre::area", 0};  // total face area
  IntView n_faces{"kdem::laguerre::n_faces", 0};
  IntView sides{"kdem::laguerre::sides", 0};    // bit s set: touches container side s (0..5)
  IntView status{"kdem::laguerre::status", 0};  // CellStatus bits
  // Distance of the farthest vertex from the grain centre (complete and gave-up cells; 0 for
  // interior or empty ones): no point farther than laguerre::search_bound(rho, R_i, R_max) can cut the cell
  // (the certificate of a caller that knows points this tessellation did not see, e.g. MPI).
  RealView rho{"kdem::laguerre::rho", 0};
  // Faces (when asked for): cell k's are [face_offset(k), face_offset(k) + face_count(k)).
  IntView face_offset{"kdem::laguerre::face_offset", 0};
  IntView face_count{"kdem::laguerre::face_count", 0};
  IntView face_neighbor{"kdem::laguerre::face_neighbor", 0};  // point index, or side tag -1..-6
  RealView face_area{"kdem::laguerre::face_area", 0};
  VecView face_normal{"kdem::laguerre::face_normal", 0};  // unit, from the cell outwards
  int total_faces = 0;
  // Polygons (TessellationOptions::polygons): face q's corners are
  // face_vertex[face_vertex_offset(q), face_vertex_offset(q) + face_vertex_count(q)).
  IntView face_vertex_offset{"kdem::laguerre::face_vertex_offset", 0};
  IntView face_vertex_count{"kdem::laguerre::face_vertex_count", 0};
  VecView face_vertex{"kdem::laguerre::face_vertex", 0};
  int total_face_vertices = 0;

  // Statistics of the last compute().
  int cells_large = 0, cells_huge = 0;  // cells retried with larger buffers
  int empty = 0;                        // (interior-stopped cells count as not empty)
  int face_passes = 0;                  // 2 when the face buffer had to grow
  int outside = 0;                      // cells with status cell_outside (tight_check)
  int screened = 0;                     // cells with status cell_screened (screen_sides)
  int reused = 0;                       // cells computed from their cached candidates (reuse_skin)
  int reuse_fallbacks = 0;              // cells whose cache did not suffice (searched again)
  bool reuse_reset = false;             // this compute started a new reuse epoch

  std::size_t memory_bytes() const;
};

class LaguerreTessellator {
 public:
  // Computes all cells of `in`; `out` views are grown as needed and reused between calls.
  void compute(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out);
  std::size_t memory_bytes() const;

  // Phases of compute() (defined with it). begin_reuse is public only because CUDA forbids
  // extended lambdas in private member functions; compute() is its only caller. It starts a new
  // reuse epoch when the points are not those of the last one (TessellationOptions::reuse_skin).
  struct ComputeFrame;
  void begin_reuse(const TessellationOptions& opt, Tessellation& out, ComputeFrame& f, const VecView& x);

 private:
  void prepare_outputs(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out, ComputeFrame& f);
  template <class Kernel>
  void configure(Kernel& kernel, const TessellationInput& in, const TessellationOptions& opt, const Tessellation& out,
                 const ComputeFrame& f) const;
  void run_cell_levels(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out,
                       const ComputeFrame& f);
  bool buffers_held_everything(Tessellation& out, const ComputeFrame& f);
  void run_cell_passes(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out, ComputeFrame& f);
  void finish_compute(const TessellationInput& in, Tessellation& out, const ComputeFrame& f);

  IntView bin_offsets_{"kdem::laguerre::bin_offsets", 0};
  IntView bin_items_{"kdem::laguerre::bin_items", 0};
  IntView bin_counts_{"kdem::laguerre::bin_counts", 0};
  IntView bin_of_{"kdem::laguerre::bin_of", 0};
  IntView retry_{"kdem::laguerre::retry", 0};
  IntView retry_next_{"kdem::laguerre::retry_next", 0};
  // Complete cells of the last Faces::all compute, packed (laguerre::Cell::pack), so that a
  // seeded compute whose seeds are those face lists restores each cell instead of re-clipping.
  IntView store_ioff_{"kdem::laguerre::store_ioff", 0}, store_roff_{"kdem::laguerre::store_roff", 0};
  IntView store_point_{"kdem::laguerre::store_point", 0}, store_first_face_{"kdem::laguerre::store_first_face", 0};
  IntView store_ibuf_{"kdem::laguerre::store_ibuf", 0}, face_cell_{"kdem::laguerre::face_cell", 0};
  RealView store_rbuf_{"kdem::laguerre::store_rbuf", 0};
  VecView store_centre_{"kdem::laguerre::store_centre", 0};
  bool stored_valid_ = false;
  const int* stored_faces_ptr_ = nullptr;
  int stored_cells_ = 0, stored_faces_ = 0;
  std::array<real, 3> stored_lo_{0, 0, 0}, stored_hi_{0, 0, 0};
  // Reuse (TessellationOptions::reuse_skin): reference positions, per point its cached
  // candidates (cache_pool_[cache_off_, + cache_cnt_), cache_cnt_ < 0: none) and their radius.
  VecView ref_x_{"kdem::laguerre::ref_x", 0};
  IntView cache_off_{"kdem::laguerre::cache_off", 0}, cache_cnt_{"kdem::laguerre::cache_cnt", 0};
  IntView cache_pool_{"kdem::laguerre::cache_pool", 0};
  RealView cache_len_{"kdem::laguerre::cache_len", 0};
  Kokkos::View<int, MemSpace> pool_counter_{"kdem::laguerre::pool_counter"};
  bool ref_valid_ = false, pool_short_ = false;
  int ref_n_ = 0;
  real ref_skin_ = 0;
};

}  // namespace kdem
