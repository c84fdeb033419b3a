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
  const real rb = b.radius_multiplier * radius_min;
  const real A = math::pi * rb * rb;
  const real k = 3.5 * std::max(b.normal_stiffness, b.shear_stiffness) * A;
  BondTimeStep t;
  t.critical_dt = 2 * std::sqrt(mass_min / k);
  t.basis = "bond: 2 sqrt(m_min / k_b), k_b = 3.5 max(kb_n, kb_s) pi (lambda R_min)^2";
  return t;
}

}  // namespace kdem
