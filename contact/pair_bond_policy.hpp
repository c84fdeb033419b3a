#pragma once
// The bond policy of the pair kernel (PairKernel<Law, true, Audit>, contact/pair_stage.hpp):
// what the contact loop calls for a pair entry that carries an intact parallel bond. It
// advances the bond (contact/parallel_bond.hpp), adds an intact bond's force and moments to the
// pair's, records a break once per bond in the device event buffer, and gives the energy audit
// the bond's share (contact/energy_audit.hpp). Device code: no allocation, no virtual calls.
#include <type_traits>

#include "contact/bond_book.hpp"
#include "contact/energy_audit.hpp"
#include "contact/parallel_bond.hpp"

namespace kdem {

// The kinematics of a pair entry in canonical orientation (a: the smaller tag; n from b to a).
struct PairKinematics {
  Vec3 n;
  real r, ra, rb;
  Vec3 va, vb, wa, wb;
};

// Records the break of the bond between tags tag_a < tag_b in the launch's event buffer (an
// event beyond its capacity is counted in n_events but not stored; the stage reports it).
KOKKOS_INLINE_FUNCTION void record_bond_break(const BondKernelData& bond, tag_t tag_a, tag_t tag_b,
                                              const BondResult& br) {
  const int slot = Kokkos::atomic_fetch_add(&bond.n_events(), 1);
  if (slot >= static_cast<int>(bond.events.extent(0))) return;
  BondEvent ev;
  ev.step = bond.step;
  ev.time = bond.time;
  ev.tag_i = tag_a;
  ev.tag_j = tag_b;
  ev.mode = br.mode;
  ev.sigma_max = br.sigma_max;
  ev.tau_max = br.tau_max;
  bond.events(slot) = ev;
}

// Entry k's intact bond over dt: its state advanced in place; while intact, its force on a and
// moments on a and b added to force_a, tau_a, tau_b. A bond that breaks now adds nothing and is
// recorded by the entry whose row is a (one event per bond; row_tag < partner_tag then). weight: 1, or 1/2 for a pair with
// a ghost (both owners compute it); the audit gets weight x the bond's elastic energy, or at a
// break weight x the energy it held.
template <bool Audit>
KOKKOS_INLINE_FUNCTION void apply_bond(const BondKernelData& bond, const int k, const PairKinematics& q, const real dt,
                                       const bool row_is_a, const tag_t row_tag, const tag_t partner_tag,
                                       [[maybe_unused]] const real weight, [[maybe_unused]] PairAuditSums<Audit>& es,
                                       Vec3& force_a, Vec3& tau_a, Vec3& tau_b) {
  real st[ParallelBond::state_size];
  for (int e = 0; e < ParallelBond::state_size; ++e) st[e] = bond.state(k, e);
  [[maybe_unused]] real bond_e0 = 0;
  if constexpr (Audit) bond_e0 = bond_energy(bond.params, q.r, q.ra, q.rb, st);
  const BondResult br = ParallelBond::compute(bond.params, q.n, q.r, q.ra, q.rb, q.va, q.vb, q.wa, q.wb, dt, st);
  for (int e = 0; e < ParallelBond::state_size; ++e) bond.state(k, e) = st[e];
  if (br.mode != bond_intact) {
    if (row_is_a) record_bond_break(bond, row_tag, partner_tag, br);
    if constexpr (Audit) es.add(audit_bond_break, weight * bond_e0);
    return;
  }
  if constexpr (Audit) es.add(audit_bond_elastic, weight * bond_energy(bond.params, q.r, q.ra, q.rb, st));
  force_a += br.force;
  tau_a += br.torque_a;
  tau_b += br.torque_b;
}

}  // namespace kdem
