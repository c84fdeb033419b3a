#pragma once
// What every contact law receives: the geometry and kinematics of one contact, computed once
// by the pair (or wall) kernel. Orientation is canonical: "i" is the grain with the smaller
// tag (for walls: i is the grain), n points from j to i, the returned force acts on i.
#include "core/vec3.hpp"

// The contact laws' functions: inline, and on host GCC/Clang builds always inlined, since the
// host pair kernel vectorises the law across contacts only when all of it is inlined into its
// force pass (contact/pair_stage.hpp PairBlockKernel; GCC's size heuristics may otherwise keep
// a law with a Coulomb limit out of line and the pass scalar).
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDACC__) && !defined(__HIPCC__)
#define KDEM_LAW_INLINE KOKKOS_INLINE_FUNCTION __attribute__((always_inline))
#else
#define KDEM_LAW_INLINE KOKKOS_INLINE_FUNCTION
#endif

namespace kdem {

struct ContactGeometry {
  Vec3 n;           // unit normal, from j to i
  real r = 0;       // centre distance (for walls: distance to the plane)
  real delta = 0;   // overlap, > 0 in contact
  real R_star = 0;  // effective radius R_i R_j / (R_i + R_j); wall: R_i
  real m_star = 0;  // effective mass; wall: m_i
  Vec3 v_rel;       // velocity of i relative to j at the contact point
  real v_n = 0;     // v_rel . n  (< 0 approaching)
  Vec3 v_t;         // tangential part of v_rel
  real spin_n = 0;  // the pair's common spin about n, (w_i + w_j) . n / 2 (rad/s); walls: w_i . n / 2
  // Rotation of i relative to j and the rotational inertias, set (add_rotation_geometry) only by
  // kernels whose law has a rolling part (ContactLaw::has_rolling); 0 otherwise.
  Vec3 w_rel;        // w_i - w_j (rad/s); walls: w_i
  real I_roll = 0;   // rolling inertia 1 / (1/(I_i + m_i R_i^2) + 1/(I_j + m_j R_j^2)); wall: I_i + m_i R_i^2
  real I_twist = 0;  // twisting inertia 1 / (1/I_i + 1/I_j); wall: I_i  (kg m^2)
};

// What a law returns. force acts on i (j gets -force); tangential is its tangential part,
// from which the kernel forms the torques tau_i = -R_i n x F_t, tau_j = -R_j n x F_t; moment is
// the rolling and twisting torque on i (j gets -moment), zero and unread unless the law has a
// rolling part.
struct ContactForce {
  Vec3 force;
  Vec3 tangential;
  Vec3 moment;
  real normal_stiffness = 0;  // current dF_n/d delta (servo gain, stability checks)
};

// Build the geometry from the two grains' state. d = x_i - x_j, r = |d| > 0.
// Relative velocity uses the full radii to the contact point (PHYSICS.md, LAMMPS' choice).
KDEM_LAW_INLINE ContactGeometry make_pair_geometry(const Vec3& d, real r, real Ri, real Rj, real mi, real mj,
                                                   const Vec3& vi, const Vec3& vj, const Vec3& wi, const Vec3& wj) {
  ContactGeometry g;
  const real rinv = real(1) / r;
  g.n = rinv * d;
  g.r = r;
  g.delta = Ri + Rj - r;
  // R* and m* from one division: q = 1 / ((Ri + Rj)(mi + mj)) (within round-off of two).
  const real rsum = Ri + Rj, msum = mi + mj;
  const real q = real(1) / (rsum * msum);
  g.R_star = (Ri * Rj) * (msum * q);
  g.m_star = (mi * mj) * (rsum * q);
  g.v_rel = (vi - vj) - cross(Ri * wi + Rj * wj, g.n);
  g.v_n = dot(g.v_rel, g.n);
  g.v_t = g.v_rel - g.v_n * g.n;
  g.spin_n = real(0.5) * dot(wi + wj, g.n);
  return g;
}

// The rotation terms of g for laws with a rolling part: grains i, j as solid spheres
// (I = 2/5 m R^2, as Particles::inertia). A wall passes mj = 0 (infinite inertia, not spinning).
KDEM_LAW_INLINE void add_rotation_geometry(ContactGeometry& g, const Vec3& wi, const Vec3& wj, real Ri, real Rj,
                                           real mi, real mj) {
  g.w_rel = wi - wj;
  const real Ii = real(0.4) * mi * Ri * Ri;
  const real Ji = Ii + mi * Ri * Ri;  // about the contact point
  const real Ij = real(0.4) * mj * Rj * Rj;
  const real Jj = Ij + mj * Rj * Rj;
  const bool wall = !(mj > real(0));  // selects, no branch (the host pair kernel vectorises)
  g.I_roll = wall ? Ji : Ji * Jj / (Ji + Jj);
  g.I_twist = wall ? Ii : Ii * Ij / (Ii + Ij);
}

// Fixed-size history storage in registers; N == 0 costs nothing.
template <int N>
struct History {
  real v[N > 0 ? N : 1];
  KOKKOS_INLINE_FUNCTION real& operator[](int k) { return v[k]; }
  KOKKOS_INLINE_FUNCTION real operator[](int k) const { return v[k]; }
};

// Carry a tangential history vector s (kept from the last step) to this step's contact: turned
// with the pair about n by the angle `twist` (rad; dt x the pair's common spin about n,
// ContactGeometry::spin_n: the rigid-body rotation of a vector fixed in the co-rotating frame,
// as YADE ScGeom and geoLAMMPS gran/shm/history), projected onto the plane normal to n and
// rescaled to keep |s| (PHYSICS.md: "project out n each step, rescale to keep |s|"). With the
// projection p, p + twist n x p rescaled is the rotation by atan(twist) (|twist| << 1 at any
// stable step); twist = 0 is the plain projection, bit for bit.
KDEM_LAW_INLINE Vec3 rotate_with_pair(const Vec3& s, const Vec3& n, real twist) {
  const real s2 = norm2(s);
  if (s2 == real(0)) return s;
  Vec3 p = s - dot(s, n) * n;
  p += twist * cross(n, p);
  const real p2 = norm2(p);
  if (p2 == real(0)) return Vec3{0, 0, 0};
  return math::sqrt(s2 / p2) * p;
}

}  // namespace kdem
