#pragma once
// Half neighbour list in CSR form, built by device binning.
// Each interacting pair appears exactly once per owning row:
//  - both grains owned: in the row of the grain with the smaller tag;
//  - one grain a ghost: in the owned grain's row (the ghost's owner, on this or another
//    rank, has the mirror entry: "newton off across ghosts", docs/architecture.md).
// A pair is listed when |x_i - x_j| < R_i + R_j + reach, reach = skin (+ stage extras).
// Within a row, neighbours are sorted by tag; the transpose (rows where a grain appears as
// the owned column) is sorted by row tag. Summing in these orders makes the force on every
// grain independent of when the list was rebuilt (bitwise on one backend).
#include <cstddef>

#include "core/particles.hpp"

namespace kdem {

class Domain;

class NeighborList {
 public:
  // CSR over owned rows: neighbours of row i are neighbors(offsets(i) .. offsets(i+1)-1).
  IntView offsets{"kdem::nlist::offsets", 0};
  IntView neighbors{"kdem::nlist::neighbors", 0};
  // Transpose over owned columns: entries (pair indices) where grain j is the owned column.
  IntView col_offsets{"kdem::nlist::col_offsets", 0};
  IntView col_pairs{"kdem::nlist::col_pairs", 0};
  // Row of each pair (inverse of offsets), for pair-parallel kernels.
  IntView pair_row{"kdem::nlist::pair_row", 0};

  int n_rows = 0;
  int n_pairs = 0;

  // Build over p's owned and ghost grains. bin_size must be >= 2 R_max + reach.
  void build(const Particles& p, const Domain& domain, real reach, real bin_size);

  std::size_t memory_bytes() const;
  // Statistics for run summaries.
  int bins = 0;
  int max_per_bin = 0;
};

}  // namespace kdem
