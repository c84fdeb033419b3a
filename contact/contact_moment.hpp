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
#include <array>

#include "contact/contact_fabric.hpp"
#include "contact/contact_geometry.hpp"
#include "contact/contact_records.hpp"
#include "contact/listed_pairs.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

// Implemented by the pair stage; found with Simulation::find_stage<ContactMomentSource>().
class ContactMomentSource {
 public:
  virtual ~ContactMomentSource() = default;
  // This rank's share of M (row-major: M[3 a + b]); not reduced over ranks.
  virtual std::array<double, 9> contact_moment(const Simulation& sim) const = 0;
  // This rank's contact-network sums and its owned grains' contact counts
  // (contact/contact_fabric.hpp); not reduced over ranks.
  virtual ContactFabric contact_fabric(const Simulation& sim,
                                       const Kokkos::View<int*, MemSpace>& grain_contacts) const = 0;
  // One record per pair of the current list (contact/contact_records.hpp), for output frames.
  virtual PairRecordView pair_records(const Simulation& sim) const = 0;
};

template <class Law>
struct ContactMomentKernel {
  using value_type = double[];
  unsigned value_count = 9;
  ListedPairs<Law> pairs;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type m) const {
    const Vec3 xi = load(pairs.x, i);
    const real ri = pairs.radius(i);
    for (int k = pairs.offsets(i); k < pairs.offsets(i + 1); ++k) {
      const int j = pairs.neighbors(k);
      const Vec3 d = xi - load(pairs.x, j);
      const real r2 = norm2(d);
      const real rsum = ri + pairs.radius(j);
      if (!(r2 < rsum * rsum) || r2 == real(0)) continue;
      const auto q = pairs.orient(i, j, d, r2);
      const ContactForce cf = pairs.force(i, j, k, q.g);
      // f on b from a is -F_a and l = x_b - x_a = -d: f (x) l = F_a (x) d.
      const double wgt = j < pairs.n_local ? 1.0 : 0.5;
      const real fa[3] = {cf.force.x, cf.force.y, cf.force.z};
      const real da[3] = {q.d.x, q.d.y, q.d.z};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m[3 * a + b] += wgt * fa[a] * da[b];
    }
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
