#pragma once
// Map a scene's contact law to the wall stage's compiled kernel (the same closed list of laws as
// make_pair_stage in contact/contact_factory.hpp), chosen once, outside every kernel.
#include <memory>
#include <vector>

#include "boundary/wall.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/contact_settings.hpp"

namespace kdem {

// The wall stage for the scene's law; nullptr when there are no walls. Each wall's parameters
// against grain material m are the law's mixing rule of (m, wall material) -- the same function as
// grain-grain pairs (contact/material_table.hpp pair_params), the wall being a partner of
// infinite radius and mass. Throws InputError (naming the wall) on bad settings.
// energy_audit: the audited kernels (WallStage<Law, true>, energy columns of the walls).
// scene_vars: the scene's [variables], constants of the target expressions.
std::unique_ptr<WallStageBase> make_wall_stage(const ContactSettings& contact, const MaterialList& materials,
                                               std::vector<WallSpec> walls, bool energy_audit = false,
                                               const SceneVariables& scene_vars = {});

}  // namespace kdem
