#pragma once
// Scene-level settings of the parallel bond ([bond] in a scene; PHYSICS.md "Parallel bond").
// A scene without [bond] has no BondSettings, and the pair stage then has no bond state and no
// bond branch in its kernel (contact/pair_stage.hpp, PairStage<Law, false>).
#include <string>

#include "core/types.hpp"

namespace kdem {

enum class BondInstallAt { start, none };

struct BondSettings {
  real normal_stiffness = 0;      // kb_n, stiffness per area (Pa/m)
  real shear_stiffness = 0;       // kb_s (Pa/m)
  real tensile_strength = 0;      // sigma_c (Pa)
  real shear_strength = 0;        // tau_c (Pa)
  real compressive_strength = 0;  // 0 = no compressive limit (Pa)
  real radius_multiplier = 1;     // lambda: Rb = lambda min(R_i, R_j)
  real install_gap = 0;           // bond pairs with overlap > install_gap (< 0: gaps up to |d|)
  BondInstallAt install = BondInstallAt::start;
  std::string install_group;  // "" = every grain; else both grains must be in this group
};

// Throws InputError ("bond.<key>: ...") for inconsistent settings.
void validate_bond(const BondSettings& b);

// Extra neighbour-list reach the bonds need beyond R_i + R_j: an intact bond was installed at
// a separation <= R_i + R_j + max(0, -install_gap) and breaks in tension at a stretch
// <= sigma_c / kb_n (sigma_max >= kb_n (r - r_0)), so |gap| + sigma_c / kb_n (plus 1 %) keeps
// every intact bond listed; the skin covers one step's motion beyond that.
real bond_reach(const BondSettings& b);

// Stable time step of the bond springs: 2 / omega of the fastest mode of two of the lightest
// grains joined by one bond: omega^2 = (A / m_min) max(2 kb_n, 7 kb_s, 1.25 lambda^2 kb_n,
// 2.5 lambda^2 kb_s) (normal, shear with rotation, bending, twisting), A = pi (lambda R_min)^2;
// basis names the mode.
struct BondTimeStep {
  real critical_dt = 0;
  std::string basis;
};
BondTimeStep bond_critical_time_step(const BondSettings& b, real radius_min, real mass_min);

}  // namespace kdem
