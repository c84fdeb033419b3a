#include "core/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

#include "core/binning.hpp"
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
    // The up to three bins cx - 1 .. cx + 1 of a (cy, cz) line are consecutive, and so are their
    // items: one run of candidates per line (9 runs, not 27 bins). The visit order does not
    // matter: rows are sorted by partner tag afterwards.
    const int cx0 = math::imax(0, bx - 1), cx1 = math::imin(nbx - 1, bx + 1);
    for (int cz = math::imax(0, bz - 1); cz <= math::imin(nbz - 1, bz + 1); ++cz)
      for (int cy = math::imax(0, by - 1); cy <= math::imin(nby - 1, by + 1); ++cy) {
        const int line = (cz * nby + cy) * nbx;
        const int s1 = bin_offsets(line + cx1 + 1);
        for (int s = bin_offsets(line + cx0); s < s1; ++s) {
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

// The scratch row length for the search: the previous build's longest row with head room
// (old_offsets still hold that list), or on the first build the longest row counted exactly
// (a second search pass, this once; row_counts then hold the counts).
int scratch_capacity(const PairVisitor& visit, const IntView& old_offsets, int n_rows_before, int n_local,
                     const IntView& row_counts) {
  int cap = 0;
  if (n_rows_before > 0 && old_offsets.extent(0) > static_cast<std::size_t>(n_rows_before)) {
    const auto old_offs = old_offsets;
    int prev = 0;
    Kokkos::parallel_reduce(
        "kdem::core::nlist_prev_row_max", Kokkos::RangePolicy<ExecSpace>(0, n_rows_before),
        KOKKOS_LAMBDA(const int i, int& m) {
          const int len = old_offs(i + 1) - old_offs(i);
          if (len > m) m = len;
        },
        Kokkos::Max<int>(prev));
    if (prev > 0) cap = prev + prev / 4 + 4;
  }
  if (cap == 0) {
    // First build: count the rows exactly (a second search pass, this once).
    Kokkos::parallel_for(
        "kdem::core::nlist_count", Kokkos::RangePolicy<ExecSpace>(0, n_local), KOKKOS_LAMBDA(const int i) {
          int c = 0;
          visit(i, [&](int) { ++c; });
          row_counts(i) = c;
        });
    int mx = 0;
    Kokkos::parallel_reduce(
        "kdem::core::nlist_row_max", Kokkos::RangePolicy<ExecSpace>(0, n_local),
        KOKKOS_LAMBDA(const int i, int& m) {
          if (row_counts(i) > m) m = row_counts(i);
        },
        Kokkos::Max<int>(mx));
    cap = math::imax(mx, 1);
  }
  return cap;
}

// Every row's partners into a scratch row of `cap` slots, row_counts(i) = row i's length. A row
// longer than cap makes the search run again with cap = the longest row (updated), so no
// row is truncated. Returns the scratch rows.
IntView search_rows(const PairVisitor& visit, int n_local, const IntView& row_counts, int& cap) {
  IntView scratch;
  int longest = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    scratch = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::scratch"),
                      static_cast<std::size_t>(n_local) * static_cast<std::size_t>(cap));
    const int c_cap = cap;
    longest = 0;
    Kokkos::parallel_reduce(
        "kdem::core::nlist_search", Kokkos::RangePolicy<ExecSpace>(0, n_local),
        KOKKOS_LAMBDA(const int i, int& m) {
          const std::size_t base = static_cast<std::size_t>(i) * static_cast<std::size_t>(c_cap);
          int c = 0;
          visit(i, [&](int j) {
            if (c < c_cap) scratch(base + c) = j;
            ++c;
          });
          row_counts(i) = c;
          if (c > m) m = c;
        },
        Kokkos::Max<int>(longest));
    if (n_local == 0) longest = 0;
    if (longest <= cap) break;
    // A row outgrew the head room: search again with every row fitting (the counts are exact).
    if (attempt == 1) Kokkos::abort("kdem::NeighborList::build: a row outgrew its counted length");
    cap = longest;
  }
  return scratch;
}

