#pragma once
// What a measurement kernel reads to evaluate the listed grain-grain pairs as the pair kernel
// does (contact/pair_stage.hpp), at the current state: the contact moment, the contact-network
// sums and the per-contact records (contact/contact_moment.hpp, contact_fabric.hpp,
// contact_records.hpp). The law is evaluated on a copy of the pair's history with no time
// increment (dt = 0), so a measurement changes nothing, needs no per-step work and gives the
// same after a rebuild or a restart. Device code: views only, no allocation, no virtual calls.
#include "contact/contact_geometry.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

template <class Law>
struct ListedPairs {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  VecView x, v, w;
  RealView radius, mass;
  IntView material;
  TagView tag;
  IntView offsets, neighbors;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> hist;
  Kokkos::View<Params**, MemSpace> params;
  int n_local = 0;

  // A listed pair in canonical orientation (a = the grain with the smaller tag): d = x_a - x_b
  // (the partner as listed: its periodic image across a periodic face), r = |d|, the radii, the
  // contact geometry of the pair kernel (with the rotation terms for a rolling law).
  struct Pair {
    Vec3 d;
    real r, ra, rb;
    bool row_is_a;
    ContactGeometry g;
  };

  // The views of the simulation's particles and list, the law's parameter table and history.
  static ListedPairs of(const Kokkos::View<Params**, MemSpace>& params, const PairState& history,
                        const Simulation& sim) {
    const auto& p = sim.particles();
    const auto& list = sim.neighbors();
    ListedPairs l;
    l.x = p.x;
    l.v = p.v;
    l.w = p.w;
    l.radius = p.radius;
    l.mass = p.mass;
    l.material = p.material;
    l.tag = p.tag;
    l.offsets = list.offsets;
    l.neighbors = list.neighbors;
    l.hist = history.values;
    l.params = params;
    l.n_local = p.n_local;
    return l;
  }

  // Entry (i, j) with d_ij = x_i - x_j and r2 = |d_ij|^2 > 0, oriented and with its geometry.
  KOKKOS_INLINE_FUNCTION Pair orient(const int i, const int j, const Vec3& d_ij, const real r2) const {
    Pair q;
    q.row_is_a = tag(i) < tag(j);
    q.d = q.row_is_a ? d_ij : -d_ij;
    q.r = math::sqrt(r2);
    q.ra = q.row_is_a ? radius(i) : radius(j);
    q.rb = q.row_is_a ? radius(j) : radius(i);
    const int ia = q.row_is_a ? i : j, ib = q.row_is_a ? j : i;
    const Vec3 wa = load(w, ia), wb = load(w, ib);
    q.g = make_pair_geometry(q.d, q.r, q.ra, q.rb, mass(ia), mass(ib), load(v, ia), load(v, ib), wa, wb);
    q.g.r = q.r;
    q.g.delta = q.ra + q.rb - q.r;
    if constexpr (Law::has_rolling) add_rotation_geometry(q.g, wa, wb, q.ra, q.rb, mass(ia), mass(ib));
    return q;
  }

  // Calls f(j, q, cf) for each pair of row i in contact (0 < r < R_i + R_j): j the partner, q
  // the oriented pair, cf the law's force on a (force()).
  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each_contact(const int i, const F& f) const {
    const Vec3 xi = load(x, i);
    const real ri = radius(i);
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = neighbors(k);
      const Vec3 d = xi - load(x, j);
      const real r2 = norm2(d);
      const real rsum = ri + radius(j);
      if (!(r2 < rsum * rsum) || r2 == real(0)) continue;
      const Pair q = orient(i, j, d, r2);
      f(j, q, force(i, j, k, q.g));
    }
  }

  // The weight of a pair with partner j in sums over ranks: 1 for an owned partner, 1/2 for a
  // ghost (its owner holds the mirror entry), so every contact counts once over all ranks.
  KOKKOS_INLINE_FUNCTION double weight(const int j) const { return j < n_local ? 1.0 : 0.5; }

  // The law's force on a for list entry k of row i (partner j), on a copy of its history.
  KOKKOS_INLINE_FUNCTION ContactForce force(const int i, const int j, const int k, const ContactGeometry& g) const {
    History<H> h;
    if constexpr (H > 0)
      for (int e = 0; e < H; ++e) h[e] = hist(k, e);
    return Law::compute(params(material(i), material(j)), g, real(0), h.v);
  }
};

}  // namespace kdem
