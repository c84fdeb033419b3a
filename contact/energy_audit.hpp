#pragma once
// Energy audit ([run] energy_audit = true; docs/output.md "Energy audit"): the energy stored in
// and dissipated by one contact (or bond) evaluation, computed from the law's own parts.
//
// Only the audited instantiations of the pair and wall kernels call these functions
// (PairStage<Law, Bonded, true>, WallStage<Law, true>, chosen by the factories); with the audit
// off they are not compiled into any kernel.
//
// For one evaluation of a contact law in a step of length dt (the geometry g seen by the law,
// the history before and after the law's update, the law's result):
//   elastic   the energy stored after the update: the normal potential U(delta) with
//             dU/d delta = the elastic normal force, plus the tangential spring:
//               Hooke/Hertz shear displacement s:  scale k_t |s|^2 / 2
//               Mindlin shear force F_s:           |F_s|^2 / (2 k_s),  k_s = 8 G* a
//   dashpot   work of the dashpots on the relative motion in this step (>= 0):
//               normal  -F_d v_n dt;  tangential  (dashpot coefficient) |v_t|^2 dt
//   friction  energy taken by Coulomb slip in this step. A step within the limit takes none.
//             A step at the limit takes the rest of the limited force's work on the relative
//             motion: -F_t . v_t dt - (E_spring after - E_spring before, rotated) - the dashpot's
//             share, which is the work of the part of F_t that the stored spring does not carry,
//             -(F_t - F_spring after) . v_t dt: every step at the limit closes exactly. With the
//             passive limit (the default, contact/contact_law.hpp passive_limit) both shares are
//             >= 0. With tangential_limit = "lammps" (spring + dashpot scaled together, the spring
//             stored so that both give F_t) the dashpot's share is the whole dashpot and the
//             slip share can be < 0: the energy that limit creates, reported as it is. Counting
//             instead the trial spring energy less the stored one, as the audit did first,
//             over-counts by ~ k_t |v_t dt|^2 / 2 per step at the limit (friction 0: 53 % of the
//             energy in 20k steps of scenes/extreme/periodic_gas.toml).
// Hertzian laws change the tangential stiffness with the overlap: the energy a change of stiffness
// takes from (or, with tangential_limit = "lammps", gives to) the stored spring at the start of a
// step, E(stored, k_old) - E(rescaled, k), counts as friction (the laws' rescale makes it >= 0:
// LinearHistoryTangential<true>, mindlin_rescale); the stiffness of the last step is history.
#include <type_traits>

#include "contact/contact_law.hpp"
#include "contact/parallel_bond.hpp"

namespace kdem {

struct ContactEnergy {
  real elastic = 0;
  real dashpot = 0;
  real friction = 0;
};

// Slots of the audit sums (pair stage view).
enum AuditSlot : int {
  audit_elastic = 0,   // stored now (reset at each force evaluation)
  audit_bond_elastic,  // stored now in intact bonds (reset at each force evaluation)
  audit_dashpot_now,   // dashpot dissipation of this evaluation's step (reset at each evaluation)
  audit_dashpot,       // cumulative
  audit_friction,      // cumulative
  audit_bond_break,    // cumulative: energy of bonds when they broke
  audit_slot_count
};
constexpr int audit_stored_slots = 3;  // the first slots are reset at each evaluation

// Velocity Verlet applies a step's forces half in this step's closing kick and half in the
// next step's opening kick, so at a thermo row the kinetic energy has felt only half of the
// latest force evaluation. A dissipation summed as dt F(t_n+1) . v over whole steps is therefore
// reported less half of its latest increment: the figure the kinetic energy is consistent with.
KOKKOS_INLINE_FUNCTION double reported_dissipation(double cumulative, double latest) {
  return cumulative - 0.5 * latest;
}

template <class Part>
struct NormalPotential {
  static_assert(!std::is_same<Part, Part>::value,
                "energy audit: add a NormalPotential specialisation for this normal part (contact/energy_audit.hpp)");
};
template <>
struct NormalPotential<HookeNormal> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static real of(const P& p, const ContactGeometry& g) {
    return real(0.5) * p.kn * g.delta * g.delta;
  }
};
template <>
struct NormalPotential<HertzNormal> {  // F = k_n sqrt(R*) delta^(3/2)
  template <class P>
  KOKKOS_INLINE_FUNCTION static real of(const P& p, const ContactGeometry& g) {
    const real d = math::max(g.delta, real(0));
    return real(0.4) * p.kn * math::sqrt(g.R_star * d) * d * d;
  }
};
template <>
struct NormalPotential<HertzMaterialNormal> {  // F = (4/3) E* sqrt(R*) delta^(3/2)
  template <class P>
  KOKKOS_INLINE_FUNCTION static real of(const P& p, const ContactGeometry& g) {
    const real d = math::max(g.delta, real(0));
    return real(8) / real(15) * p.E_star * math::sqrt(g.R_star * d) * d * d;
  }
};

