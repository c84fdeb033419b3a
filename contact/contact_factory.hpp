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
std::unique_ptr<Stage> make_pair_stage(const ContactSettings& contact, const MaterialList& materials,
                                       const BondSettings* bond = nullptr);

// The damping stage, or nullptr when the settings ask for no damping.
std::unique_ptr<Stage> make_damping_stage(const DampingSettings& damping);

struct TimeStepEstimate {
  real critical_dt = 0;  // the stable limit (spring: 2 sqrt(m_min/k_max); Hertzian: Rayleigh time)
  std::string basis;     // e.g. "spring: 2 sqrt(m_min / k_n,max)" or "Rayleigh time"
};

// Critical time step from the law, the materials and the grains' extremes.
TimeStepEstimate critical_time_step(const ContactSettings& contact, const MaterialList& materials,
                                    real radius_min, real mass_min);

}  // namespace kdem
