#include "boundary/grain_removal.hpp"

#include "core/grain_buffer.hpp"
#include "core/simulation.hpp"

namespace kdem {

int remove_grains_in_box(Particles& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const int n = p.n_local;
  if (n == 0) return 0;
  IntView keep(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::keep"), n);
  const auto x = p.x;
  const real lx = lo[0], ly = lo[1], lz = lo[2], hx = hi[0], hy = hi[1], hz = hi[2];
  Kokkos::parallel_for(
      "kdem::boundary::remove_flag", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const bool inside =
            x(i, 0) >= lx && x(i, 0) <= hx && x(i, 1) >= ly && x(i, 1) <= hy && x(i, 2) >= lz && x(i, 2) <= hz;
        keep(i) = inside ? 0 : 1;
      });
  // Core's stable compaction (the migration packing: every per-grain field, aux columns and
  // forces included); it drops the ghosts.
  compact_owned(p, keep);
  return n - p.n_local;
}

int remove_grains_in_box(Simulation& sim, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const int removed = remove_grains_in_box(sim.particles(), lo, hi);
  sim.request_rebuild();
  return removed;
}

}  // namespace kdem