template <class Part>
struct TangentialEnergy {
  static_assert(
      !std::is_same<Part, Part>::value,
      "energy audit: add a TangentialEnergy specialisation for this tangential part (contact/energy_audit.hpp)");
};
template <>
struct TangentialEnergy<NoTangential> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P&, const ContactGeometry&, const NormalState&, real, const real*,
                                         const real*, const Vec3&, ContactEnergy&) {}
};
template <>
struct TangentialEnergy<ViscousTangential> {  // all dissipative: dashpot, or slip when limited
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P& p, const ContactGeometry& g, const NormalState& st, real dt,
                                         const real*, const real*, const Vec3& ft, ContactEnergy& e) {
    const real vt = norm(g.v_t);
    const real w = -dot(ft, g.v_t) * dt;
    const real unlimited = st.scale * g.m_star * p.gamma_t * vt;
    if (norm(ft) < unlimited * (real(1) - real(1e-12)))
      e.friction += w;
    else
      e.dashpot += w;
  }
};
template <bool KeepForce>
struct TangentialEnergy<LinearHistoryTangential<KeepForce>> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P& p, const ContactGeometry& g, const NormalState& st, real dt,
                                         const real* before, const real* after, const Vec3& ft, ContactEnergy& e) {
    Vec3 rotated = rotate_with_pair(Vec3{before[0], before[1], before[2]}, g.n, pair_turn(p, g, dt));
    const real k = real(0.5) * st.scale * p.kt;
    if constexpr (KeepForce) {
      // The stiffness change since the last step (scale a_old -> a) at the start of the step:
      // the energy the stored displacement loses to it (>= 0 unless lammps, which keeps s).
      const real a_old = before[3];
      const real e_old = real(0.5) * a_old * p.kt * norm2(rotated);
      rotated = LinearHistoryTangential<KeepForce>::keep_force(p, st, a_old) * rotated;
      if (a_old > real(0)) e.friction += e_old - k * norm2(rotated);
    }
    const Vec3 trial = rotated + dt * g.v_t;
    const Vec3 s{after[0], after[1], after[2]};
    const real c = st.scale * g.m_star * p.gamma_t;  // dashpot coefficient
    e.elastic += k * norm2(s);
    const real unlimited = norm(st.scale * p.kt * trial + c * g.v_t);
    const real limited = norm(ft);
    if (limited < unlimited * (real(1) - real(1e-12))) {
      // At the Coulomb limit: see the header comment.
      const Vec3 spring = (-st.scale * p.kt) * s;
      const real dash = -dot(ft - spring, g.v_t) * dt;
      e.dashpot += dash;
      e.friction += -dot(ft, g.v_t) * dt - k * (norm2(s) - norm2(rotated)) - dash;
    } else {
      e.friction += k * (norm2(trial) - norm2(s));
      e.dashpot += c * norm2(g.v_t) * dt;
    }
  }
};
// The Mindlin parts' stored force after the turn and the rescale on unloading (mindlin_rescale),
// and the energy the rescale takes, |F_0|^2 / (2 k_old) - |F_s|^2 / (2 k_s) (>= 0; with lammps,
// no rescale, it is < 0 while the contact unloads: energy that law creates).
template <class P>
KOKKOS_INLINE_FUNCTION Vec3 mindlin_start(const P& p, const ContactGeometry& g, real ks, real dt, const real* before,
                                          ContactEnergy& e) {
  const Vec3 f0 = rotate_with_pair(Vec3{before[0], before[1], before[2]}, g.n, pair_turn(p, g, dt));
  const Vec3 fs = mindlin_rescale(p, ks, before[3]) * f0;
  if (before[3] > real(0)) e.friction += norm2(f0) / (real(2) * before[3]) - norm2(fs) / (real(2) * ks);
  return fs;
}
template <>
struct TangentialEnergy<MindlinTangential> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P& p, const ContactGeometry& g, const NormalState& st, real dt,
                                         const real* before, const real* after, const Vec3& ft, ContactEnergy& e) {
    const real ks = real(8) * p.G_star * st.scale;
    if (!(ks > real(0))) return;
    const Vec3 rotated = mindlin_start(p, g, ks, dt, before, e);
    const Vec3 trial = rotated - (ks * dt) * g.v_t;
    const Vec3 fs{after[0], after[1], after[2]};
    const real inv2k = real(1) / (real(2) * ks);
    e.elastic += norm2(fs) * inv2k;
    if (norm2(fs) < norm2(trial) * (real(1) - real(1e-12)))  // at the Coulomb limit
      e.friction += -dot(ft, g.v_t) * dt - (norm2(fs) - norm2(rotated)) * inv2k;
  }
};
template <>
struct TangentialEnergy<MindlinDampedTangential> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P& p, const ContactGeometry& g, const NormalState& st, real dt,
                                         const real* before, const real* after, const Vec3& ft, ContactEnergy& e) {
    const real ks = real(8) * p.G_star * st.scale;
    if (!(ks > real(0))) return;
    const Vec3 rotated = mindlin_start(p, g, ks, dt, before, e);
    const Vec3 trial = rotated - (ks * dt) * g.v_t;
    const Vec3 fs{after[0], after[1], after[2]};
    const real inv2k = real(1) / (real(2) * ks);
    e.elastic += norm2(fs) * inv2k;
    // The law's own coefficient (one expression, so the audit and the force agree bit for bit).
    const real gamma_t = MindlinDampedTangential::gamma_t(p, g, st);
    const real unlimited = norm(trial - gamma_t * g.v_t);
    const real limited = norm(ft);
    if (limited < unlimited * (real(1) - real(1e-12))) {
      // At the Coulomb limit (as LinearHistoryTangential): the dashpot's share is the work of
      // the part of F_t the stored spring force F_s does not carry, slip the rest.
      const real dash = -dot(ft - fs, g.v_t) * dt;
      e.dashpot += dash;
      e.friction += -dot(ft, g.v_t) * dt - (norm2(fs) - norm2(rotated)) * inv2k - dash;
    } else {
      e.friction += (norm2(trial) - norm2(fs)) * inv2k;
      e.dashpot += gamma_t * norm2(g.v_t) * dt;
    }
  }
};

