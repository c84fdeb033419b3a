#include "boundary/user_columns.hpp"

#include <algorithm>
#include <cctype>

#include "boundary/expression_name.hpp"
#include "boundary/scene_variables.hpp"
#include "core/error.hpp"

namespace kdem {

UserColumns::UserColumns(std::vector<UserColumnSpec> specs, const std::vector<std::string>& builtin,
                         const SceneVariables& scene_vars)
    : specs_(std::move(specs)) {
  for (const std::string& c : builtin) vars_.define(c);
  define_scene_variables(vars_, scene_vars, "thermo.csv (a thermo column)");
  for (std::size_t k = 0; k < specs_.size(); ++k) {
    const UserColumnSpec& s = specs_[k];
    if (!is_expression_name(s.name))
      throw InputError(s.name_at + ": \"" + s.name +
                       "\" is not a valid column name (letters, digits and '_', not starting with a digit)");
    if (std::find(builtin.begin(), builtin.end(), s.name) != builtin.end())
      throw InputError(s.name_at + ": \"" + s.name + "\" is a built-in thermo column; choose another name");
    for (const SceneVariable& v : scene_vars)
      if (v.name == s.name)
        throw InputError(s.name_at + ": \"" + s.name + "\" is a [variables] name (at " + v.where + ")");
    for (std::size_t j = 0; j < k; ++j)
      if (specs_[j].name == s.name) throw InputError(s.name_at + ": column \"" + s.name + "\" is defined twice");
    // Compiled against the columns before it: an earlier user column is a variable, a later one not.
    exprs_.emplace_back(s.expression, s.expression_at, vars_);
    vars_.define(s.name);
  }
}

UserColumns::~UserColumns() = default;

std::vector<std::string> UserColumns::thermo_columns() const {
  std::vector<std::string> out;
  for (const UserColumnSpec& s : specs_) out.push_back(s.name);
  return out;
}

void UserColumns::thermo_values(Simulation&, ThermoValues& row) {
  for (const auto& kv : row)
    if (vars_.has(kv.first)) vars_.set(kv.first, kv.second);
  for (std::size_t k = 0; k < specs_.size(); ++k) {
    const double v = exprs_[k].eval();
    vars_.set(specs_[k].name, v);
    row.emplace_back(specs_[k].name, v);
  }
}

}  // namespace kdem
