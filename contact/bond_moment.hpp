#pragma once
// The parallel bonds' share of the average-stress moment (boundary/sample_stress.hpp):
//   M_ab += sum over intact bonds of F_a d_b,
// F the bond force on grain a (the smaller tag), F_n n + F_s with F_n = k_n A (r_0 - r) at the
// current centre distance r and F_s the stored shear force (contact/parallel_bond.hpp), and
// d = x_a - x_b, so that, as for contacts, f (x) l with f the force on b and l = x_b - x_a.
// Measured at thermo rows from the state (nothing is updated); a bond with a ghost partner counts
// 1/2 on each of the two owners, so the sum over ranks counts every bond once. This rank's share,
// not reduced over ranks.
#include <array>

#include "contact/bond_book.hpp"
#include "contact/parallel_bond.hpp"
#include "core/simulation.hpp"

namespace kdem {

struct BondMomentKernel {
  using value_type = double[];
  unsigned value_count = 9;
  VecView x;
  RealView radius;
  TagView tag;
  IntView rows, neighbors;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> state;
  BondParams params;
  int n_local;

  KOKKOS_INLINE_FUNCTION void operator()(const int k, value_type m) const {
    if (state(k, ParallelBond::intact) == real(0)) return;
    const int i = rows(k), j = neighbors(k);
    const bool row_is_a = tag(i) < tag(j);
    Vec3 d = load(x, i) - load(x, j);
    if (!row_is_a) d = -d;
    const real r = norm(d);
    if (!(r > real(0))) return;
    const Vec3 n = (real(1) / r) * d;
    const real rb = params.lambda * math::min(radius(i), radius(j));
    const real fn = params.kn * math::pi * rb * rb * (state(k, ParallelBond::r0) - r);
    const real f[3] = {fn * n.x + state(k, ParallelBond::fs), fn * n.y + state(k, ParallelBond::fs + 1),
                       fn * n.z + state(k, ParallelBond::fs + 2)};
    const real l[3] = {d.x, d.y, d.z};
    const double wgt = j < n_local ? 1.0 : 0.5;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m[3 * a + b] += wgt * f[a] * l[b];
  }
};

inline std::array<double, 9> bond_moment(const BondBook& book, const Simulation& sim) {
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  std::array<double, 9> out{};
  const PairState& bonds = book.bond_state();
  // The bond state is keyed like the list (one entry per pair) once it was remapped.
  if (bonds.entries() != list.n_pairs || list.n_pairs == 0) return out;
  BondMomentKernel k;
  k.x = p.x;
  k.radius = p.radius;
  k.tag = p.tag;
  k.rows = list.pair_row;
  k.neighbors = list.neighbors;
  k.state = bonds.values;
  k.params = book.bond_params();
  k.n_local = p.n_local;
  Kokkos::View<double*, HostSpace> result("kdem::contact::bond_moment", 9);
  Kokkos::parallel_reduce("kdem::contact::bond_moment", Kokkos::RangePolicy<ExecSpace>(0, list.n_pairs), k, result);
  Kokkos::fence();
  for (int c = 0; c < 9; ++c) out[c] = result(c);
  return out;
}

}  // namespace kdem
