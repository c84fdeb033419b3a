#include "contact/bond_settings.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/math.hpp"

namespace kdem {

namespace {

[[noreturn]] void bad(const char* key, const std::string& what, real got) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "bond." << key << ": " << what << ", got " << got;
  throw InputError(msg.str());
}

}  // namespace

void validate_bond(const BondSettings& b) {
  auto positive = [](const char* key, real v) {
    if (!(v > 0) || !std::isfinite(v)) bad(key, "expected a positive finite number", v);
  };
  positive("normal_stiffness", b.normal_stiffness);
  positive("shear_stiffness", b.shear_stiffness);
  positive("tensile_strength", b.tensile_strength);
  positive("shear_strength", b.shear_strength);
  positive("radius_multiplier", b.radius_multiplier);
  if (!(b.compressive_strength >= 0) || !std::isfinite(b.compressive_strength))
    bad("compressive_strength", "expected a positive number (or leave it out: no compressive limit)",
        b.compressive_strength);
  if (!std::isfinite(b.install_gap)) bad("install_gap", "expected a finite number", b.install_gap);
}

real bond_reach(const BondSettings& b) {
  const real gap = b.install_gap < 0 ? -b.install_gap : real(0);
  return gap + 1.01 * b.tensile_strength / b.normal_stiffness;
}

BondTimeStep bond_critical_time_step(const BondSettings& b, real radius_min, real mass_min) {
  validate_bond(b);
  const real lambda = b.radius_multiplier;
  const real A = math::pi * (lambda * radius_min) * (lambda * radius_min);
  // omega^2 / (A / m_min) of each mode of two of the lightest grains (solid spheres,
  // I = 0.4 m R^2) joined by one bond: normal 2 kb_n (m* = m / 2); shear 7 kb_s (the shear spring
  // moves the contact point through both translation and rotation: 1 / m_t = 2 / m + 2 R^2 / I);
  // bending 1.25 lambda^2 kb_n (k_b,bend = kb_n I_b, I_b = A (lambda R)^2 / 4, on I / 2);
  // twisting 2.5 lambda^2 kb_s (kb_s J_b, J_b = 2 I_b, on I / 2).
  struct Mode {
    real w2;
    const char* basis;
  };
  const Mode modes[] = {
      {2 * b.normal_stiffness, "bond normal: 2 sqrt(m_min / (2 kb_n A)), A = pi (lambda R_min)^2"},
      {7 * b.shear_stiffness, "bond shear with rotation: 2 sqrt(m_min / (7 kb_s A)), A = pi (lambda R_min)^2"},
      {1.25 * lambda * lambda * b.normal_stiffness,
       "bond bending: 2 sqrt(m_min / (1.25 lambda^2 kb_n A)), A = pi (lambda R_min)^2"},
      {2.5 * lambda * lambda * b.shear_stiffness,
       "bond twisting: 2 sqrt(m_min / (2.5 lambda^2 kb_s A)), A = pi (lambda R_min)^2"}};
  const Mode* worst = &modes[0];
  for (const Mode& m : modes)
    if (m.w2 > worst->w2) worst = &m;
  BondTimeStep t;
  t.critical_dt = 2 * std::sqrt(mass_min / (worst->w2 * A));
  t.basis = worst->basis;
  return t;
}

}  // namespace kdem
