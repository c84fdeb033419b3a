#pragma once
// What a progress line shows of a phase's `until` condition: the current value of each
// comparison's left-hand side against its right-hand side, e.g. "axial_strain 0.043 / 0.1" for
// "axial_strain >= 0.1", and "time 1.2 / 1.5, kinetic_energy 5.3 / 2" for
// "time > 1.5 && kinetic_energy < 2.0". An expression that is not a chain of comparisons
// joined by && or || at its top level has no values (the progress line shows its text).
//
// Values come from a thermo row (the variables of `until`: every thermo column) and the phase
// clock (phase_time, phase_step); evaluating reads no simulation state, so it is free to call
// on one rank between collective steps.
#include <memory>
#include <string>
#include <vector>

#include "core/scene_variables.hpp"
#include "core/stage.hpp"

namespace kdem {

class Expression;
class ExpressionVariables;

class UntilDisplay {
 public:
  UntilDisplay();
  // `text`: the until expression (may be empty: nothing to show); `columns`: the thermo columns;
  // `scene_vars`: the scene's [variables] (constants).
  UntilDisplay(const std::string& text, const std::vector<std::string>& columns, const SceneVariables& scene_vars = {});
  ~UntilDisplay();
  UntilDisplay(UntilDisplay&&) noexcept;
  UntilDisplay& operator=(UntilDisplay&&) noexcept;

  bool empty() const { return text_.empty(); }
  // True when the expression was split into comparisons (values are shown), false when only
  // its text can be shown.
  bool has_values() const { return !parts_.empty(); }
  // "lhs value / rhs value[, ...]" from the row; "" when has_values() is false or the row is
  // empty (the caller shows the text).
  std::string format(const ThermoValues& row, double phase_time, double phase_step) const;

  // The top-level comparisons of `text` as (lhs, rhs) pairs; empty when it is not a chain of
  // comparisons joined by && / || (exposed for tests).
  static std::vector<std::pair<std::string, std::string>> split_comparisons(const std::string& text);

 private:
  struct Part;
  std::string text_;
  std::unique_ptr<ExpressionVariables> vars_;  // stable addresses for the compiled parts
  std::vector<Part> parts_;
};

}  // namespace kdem
