#include "boundary/wall_factory.hpp"

#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/material_table.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

template <class Law>
std::unique_ptr<WallStageBase> make_for(const ContactSettings& contact, const MaterialList& materials,
                                        std::vector<WallSpec> walls) {
  validate_contact(contact, materials);
  const int nm = static_cast<int>(materials.size());
  const int nw = static_cast<int>(walls.size());
  typename WallStage<Law>::ParamTable table("kdem::boundary::wall_params", nw, nm);
  auto h = Kokkos::create_mirror_view(table);
  for (int k = 0; k < nw; ++k) {
    const int wm = walls[k].material;
    if (wm < 0 || wm >= nm)
      throw InputError(walls[k].where + ".material: material index " + std::to_string(wm) +
                       " does not name a [[material]] (" + std::to_string(nm) + " given)");
    for (int m = 0; m < nm; ++m) h(k, m) = pair_params<Law>(contact, materials, m, wm);
  }
  Kokkos::deep_copy(table, h);
  return std::make_unique<WallStage<Law>>(std::move(walls), table);
}

}  // namespace

std::unique_ptr<WallStageBase> make_wall_stage(const ContactSettings& contact, const MaterialList& materials,
                                               std::vector<WallSpec> walls) {
  if (walls.empty()) return nullptr;
  switch (contact.law) {
    case ContactLawKind::hooke: return make_for<HookeLaw>(contact, materials, std::move(walls));
    case ContactLawKind::hooke_no_history: return make_for<HookeNoHistoryLaw>(contact, materials, std::move(walls));
    case ContactLawKind::hertz: return make_for<HertzLaw>(contact, materials, std::move(walls));
    case ContactLawKind::hertz_mindlin: return make_for<HertzMindlinLaw>(contact, materials, std::move(walls));
  }
  throw InputError("[contact] law: unknown law");
}

}  // namespace kdem
