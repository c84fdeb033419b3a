#pragma once
// Materials -> per-pair law parameters: mixing rules run once on the host into a device table
// indexed by (material_i, material_j) (grain-grain) or by the grain's material (grain-wall;
// a wall is a partner of infinite radius and mass, so only its material enters here).
//
// Mixing rules (PHYSICS.md):
//   1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b
//   1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b
//   E = 2 G (1 + nu) when a material gives only G (and G = E / (2 (1 + nu)) when only E)
//   friction: geometric mean sqrt(mu_a mu_b) (LAMMPS pair_style granular's mixing rule; equal
//     materials keep their value, a frictionless partner makes the pair frictionless), unless
//     ContactSettings::friction_overrides names the pair (either order).
//   restitution (hertz-mindlin with restitution on every material): geometric mean.
//   rolling_friction, rolling_damping, twisting_friction, twisting_damping (EPSD rolling and
//     twisting resistance, any law): geometric mean of the two materials' values, as friction.
//   hooke / hertz: k_n, k_t, gamma_n, gamma_t are the scene's global values (LAMMPS semantics);
//     a material's restitution is not used by them.
#include <string>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/contact_settings.hpp"
#include "core/error.hpp"
#include "core/types.hpp"

namespace kdem {

// A material's Young's and shear moduli, derived from the other with nu when not given.
real youngs_modulus_of(const Material& m);
real shear_modulus_of(const Material& m);

// Effective moduli of a pair (a wall uses its own material as b).
real effective_youngs_modulus(const Material& a, const Material& b);
real effective_shear_modulus(const Material& a, const Material& b);

// sqrt(mu_a mu_b).
real mixed_friction(const Material& a, const Material& b);
// The override for (a, b) if one is given, otherwise mixed_friction.
real pair_friction(const ContactSettings& c, const MaterialList& materials, int a, int b);

// Restitution: geometric mean sqrt(e_a e_b), and the damping ratio
// beta = -ln e / sqrt(ln^2 e + pi^2) (0 for e = 1).
real mixed_restitution(const Material& a, const Material& b);
real restitution_beta(real e);
// True when every material gives a restitution coefficient (law = "hertz-mindlin" then adds
// the restitution dashpots: HertzMindlinDampedLaw); false when none does; InputError naming
// the first material without one when only some do.
bool restitution_given(const MaterialList& materials);
// True when a material gives rolling_friction > 0 or twisting_friction > 0: the scene's law is
// then compiled with the EPSD rolling part (WithRolling<Law>, contact/law_dispatch.hpp).
bool rolling_given(const MaterialList& materials);

// Name of a law as scenes spell it ("hooke", "hertz", "hertz-mindlin", "hooke-no-history").
const char* law_name(ContactLawKind kind);

// Throws InputError naming the key when the settings or materials cannot define the law:
// every law: at least one material, friction >= 0, overrides name existing materials with
// friction >= 0; hooke/hertz: kn > 0, kt >= 0, gamma_n >= 0, gamma_t >= 0;
// hertz-mindlin: every material has youngs_modulus > 0 or shear_modulus > 0 (consistent with
// each other if both are given), poisson_ratio in (-1, 0.5), and restitution in (0, 1] on
// every material or on none; every law: rolling_friction >= 0, twisting_friction >= 0,
// rolling_damping and twisting_damping in [0, 1], rolling_stiffness_factor > 0,
// twisting_stiffness_factor > 0.
void validate_contact(const ContactSettings& c, const MaterialList& materials);

template <class Law>
using PairTable = Kokkos::View<typename Law::PairParams**, MemSpace>;
template <class Law>
using WallTable = Kokkos::View<typename Law::PairParams*, MemSpace>;

// Host values of one pair (the same function the tables are filled with).
template <class Law>
typename Law::PairParams pair_params(const ContactSettings& c, const MaterialList& materials, int a, int b) {
  return Law::mix(c, materials.at(a), materials.at(b), pair_friction(c, materials, a, b));
}

// Fills a grain-grain table (n_materials x n_materials, symmetric) in place: host mixing, one
// copy to the device. Validates first; InputError when the table has another size.
template <class Law>
void fill_pair_table(const PairTable<Law>& table, const ContactSettings& c, const MaterialList& materials) {
  validate_contact(c, materials);
  const int n = static_cast<int>(materials.size());
  if (static_cast<int>(table.extent(0)) != n || static_cast<int>(table.extent(1)) != n)
    throw InputError("pair parameter table: " + std::to_string(table.extent(0)) + " materials, got " +
                     std::to_string(n));
  auto h = Kokkos::create_mirror_view(table);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) h(a, b) = pair_params<Law>(c, materials, a, b);
  Kokkos::deep_copy(table, h);
}

// Grain-grain table (n_materials x n_materials, symmetric). Validates first.
template <class Law>
PairTable<Law> make_pair_table(const ContactSettings& c, const MaterialList& materials) {
  const int n = static_cast<int>(materials.size());
  PairTable<Law> table("kdem::contact::pair_params", n, n);
  fill_pair_table<Law>(table, c, materials);
  return table;
}

// Fills the walls' table in place: table(k, m) is wall k (material wall_materials[k]) against
// grain material m. Validates first; InputError naming the wall (wall_where[k]) whose material
// index is out of range, or when the table has another size.
template <class Law>
void fill_wall_params(const Kokkos::View<typename Law::PairParams**, MemSpace>& table, const ContactSettings& c,
                      const MaterialList& materials, const std::vector<int>& wall_materials,
                      const std::vector<std::string>& wall_where) {
  validate_contact(c, materials);
  const int nm = static_cast<int>(materials.size());
  const int nw = static_cast<int>(wall_materials.size());
  if (static_cast<int>(table.extent(0)) != nw || static_cast<int>(table.extent(1)) != nm)
    throw InputError("wall parameter table: " + std::to_string(table.extent(0)) + " walls and " +
                     std::to_string(table.extent(1)) + " materials, got " + std::to_string(nw) + " and " +
                     std::to_string(nm));
  auto h = Kokkos::create_mirror_view(table);
  for (int k = 0; k < nw; ++k) {
    const int wm = wall_materials[k];
    if (wm < 0 || wm >= nm)
      throw InputError(wall_where[k] + ".material: material index " + std::to_string(wm) +
                       " does not name a [[material]] (" + std::to_string(nm) + " given)");
    for (int m = 0; m < nm; ++m) h(k, m) = pair_params<Law>(c, materials, m, wm);
  }
  Kokkos::deep_copy(table, h);
}

// Grain-wall table indexed by the grain's material; the wall's material is materials[wall]
// (so friction overrides by material index apply to walls too).
template <class Law>
WallTable<Law> make_wall_table(const ContactSettings& c, const MaterialList& materials, int wall_material) {
  validate_contact(c, materials);
  const int n = static_cast<int>(materials.size());
  if (wall_material < 0 || wall_material >= n)
    throw InputError("wall material index " + std::to_string(wall_material) + " does not name a [[material]] (" +
                     std::to_string(n) + " given)");
  WallTable<Law> table("kdem::contact::wall_params", n);
  auto h = Kokkos::create_mirror_view(table);
  for (int a = 0; a < n; ++a) h(a) = pair_params<Law>(c, materials, a, wall_material);
  Kokkos::deep_copy(table, h);
  return table;
}

}  // namespace kdem
