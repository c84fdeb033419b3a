#pragma once
// The contact moment behind the average-stress tensor (PHYSICS.md "Stresses and strains"):
//   M_ab = sum over grain-grain contacts of f_a l_b,
// f the contact force on grain j from grain i and l = x_j - x_i (the branch vector), so that
// sigma = M / V is compression positive. Measured at thermo rows only, from the current state
// (positions, velocities, contact history): the law is evaluated on a copy of the history with
// no time increment (dt = 0), so the measurement changes nothing, needs no per-step work, is the
// same after a rebuild or a restart, and does not depend on when the list was last rebuilt.
// Pairs with a ghost partner count 1/2 on each of the two owners (the ghost's owner holds the
// mirror entry), so the sum over ranks counts every contact once.
// Parallel-bond forces are not included (the moment is that of the contact law's forces).
// A thermo row measures it with the contact-network sums in one pass (contact/contact_network.hpp);
// this moment-only pass serves the periodic cell's stress servo within a step.
#include <array>

#include "contact/contact_geometry.hpp"
#include "contact/listed_pairs.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

// Adds wgt F_a (x) d to m[9] (row-major): the moment of one contact, F_a the law's force on a
// and d = x_a - x_b (f on b from a is -F_a and l = x_b - x_a = -d, so f (x) l = F_a (x) d).
KOKKOS_INLINE_FUNCTION void add_contact_moment(double* m, const double wgt, const Vec3& fa, const Vec3& d) {
  const real f[3] = {fa.x, fa.y, fa.z};
  const real l[3] = {d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) m[3 * a + b] += wgt * f[a] * l[b];
}

template <class Law>
struct ContactMomentKernel {
  using value_type = double[];
  unsigned value_count = 9;
  ListedPairs<Law> pairs;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type m) const {
    pairs.for_each_contact(i, [&](const int j, const typename ListedPairs<Law>::Pair& q, const ContactForce& cf) {
      add_contact_moment(m, pairs.weight(j), cf.force, q.d);
    });
  }
};

// The pair stage's implementation (its law's parameter table and contact history).
template <class Law>
std::array<double, 9> compute_contact_moment(const Kokkos::View<typename Law::PairParams**, MemSpace>& params,
                                             const PairState& history, const Simulation& sim) {
  const auto& p = sim.particles();
  ContactMomentKernel<Law> k;
  k.pairs = ListedPairs<Law>::of(params, history, sim);
  std::array<double, 9> out{};
  if (p.n_local == 0) return out;
  Kokkos::View<double*, HostSpace> result("kdem::contact::moment", 9);
  Kokkos::parallel_reduce("kdem::contact::contact_moment", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k, result);
  Kokkos::fence();
  for (int c = 0; c < 9; ++c) out[c] = result(c);
  return out;
}

}  // namespace kdem
