#pragma once
// Contact-network figures behind the packing measures (boundary/packing_measures.hpp), measured
// at thermo rows only from the current state, as the contact moment (contact/contact_moment.hpp):
// the law is evaluated on a copy of the history with no time increment, so the measurement
// changes nothing. Over the grain-grain pairs in contact (r < R_i + R_j; a pair with a ghost
// partner counts 1/2 on each of the two owners, so the sums over ranks count every contact once):
//   contacts        sum of the weights
//   sliding         weight of the contacts at the Coulomb limit: |F_t| >= (1 - 1e-9) mu |F_n|
//                   (a frictionless pair, mu = 0, counts as sliding)
//   force_sum       sum of |F| (the law's total force on the pair, normal + tangential)
//   fabric[6]       sum of n_a n_b: xx, yy, zz, xy, xz, yz (n the unit normal)
// and per owned grain the number of its grain-grain contacts (grain_contacts, integers: each
// pair adds 1 to its owned grains; the order of the additions does not change an integer sum).
#include <array>

#include "contact/contact_geometry.hpp"
#include "contact/listed_pairs.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

struct ContactFabric {
  double contacts = 0;
  double sliding = 0;
  double force_sum = 0;
  std::array<double, 6> fabric{};
};

// The values of one ContactFabricKernel reduction, in order.
enum ContactFabricSum : int {
  fabric_contacts = 0,
  fabric_sliding,
  fabric_force,
  fabric_nn,
  fabric_sum_count = fabric_nn + 6
};

template <class Law>
struct ContactFabricKernel {
  using value_type = double[];
  unsigned value_count = fabric_sum_count;
  ListedPairs<Law> pairs;
  Kokkos::View<int*, MemSpace> grain_contacts;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type m) const {
    const Vec3 xi = load(pairs.x, i);
    const real ri = pairs.radius(i);
    int own = 0;
    for (int k = pairs.offsets(i); k < pairs.offsets(i + 1); ++k) {
      const int j = pairs.neighbors(k);
      const Vec3 d = xi - load(pairs.x, j);
      const real r2 = norm2(d);
      const real rsum = ri + pairs.radius(j);
      if (!(r2 < rsum * rsum) || r2 == real(0)) continue;
      ++own;
      if (j < pairs.n_local) Kokkos::atomic_add(&grain_contacts(j), 1);
      const auto q = pairs.orient(i, j, d, r2);
      const ContactForce cf = pairs.force(i, j, k, q.g);
      const double wgt = j < pairs.n_local ? 1.0 : 0.5;
      const double fn = math::abs(dot(cf.force, q.g.n));
      const double ft = math::sqrt(norm2(cf.tangential));
      m[fabric_contacts] += wgt;
      if (ft >= (1.0 - 1e-9) * pairs.params(pairs.material(i), pairs.material(j)).mu * fn) m[fabric_sliding] += wgt;
      m[fabric_force] += wgt * math::sqrt(norm2(cf.force));
      const double n[3] = {q.g.n.x, q.g.n.y, q.g.n.z};
      m[fabric_nn + 0] += wgt * n[0] * n[0];
      m[fabric_nn + 1] += wgt * n[1] * n[1];
      m[fabric_nn + 2] += wgt * n[2] * n[2];
      m[fabric_nn + 3] += wgt * n[0] * n[1];
      m[fabric_nn + 4] += wgt * n[0] * n[2];
      m[fabric_nn + 5] += wgt * n[1] * n[2];
    }
    if (own > 0) Kokkos::atomic_add(&grain_contacts(i), own);
  }
};

// The pair stage's implementation. grain_contacts: at least n_local entries, zeroed here.
template <class Law>
ContactFabric compute_contact_fabric(const Kokkos::View<typename Law::PairParams**, MemSpace>& params,
                                     const PairState& history, const Simulation& sim,
                                     const Kokkos::View<int*, MemSpace>& grain_contacts) {
  const auto& p = sim.particles();
  ContactFabric out;
  if (p.n_local == 0) return out;
  Kokkos::deep_copy(Kokkos::subview(grain_contacts, std::make_pair(0, p.n_local)), 0);
  ContactFabricKernel<Law> k;
  k.pairs = ListedPairs<Law>::of(params, history, sim);
  k.grain_contacts = grain_contacts;
  Kokkos::View<double*, HostSpace> result("kdem::contact::fabric", fabric_sum_count);
  Kokkos::parallel_reduce("kdem::contact::contact_fabric", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k, result);
  Kokkos::fence();
  out.contacts = result(fabric_contacts);
  out.sliding = result(fabric_sliding);
  out.force_sum = result(fabric_force);
  for (int c = 0; c < 6; ++c) out.fabric[c] = result(fabric_nn + c);
  return out;
}

}  // namespace kdem
