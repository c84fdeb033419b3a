#include "core/decomposition.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace kdem {

std::array<int, 3> choose_grid(int ranks, const std::array<real, 3>& L, const std::array<int, 3>& requested) {
  // Every factorisation a x b x c = ranks that agrees with the requested entries (> 0); the one
  // with the smallest sub-domain surface wins (ties: the first in a, b order).
  std::array<int, 3> best{0, 0, 0};
  double best_cost = std::numeric_limits<double>::max();
  // Lengths relative to the longest, so that the surface stays finite for any finite box.
  const double scale = std::max({L[0], L[1], L[2]});
  for (int a = 1; a <= ranks; ++a) {
    if (ranks % a != 0) continue;
    for (int b = 1; a * b <= ranks; ++b) {
      if ((ranks / a) % b != 0) continue;
      const std::array<int, 3> g{a, b, ranks / (a * b)};
      bool matches = true;
      for (int d = 0; d < 3; ++d) matches = matches && (requested[d] <= 0 || requested[d] == g[d]);
      if (!matches) continue;
      const double sx = L[0] / scale / g[0], sy = L[1] / scale / g[1], sz = L[2] / scale / g[2];
      const double cost = sx * sy + sy * sz + sx * sz;
      if (cost < best_cost * (1 - 1e-12)) {
        best_cost = cost;
        best = g;
      }
    }
  }
  if (best[0] == 0) {
    std::ostringstream msg;
    msg << "[domain] grid = [" << requested[0] << ", " << requested[1] << ", " << requested[2]
        << "] cannot be made from " << ranks << " ranks (0 = choose that axis)";
    throw InputError(msg.str());
  }
  return best;
}

Decomposition decompose(const Comm& comm, const std::array<real, 3>& lo, const std::array<real, 3>& hi,
                        const std::array<bool, 3>& periodic, const std::array<int, 3>& requested) {
  Decomposition dec;
  const std::array<real, 3> L{hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  dec.dims = choose_grid(comm.size(), L, requested);
  // Rank order: x fastest (the same on every rank, no MPI_Cart reordering, so that rank r's
  // sub-domain is a pure function of r and the grid).
  const int r = comm.rank();
  dec.coords = {r % dec.dims[0], (r / dec.dims[0]) % dec.dims[1], r / (dec.dims[0] * dec.dims[1])};
  auto rank_of = [&](std::array<int, 3> c) { return c[0] + dec.dims[0] * (c[1] + dec.dims[1] * c[2]); };
  for (int d = 0; d < 3; ++d) {
    for (int side = 0; side < 2; ++side) {
      std::array<int, 3> c = dec.coords;
      c[d] += side == 0 ? -1 : 1;
      if (c[d] < 0 || c[d] >= dec.dims[d]) {
        if (!periodic[d]) {
          dec.neighbor[d][side] = -1;
          continue;
        }
        c[d] = (c[d] + dec.dims[d]) % dec.dims[d];
      }
      dec.neighbor[d][side] = rank_of(c);
    }
    dec.sub_lo[d] = lo[d] + L[d] * dec.coords[d] / dec.dims[d];
    dec.sub_hi[d] = dec.coords[d] == dec.dims[d] - 1 ? hi[d] : lo[d] + L[d] * (dec.coords[d] + 1) / dec.dims[d];
  }
  return dec;
}

}  // namespace kdem
