#include "boundary/wall_factory.hpp"

#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/material_table.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

template <class Law, bool Audit>
std::unique_ptr<WallStageBase> make_for(const ContactSettings& contact, const MaterialList& materials,
                                        std::vector<WallSpec> walls) {
  validate_contact(contact, materials);
  const int nm = static_cast<int>(materials.size());
  const int nw = static_cast<int>(walls.size());
  typename WallStage<Law, Audit>::ParamTable table("kdem::boundary::wall_params", nw, nm);
  auto h = Kokkos::create_mirror_view(table);
  for (int k = 0; k < nw; ++k) {
    const int wm = walls[k].material;
    if (wm < 0 || wm >= nm)
      throw InputError(walls[k].where + ".material: material index " + std::to_string(wm) +
                       " does not name a [[material]] (" + std::to_string(nm) + " given)");
    for (int m = 0; m < nm; ++m) h(k, m) = pair_params<Law>(contact, materials, m, wm);
  }
  Kokkos::deep_copy(table, h);
  return std::make_unique<WallStage<Law, Audit>>(std::move(walls), table);
}

}  // namespace

std::unique_ptr<WallStageBase> make_wall_stage(const ContactSettings& contact, const MaterialList& materials,
                                               std::vector<WallSpec> walls, bool energy_audit) {
  if (walls.empty()) return nullptr;
  if (energy_audit) {  // the audited kernels only when asked for
    switch (contact.law) {
      case ContactLawKind::hooke: return make_for<HookeLaw, true>(contact, materials, std::move(walls));
      case ContactLawKind::hooke_no_history:
        return make_for<HookeNoHistoryLaw, true>(contact, materials, std::move(walls));
      case ContactLawKind::hertz: return make_for<HertzLaw, true>(contact, materials, std::move(walls));
      case ContactLawKind::hertz_mindlin: return make_for<HertzMindlinLaw, true>(contact, materials, std::move(walls));
    }
  }
  switch (contact.law) {
    case ContactLawKind::hooke: return make_for<HookeLaw, false>(contact, materials, std::move(walls));
    case ContactLawKind::hooke_no_history:
      return make_for<HookeNoHistoryLaw, false>(contact, materials, std::move(walls));
    case ContactLawKind::hertz: return make_for<HertzLaw, false>(contact, materials, std::move(walls));
    case ContactLawKind::hertz_mindlin: return make_for<HertzMindlinLaw, false>(contact, materials, std::move(walls));
  }
  throw InputError("[contact] law: unknown law");
}

}  // namespace kdem
