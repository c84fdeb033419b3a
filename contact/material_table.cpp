#include "contact/material_table.hpp"

#include <cmath>
#include <sstream>

namespace kdem {

namespace {

std::string material_key(const MaterialList& materials, int k) {
  std::ostringstream o;
  o << "[[material]] #" << k;
  if (!materials[k].name.empty()) o << " (\"" << materials[k].name << "\")";
  return o.str();
}

[[noreturn]] void fail(const std::string& key, const std::string& what, double got) {
  std::ostringstream o;
  o.precision(17);
  o << key << ": " << what << " (got " << got << ")";
  throw InputError(o.str());
}

}  // namespace

real youngs_modulus_of(const Material& m) {
  if (m.youngs_modulus > 0) return m.youngs_modulus;
  return real(2) * m.shear_modulus * (real(1) + m.poisson_ratio);
}

real shear_modulus_of(const Material& m) {
  if (m.shear_modulus > 0) return m.shear_modulus;
  return m.youngs_modulus / (real(2) * (real(1) + m.poisson_ratio));
}

real effective_youngs_modulus(const Material& a, const Material& b) {
  const real na = a.poisson_ratio, nb = b.poisson_ratio;
  return real(1) / ((real(1) - na * na) / youngs_modulus_of(a) + (real(1) - nb * nb) / youngs_modulus_of(b));
}

real effective_shear_modulus(const Material& a, const Material& b) {
  return real(1) /
         ((real(2) - a.poisson_ratio) / shear_modulus_of(a) + (real(2) - b.poisson_ratio) / shear_modulus_of(b));
}

real mixed_friction(const Material& a, const Material& b) { return std::sqrt(a.friction * b.friction); }

real mixed_restitution(const Material& a, const Material& b) { return std::sqrt(a.restitution * b.restitution); }

real restitution_beta(real e) {
  if (!(e < 1)) return 0;
  const real l = std::log(e);
  return -l / std::sqrt(l * l + M_PI * M_PI);
}

bool restitution_given(const MaterialList& materials) {
  int given = 0;
  for (const Material& m : materials) given += m.restitution >= 0 ? 1 : 0;
  if (given != 0 && given != static_cast<int>(materials.size())) {
    for (std::size_t k = 0; k < materials.size(); ++k)
      if (materials[k].restitution < 0)
        throw InputError(material_key(materials, static_cast<int>(k)) +
                         " restitution: missing (give it for every material or for none)");
  }
  return given > 0;
}

bool rolling_given(const MaterialList& materials) {
  for (const Material& m : materials)
    if (m.rolling_friction > 0 || m.twisting_friction > 0) return true;
  return false;
}

real pair_friction(const ContactSettings& c, const MaterialList& materials, int a, int b) {
  // The last override naming the pair wins (a scene may refine an earlier line).
  const FrictionOverride* found = nullptr;
  for (const auto& o : c.friction_overrides)
    if ((o.material_a == a && o.material_b == b) || (o.material_a == b && o.material_b == a)) found = &o;
  if (found) return found->friction;
  return mixed_friction(materials.at(a), materials.at(b));
}

const char* law_name(ContactLawKind kind) {
  switch (kind) {
    case ContactLawKind::hooke: return "hooke";
    case ContactLawKind::hertz: return "hertz";
    case ContactLawKind::hertz_mindlin: return "hertz-mindlin";
    case ContactLawKind::hooke_no_history: return "hooke-no-history";
  }
  return "?";
}

void validate_contact(const ContactSettings& c, const MaterialList& materials) {
  const int n = static_cast<int>(materials.size());
  if (n == 0) throw InputError("[[material]]: at least one material is required");
  for (int k = 0; k < n; ++k) {
    const Material& m = materials[k];
    const std::string key = material_key(materials, k);
    if (!(m.friction >= 0)) fail(key + " friction", "must be >= 0", m.friction);
    if (!(m.density > 0)) fail(key + " density", "must be > 0", m.density);
    if (!(m.rolling_friction >= 0)) fail(key + " rolling_friction", "must be >= 0", m.rolling_friction);
    if (!(m.twisting_friction >= 0)) fail(key + " twisting_friction", "must be >= 0", m.twisting_friction);
    if (!(m.rolling_damping >= 0 && m.rolling_damping <= 1))
      fail(key + " rolling_damping", "must be in [0, 1]", m.rolling_damping);
    if (!(m.twisting_damping >= 0 && m.twisting_damping <= 1))
      fail(key + " twisting_damping", "must be in [0, 1]", m.twisting_damping);
  }
  if (!(c.rolling_stiffness_factor > 0))
    fail("[contact] rolling_stiffness_factor", "must be > 0", c.rolling_stiffness_factor);
  if (!(c.twisting_stiffness_factor > 0))
    fail("[contact] twisting_stiffness_factor", "must be > 0", c.twisting_stiffness_factor);
  for (std::size_t k = 0; k < c.friction_overrides.size(); ++k) {
    const auto& o = c.friction_overrides[k];
    const std::string key = "[contact] friction override #" + std::to_string(k);
    if (o.material_a < 0 || o.material_a >= n) fail(key, "names no material", o.material_a);
    if (o.material_b < 0 || o.material_b >= n) fail(key, "names no material", o.material_b);
    if (!(o.friction >= 0)) fail(key + " friction", "must be >= 0", o.friction);
  }
  switch (c.law) {
    case ContactLawKind::hooke:
    case ContactLawKind::hooke_no_history:
    case ContactLawKind::hertz:
      if (!(c.kn > 0)) fail("[contact] kn", "must be > 0", c.kn);
      if (!(c.kt >= 0)) fail("[contact] kt", "must be >= 0", c.kt);
      if (!(c.gamma_n >= 0)) fail("[contact] gamma_n", "must be >= 0", c.gamma_n);
      if (!(c.gamma_t >= 0)) fail("[contact] gamma_t", "must be >= 0", c.gamma_t);
      break;
    case ContactLawKind::hertz_mindlin:
      restitution_given(materials);  // all or none
      for (int k = 0; k < n; ++k) {
        const Material& m = materials[k];
        const std::string key = material_key(materials, k);
        if (m.restitution >= 0 && !(m.restitution > 0 && m.restitution <= 1))
          fail(key + " restitution", "must be in (0, 1]", m.restitution);
        if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5))
          fail(key + " poisson_ratio", "must be in (-1, 0.5) for law = \"hertz-mindlin\"", m.poisson_ratio);
        if (!(m.youngs_modulus > 0) && !(m.shear_modulus > 0))
          fail(key + " youngs_modulus / shear_modulus", "one of them must be > 0 for law = \"hertz-mindlin\"",
               m.youngs_modulus > m.shear_modulus ? m.youngs_modulus : m.shear_modulus);
        if (m.youngs_modulus < 0) fail(key + " youngs_modulus", "must be > 0", m.youngs_modulus);
        if (m.shear_modulus < 0) fail(key + " shear_modulus", "must be > 0", m.shear_modulus);
        if (m.youngs_modulus > 0 && m.shear_modulus > 0) {
          const real e_from_g = real(2) * m.shear_modulus * (real(1) + m.poisson_ratio);
          if (std::abs(e_from_g - m.youngs_modulus) > 1e-6 * m.youngs_modulus)
            fail(key + " youngs_modulus",
                 "disagrees with 2 shear_modulus (1 + poisson_ratio) = " + std::to_string(e_from_g) +
                     "; give only one of the two moduli",
                 m.youngs_modulus);
        }
      }
      break;
  }
}

