#pragma once
// Counting sort of grains into a regular grid of bins: the one binning shared by the neighbour
// list (core/neighbor_list.cpp) and the spatial sort at rebuilds (sort_owned_by_cell in
// core/grain_buffer.cpp). The grid spans the grains' bounding box; a bin is at least `min_cell`
// wide on every axis (one bin on an axis thinner than that), and the grid is coarsened by
// factors of 1.25 until it has at most `max_bins` bins (a sparse or elongated sample would
// otherwise allocate far more bins than grains; coarser bins stay correct for a neighbour
// search, since every bin is still >= min_cell).
#include "core/types.hpp"

namespace kdem {

struct GrainBins {
  int nx = 1, ny = 1, nz = 1;  // bins per axis; bin index = (bz * ny + by) * nx + bx
  int n_bins = 1;
  real lo[3] = {0, 0, 0};    // lower corner of the grid (the grains' bounding box)
  real cell[3] = {0, 0, 0};  // bin size per axis
  IntView bin_of;            // [n]: bin of grain i
  IntView offsets;           // [n_bins + 1]: grains of bin b are items(offsets(b) .. offsets(b+1)-1)
  IntView items;             // [n]: grain indices grouped by bin (order inside a bin: unspecified)
  IntView counts;            // [n_bins]: grains per bin
};

// Bins grains [0, n) of positions x. max_bins < 1 is taken as 1.
GrainBins bin_grains(const VecView& x, int n, real min_cell, double max_bins);

}  // namespace kdem
