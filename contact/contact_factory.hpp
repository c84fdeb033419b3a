#pragma once
// Map a scene's [contact] and [damping] choice to stages: the closed list of compiled
// instantiations is chosen here, once, outside every kernel.
#include <memory>
#include <string>

#include "contact/bond_settings.hpp"
#include "contact/contact_settings.hpp"
#include "core/stage.hpp"

namespace kdem {

// The grain-grain pair stage for the scene's law (throws InputError on inconsistent settings).
// With bond settings (a scene with [bond]) the stage is the law's bonded instantiation
// (PairStage<Law, true>, a BondedStage); without, it has no bond state at all.
// energy_audit ([run] energy_audit): the audited instantiation PairStage<Law, Bonded, true>
// (energy_* thermo columns, contact/energy_audit.hpp); otherwise no audit code is compiled in.
std::unique_ptr<Stage> make_pair_stage(const ContactSettings& contact, const MaterialList& materials,
                                       const BondSettings* bond = nullptr, bool energy_audit = false);

// The damping stage, or nullptr when the settings ask for no damping. energy_audit: the stage
// also sums the energy it dissipates (column energy_dissipated_numerical).
std::unique_ptr<Stage> make_damping_stage(const DampingSettings& damping, bool energy_audit = false);

struct TimeStepEstimate {
  real critical_dt = 0;  // the stable limit (spring: 2 sqrt(m*/k), m* = m_min/2; Hertzian: Rayleigh time)
  std::string basis;     // e.g. "spring: 2 sqrt(m* / k_n), m* = m_min / 2" or "Rayleigh time"
};

// Critical time step from the law, the materials and the grains' extremes.
TimeStepEstimate critical_time_step(const ContactSettings& contact, const MaterialList& materials, real radius_min,
                                    real mass_min);

}  // namespace kdem
