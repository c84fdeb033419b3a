#pragma once
// Compile-time composition of contact laws from normal, normal-damping and tangential parts
// (PHYSICS.md laws 1-3; the split follows LAMMPS' granular sub-models).
//
//   template <class Normal, class Damping, class Tangential> struct ContactLaw
//
// keeps the interface the pair kernel expects of every law:
//   static constexpr int history_size;        // sum of the parts' history sizes
//   struct PairParams;                         // the parts' parameter structs + mu, flat
//   KDEM_LAW_INLINE static ContactForce compute(const PairParams&,
//                                                      const ContactGeometry&, real dt, real* hist);
//   static PairParams mix(settings, material_a, material_b, mu);   // host only
// A part that is switched off (NoDamping, NoTangential) has no parameters, no history and no
// code: its branch is removed with `if constexpr`.
//
// Each part declares
//   static constexpr int history_size;          // values it keeps in the per-pair history
//   (normal parts) static constexpr bool scale_is_contact_radius;
//   (tangential parts) static constexpr bool needs_contact_radius;  // checked by static_assert
//   struct Params { ... };                      // its per-pair parameters (may be empty)
//   static void mix(Params&, const ContactSettings&, const Material& a, const Material& b);
// Normal parts return a NormalState; the damping and tangential parts of the LAMMPS
// gran/*/history family scale their coefficients with NormalState::scale (1 for Hooke,
// sqrt(delta R*) for Hertz), exactly as LAMMPS' "polyhertz" factor.
//
// History is the tail of one fixed-size per-pair record in CANONICAL orientation (i = smaller
// tag, n from j to i); parts take consecutive slices in the order normal, damping, tangential.
#include <type_traits>

#include "contact/contact_geometry.hpp"
#include "contact/contact_settings.hpp"

