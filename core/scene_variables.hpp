#pragma once
// A scene's user variables ([variables], docs/scenes.md): names with values fixed at set-up
// (numbers, or expressions of other [variables] evaluated once by the scene reader). Every
// expression of the scene (wall targets, membrane pressures, phase `until`, user thermo
// columns) may read them; they never change during a run.
#include <string>
#include <vector>

namespace kdem {

struct SceneVariable {
  std::string name;   // letters, digits and '_', not starting with a digit
  double value = 0;   // finite
  std::string where;  // "file:line:col" or "--set variables.NAME=VALUE", for messages
};
using SceneVariables = std::vector<SceneVariable>;

}  // namespace kdem
