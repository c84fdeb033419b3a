#pragma once
// [variables] of a scene (docs/scenes.md): resolution at set-up and their definition in the
// variable sets of the expressions that read them.
//
// Rule: a variable is a number or an expression (muparser, boundary/expression.hpp) of other
// [variables] only -- no run variable (time, thermo columns, wall state) exists at set-up.
// Each is evaluated once, in dependency order; a cycle, an unknown name, a syntax error or a
// non-finite result is an InputError naming the variable's location and key.
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "core/scene_variables.hpp"

namespace kdem {

struct SceneVariableInput {
  std::string name;
  bool is_expression = false;
  double value = 0;   // when !is_expression
  std::string text;   // when is_expression
  std::string where;  // "file:line:col" or "--set ..." (no key)
};

// Values of every input, in the inputs' order. Throws InputError
// "<where>: variables.NAME: ..." on an invalid or repeated name, a bad expression, a cycle
// ("... a -> b -> a") or a non-finite value.
SceneVariables resolve_scene_variables(const std::vector<SceneVariableInput>& inputs);

// Define each scene variable in `vars` with its value. A name `vars` already holds (a built-in
// variable of those expressions, e.g. time or a wall's lid_force) is an InputError
// "<where>: variables.NAME: \"NAME\" is a built-in variable of <what>; choose another name".
void define_scene_variables(ExpressionVariables& vars, const SceneVariables& scene, const std::string& what);

}  // namespace kdem
