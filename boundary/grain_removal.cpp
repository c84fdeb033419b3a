#include "boundary/grain_removal.hpp"

#include "core/simulation.hpp"

namespace kdem {

namespace {

// Stable compaction of rows [0, n) of one per-grain view: row i goes to dest(i) when kept.
// NOTE for maintainers: every per-grain field of Particles must be listed in
// remove_grains_in_box below (this belongs next to Particles in core once the lead takes it).
// to(j) = from(i) for a rank-1 view, row i -> row j for a rank-2 one. (The `if constexpr` is
// here, not in the kernels: nvcc rejects an extended lambda that first captures a variable
// inside an `if constexpr`.)
template <class V>
KOKKOS_INLINE_FUNCTION void copy_row(const V& to, int j, const V& from, int i, int cols) {
  if constexpr (static_cast<int>(V::rank) == 1) {
    (void)cols;
    to(j) = from(i);
  } else {
    for (int c = 0; c < cols; ++c) to(j, c) = from(i, c);
  }
}

template <class V>
void compact(const V& view, const IntView& keep, const IntView& dest, int n) {
  if (view.extent(0) == 0 || n == 0) return;
  V tmp(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(view.label()) + "_compact"), view.layout());
  const int cols = static_cast<int>(V::rank) == 1 ? 1 : static_cast<int>(view.extent(1));
  Kokkos::parallel_for(
      "kdem::boundary::compact_grains", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        if (keep(i)) copy_row(tmp, dest(i), view, i, cols);
      });
  Kokkos::parallel_for(
      "kdem::boundary::compact_grains_back", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i) { copy_row(view, i, tmp, i, cols); });
}

}  // namespace

int remove_grains_in_box(Particles& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const int n = p.n_local;
  if (n == 0) return 0;
  IntView keep("kdem::boundary::keep", n), dest("kdem::boundary::dest", n);
  const auto x = p.x;
  const real lx = lo[0], ly = lo[1], lz = lo[2], hx = hi[0], hy = hi[1], hz = hi[2];
  Kokkos::parallel_for(
      "kdem::boundary::remove_flag", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const bool inside = x(i, 0) >= lx && x(i, 0) <= hx && x(i, 1) >= ly && x(i, 1) <= hy && x(i, 2) >= lz &&
                            x(i, 2) <= hz;
        keep(i) = inside ? 0 : 1;
      });
  int kept = 0;
  Kokkos::parallel_scan(
      "kdem::boundary::remove_scan", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& acc, const bool final) {
        if (final) dest(i) = acc;
        acc += keep(i);
      },
      kept);
  if (kept == n) return 0;
  compact(p.x, keep, dest, n);
  compact(p.v, keep, dest, n);
  compact(p.w, keep, dest, n);
  compact(p.f, keep, dest, n);
  compact(p.torque, keep, dest, n);
  compact(p.radius, keep, dest, n);
  compact(p.mass, keep, dest, n);
  compact(p.inertia, keep, dest, n);
  compact(p.material, keep, dest, n);
  compact(p.tag, keep, dest, n);
  compact(p.group_mask, keep, dest, n);
  compact(p.x_at_build, keep, dest, n);
  if (p.aux_columns() > 0) compact(p.aux, keep, dest, n);
  Kokkos::fence();
  p.n_local = kept;
  p.n_ghost = 0;
  return n - kept;
}

int remove_grains_in_box(Simulation& sim, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const int removed = remove_grains_in_box(sim.particles(), lo, hi);
  sim.request_rebuild();
  return removed;
}

}  // namespace kdem
