#pragma once
// Scalar expressions of run-time variables (servo targets, phase `until` conditions), parsed and
// evaluated by muparser (https://beltoforion.de/en/muparser/; Debian libmuparser-dev). muparser
// is private to expression.cpp: no kdem header includes it.
//
// Syntax: muparser's (+ - * / ^, parentheses, sin cos tan exp log sqrt abs min max ..., the
// comparisons < <= > >= == !=, && || and the ternary a ? b : c; true = 1, false = 0), variables
// by name. Names are letters, digits and '_' (not starting with a digit); for readability a dot
// between two name parts is accepted and read as '_': "xhi.pos" is the variable "xhi_pos".
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace kdem {

// Named values an expression may read. Addresses are stable (a node-based map), so compiled
// expressions keep reading the current value after set().
class ExpressionVariables {
 public:
  // Define (or redefine) a variable; returns its storage.
  double* define(const std::string& name, double value = 0.0);
  void set(const std::string& name, double value);  // must be defined
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  double get(const std::string& name) const;
  std::vector<std::string> names() const;
  const std::map<std::string, double>& values() const { return values_; }

 private:
  std::map<std::string, double> values_;
};

class Expression {
 public:
  Expression();
  // Parses `text` against the variables defined in `vars` now (later definitions are not seen).
  // Throws InputError "<key>: cannot read expression \"<text>\": <muparser message>" on a syntax
  // error or an unknown variable (the message lists the known variables).
  Expression(const std::string& text, const std::string& key, ExpressionVariables& vars);
  ~Expression();
  Expression(Expression&&) noexcept;
  Expression& operator=(Expression&&) noexcept;

  bool empty() const { return impl_ == nullptr; }
  const std::string& text() const;
  const std::string& key() const;
  // The variables the expression reads (empty: a constant).
  const std::vector<std::string>& used_variables() const;
  // Evaluate with the variables' current values (InputError naming the key on failure).
  double eval() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// "xhi.pos * 2" -> "xhi_pos * 2" (dots inside names become '_'; numbers are left alone).
std::string normalise_expression_names(const std::string& text);

}  // namespace kdem
