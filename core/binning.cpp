#include "core/binning.hpp"

#include <algorithm>
#include <cmath>

#include "core/math.hpp"

namespace kdem {

GrainBins bin_grains(const VecView& x, int n, real min_cell, double max_bins) {
  GrainBins b;
  real hi[3] = {0, 0, 0};
  for (int d = 0; d < 3; ++d) {
    Kokkos::MinMaxScalar<real> mm;
    mm.min_val = 0;
    mm.max_val = 0;
    if (n > 0)
      Kokkos::parallel_reduce(
          "kdem::core::bin_bounds", Kokkos::RangePolicy<ExecSpace>(0, n),
          KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<real>& acc) {
            if (x(i, d) < acc.min_val) acc.min_val = x(i, d);
            if (x(i, d) > acc.max_val) acc.max_val = x(i, d);
          },
          Kokkos::MinMax<real>(mm));
    b.lo[d] = mm.min_val;
    hi[d] = mm.max_val;
  }
  int nb[3] = {1, 1, 1};
  const double limit = std::max(max_bins, 1.0);
  double scale = 1.0;
  for (int attempt = 0; attempt < 64; ++attempt) {
    double total = 1;
    for (int d = 0; d < 3; ++d) {
      const real extent = hi[d] - b.lo[d];
      nb[d] = min_cell > 0 ? std::max(1, static_cast<int>(std::floor(extent / (min_cell * scale)))) : 1;
      b.cell[d] = nb[d] > 1 ? extent / nb[d] : std::max(extent, min_cell);
      total *= nb[d];
    }
    if (total <= limit) break;
    scale *= 1.25;
  }
  b.nx = nb[0];
  b.ny = nb[1];
  b.nz = nb[2];
  b.n_bins = b.nx * b.ny * b.nz;
  const int nbx = b.nx, nby = b.ny, nbz = b.nz, n_bins = b.n_bins;
  const real lo0 = b.lo[0], lo1 = b.lo[1], lo2 = b.lo[2];
  // A zero-width axis (one bin) maps every grain to bin 0 whatever the inverse.
  const real ic0 = b.cell[0] > 0 ? 1 / b.cell[0] : 0, ic1 = b.cell[1] > 0 ? 1 / b.cell[1] : 0,
             ic2 = b.cell[2] > 0 ? 1 / b.cell[2] : 0;

  b.bin_of = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::bins::bin_of"), n);
  b.counts = IntView("kdem::bins::counts", n_bins);
  b.offsets = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::bins::offsets"), n_bins + 1);
  b.items = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::bins::items"), n);
  const auto bin_of = b.bin_of, counts = b.counts, offsets = b.offsets, items = b.items;
  Kokkos::parallel_for(
      "kdem::core::bin_assign", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const int bx = math::imin(nbx - 1, math::imax(0, static_cast<int>((x(i, 0) - lo0) * ic0)));
        const int by = math::imin(nby - 1, math::imax(0, static_cast<int>((x(i, 1) - lo1) * ic1)));
        const int bz = math::imin(nbz - 1, math::imax(0, static_cast<int>((x(i, 2) - lo2) * ic2)));
        const int bin = (bz * nby + by) * nbx + bx;
        bin_of(i) = bin;
        Kokkos::atomic_add(&counts(bin), 1);
      });
  // Exclusive scan of the counts (offsets(n_bins) = n).
  Kokkos::parallel_scan(
      "kdem::core::bin_scan", Kokkos::RangePolicy<ExecSpace>(0, n_bins),
      KOKKOS_LAMBDA(const int c, int& sum, const bool final) {
        if (final) offsets(c) = sum;
        sum += counts(c);
        if (final && c == n_bins - 1) offsets(n_bins) = sum;
      });
  // Fill with a per-bin cursor (the counts are rebuilt to their final values on the way).
  Kokkos::deep_copy(counts, 0);
  Kokkos::parallel_for(
      "kdem::core::bin_fill", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const int bin = bin_of(i);
        items(offsets(bin) + Kokkos::atomic_fetch_add(&counts(bin), 1)) = i;
      });
  return b;
}

}  // namespace kdem