// The rolling part's share (EpsdRolling; nothing for NoRolling), added to the contact's elastic,
// dashpot and friction energies. For each of the rolling and twisting springs (stiffness k, stored
// torque M, relative rotation rate w of its kind):
//   elastic   M^2 / (2 k) after the update;
//   friction  the stiffness change at the start of the step, M_0^2 / (2 k_old) - M_s^2 / (2 k)
//             with M_s the rescaled torque (>= 0: the rescale never raises the energy); and at the
//             limit the limited spring's work less its energy change, -M . w dt - (M^2 - M_s^2) / (2 k);
//   dashpot   the work of the part of the applied torque the spring does not carry,
//             -(M_applied - M) . w dt (C |w|^2 dt below the limit, less when reduced at it, 0 when
//             the spring is at the limit).
template <class Part>
struct RollingEnergy {
  static_assert(!std::is_same<Part, Part>::value,
                "energy audit: add a RollingEnergy specialisation for this rolling part (contact/energy_audit.hpp)");
};
template <>
struct RollingEnergy<NoRolling> {
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P&, const ContactGeometry&, const NormalState&, real, const real*,
                                         const real*, const Vec3&, ContactEnergy&) {}
};
template <>
struct RollingEnergy<EpsdRolling> {
  // One spring: m0 the stored torque turned onto this step's plane (before the rescale), ms after
  // the rescale, trial = ms - k w dt, m the stored torque after the update; m_dot_w = m . w,
  // total_dot_w = (the torque applied, spring and dashpot) . w.
  KOKKOS_INLINE_FUNCTION static void spring(real k, real k_old, real m0_2, real ms_2, real trial_2, real m_2,
                                            real m_dot_w, real total_dot_w, real dt, ContactEnergy& e) {
    if (!(k > real(0))) return;
    e.elastic += m_2 / (real(2) * k);
    if (k_old > real(0)) e.friction += m0_2 / (real(2) * k_old) - ms_2 / (real(2) * k);
    if (m_2 < trial_2 * (real(1) - real(1e-12)))  // the spring at the limit
      e.friction += -m_dot_w * dt - (m_2 - ms_2) / (real(2) * k);
    e.dashpot += -(total_dot_w - m_dot_w) * dt;  // the part of the torque the spring does not carry
  }
  template <class P>
  KOKKOS_INLINE_FUNCTION static void add(const P& p, const ContactGeometry& g, const NormalState& st, real dt,
                                         const real* before, const real* after, const Vec3& moment, ContactEnergy& e) {
    using R = EpsdRolling;
    const real kr = R::rolling_stiffness(p, g, st), ktw = R::twisting_stiffness(p, g, st);
    const real wt = dot(g.w_rel, g.n);
    const Vec3 wr = g.w_rel - wt * g.n;
    const Vec3 m0 = rotate_with_pair(Vec3{before[0], before[1], before[2]}, g.n, dt * g.spin_n);
    const Vec3 ms = R::rescale(kr, before[4]) * m0;
    const Vec3 trial = ms - (kr * dt) * wr;
    const Vec3 m{after[0], after[1], after[2]};
    const real mt = dot(moment, g.n);
    const Vec3 mr = moment - mt * g.n;
    spring(kr, before[4], norm2(m0), norm2(ms), norm2(trial), norm2(m), dot(m, wr), dot(mr, wr), dt, e);
    const real t0 = before[3], ts = R::rescale(ktw, before[5]) * t0, tt = ts - ktw * dt * wt, t = after[3];
    spring(ktw, before[5], t0 * t0, ts * ts, tt * tt, t * t, t * wt, mt * wt, dt, e);
  }
};

