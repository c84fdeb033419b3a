#include "core/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

#include "core/domain.hpp"
#include "core/math.hpp"

namespace kdem {

namespace {

// Exclusive scan of counts[0..n) into offsets[0..n] (offsets(n) = total). Returns the total.
int exclusive_scan(const IntView& counts, const IntView& offsets, int n) {
  int total = 0;
  Kokkos::parallel_scan(
      "kdem::core::nlist_scan", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& sum, const bool final) {
        const int c = counts(i);
        if (final) offsets(i) = sum;
        sum += c;
        if (final && i == n - 1) offsets(n) = sum;
      },
      total);
  if (n == 0) Kokkos::deep_copy(offsets, 0);
  return total;
}

template <class V>
void ensure(V& view, std::size_t n) {
  if (view.extent(0) < n) {
    // Reallocate without copying (contents are rebuilt), with head room against regrowth.
    view = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, view.label()), n + n / 8 + 16);
  }
}

// Visits the listed partners of row i: one functor for the counting and the filling pass, so
// the two can never disagree.
struct PairVisitor {
  VecView xs;
  RealView rad;
  TagView tags;
  IntView bin_of, bin_offsets, bin_items;
  int nbx, nby, nbz, n_local;
  real reach;
  template <class F>
  KOKKOS_INLINE_FUNCTION void operator()(const int i, F&& on_pair) const {
    const int bin = bin_of(i);
    const int bx = bin % nbx, by = (bin / nbx) % nby, bz = bin / (nbx * nby);
    const real xi = xs(i, 0), yi = xs(i, 1), zi = xs(i, 2), ri = rad(i);
    const tag_t ti = tags(i);
    for (int cz = math::imax(0, bz - 1); cz <= math::imin(nbz - 1, bz + 1); ++cz)
      for (int cy = math::imax(0, by - 1); cy <= math::imin(nby - 1, by + 1); ++cy)
        for (int cx = math::imax(0, bx - 1); cx <= math::imin(nbx - 1, bx + 1); ++cx) {
          const int nbin = (cz * nby + cy) * nbx + cx;
          for (int s = bin_offsets(nbin); s < bin_offsets(nbin + 1); ++s) {
            const int j = bin_items(s);
            if (j == i) continue;
            if (j < n_local && tags(j) < ti) continue;  // owned pair: row of the smaller tag
            const real dx = xi - xs(j, 0), dy = yi - xs(j, 1), dz = zi - xs(j, 2);
            const real cut = ri + rad(j) + reach;
            if (dx * dx + dy * dy + dz * dz < cut * cut) on_pair(j);
          }
        }
  }
};

}  // namespace