// The CSR rows from the scratch rows, each sorted by partner tag; pair_row(k) = the row of pair k.
void fill_rows(const IntView& scratch, int cap, int n_local, const TagView& tag, const IntView& offs,
               const IntView& nbrs, const IntView& prow) {
  const int c_cap = cap;
  Kokkos::parallel_for(
      "kdem::core::nlist_fill", Kokkos::RangePolicy<ExecSpace>(0, n_local), KOKKOS_LAMBDA(const int i) {
        const int begin = offs(i), end = offs(i + 1);
        const std::size_t base = static_cast<std::size_t>(i) * static_cast<std::size_t>(c_cap);
        for (int k = begin; k < end; ++k) {
          nbrs(k) = scratch(base + (k - begin));
          prow(k) = i;
        }
        // Sort the row by partner tag (rows are short: insertion sort).
        for (int a = begin + 1; a < end; ++a) {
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
}

// The transpose over owned columns: col_pairs lists, per owned grain j, the pairs k whose
// partner is j, sorted by the tag of their row grain.
void build_transpose(const IntView& nbrs, const IntView& prow, const TagView& tag, int n_local, int np,
                     IntView& col_offsets, IntView& col_pairs) {
  ensure(col_offsets, static_cast<std::size_t>(n_local) + 1);
  IntView col_counts("kdem::nlist::col_counts", n_local);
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

}  // namespace

void NeighborList::build(const Particles& p, const Domain&, real reach, real bin_size) {
  const int n_local = p.n_local;
  const int n_total = p.n_total();
  const int n_rows_before = n_rows;
  n_rows = n_local;
  const auto x = p.x;
  const auto radius = p.radius;
  const auto tag = p.tag;

  // Bins over the extent of all grains (owned and ghosts), at most ~8 per grain
  // (core/binning.hpp, shared with the spatial sort).
  const GrainBins gb = bin_grains(x, n_total, bin_size, std::max(8.0 * n_total, 27.0));
  const int nbx = gb.nx, nby = gb.ny, nbz = gb.nz;
  bins = gb.n_bins;
  const IntView bin_of = gb.bin_of, bin_offsets = gb.offsets, bin_items = gb.items, bin_counts = gb.counts;
  {
    int mx = 0;
    Kokkos::parallel_reduce(
        "kdem::core::nlist_bin_max", Kokkos::RangePolicy<ExecSpace>(0, gb.n_bins),
        KOKKOS_LAMBDA(const int k, int& m) {
          if (bin_counts(k) > m) m = bin_counts(k);
        },
        Kokkos::Max<int>(mx));
    max_per_bin = mx;
  }

  const PairVisitor visit{x, radius, tag, bin_of, bin_offsets, bin_items, nbx, nby, nbz, n_local, reach};

  // One search pass: every row writes its partners into a scratch row of `cap` slots (cap from
  // the previous build's longest row, with head room) and counts them all; the rows are then
  // packed into CSR. A row longer than cap (rare: the first build, or a denser packing) makes
  // the pass run again with cap = the longest row seen, so the list is never truncated. Visit
  // order and the in-row sort are those of a count + fill build: the list is the same.
  IntView row_counts(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::nlist::row_counts"), n_local);
  int cap = scratch_capacity(visit, offsets, n_rows_before, n_local, row_counts);
  // The scratch rows live only during the build (freed on return: no lasting memory per grain).
  const IntView scratch = search_rows(visit, n_local, row_counts, cap);
  // Counted (or searched) first, then allocated exactly: the list is never truncated.
  ensure(offsets, static_cast<std::size_t>(n_local) + 1);
  n_pairs = exclusive_scan(row_counts, offsets, n_local);
  if (n_local == 0) Kokkos::deep_copy(offsets, 0);
  ensure(neighbors, static_cast<std::size_t>(n_pairs));
  ensure(pair_row, static_cast<std::size_t>(n_pairs));
  fill_rows(scratch, cap, n_local, tag, offsets, neighbors, pair_row);
  build_transpose(neighbors, pair_row, tag, n_local, n_pairs, col_offsets, col_pairs);
}

std::size_t NeighborList::memory_bytes() const {
  return sizeof(int) *
         (offsets.extent(0) + neighbors.extent(0) + col_offsets.extent(0) + col_pairs.extent(0) + pair_row.extent(0));
}

}  // namespace kdem
