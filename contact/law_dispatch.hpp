#pragma once
// The closed list of compiled contact laws, chosen once from the scene, outside every kernel.
// Every factory that instantiates a kernel per law (grain-grain pairs, walls, benchmarks) goes
// through dispatch_law, so all of them pick the same law for the same scene:
//
//   return dispatch_law(contact, materials, [&](auto tag) {
//     using Law = typename decltype(tag)::type;
//     return std::make_unique<MyStage<Law>>(...);   // the same return type for every law
//   });
//
// Selection: hooke -> HookeLaw; hooke-no-history -> HookeNoHistoryLaw; hertz -> HertzLaw;
// hertz-mindlin -> HertzMindlinDampedLaw when every material gives a restitution coefficient,
// HertzMindlinLaw (no dashpot) when none does (InputError when only some do).
#include "contact/contact_settings.hpp"
#include "contact/hertz.hpp"
#include "contact/hooke.hpp"
#include "contact/material_table.hpp"
#include "core/error.hpp"

namespace kdem {

template <class Law>
struct LawTag {
  using type = Law;
};

template <class F>
decltype(auto) dispatch_law(const ContactSettings& contact, const MaterialList& materials, F&& f) {
  switch (contact.law) {
    case ContactLawKind::hooke: return f(LawTag<HookeLaw>{});
    case ContactLawKind::hooke_no_history: return f(LawTag<HookeNoHistoryLaw>{});
    case ContactLawKind::hertz: return f(LawTag<HertzLaw>{});
    case ContactLawKind::hertz_mindlin:
      validate_contact(contact, materials);  // restitution: all or none
      if (restitution_given(materials)) return f(LawTag<HertzMindlinDampedLaw>{});
      return f(LawTag<HertzMindlinLaw>{});
  }
  throw InputError("[contact] law: unknown law");
}

}  // namespace kdem