void NeighborList::build(const Particles& p, const Domain&, real reach, real bin_size) {
  const int n_local = p.n_local;
  const int n_total = p.n_total();
  n_rows = n_local;
  const auto x = p.x;
  const auto radius = p.radius;
  const auto tag = p.tag;

  // Bin grid over the extent of all grains (owned and ghosts).
  struct {
    real lo[3] = {0, 0, 0};
    real hi[3] = {0, 0, 0};
  } b;
  for (int d = 0; d < 3; ++d) {
    Kokkos::MinMaxScalar<real> mm;
    mm.min_val = 0;
    mm.max_val = 0;
    if (n_total > 0)
      Kokkos::parallel_reduce(
          "kdem::core::nlist_bounds", Kokkos::RangePolicy<ExecSpace>(0, n_total),
          KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<real>& acc) {
            if (x(i, d) < acc.min_val) acc.min_val = x(i, d);
            if (x(i, d) > acc.max_val) acc.max_val = x(i, d);
          },
          Kokkos::MinMax<real>(mm));
    b.lo[d] = mm.min_val;
    b.hi[d] = mm.max_val;
  }
  int nb[3];
  real cell[3];
  // Cap the bin count near the grain count: a sparse or elongated sample would otherwise
  // allocate far more bins than grains. Coarser bins stay correct (cell >= bin_size).
  const double max_bins = std::max(8.0 * n_total, 27.0);
  double scale = 1.0;
  for (int attempt = 0; attempt < 64; ++attempt) {
    double total = 1;
    for (int d = 0; d < 3; ++d) {
      const real extent = b.hi[d] - b.lo[d];
      nb[d] = std::max(1, static_cast<int>(std::floor(extent / (bin_size * scale))));
      cell[d] = nb[d] > 1 ? extent / nb[d] : std::max(extent, bin_size);
      total *= nb[d];
    }
    if (total <= max_bins) break;
    scale *= 1.25;
  }
  const int nbx = nb[0], nby = nb[1], nbz = nb[2];
  const int n_bins = nbx * nby * nbz;
  bins = n_bins;
  const real lo0 = b.lo[0], lo1 = b.lo[1], lo2 = b.lo[2];
  const real ic0 = 1 / cell[0], ic1 = 1 / cell[1], ic2 = 1 / cell[2];

  IntView bin_of(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::bin_of"), n_total);
  IntView bin_counts("kdem::nlist::bin_counts", n_bins);
  IntView bin_offsets(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::bin_offsets"), n_bins + 1);
  IntView bin_items(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::bin_items"), n_total);

  Kokkos::parallel_for(
      "kdem::core::nlist_bin", Kokkos::RangePolicy<ExecSpace>(0, n_total), KOKKOS_LAMBDA(const int i) {
        const int bx = math::imin(nbx - 1, math::imax(0, static_cast<int>((x(i, 0) - lo0) * ic0)));
        const int by = math::imin(nby - 1, math::imax(0, static_cast<int>((x(i, 1) - lo1) * ic1)));
        const int bz = math::imin(nbz - 1, math::imax(0, static_cast<int>((x(i, 2) - lo2) * ic2)));
        const int bin = (bz * nby + by) * nbx + bx;
        bin_of(i) = bin;
        Kokkos::atomic_add(&bin_counts(bin), 1);
      });
  exclusive_scan(bin_counts, bin_offsets, n_bins);
  Kokkos::deep_copy(bin_counts, 0);
  Kokkos::parallel_for(
      "kdem::core::nlist_bin_fill", Kokkos::RangePolicy<ExecSpace>(0, n_total), KOKKOS_LAMBDA(const int i) {
        const int bin = bin_of(i);
        const int slot = Kokkos::atomic_fetch_add(&bin_counts(bin), 1);
        bin_items(bin_offsets(bin) + slot) = i;
      });
  {
    int mx = 0;
    Kokkos::parallel_reduce(
        "kdem::core::nlist_bin_max", Kokkos::RangePolicy<ExecSpace>(0, n_bins),
        KOKKOS_LAMBDA(const int k, int& m) {
          if (bin_counts(k) > m) m = bin_counts(k);
        },
        Kokkos::Max<int>(mx));
    max_per_bin = mx;
  }

  const PairVisitor visit{x, radius, tag, bin_of, bin_offsets, bin_items, nbx, nby, nbz, n_local, reach};

  ensure(offsets, static_cast<std::size_t>(n_local) + 1);
  IntView row_counts(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::row_counts"), n_local);
  Kokkos::parallel_for(
      "kdem::core::nlist_count", Kokkos::RangePolicy<ExecSpace>(0, n_local), KOKKOS_LAMBDA(const int i) {
        int c = 0;
        visit(i, [&](int) { ++c; });
        row_counts(i) = c;
      });
  // Count first, then allocate exactly: the list is never truncated.
  n_pairs = exclusive_scan(row_counts, offsets, n_local);
  if (n_local == 0) Kokkos::deep_copy(offsets, 0);
  ensure(neighbors, static_cast<std::size_t>(n_pairs));
  ensure(pair_row, static_cast<std::size_t>(n_pairs));
  const auto offs = offsets;
  const auto nbrs = neighbors;
  const auto prow = pair_row;
  Kokkos::parallel_for(
      "kdem::core::nlist_fill", Kokkos::RangePolicy<ExecSpace>(0, n_local), KOKKOS_LAMBDA(const int i) {
        const int begin = offs(i);
        int k = begin;
        visit(i, [&](int j) {
          nbrs(k) = j;
          prow(k) = i;
          ++k;
        });
        // Sort the row by partner tag (rows are short: insertion sort).
        for (int a = begin + 1; a < k; ++a) {
          const int item = nbrs(a);
          const tag_t key = tag(item);
          int b = a - 1;
          while (b >= begin && tag(nbrs(b)) > key) {
            nbrs(b + 1) = nbrs(b);
            --b;
          }
          nbrs(b + 1) = item;
        }
      });

  // Transpose over owned columns.
  ensure(col_offsets, static_cast<std::size_t>(n_local) + 1);
  IntView col_counts("kdem::nlist::col_counts", n_local);
  const int np = n_pairs;
  Kokkos::parallel_for(
      "kdem::core::nlist_col_count", Kokkos::RangePolicy<ExecSpace>(0, np), KOKKOS_LAMBDA(const int k) {
        const int j = nbrs(k);
        if (j < n_local) Kokkos::atomic_add(&col_counts(j), 1);
      });
  const int n_col = exclusive_scan(col_counts, col_offsets, n_local);
  if (n_local == 0) Kokkos::deep_copy(col_offsets, 0);
  ensure(col_pairs, static_cast<std::size_t>(n_col));
  Kokkos::deep_copy(col_counts, 0);
  const auto coffs = col_offsets;
  const auto cpairs = col_pairs;
  Kokkos::parallel_for(
      "kdem::core::nlist_col_fill", Kokkos::RangePolicy<ExecSpace>(0, np), KOKKOS_LAMBDA(const int k) {
        const int j = nbrs(k);
        if (j < n_local) {
          const int slot = Kokkos::atomic_fetch_add(&col_counts(j), 1);
          cpairs(coffs(j) + slot) = k;
        }
      });
  Kokkos::parallel_for(
      "kdem::core::nlist_col_sort", Kokkos::RangePolicy<ExecSpace>(0, n_local), KOKKOS_LAMBDA(const int j) {
        const int begin = coffs(j), end = coffs(j + 1);
        for (int a = begin + 1; a < end; ++a) {
          const int item = cpairs(a);
          const tag_t key = tag(prow(item));
          int b = a - 1;
          while (b >= begin && tag(prow(cpairs(b))) > key) {
            cpairs(b + 1) = cpairs(b);
            --b;
          }
          cpairs(b + 1) = item;
        }
      });
}

std::size_t NeighborList::memory_bytes() const {
  return sizeof(int) * (offsets.extent(0) + neighbors.extent(0) + col_offsets.extent(0) +
                        col_pairs.extent(0) + pair_row.extent(0));
}

}  // namespace kdem
