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
  virtual ContactFabric contact_fabric(const Simulation& sim, const Kokkos::View<int*, MemSpace>& grain_contacts) const = 0;
  // One record per pair of the current list (contact/contact_records.hpp), for output frames.
  virtual PairRecordView pair_records(const Simulation& sim) const = 0;
};

template <class Law>
struct ContactMomentKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  using value_type = double[];
  unsigned value_count = 9;
  VecView x, v, w;
  RealView radius, mass;
  IntView material;
  TagView tag;
  IntView offsets, neighbors;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> hist;
  Kokkos::View<Params**, MemSpace> params;
  int n_local;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type m) const {
    const Vec3 xi = load(x, i);
    const real ri = radius(i);
    const tag_t ti = tag(i);
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = neighbors(k);
      const real rj = radius(j);
      Vec3 d = xi - load(x, j);
      const real r2 = norm2(d);
      const real rsum = ri + rj;
      if (!(r2 < rsum * rsum) || r2 == real(0)) continue;
      // Canonical orientation as in the pair kernel: a = smaller tag, d = x_a - x_b.
      const bool row_is_a = ti < tag(j);
      if (!row_is_a) d = -d;
      const real r = math::sqrt(r2);
      const real ra = row_is_a ? ri : rj, rb = row_is_a ? rj : ri;
      const int ia = row_is_a ? i : j, ib = row_is_a ? j : i;
      ContactGeometry g = make_pair_geometry(d, r, ra, rb, mass(ia), mass(ib), load(v, ia), load(v, ib),
                                             load(w, ia), load(w, ib));
      g.r = r;
      g.delta = ra + rb - r;
      History<H> h;
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h[e] = hist(k, e);
      const ContactForce cf = Law::compute(params(material(i), material(j)), g, real(0), h.v);
      // f on b from a is -F_a and l = x_b - x_a = -d: f (x) l = F_a (x) d.
      const double wgt = j < n_local ? 1.0 : 0.5;
      const real fa[3] = {cf.force.x, cf.force.y, cf.force.z};
      const real da[3] = {d.x, d.y, d.z};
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
  const auto& list = sim.neighbors();
  ContactMomentKernel<Law> k;
  k.x = p.x;
  k.v = p.v;
  k.w = p.w;
  k.radius = p.radius;
  k.mass = p.mass;
  k.material = p.material;
  k.tag = p.tag;
  k.offsets = list.offsets;
  k.neighbors = list.neighbors;
  k.hist = history.values;
  k.params = params;
  k.n_local = p.n_local;
  std::array<double, 9> out{};
  if (p.n_local == 0) return out;
  Kokkos::View<double*, HostSpace> result("kdem::contact::moment", 9);
  Kokkos::parallel_reduce("kdem::contact::contact_moment", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k, result);
  Kokkos::fence();
  for (int c = 0; c < 9; ++c) out[c] = result(c);
  return out;
}

}  // namespace kdem