// One evaluation of Law (ContactLaw<Normal, Damping, Tangential>) on geometry g: hist_before and
// hist_after are the law's history before and after its update, cf its result.
template <class Law>
KOKKOS_INLINE_FUNCTION ContactEnergy contact_energy(const typename Law::PairParams& p, const ContactGeometry& g,
                                                    real dt, const real* hist_before, const real* hist_after,
                                                    const ContactForce& cf) {
  using N = typename Law::normal_part;
  using D = typename Law::damping_part;
  using T = typename Law::tangential_part;
  ContactEnergy e;
  const NormalState st = N::evaluate(p, g);
  e.elastic = NormalPotential<N>::of(p, g);
  if constexpr (Law::has_damping) e.dashpot = -D::normal(p, g, st) * g.v_n * dt;
  constexpr int off = N::history_size + D::history_size;
  TangentialEnergy<T>::add(p, g, st, dt, hist_before + off, hist_after + off, cf.tangential, e);
  constexpr int roff = Law::rolling_offset;
  RollingEnergy<typename Law::rolling_part>::add(p, g, st, dt, hist_before + roff, hist_after + roff, cf.moment, e);
  return e;
}

// Elastic energy of an intact parallel bond in state s at centre distance r:
//   k_n A (r0 - r)^2 / 2 + |F_s|^2 / (2 k_s A) + M_n^2 / (2 k_s J) + |M_s|^2 / (2 k_n I).
KOKKOS_INLINE_FUNCTION real bond_energy(const BondParams& p, real r, real Ra, real Rb, const real* s) {
  using PB = ParallelBond;
  if (s[PB::intact] == real(0)) return 0;
  const real rb = p.lambda * math::min(Ra, Rb);
  const real A = math::pi * rb * rb;
  const real I = real(0.25) * A * rb * rb;
  const real J = real(2) * I;
  const real dn = s[PB::r0] - r;
  real e = real(0.5) * p.kn * A * dn * dn;
  const real fs2 = s[PB::fs] * s[PB::fs] + s[PB::fs + 1] * s[PB::fs + 1] + s[PB::fs + 2] * s[PB::fs + 2];
  const real ms2 = s[PB::ms] * s[PB::ms] + s[PB::ms + 1] * s[PB::ms + 1] + s[PB::ms + 2] * s[PB::ms + 2];
  if (p.ks > real(0)) e += fs2 / (real(2) * p.ks * A) + s[PB::mn] * s[PB::mn] / (real(2) * p.ks * J);
  if (p.kn > real(0)) e += ms2 / (real(2) * p.kn * I);
  return e;
}

// Per-work-item audit sums of a kernel, added into that work item's share of a reduction over
// audit_slot_count doubles (no atomics: the sums are reproducible run to run for a given thread
// count); PairAuditSums<false> is empty and its calls vanish.
template <bool On>
struct PairAuditSums {
  KOKKOS_INLINE_FUNCTION void contact(real, const ContactEnergy&) {}
  KOKKOS_INLINE_FUNCTION void add(int, real) {}
};
template <>
struct PairAuditSums<true> {
  double* e;  // audit_slot_count sums (AuditSlot)
  KOKKOS_INLINE_FUNCTION void contact(real weight, const ContactEnergy& c) {
    e[audit_elastic] += weight * c.elastic;
    e[audit_dashpot] += weight * c.dashpot;
    e[audit_dashpot_now] += weight * c.dashpot;
    e[audit_friction] += weight * c.friction;
  }
  KOKKOS_INLINE_FUNCTION void add(int slot, real value) { e[slot] += value; }
};

}  // namespace kdem
