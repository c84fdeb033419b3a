#pragma once
// Per-contact records of the grain-grain pairs (docs/output.md "Contacts"), for the output
// frames that ask for them (series field "contacts", the VTK layer "contacts", the per-grain
// stress "stress"): one kernel over the owned rows fills one record per listed pair
// (PairRecordView), evaluated as the contact moment is (contact/contact_moment.hpp): the law on a
// copy of the history with no time increment, so the measurement changes nothing, needs no
// per-step work and is the same after a rebuild or a restart. Nothing of it runs or is allocated
// unless an output frame asks.
//
// A record is valid for a pair in contact (r < R_a + R_b, r > 0) or joined by an intact parallel
// bond. In canonical orientation (a = the grain with the smaller tag, b the other):
//   force     F, the pair's force on a: the contact law's (when touching) plus the bond's
//             (F_n n + F_s as contact/bond_moment.hpp, when bonded); b gets -F
//   normal    n = (x_a - x_b) / r, the unit normal from b to a
//   normal_force  F . n (N; > 0 pushes the grains apart: compression)
//   tangential    F - (F . n) n
//   point     the contact point, the middle of the overlap on the line of centres:
//             x_a - (R_a - delta / 2) n  (= x_b + (R_b - delta / 2) n)
//   overlap   delta = R_a + R_b - r (m; < 0: the gap of a bonded pair not in contact)
//   sliding   1 when the law's tangential force is at the Coulomb limit,
//             |F_t| >= (1 - 1e-9) mu |F_n| (as contact/contact_fabric.hpp; 0 when not touching)
//   bonded    1 when an intact parallel bond joins the pair
//   branch    x_a - x_b (the partner as listed: its periodic image where the pair straddles a
//             periodic boundary)
#include "contact/contact_geometry.hpp"
#include "contact/listed_pairs.hpp"
#include "contact/parallel_bond.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

// Columns of a pair record (PairRecordView(k, c), k = the pair's index in the neighbour list).
enum PairRecordColumn : int {
  record_valid = 0,
  record_force = 1,       // 3: F on a
  record_tangential = 4,  // 3
  record_normal = 7,      // 3: n from b to a
  record_point = 10,      // 3
  record_branch = 13,     // 3: x_a - x_b
  record_normal_force = 16,
  record_overlap,
  record_sliding,
  record_bonded,
  record_width
};
using PairRecordView = Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>;

// The bond part of a record: the bond state and whether it is keyed like the list (one entry
// per pair, as after every remap); keyed = false: no bonds.
struct RecordBonds {
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> state{"kdem::contact::record_bonds", 0, 0};
  BondParams params;
  bool keyed = false;
};

template <class Law>
struct PairRecordKernel {
  ListedPairs<Law> pairs;
  RecordBonds bonds;
  bool has_bonds = false;
  PairRecordView rec;

  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    const Vec3 xi = load(pairs.x, i);
    const real ri = pairs.radius(i);
    for (int k = pairs.offsets(i); k < pairs.offsets(i + 1); ++k) {
      for (int c = 0; c < record_width; ++c) rec(k, c) = 0;
      const int j = pairs.neighbors(k);
      const real rj = pairs.radius(j);
      const Vec3 d_ij = xi - load(pairs.x, j);
      const real r2 = norm2(d_ij);
      const real rsum = ri + rj;
      const bool touching = r2 < rsum * rsum && r2 > real(0);
      const bool bonded = has_bonds && bonds.state(k, ParallelBond::intact) != real(0) && r2 > real(0);
      if (!touching && !bonded) continue;
      const auto q = pairs.orient(i, j, d_ij, r2);
      const ContactGeometry& g = q.g;
      const Vec3& d = q.d;
      const real r = q.r, ra = q.ra;
      Vec3 force{0, 0, 0};
      real sliding = 0;
      if (touching) {
        const ContactForce cf = pairs.force(i, j, k, g);
        const auto& p = pairs.params(pairs.material(i), pairs.material(j));
        force = cf.force;
        const real fn = math::abs(dot(cf.force, g.n));
        const real ft = math::sqrt(norm2(cf.tangential));
        sliding = ft >= (real(1) - real(1e-9)) * p.mu * fn ? real(1) : real(0);
      }
      if (bonded) {
        const real rbond = bonds.params.lambda * math::min(ri, rj);
        const real fn = bonds.params.kn * math::pi * rbond * rbond * (bonds.state(k, ParallelBond::r0) - r);
        force += fn * g.n + Vec3{bonds.state(k, ParallelBond::fs), bonds.state(k, ParallelBond::fs + 1),
                                 bonds.state(k, ParallelBond::fs + 2)};
      }
      const real fn = dot(force, g.n);
      const Vec3 ft = force - fn * g.n;
      const Vec3 xa = q.row_is_a ? xi : load(pairs.x, j);
      const Vec3 point = xa - (ra - real(0.5) * g.delta) * g.n;
      rec(k, record_valid) = 1;
      const Vec3* vecs[5] = {&force, &ft, &g.n, &point, &d};
      for (int q = 0; q < 5; ++q) {
        rec(k, record_force + 3 * q) = vecs[q]->x;
        rec(k, record_force + 3 * q + 1) = vecs[q]->y;
        rec(k, record_force + 3 * q + 2) = vecs[q]->z;
      }
      rec(k, record_normal_force) = fn;
      rec(k, record_overlap) = g.delta;
      rec(k, record_sliding) = sliding;
      rec(k, record_bonded) = bonded ? real(1) : real(0);
    }
  }
};

// The pair stage's implementation: the records of the current list (n_pairs rows).
template <class Law>
PairRecordView compute_pair_records(const Kokkos::View<typename Law::PairParams**, MemSpace>& params,
                                    const PairState& history, const RecordBonds& bonds, const Simulation& sim) {
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  PairRecordView rec(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::contact::pair_records"), list.n_pairs,
                     static_cast<int>(record_width));
  if (p.n_local == 0 || list.n_pairs == 0) return rec;
  PairRecordKernel<Law> k;
  k.pairs = ListedPairs<Law>::of(params, history, sim);
  k.has_bonds = bonds.keyed;
  k.bonds = bonds;
  k.rec = rec;
  Kokkos::parallel_for("kdem::contact::pair_records", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k);
  Kokkos::fence();
  return rec;
}

}  // namespace kdem