// Host mixing of the material-based parts (declared in contact/contact_law.hpp).
void HertzMaterialNormal::mix(Params& out, const ContactSettings&, const Material& a, const Material& b) {
  out.E_star = effective_youngs_modulus(a, b);
}

void RestitutionDamping::mix(Params& out, const ContactSettings&, const Material& a, const Material& b) {
  out.beta = restitution_beta(mixed_restitution(a, b));
}

void MindlinDampedTangential::mix(Params& out, const ContactSettings& c, const Material& a, const Material& b) {
  out.G_star = effective_shear_modulus(a, b);
  out.lammps = c.tangential_limit == TangentialLimit::lammps ? real(1) : real(0);
  out.beta_t = restitution_beta(mixed_restitution(a, b));
  // k_s / S_n = 8 G* a / (2 E* a) for the Hertz material normal (contact/contact_law.hpp).
  const real E_star = effective_youngs_modulus(a, b);
  out.root_ks_sn = E_star > real(0) ? std::sqrt(real(4) * out.G_star / E_star) : real(0);
}

void EpsdRolling::mix(Params& out, const ContactSettings& c, const Material& a, const Material& b) {
  out.mu_r = std::sqrt(a.rolling_friction * b.rolling_friction);
  out.eta_r = std::sqrt(a.rolling_damping * b.rolling_damping);
  out.mu_tw = std::sqrt(a.twisting_friction * b.twisting_friction);
  out.eta_tw = std::sqrt(a.twisting_damping * b.twisting_damping);
  out.kappa_r = c.rolling_stiffness_factor;
  out.kappa_tw = c.twisting_stiffness_factor;
}

void MindlinTangential::mix(Params& out, const ContactSettings& c, const Material& a, const Material& b) {
  out.G_star = effective_shear_modulus(a, b);
  out.lammps = c.tangential_limit == TangentialLimit::lammps ? real(1) : real(0);
}

}  // namespace kdem
