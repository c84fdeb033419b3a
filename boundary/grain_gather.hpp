#pragma once
// Completing Laguerre cells over MPI (the membrane's two tessellations, io/cell_volume).
//
// A rank knows every grain of the region known_region(): its sub-domain grown, on inner faces
// and periodic axes, by the ghost width less half the skin (a grain that was not sent as a ghost
// at the last rebuild lay farther than the width, and has moved at most skin/2 since). A cell
// computed from the known grains is complete when its certificate ball (centre x_i, radius
// laguerre::search_bound(rho, R_i, R_max) with the largest radius of ALL grains: no grain beyond
// it can cut the cell) lies in that region; otherwise it is "uncertified" (find_uncertified).
// The truncated cell contains the true one, so every grain that can cut the true cell lies in
// the truncated cell's ball: gathering the grains inside the balls (gather_grains_near, one
// collective exchange of the balls and then of the grains inside them, O(grains near the balls)
// data, O(n_owned) work per rank) and recomputing those cells with them gives the complete cells
// in one round.
#include <array>
#include <vector>

#include "boundary/laguerre_tessellation.hpp"
#include "core/simulation.hpp"

namespace kdem {

struct GatherBall {
  real x[3] = {0, 0, 0};
  real r = 0;
};

// Coordinate c of the imaginary grain that a grain at coordinate x_c (radius r) gets beyond
// container side `side` (0..5: xlo, xhi, ylo, yhi, zlo, zhi): x + 2 r e (PHYSICS.md, membrane
// step B). The membrane makes its imaginary grains with it and gather_grains_near sends the
// grains whose imaginary grains fall in a ball with it: one definition keeps the two the same.
KOKKOS_INLINE_FUNCTION real imaginary_coordinate(const real x_c, const int c, const real r, const int side) {
  const real sign = (side % 2) ? real(1) : real(-1);
  return x_c + (c == side / 2 ? 2 * sign * r : real(0));
}

struct KnownRegion {
  std::array<real, 3> lo, hi;
};
// The region in which this rank knows every grain now (owned and ghosts; +-inf on faces of the
// global box that are not periodic).
KnownRegion known_region(const Simulation& sim);

struct UncertifiedCell {
  int k = 0;        // cell index in the tessellation
  int i = 0;        // its point
  real radius = 0;  // the point's radius
  GatherBall ball;  // certificate ball (centre: the point; radius grown by `extra`)
};
// Cells k in [0, n_cells) of `t` (point cells(k), or k when cells is empty) that are complete
// (not interior, empty) and whose ball x +- (search_bound(rho, R, r_max) + extra) leaves the box
// lo..hi, in increasing k. Runs on the device; the short list comes to the host.
std::vector<UncertifiedCell> find_uncertified(const Tessellation& t, const IntView& cells, int n_cells,
                                              const VecView& x, const RealView& radius, const std::array<real, 3>& lo,
                                              const std::array<real, 3>& hi, real r_max, real extra = 0);

// Grains of all ranks gathered for this rank.
struct GatheredGrains {
  int n = 0;
  std::vector<real> x;           // 3 n (the image's position)
  std::vector<real> r;           // n
  std::vector<int> payload;      // the owner's payload value of the grain (0 without payload)
  std::vector<int> rank, index;  // owner rank and the grain's owned index there
  std::vector<int> image;        // 0: the grain itself; else its periodic image (shift code)
  // Cell points of this rank's owned grains (their unshifted copies), -1 where not gathered.
  std::vector<int> find_own(int my_rank, const std::vector<int>& owned) const;
};

// Collective: every owned grain of every rank, with its periodic images (shifts of one box
// length on the domain's periodic axes), whose centre lies within one of this rank's balls
// (each grain once, however many balls hold it). `payload` (optional, one int per owned grain)
// travels with the grains. With no ball on any rank it returns at once after one reduction.
// payload_imaginary (the membrane's second cells): the payload is a mask of container sides s
// (bit s, 0..5 = xlo..zhi), and a grain also goes where one of its imaginary grains
// x + 2 R e_s (s in its mask; e_s the outward axis direction) lies inside a ball, so the balls
// need only hold the points that can cut the cells, real or imaginary.
GatheredGrains gather_grains_near(const Simulation& sim, const std::vector<GatherBall>& balls,
                                  const IntView& payload = IntView(), bool payload_imaginary = false);

// Statistics of this process's gathers (cumulative, this rank): calls that gathered, balls
// asked for, grains received, seconds (host clock, collectives included), of which the
// selection of the grains to send (host loop over the owned grains).
struct GatherStats {
  long gathers = 0, balls = 0, grains = 0;
  double seconds = 0, select_seconds = 0;
};
const GatherStats& gather_stats();

}  // namespace kdem
