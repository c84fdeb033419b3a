#include "boundary/wall_factory.hpp"

#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/law_dispatch.hpp"
#include "contact/material_table.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

template <class Law, bool Audit>
std::unique_ptr<WallStageBase> make_for(const ContactSettings& contact, const MaterialList& materials,
                                        std::vector<WallSpec> walls, const SceneVariables& scene_vars) {
  const int nm = static_cast<int>(materials.size());
  const int nw = static_cast<int>(walls.size());
  typename WallStage<Law, Audit>::ParamTable table("kdem::boundary::wall_params", nw, nm);
  std::vector<int> wall_materials;
  std::vector<std::string> wall_where;
  for (const WallSpec& w : walls) {
    wall_materials.push_back(w.material);
    wall_where.push_back(w.where);
  }
  fill_wall_params<Law>(table, contact, materials, wall_materials, wall_where);
  return std::make_unique<WallStage<Law, Audit>>(std::move(walls), table, scene_vars);
}

}  // namespace

std::unique_ptr<WallStageBase> make_wall_stage(const ContactSettings& contact, const MaterialList& materials,
                                               std::vector<WallSpec> walls, bool energy_audit,
                                               const SceneVariables& scene_vars) {
  if (walls.empty()) return nullptr;
  // The same law as the grain pairs (contact/law_dispatch.hpp): hertz-mindlin with restitution
  // coefficients is the damped law against walls too (it was the undamped one before).
  return dispatch_law(contact, materials, [&](auto tag) -> std::unique_ptr<WallStageBase> {
    using Law = typename decltype(tag)::type;
    if (energy_audit)
      return make_for<Law, true>(contact, materials, std::move(walls), scene_vars);  // audited kernels only when asked
    return make_for<Law, false>(contact, materials, std::move(walls), scene_vars);
  });
}

}  // namespace kdem
