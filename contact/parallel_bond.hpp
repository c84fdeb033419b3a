#pragma once
// The parallel bond (Potyondy & Cundall 2004; PHYSICS.md "Parallel bond") as a value type with
// one KOKKOS_INLINE_FUNCTION: the pair kernel (device) and the tests (host) call the same code.
//
// State per bonded pair (canonical orientation: a = smaller tag, n from b to a), 9 reals:
//   [0] intact flag (1 = intact; 0 = no bond, all other slots 0 too)
//   [1] r_0, the centre distance at installation
//   [2..4] F_s, the shear force on a (tangent plane)
//   [5] M_n, the twisting moment on a, a scalar along n (M_n n is the moment vector)
//   [6..8] M_s, the bending moment on a (tangent plane)
// An entry with the flag set is never all-zero, so PairState::remap and move_rows carry it over
// rebuilds and migration; a broken bond is cleared to zeros and disappears at the next remap.
//
// Arms: the bond acts at the middle of the gap (or overlap), at L_a = R_a - delta/2 from a's
// centre and L_b = R_b - delta/2 from b's (L_a + L_b = r), both for the relative velocity and for
// the moments of the shear force, so bonded pairs conserve angular momentum exactly. (Contacts
// use the full radii; at touching, delta = 0, the two agree.)
#include "contact/contact_geometry.hpp"
#include "core/math.hpp"

namespace kdem {

// Breakage modes (also the `mode` column of bond_events.csv, by name).
enum BondMode : int { bond_intact = 0, bond_tension = 1, bond_compression = 2, bond_shear = 3, bond_torsion = 4 };
constexpr int bond_mode_count = 5;
inline const char* bond_mode_name(int m) {
  switch (m) {
    case bond_tension: return "tension";
    case bond_compression: return "compression";
    case bond_shear: return "shear";
    case bond_torsion: return "torsion";
    default: return "intact";
  }
}

struct BondParams {
  real kn = 0, ks = 0;  // stiffness per area (Pa/m)
  real sigma_c = 0;     // tensile strength
  real tau_c = 0;       // shear strength
  real sigma_comp = 0;  // compressive strength; <= 0: none
  real lambda = 1;      // radius multiplier
};

// What one bond evaluation gives: force on a (b gets -force), the two torques, the stresses.
struct BondResult {
  Vec3 force;
  Vec3 torque_a, torque_b;
  real sigma_max = 0;      // tensile: -F_n / A + |M_s| Rb / I
  real sigma_min = 0;      // compressive: F_n / A + |M_s| Rb / I
  real tau_max = 0;        // |F_s| / A + |M_n| Rb / J
  int mode = bond_intact;  // != bond_intact: the bond broke this step (state cleared, no force)
};

struct ParallelBond {
  static constexpr int state_size = 9;
  enum Slot : int { intact = 0, r0 = 1, fs = 2, mn = 5, ms = 6 };

  // The three stresses of PHYSICS.md from the normal force and the stress parts.
  // normal = F_n / A (> 0 compression), shear = |F_s| / A, twist = |M_n| Rb / J, bend = |M_s| Rb / I.
  KOKKOS_INLINE_FUNCTION static void stresses_from(real normal, real shear, real twist, real bend, BondResult& res) {
    res.sigma_max = -normal + bend;
    res.sigma_min = normal + bend;
    res.tau_max = shear + twist;
  }

  // Stresses of an intact bond in state s at centre distance r (thermo figures; no update).
  KOKKOS_INLINE_FUNCTION static BondResult stresses(const BondParams& p, real r, real Ra, real Rb, const real* s) {
    const real rb = p.lambda * math::min(Ra, Rb);
    const real q = real(1) / (math::pi * rb * rb * rb);
    const real normal = p.kn * (s[r0] - r);  // F_n / A
    const real shear = rb * q * math::sqrt(s[fs] * s[fs] + s[fs + 1] * s[fs + 1] + s[fs + 2] * s[fs + 2]);
    const real twist = real(2) * q * math::abs(s[mn]);
    const real bend = real(4) * q * math::sqrt(s[ms] * s[ms] + s[ms + 1] * s[ms + 1] + s[ms + 2] * s[ms + 2]);
    BondResult res;
    stresses_from(normal, shear, twist, bend, res);
    return res;
  }

