#pragma once
// Cartesian decomposition of the box over the ranks: the grid, this rank's sub-domain and its
// six face neighbours (-1 where a non-periodic box ends).
#include <array>

#include "core/comm.hpp"
#include "core/types.hpp"

namespace kdem {

struct Decomposition {
  std::array<int, 3> dims{1, 1, 1};
  std::array<int, 3> coords{0, 0, 0};
  // neighbor[d][0] = rank on the lo side along d, neighbor[d][1] = hi side; -1 = none.
  std::array<std::array<int, 2>, 3> neighbor{{{-1, -1}, {-1, -1}, {-1, -1}}};
  std::array<real, 3> sub_lo{0, 0, 0}, sub_hi{0, 0, 0};
  // This rank touches the global box face on that side (owned grains must stay inside there
  // on non-periodic axes; periodic images are shifted there).
  bool at_global_lo(int d) const { return coords[d] == 0; }
  bool at_global_hi(int d) const { return coords[d] == dims[d] - 1; }
};

// Grid for `ranks` ranks over a box of lengths L: the factorisation with the smallest total
// sub-domain surface (communication volume), or the user's grid (entries > 0) when given.
std::array<int, 3> choose_grid(int ranks, const std::array<real, 3>& L, const std::array<int, 3>& requested);

Decomposition decompose(const Comm& comm, const std::array<real, 3>& lo, const std::array<real, 3>& hi,
                        const std::array<bool, 3>& periodic, const std::array<int, 3>& requested);

}  // namespace kdem
