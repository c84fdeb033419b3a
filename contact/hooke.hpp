#pragma once
// Linear spring-dashpot with tangential history (LAMMPS gran/hooke/history), PHYSICS.md law 1.
#include "contact/contact_geometry.hpp"

namespace kdem {

struct HookeLaw {
  static constexpr int history_size = 3;  // shear displacement s (canonical orientation)
  static constexpr const char* name = "hooke";

  struct PairParams {
    real kn = 0, kt = 0;            // N/m
    real gamma_n = 0, gamma_t = 0;  // 1/s (multiplied by m*)
    real mu = 0;                    // Coulomb friction
  };

  KOKKOS_INLINE_FUNCTION static ContactForce compute(const PairParams& p, const ContactGeometry& g,
                                                     real dt, real* hist) {
    ContactForce out;
    const real fn_mag = p.kn * g.delta - g.m_star * p.gamma_n * g.v_n;
    const Vec3 fn = fn_mag * g.n;
    // Shear displacement: rotate into the current tangent plane, then integrate v_t.
    Vec3 s = rotate_onto_plane(Vec3{hist[0], hist[1], hist[2]}, g.n);
    s += dt * g.v_t;
    Vec3 ft = -(p.kt * s + g.m_star * p.gamma_t * g.v_t);
    const real ft_mag = norm(ft);
    // Coulomb limit on the magnitude of the normal force, damping included (LAMMPS).
    const real limit = p.mu * math::abs(fn_mag);
    if (ft_mag > limit) {
      if (ft_mag > real(0)) {
        const real scale = limit / ft_mag;
        ft = scale * ft;
        // Keep s consistent with the limited force: kt s = -(ft + m* gamma_t v_t).
        if (p.kt > real(0))
          s = (real(-1) / p.kt) * (ft + g.m_star * p.gamma_t * g.v_t);
        else
          s = Vec3{0, 0, 0};
      }
    }
    hist[0] = s.x;
    hist[1] = s.y;
    hist[2] = s.z;
    out.force = fn + ft;
    out.tangential = ft;
    out.normal_stiffness = p.kn;
    return out;
  }
};

}  // namespace kdem