  // Install: remember the distance, start with no force or moment.
  KOKKOS_INLINE_FUNCTION static void install(real r, real* s) {
    for (int e = 0; e < state_size; ++e) s[e] = 0;
    s[intact] = 1;
    s[r0] = r;
  }

  // One step of an intact bond. n (unit, from b to a), r: current geometry; va..wb: the two
  // grains' velocities and spins. Updates s (or clears it when the bond breaks).
  KOKKOS_INLINE_FUNCTION static BondResult compute(const BondParams& p, const Vec3& n, real r, real Ra, real Rb,
                                                   const Vec3& va, const Vec3& vb, const Vec3& wa, const Vec3& wb,
                                                   real dt, real* s) {
    const real rb = p.lambda * math::min(Ra, Rb);
    const real A = math::pi * rb * rb;
    // One division for every stress: 1/A = rb q, rb/I = 4 q, rb/J = 2 q with q = 1 / (pi rb^3)
    // (I = pi rb^4 / 4, J = 2 I).
    const real q = real(1) / (A * rb);
    const real I = real(0.25) * A * rb * rb;
    const real J = real(2) * I;
    const real delta = Ra + Rb - r;
    const real La = Ra - real(0.5) * delta, Lb = Rb - real(0.5) * delta;
    const Vec3 v_rel = (va - vb) - cross(La * wa + Lb * wb, n);
    const Vec3 v_t = v_rel - dot(v_rel, n) * n;
    const Vec3 w_rel = wa - wb;
    const real w_n = dot(w_rel, n);
    const Vec3 w_t = w_rel - w_n * n;

    const real Fn = p.kn * A * (s[r0] - r);  // > 0: compression
    // The stored shear force and bending moment turn with the pair's common spin about n.
    const real turn = real(0.5) * dt * dot(wa + wb, n);
    const Vec3 Fs = rotate_with_pair(Vec3{s[fs], s[fs + 1], s[fs + 2]}, n, turn) - (p.ks * A * dt) * v_t;
    const real Mn = s[mn] - p.ks * J * w_n * dt;
    const Vec3 Ms = rotate_with_pair(Vec3{s[ms], s[ms + 1], s[ms + 2]}, n, turn) - (p.kn * I * dt) * w_t;

    BondResult res;
    const real bend = real(4) * q * norm(Ms);
    const real shear = rb * q * norm(Fs), twist = real(2) * q * math::abs(Mn);
    stresses_from(Fn * rb * q, shear, twist, bend, res);
    // The mode with the largest stress / strength ratio (ties: tension, compression, shear).
    real worst = real(1);
    bool broken = false;
    if (res.sigma_max >= p.sigma_c) {
      worst = res.sigma_max / p.sigma_c;
      res.mode = bond_tension;
      broken = true;
    }
    if (p.sigma_comp > real(0) && res.sigma_min >= p.sigma_comp && (!broken || res.sigma_min / p.sigma_comp > worst)) {
      worst = res.sigma_min / p.sigma_comp;
      res.mode = bond_compression;
      broken = true;
    }
    if (res.tau_max >= p.tau_c && (!broken || res.tau_max / p.tau_c > worst)) {
      res.mode = twist > shear ? bond_torsion : bond_shear;
      broken = true;
    }
    if (broken) {
      for (int e = 0; e < state_size; ++e) s[e] = 0;
      return res;  // afterwards only the contact law acts: no bond force this step
    }
    s[fs] = Fs.x;
    s[fs + 1] = Fs.y;
    s[fs + 2] = Fs.z;
    s[mn] = Mn;
    s[ms] = Ms.x;
    s[ms + 1] = Ms.y;
    s[ms + 2] = Ms.z;
    res.force = Fn * n + Fs;
    const Vec3 moment = Mn * n + Ms;
    const Vec3 nxfs = cross(n, Fs);
    res.torque_a = moment - La * nxfs;
    res.torque_b = -moment - Lb * nxfs;
    return res;
  }
};

}  // namespace kdem
