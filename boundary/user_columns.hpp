#pragma once
// User columns of thermo.csv ([[output.column]], docs/output.md): each an expression of the
// thermo columns before it in the row (every built-in column and the earlier user columns) and
// of the scene's [variables], evaluated at every thermo row from that row's values. They take
// no part in a step and hold no state: a restarted run computes them from the same values.
// Installed as the simulation's derived columns (Simulation::set_derived_columns), so they are
// the last columns of the row.
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "core/scene_variables.hpp"
#include "core/stage.hpp"

namespace kdem {

struct UserColumnSpec {
  std::string name;
  std::string expression;
  std::string name_at;        // "file:line:col: output.column[k].name", for messages
  std::string expression_at;  // "file:line:col: output.column[k].expression"
};

class UserColumns final : public Stage {
 public:
  // builtin: the row's columns before these (Simulation::thermo_columns() at set-up, plus any
  // column a later set-up step adds, e.g. `phase`). A name that is invalid (letters, digits and
  // '_', not starting with a digit), repeated, a built-in column or a [variables] name, or an
  // expression that does not compile against those variables, is an InputError naming the key.
  UserColumns(std::vector<UserColumnSpec> specs, const std::vector<std::string>& builtin,
              const SceneVariables& scene_vars);
  ~UserColumns() override;

  std::string name() const override { return "user_columns"; }
  void apply(Simulation&) override {}
  std::vector<std::string> thermo_columns() const override;
  // Reads the row built so far and appends one value per user column (nan or inf when the
  // expression gives it, e.g. q / p at p = 0).
  void thermo_values(Simulation&, ThermoValues& row) override;

 private:
  std::vector<UserColumnSpec> specs_;
  ExpressionVariables vars_;
  std::vector<Expression> exprs_;
};

}  // namespace kdem
