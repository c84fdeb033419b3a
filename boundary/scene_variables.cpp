#include "boundary/scene_variables.hpp"

#include <cctype>
#include <cmath>
#include <map>

#include "boundary/expression_name.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

std::string key_of(const SceneVariableInput& in) { return in.where + ": variables." + in.name; }

// Depth-first evaluation in dependency order (state: 0 = not seen, 1 = on the path, 2 = done).
class Resolver {
 public:
  Resolver(const std::vector<SceneVariableInput>& in, ExpressionVariables& vars, std::vector<Expression>& exprs)
      : in_(in), vars_(vars), exprs_(exprs), state_(in.size(), 0) {
    for (std::size_t k = 0; k < in.size(); ++k) index_[in[k].name] = k;
  }

  void visit(std::size_t k) {
    if (state_[k] == 2) return;
    if (state_[k] == 1) throw_cycle(k);
    state_[k] = 1;
    path_.push_back(k);
    double v = in_[k].value;
    if (in_[k].is_expression) {
      for (const std::string& dep : exprs_[k].used_variables()) visit(index_.at(dep));
      v = exprs_[k].eval();
      if (!std::isfinite(v))
        throw InputError(key_of(in_[k]) + ": the expression \"" + in_[k].text + "\" is not a finite number (" +
                         std::to_string(v) + ")");
    }
    vars_.set(in_[k].name, v);
    path_.pop_back();
    state_[k] = 2;
  }

 private:
  [[noreturn]] void throw_cycle(std::size_t k) const {
    std::string chain;
    bool on = false;
    for (std::size_t p : path_) {
      on = on || p == k;
      if (on) chain += in_[p].name + " -> ";
    }
    chain += in_[k].name;
    throw InputError(key_of(in_[k]) + ": the variables refer to each other in a cycle: " + chain);
  }

  const std::vector<SceneVariableInput>& in_;
  ExpressionVariables& vars_;
  std::vector<Expression>& exprs_;
  std::vector<int> state_;
  std::vector<std::size_t> path_;
  std::map<std::string, std::size_t> index_;
};

}  // namespace

SceneVariables resolve_scene_variables(const std::vector<SceneVariableInput>& inputs) {
  ExpressionVariables vars;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const SceneVariableInput& in = inputs[k];
    if (!is_expression_name(in.name))
      throw InputError(key_of(in) + ": \"" + in.name +
                       "\" is not a valid variable name (letters, digits and '_', not starting with a digit)");
    if (vars.has(in.name)) throw InputError(key_of(in) + ": variable \"" + in.name + "\" is defined twice");
    if (!in.is_expression && !std::isfinite(in.value)) throw InputError(key_of(in) + ": expected a finite number");
    vars.define(in.name, 0.0);
  }
  // Compiled against every name (so the order of definition does not matter), then evaluated
  // with each dependency evaluated first.
  std::vector<Expression> exprs(inputs.size());
  for (std::size_t k = 0; k < inputs.size(); ++k)
    if (inputs[k].is_expression) exprs[k] = Expression(inputs[k].text, key_of(inputs[k]), vars);
  Resolver r(inputs, vars, exprs);
  for (std::size_t k = 0; k < inputs.size(); ++k) r.visit(k);
  SceneVariables out;
  for (const SceneVariableInput& in : inputs) out.push_back({in.name, vars.get(in.name), in.where});
  return out;
}

void define_scene_variables(ExpressionVariables& vars, const SceneVariables& scene, const std::string& what) {
  for (const SceneVariable& v : scene) {
    if (vars.has(v.name))
      throw InputError(v.where + ": variables." + v.name + ": \"" + v.name + "\" is a built-in variable of " + what +
                       "; choose another name");
    vars.define(v.name, v.value);
  }
}

}  // namespace kdem
