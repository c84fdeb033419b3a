#include "core/grain_extent.hpp"

#include <limits>

namespace kdem {

void global_grain_extent(const Particles& p, const Comm& comm, real grow, std::array<real, 3>& lo,
                         std::array<real, 3>& hi) {
  const int nl = p.n_local;
  const auto x = p.x;
  const auto radius = p.radius;
  for (int d = 0; d < 3; ++d) {
    Kokkos::MinMaxScalar<real> mm;
    mm.min_val = std::numeric_limits<real>::infinity();
    mm.max_val = -std::numeric_limits<real>::infinity();
    if (nl > 0)
      Kokkos::parallel_reduce(
          "kdem::core::grain_extent", Kokkos::RangePolicy<ExecSpace>(0, nl),
          KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<real>& acc) {
            const real a = x(i, d) - grow * radius(i), b = x(i, d) + grow * radius(i);
            if (a < acc.min_val) acc.min_val = a;
            if (b > acc.max_val) acc.max_val = b;
          },
          Kokkos::MinMax<real>(mm));
    lo[d] = comm.min(static_cast<double>(mm.min_val));
    hi[d] = comm.max(static_cast<double>(mm.max_val));
  }
}

}  // namespace kdem
