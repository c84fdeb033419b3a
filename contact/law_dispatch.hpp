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
// HertzMindlinLaw (no dashpot) when none does (InputError when only some do). When a material
// gives rolling_friction or twisting_friction > 0 (rolling_given), the same law with the EPSD
// rolling part, WithRolling<Law> (contact/contact_law.hpp); otherwise no rolling code or history.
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

// Law, or WithRolling<Law> when `rolling`.
template <class Law, class F>
decltype(auto) dispatch_rolling(bool rolling, F&& f) {
  if (rolling) return f(LawTag<WithRolling<Law>>{});
  return f(LawTag<Law>{});
}

template <class F>
decltype(auto) dispatch_law(const ContactSettings& contact, const MaterialList& materials, F&& f) {
  const bool rolling = rolling_given(materials);
  switch (contact.law) {
    case ContactLawKind::hooke: return dispatch_rolling<HookeLaw>(rolling, f);
    case ContactLawKind::hooke_no_history: return dispatch_rolling<HookeNoHistoryLaw>(rolling, f);
    case ContactLawKind::hertz: return dispatch_rolling<HertzLaw>(rolling, f);
    case ContactLawKind::hertz_mindlin:
      validate_contact(contact, materials);  // restitution: all or none
      if (restitution_given(materials)) return dispatch_rolling<HertzMindlinDampedLaw>(rolling, f);
      return dispatch_rolling<HertzMindlinLaw>(rolling, f);
  }
  throw InputError("[contact] law: unknown law");
}

}  // namespace kdem