namespace kdem {

// What a normal part hands on to the damping and tangential parts.
struct NormalState {
  real elastic = 0;    // elastic normal force magnitude (> 0 repulsive)
  real stiffness = 0;  // d(elastic)/d(delta), for time-step and servo estimates
  real scale = 1;      // coefficient scale of the LAMMPS gran/* family: 1, or for Hertzian
                       // normals the contact radius a = sqrt(delta R*) (computed once per pair)
};

// ---------------------------------------------------------------------------------------------
// Normal parts

// Linear spring: F_n = k_n delta (LAMMPS gran/hooke*).
struct HookeNormal {
  static constexpr int history_size = 0;
  static constexpr bool scale_is_contact_radius = false;
  struct Params {
    real kn = 0;  // N/m
  };
  KDEM_LAW_INLINE static NormalState evaluate(const Params& p, const ContactGeometry& g) {
    NormalState s;
    s.elastic = p.kn * g.delta;
    s.stiffness = p.kn;
    s.scale = real(1);
    return s;
  }
  static void mix(Params& out, const ContactSettings& c, const Material&, const Material&) { out.kn = c.kn; }
};

// LAMMPS gran/hertz/history normal part: F_n = k_n delta sqrt(delta R*); every other
// coefficient of the pair (gamma_n, k_t, gamma_t) is multiplied by the same sqrt(delta R*).
struct HertzNormal {
  static constexpr int history_size = 0;
  static constexpr bool scale_is_contact_radius = true;  // scale = sqrt(delta R*)
  struct Params {
    real kn = 0;  // N/m^2 (LAMMPS' Kn for hertz: F = Kn delta sqrt(delta R*))
  };
  KDEM_LAW_INLINE static NormalState evaluate(const Params& p, const ContactGeometry& g) {
    NormalState s;
    const real a = math::sqrt(math::max(g.delta, real(0)) * g.R_star);
    s.elastic = p.kn * g.delta * a;
    s.stiffness = real(1.5) * p.kn * a;
    s.scale = a;
    return s;
  }
  static void mix(Params& out, const ContactSettings& c, const Material&, const Material&) { out.kn = c.kn; }
};

// Hertz from the materials: F_n = (4/3) E* sqrt(R*) delta^(3/2), stiffness 2 E* sqrt(R* delta).
// E* from the mixing rule 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j (contact/material_table.hpp).
struct HertzMaterialNormal {
  static constexpr int history_size = 0;
  static constexpr bool scale_is_contact_radius = true;  // scale = sqrt(delta R*)
  struct Params {
    real E_star = 0;  // Pa
  };
  KDEM_LAW_INLINE static NormalState evaluate(const Params& p, const ContactGeometry& g) {
    NormalState s;
    const real a = math::sqrt(math::max(g.delta, real(0)) * g.R_star);  // contact radius
    s.elastic = real(4) / real(3) * p.E_star * a * g.delta;
    s.stiffness = real(2) * p.E_star * a;
    s.scale = a;
    return s;
  }
  static void mix(Params& out, const ContactSettings&, const Material& a, const Material& b);
};

// ---------------------------------------------------------------------------------------------
// Normal damping parts

struct NoDamping {
  static constexpr int history_size = 0;
  struct Params {};
  static void mix(Params&, const ContactSettings&, const Material&, const Material&) {}
};

// LAMMPS gran/*/history: F_d = -scale m* gamma_n (v_rel . n)  (gamma_n in 1/s).
struct MassVelocityDamping {
  static constexpr int history_size = 0;
  struct Params {
    real gamma_n = 0;  // 1/s
  };
  KDEM_LAW_INLINE static real normal(const Params& p, const ContactGeometry& g, const NormalState& s) {
    return -s.scale * g.m_star * p.gamma_n * g.v_n;
  }
  static void mix(Params& out, const ContactSettings& c, const Material&, const Material&) { out.gamma_n = c.gamma_n; }
};

// Restitution-based viscoelastic damping in the form of LIGGGHTS' hertz model and LAMMPS
// pair granular "damping tsuji"-like laws: F_d = -gamma_n (v_rel . n) with
//   gamma_n = 2 sqrt(5/6) beta sqrt(S_n m*),  S_n = dF_n/d delta (2 E* sqrt(R* delta) for Hertz),
//   beta = -ln e / sqrt(ln^2 e + pi^2)   (e = the pair's restitution coefficient; beta >= 0).
// The normal force is not clipped at zero (as LAMMPS and LIGGGHTS' default).
constexpr real sqrt_five_sixths = 0.91287092917527685576;

struct RestitutionDamping {
  static constexpr int history_size = 0;
  struct Params {
    real beta = 0;  // -ln e / sqrt(ln^2 e + pi^2)
  };
  KDEM_LAW_INLINE static real normal(const Params& p, const ContactGeometry& g, const NormalState& s) {
    const real gamma_n = real(2) * sqrt_five_sixths * p.beta * math::sqrt(s.stiffness * g.m_star);
    return -gamma_n * g.v_n;
  }
  static void mix(Params& out, const ContactSettings&, const Material& a, const Material& b);
};

// ---------------------------------------------------------------------------------------------
// The Coulomb limit of a spring-dashpot tangential force (tangential_limit, [contact]).
//
// passive (default): the trial force is T = S + D, S the elastic spring's trial force, D the
// dashpot's; when |T| > L = mu |F_n| the contact slides and
//   |S| >  L:  F_t = (L / |S|) S, along the trial spring force, the spring (stored displacement
//              or force) scaled by L / |S| so that it carries F_t, no dashpot;
//   |S| <= L:  F_t = S + lambda D with 0 <= lambda < 1 such that |F_t| = L, the spring kept.
// Either way |F_t| = L, the stored spring energy never exceeds what the work on the contact
// paid for, and the dashpot only dissipates (its share lambda >= 0): the limit adds no energy.
// lammps: LAMMPS gran/*/history's legacy rescaling: F_t = (L / |T|) T and the spring stored so
// that spring + dashpot give exactly F_t (it can then hold more energy than was put in: up to
// (m* gamma_t |v_t|)^2 / (2 k_t) per contact; docs/verification.md). The same option also keeps
// the history from turning with the pair's spin (pair_turn), as LAMMPS: a LAMMPS-identical
// tangential law for side-by-side runs.
struct PassiveLimit {
  Vec3 force;             // the limited tangential force, |force| = L
  real spring_scale = 1;  // factor on the stored spring
};
KDEM_LAW_INLINE PassiveLimit passive_limit(const Vec3& S, const Vec3& D, real L) {
  // For |S| <= L: |S + lambda D|^2 = L^2, a lambda^2 + 2 b lambda + c = 0 with c <= 0 < a
  // (|S + D| > L >= |S|); its positive root in the form without cancellation (den > 0 unless
  // c = 0, where lambda = 0). Straight-line code with selects (no branch): the host pair kernel
  // vectorises the law across contacts only without control flow; the values a case does not
  // select may be inf or NaN.
  const real s2 = norm2(S);
  const real a = norm2(D), b = dot(S, D), c = s2 - L * L;
  const real q = math::sqrt(math::max(b * b - a * c, real(0)));
  const bool b_up = b >= real(0);
  const real den = b_up ? b + q : a;
  const real root = (b_up ? -c : q - b) / den;
  const real lambda = den > real(0) ? root : real(0);
  const bool spring_slides = c > real(0);  // |S| > L
  const real r = L / math::sqrt(s2);
  PassiveLimit out;
  out.spring_scale = spring_slides ? r : real(1);
  const real on_d = spring_slides ? real(0) : lambda;
  out.force = out.spring_scale * S + on_d * D;
  return out;
}

// a where c, else b, component by component (scalar selects, which GCC if-converts).
KDEM_LAW_INLINE Vec3 select_vec(bool c, const Vec3& a, const Vec3& b) {
  return Vec3{c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}

// The angle the stored tangential history turns by in a step: dt x the pair's common spin about
// n (rotate_with_pair), or 0 with tangential_limit = "lammps" (LAMMPS' history only follows the
// contact plane).
template <class P>
KDEM_LAW_INLINE real pair_turn(const P& p, const ContactGeometry& g, real dt) {
  return p.lammps != real(0) ? real(0) : dt * g.spin_n;
}

// The factor on a stored spring FORCE (or torque) whose stiffness changed from k_old to k in a
// step: k / k_old when it fell, else 1 (k_old = 0: a new contact, nothing stored). With it a
// change of stiffness never raises the stored energy |F|^2 / (2 k): LAMMPS' mindlin_rescale
// (Walton 1993). A select, no branch.
KDEM_LAW_INLINE real stiffness_rescale(real k, real k_old) { return k < k_old ? k / k_old : real(1); }

// ---------------------------------------------------------------------------------------------
// Tangential parts. Each receives the total normal force magnitude fn (damping included, as
// LAMMPS does) for the Coulomb limit |F_t| <= mu |fn|, and returns F_t acting on i.

struct NoTangential {
  static constexpr bool needs_contact_radius = false;
  static constexpr int history_size = 0;
  struct Params {};
  static void mix(Params&, const ContactSettings&, const Material&, const Material&) {}
};

// LAMMPS gran/hooke (no history): F_t = -scale m* gamma_t v_t, limited to mu |F_n|.
struct ViscousTangential {
  static constexpr bool needs_contact_radius = false;
  static constexpr int history_size = 0;
  struct Params {
    real gamma_t = 0;  // 1/s
  };
  KDEM_LAW_INLINE static Vec3 evaluate(const Params& p, const ContactGeometry& g, const NormalState& s, real fn,
                                       real mu, real, real*) {
    const real vt = norm(g.v_t);
    if (vt == real(0)) return Vec3{0, 0, 0};
    const real fs = s.scale * g.m_star * p.gamma_t * vt;
    const real limit = mu * math::abs(fn);
    const real f = math::min(fs, limit);
    return (-f / vt) * g.v_t;
  }
  static void mix(Params& out, const ContactSettings& c, const Material&, const Material&) { out.gamma_t = c.gamma_t; }
};

// LAMMPS gran/*/history: shear displacement s turned with the pair and rotated onto the current
// tangent plane (magnitude kept, rotate_with_pair), s += v_t dt,
// F_t = -scale (k_t s + m* gamma_t v_t); when |F_t| > mu |F_n| the Coulomb limit above
// (passive_limit, or with lammps LAMMPS' rescaling: s reset so that the spring-dashpot
// gives exactly the limited force).
// KeepForce (the Hertzian normal, scale = a = sqrt(delta R*)): the spring k_t a changes with the
// overlap, and a stored s would then gain energy a k_t |s|^2 / 2 on loading with no work done.
// So, unless lammps (LAMMPS keeps s), when a grew since the last step s is scaled by a_old / a:
// the force is kept on loading and falls with the stiffness on unloading (s kept), the
// incremental Mindlin behaviour with mindlin_rescale; the stored energy never rises without
// work. History: s (3 values), and with KeepForce the scale a of the last step.
template <bool KeepForce>
struct LinearHistoryTangential {
  static constexpr bool needs_contact_radius = false;
  static constexpr int history_size = KeepForce ? 4 : 3;
  struct Params {
    real kt = 0;       // N/m (hertz: times sqrt(delta R*))
    real gamma_t = 0;  // 1/s
    real lammps = 0;   // 1: LAMMPS-identical (tangential_limit = "lammps"), 0: passive, spin-turned
  };
  // The factor on the stored s at the start of a step (KeepForce only).
  template <class P>
  KDEM_LAW_INLINE static real keep_force(const P& p, const NormalState& st, real a_old) {
    return (st.scale > a_old) & (p.lammps == real(0)) ? a_old / st.scale : real(1);
  }
  KDEM_LAW_INLINE static Vec3 evaluate(const Params& p, const ContactGeometry& g, const NormalState& st, real fn,
                                       real mu, real dt, real* hist) {
    Vec3 s = rotate_with_pair(Vec3{hist[0], hist[1], hist[2]}, g.n, pair_turn(p, g, dt));
    if constexpr (KeepForce) s = keep_force(p, st, hist[3]) * s;
    s += dt * g.v_t;
    const Vec3 damp = (g.m_star * p.gamma_t) * g.v_t;
    Vec3 ft = (-st.scale) * (p.kt * s + damp);
    const real limit = mu * math::abs(fn);
    const real ft2 = norm2(ft);
    if (ft2 > limit * limit) {  // sliding (ft2 > 0)
      // lammps: ft scaled to the limit, kt s = -(ft / scale) - m* gamma_t v_t (scale > 0
      // whenever ft != 0). Both limits are computed and one is selected (no control flow).
      const Vec3 ft_lammps = (limit / math::sqrt(ft2)) * ft;
      const bool spring = (p.kt > real(0)) & (st.scale > real(0));
      const Vec3 s_lammps =
          select_vec(spring, (real(-1) / p.kt) * ((real(1) / st.scale) * ft_lammps + damp), Vec3{0, 0, 0});
      const PassiveLimit lim = passive_limit((-st.scale) * (p.kt * s), (-st.scale) * damp, limit);
      const Vec3 s_passive = select_vec(p.kt > real(0), lim.spring_scale * s, Vec3{0, 0, 0});
      const bool lammps = p.lammps != real(0);
      ft = select_vec(lammps, ft_lammps, lim.force);
      s = select_vec(lammps, s_lammps, s_passive);
    }
    hist[0] = s.x;
    hist[1] = s.y;
    hist[2] = s.z;
    if constexpr (KeepForce) hist[3] = st.scale;
    return ft;
  }
  static void mix(Params& out, const ContactSettings& c, const Material&, const Material&) {
    out.kt = c.kt;
    out.gamma_t = c.gamma_t;
    out.lammps = c.tangential_limit == TangentialLimit::lammps ? real(1) : real(0);
  }
};

// Mindlin (no-slip) incremental shear force, the seed's gran/shm/history: the history is the
// shear FORCE F_s: F_s <- rotate_with_pair(F_s onto the new tangent plane) - k_s v_t dt with
// k_s = 8 G* sqrt(R* delta), then |F_s| <= mu |F_n| (the stored force is the limited one).
// 1/G* = (2-nu_i)/G_i + (2-nu_j)/G_j.
// When the contact unloads (k_s below the last step's) the turned F_s is first scaled by
// k_s / k_s,old (stiffness_rescale, LAMMPS' mindlin_rescale), unless lammps (LAMMPS' plain
// mindlin): a kept F_s would gain energy |F_s|^2 / (2 k_s) as k_s falls with no work done.
// History (4 values): F_s, and k_s of the last step.
template <class P>
KDEM_LAW_INLINE real mindlin_rescale(const P& p, real ks, real ks_old) {
  return p.lammps == real(0) ? stiffness_rescale(ks, ks_old) : real(1);
}

struct MindlinTangential {
  static constexpr bool needs_contact_radius = true;  // uses NormalState::scale as a
  static constexpr int history_size = 4;
  struct Params {
    real G_star = 0;  // Pa
    real lammps = 0;  // 1: LAMMPS-identical (tangential_limit = "lammps"): no turning with the spin
  };
  KDEM_LAW_INLINE static Vec3 evaluate(const Params& p, const ContactGeometry& g, const NormalState& st, real fn,
                                       real mu, real dt, real* hist) {
    const real ks = real(8) * p.G_star * st.scale;  // st.scale = a = sqrt(R* delta)
    Vec3 fs = rotate_with_pair(Vec3{hist[0], hist[1], hist[2]}, g.n, pair_turn(p, g, dt));
    fs = mindlin_rescale(p, ks, hist[3]) * fs;
    fs -= (ks * dt) * g.v_t;
    const real limit = mu * math::abs(fn);
    const real fs2 = norm2(fs);
    if (fs2 > limit * limit) fs = (limit / math::sqrt(fs2)) * fs;
    hist[0] = fs.x;
    hist[1] = fs.y;
    hist[2] = fs.z;
    hist[3] = ks;
    return fs;
  }
  static void mix(Params& out, const ContactSettings&, const Material& a, const Material& b);
};

// MindlinTangential plus a tangential dashpot of the same restitution form (LIGGGHTS hertz,
// LAMMPS granular mindlin with damping): the history is the elastic shear force F_s,
//   F_s <- rotate(F_s) - k_s v_t dt,  F_t = F_s - gamma_t v_t,
//   gamma_t = 2 sqrt(5/6) beta sqrt(k_s m*),
// and when |F_t| > mu |F_n| the Coulomb limit above: passive_limit (default), or with
// lammps the total scaled to the limit and F_s = F_t + gamma_t v_t stored, so the spring
// carries exactly the limited force less the dashpot (as LAMMPS). The rescale on unloading
// and the history (4 values) as MindlinTangential.
// With the Hertz material normal (S_n = 2 E* a, k_s = 8 G* a) k_s / S_n = 4 G* / E* is a pair
// constant, so sqrt(k_s m*) = sqrt(4 G* / E*) sqrt(S_n m*): the square root sqrt(S_n m*) is the
// one RestitutionDamping takes (the same expression, computed once after inlining), and the
// constant sqrt(4 G* / E*) is mixed on the host (root_ks_sn). One square root less per contact;
// gamma_t changes at round-off level.
struct MindlinDampedTangential {
  static constexpr bool needs_contact_radius = true;  // uses NormalState::scale as a
  static constexpr int history_size = 4;
  struct Params {
    real G_star = 0;      // Pa
    real beta_t = 0;      // as RestitutionDamping::beta (same pair restitution)
    real root_ks_sn = 0;  // sqrt(k_s / S_n) = sqrt(4 G* / E*) (Hertz material normal only)
    real lammps = 0;      // 1: LAMMPS-identical (tangential_limit = "lammps"), 0: passive, spin-turned
  };
  KDEM_LAW_INLINE static real gamma_t(const Params& p, const ContactGeometry& g, const NormalState& st) {
    return real(2) * sqrt_five_sixths * p.beta_t * p.root_ks_sn * math::sqrt(st.stiffness * g.m_star);
  }
  KDEM_LAW_INLINE static Vec3 evaluate(const Params& p, const ContactGeometry& g, const NormalState& st, real fn,
                                       real mu, real dt, real* hist) {
    const real ks = real(8) * p.G_star * st.scale;  // st.scale = a = sqrt(R* delta)
    Vec3 fs = rotate_with_pair(Vec3{hist[0], hist[1], hist[2]}, g.n, pair_turn(p, g, dt));
    fs = mindlin_rescale(p, ks, hist[3]) * fs;
    fs -= (ks * dt) * g.v_t;
    const Vec3 damp = gamma_t(p, g, st) * g.v_t;
    Vec3 ft = fs - damp;
    const real limit = mu * math::abs(fn);
    const real ft2 = norm2(ft);
    if (ft2 > limit * limit) {  // both limits computed, one selected (no control flow)
      const Vec3 ft_lammps = (limit / math::sqrt(ft2)) * ft;
      const PassiveLimit lim = passive_limit(fs, -damp, limit);
      const bool lammps = p.lammps != real(0);
      fs = select_vec(lammps, ft_lammps + damp, lim.spring_scale * fs);
      ft = select_vec(lammps, ft_lammps, lim.force);
    }
    hist[0] = fs.x;
    hist[1] = fs.y;
    hist[2] = fs.z;
    hist[3] = ks;
    return ft;
  }
  static void mix(Params& out, const ContactSettings&, const Material& a, const Material& b);
};

// ---------------------------------------------------------------------------------------------
// Rolling and twisting parts (the torque a contact exerts besides R n x F_t).

struct NoRolling {
  static constexpr int history_size = 0;
  struct Params {};
  static void mix(Params&, const ContactSettings&, const Material&, const Material&) {}
};

// Elastic-plastic spring-dashpot (EPSD) rolling resistance, Ai et al. 2011 (Powder Technol
// 206:269, "model type C"; LIGGGHTS rolling_friction epsd2/epsd3, LAMMPS rolling sds, PFC
// rrlinear), and a twisting resistance of the same kind. With w_rel = w_i - w_j split into its
// rolling part w_r (in the contact plane) and twisting part w_tw = w_rel . n, per step:
//   rolling:  M_r <- rotate_with_pair(M_r) - k_r w_r dt, k_r = kappa_r S_n (mu_r R*)^2 (Ai et al.:
//             kappa_r = 2.25, S_n the normal stiffness dF_n/d delta), dashpot -C_r w_r with
//             C_r = 2 eta_r sqrt(I_roll k_r); the torque never exceeds L_r = mu_r R* |F_n|: with
//             the spring beyond L_r it is scaled onto it and the dashpot is off (Ai et al.'s f = 0),
//             with the spring within L_r and spring + dashpot beyond it the dashpot is reduced
//             until the total is L_r (the tangential part's passive_limit);
//   twisting: M_tw <- M_tw - k_tw w_tw dt, |M_tw| <= mu_tw a |F_n|, k_tw = kappa_tw S_n a^2 with
//             the contact radius a = sqrt(delta R*) (Marshall 2009, J Comput Phys 228:1541, and
//             LAMMPS twisting marshall: k_tw = k_t a^2 / 2, the torsional stiffness of a tangential
//             stiffness spread evenly over the contact disc; here with S_n for k_t, so that every
//             law defines it: kappa_tw = 0.5), dashpot C_tw = 2 eta_tw sqrt(I_twist k_tw), limited
//             as the rolling torque.
// The torque on i is M_r + C_r-part + (M_tw + C_tw-part) n; j receives its opposite.
// When a stiffness falls (unloading of a Hertzian contact, or of the contact radius) the stored
// torque is scaled by k_new / k_old (as LAMMPS' mindlin_rescale for the shear force), so a
// change of stiffness never raises the stored energy M^2 / (2 k); the stiffnesses of the last
// step are history. History (6 values): M_r (3), M_tw, k_r, k_tw.
struct EpsdRolling {
  static constexpr int history_size = 6;
  struct Params {
    real mu_r = 0;      // rolling friction (dimensionless; torque limit mu_r R* |F_n|)
    real eta_r = 0;     // rolling damping ratio, C_r / (2 sqrt(I_roll k_r))
    real mu_tw = 0;     // twisting friction (torque limit mu_tw a |F_n|)
    real eta_tw = 0;    // twisting damping ratio
    real kappa_r = 0;   // k_r / (S_n (mu_r R*)^2)
    real kappa_tw = 0;  // k_tw / (S_n a^2)
  };
  // The two stiffnesses at this contact.
  KDEM_LAW_INLINE static real rolling_stiffness(const Params& p, const ContactGeometry& g, const NormalState& st) {
    const real lr = p.mu_r * g.R_star;
    return p.kappa_r * st.stiffness * lr * lr;
  }
  KDEM_LAW_INLINE static real twisting_stiffness(const Params& p, const ContactGeometry& g, const NormalState& st) {
    return p.kappa_tw * st.stiffness * math::max(g.delta, real(0)) * g.R_star;
  }
  // The stored torque's factor for a stiffness that changed from k_old to k.
  KDEM_LAW_INLINE static real rescale(real k, real k_old) { return stiffness_rescale(k, k_old); }
  // Rolling history after the rotation and the rescale (what the step starts from).
  KDEM_LAW_INLINE static Vec3 start_rolling(const ContactGeometry& g, real dt, real kr, const real* hist) {
    const Vec3 m = rotate_with_pair(Vec3{hist[0], hist[1], hist[2]}, g.n, dt * g.spin_n);
    return rescale(kr, hist[4]) * m;
  }
  KDEM_LAW_INLINE static Vec3 evaluate(const Params& p, const ContactGeometry& g, const NormalState& st, real fn,
                                       real dt, real* hist) {
    const real kr = rolling_stiffness(p, g, st);
    const real ktw = twisting_stiffness(p, g, st);
    const real wt = dot(g.w_rel, g.n);
    const Vec3 wr = g.w_rel - wt * g.n;
    Vec3 mr = start_rolling(g, dt, kr, hist) - (kr * dt) * wr;
    real mt = rescale(ktw, hist[5]) * hist[3] - ktw * dt * wt;
    const real fabs = math::abs(fn);
    const real lr = p.mu_r * g.R_star * fabs;
    const real lt = p.mu_tw * math::sqrt(math::max(g.delta, real(0)) * g.R_star) * fabs;
    const real cr = real(2) * p.eta_r * math::sqrt(g.I_roll * kr);
    const real ct = real(2) * p.eta_tw * math::sqrt(g.I_twist * ktw);
    // Rolling: the tangential part's passive limit (passive_limit) on spring mr and dashpot
    // -cr wr: beyond the limit either the spring is scaled onto it with no dashpot, or the
    // spring is kept and the dashpot reduced until the total is at the limit. Selects only.
    const Vec3 dr = (-cr) * wr;
    const bool roll_over = norm2(mr + dr) > lr * lr;
    const PassiveLimit lim = passive_limit(mr, dr, lr);
    const Vec3 roll_total = select_vec(roll_over, lim.force, mr + dr);
    mr = (roll_over ? lim.spring_scale : real(1)) * mr;
    // Twisting, the same in one dimension.
    const bool twist_slides = mt * mt > lt * lt;
    mt = twist_slides ? (mt > real(0) ? lt : -lt) : mt;
    const real tw_total = twist_slides ? mt : math::min(math::max(mt - ct * wt, -lt), lt);
    hist[0] = mr.x;
    hist[1] = mr.y;
    hist[2] = mr.z;
    hist[3] = mt;
    hist[4] = kr;
    hist[5] = ktw;
    return roll_total + tw_total * g.n;
  }
  static void mix(Params& out, const ContactSettings& c, const Material& a, const Material& b);
};

// ---------------------------------------------------------------------------------------------
// The composition

template <class Normal, class Damping, class Tangential, class Rolling = NoRolling>
struct ContactLaw {
  using normal_part = Normal;
  using damping_part = Damping;
  using tangential_part = Tangential;
  using rolling_part = Rolling;

  static constexpr int history_size =
      Normal::history_size + Damping::history_size + Tangential::history_size + Rolling::history_size;
  static constexpr int rolling_offset = Normal::history_size + Damping::history_size + Tangential::history_size;
  static constexpr bool has_damping = !std::is_same<Damping, NoDamping>::value;
  static constexpr bool has_tangential = !std::is_same<Tangential, NoTangential>::value;
  // Kernels fill ContactGeometry's rotation terms (add_rotation_geometry) and apply
  // ContactForce::moment only when this is true.
  static constexpr bool has_rolling = !std::is_same<Rolling, NoRolling>::value;
  static_assert(!Tangential::needs_contact_radius || Normal::scale_is_contact_radius,
                "this tangential part (Mindlin) needs a Hertzian normal part: its k_s uses the "
                "contact radius sqrt(delta R*) that Hertzian normals pass as NormalState::scale");
  static_assert(!std::is_same<Tangential, MindlinDampedTangential>::value ||
                    std::is_same<Normal, HertzMaterialNormal>::value,
                "MindlinDampedTangential takes its dashpot from sqrt(S_n m*) with S_n = 2 E* a "
                "(root_ks_sn = sqrt(4 G* / E*)): it needs the Hertz material normal");

  // Flat parameter record: the parts' fields (empty parts take no space) and the friction.
  struct PairParams : Normal::Params, Damping::Params, Tangential::Params, Rolling::Params {
    real mu = 0;  // Coulomb friction coefficient of the pair (mixing rule or override)
  };

  KDEM_LAW_INLINE static ContactForce compute(const PairParams& p, const ContactGeometry& g, real dt, real* hist) {
    // Plain locals, the result struct filled once at the end: GCC then keeps every value in
    // registers (scalar replacement), which the SIMD contact pass needs to vectorise the law.
    const NormalState st = Normal::evaluate(p, g);
    real fn = st.elastic;
    if constexpr (has_damping) fn += Damping::normal(p, g, st);
    Vec3 force = fn * g.n;
    Vec3 ft{0, 0, 0};
    if constexpr (has_tangential) {
      real* th = nullptr;
      if constexpr (Tangential::history_size > 0) th = hist + (Normal::history_size + Damping::history_size);
      ft = Tangential::evaluate(p, g, st, fn, p.mu, dt, th);
      force += ft;
    }
    Vec3 moment{0, 0, 0};
    if constexpr (has_rolling) moment = Rolling::evaluate(p, g, st, fn, dt, hist + rolling_offset);
    (void)dt;
    (void)hist;
    ContactForce out;
    out.force = force;
    out.tangential = ft;
    out.moment = moment;
    out.normal_stiffness = st.stiffness;
    return out;
  }

  // Host: the pair's parameters from the settings, the two materials and the pair friction.
  static PairParams mix(const ContactSettings& c, const Material& a, const Material& b, real mu) {
    PairParams p;
    Normal::mix(p, c, a, b);
    Damping::mix(p, c, a, b);
    Tangential::mix(p, c, a, b);
    Rolling::mix(p, c, a, b);
    p.mu = mu;
    return p;
  }
};

// Law with the EPSD rolling and twisting resistance added to Base's parts; named
// Base::rolling_name ("hooke-rolling", ...). Chosen by dispatch_law when a material gives
// rolling_friction or twisting_friction > 0 (contact/law_dispatch.hpp).
template <class Base>
struct WithRolling
    : ContactLaw<typename Base::normal_part, typename Base::damping_part, typename Base::tangential_part, EpsdRolling> {
  static constexpr const char* name = Base::rolling_name;
};

}  // namespace kdem
