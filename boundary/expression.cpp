#include "boundary/expression.hpp"

#include <muParser.h>

#include <cctype>
#include <stdexcept>

#include "core/error.hpp"

namespace kdem {

double* ExpressionVariables::define(const std::string& name, double value) {
  auto it = values_.find(name);
  if (it == values_.end()) it = values_.emplace(name, value).first;
  it->second = value;
  return &it->second;
}

void ExpressionVariables::set(const std::string& name, double value) {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("ExpressionVariables::set: undefined variable " + name);
  it->second = value;
}

double ExpressionVariables::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("ExpressionVariables::get: undefined variable " + name);
  return it->second;
}

std::vector<std::string> ExpressionVariables::names() const {
  std::vector<std::string> out;
  for (const auto& kv : values_) out.push_back(kv.first);
  return out;
}

std::string normalise_expression_names(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  auto name_start = [](char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; };
  auto name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])))) {
      // A number: digits, '.', exponent with its sign.
      while (i < text.size()) {
        const char d = text[i];
        if (std::isalnum(static_cast<unsigned char>(d)) || d == '.') {
          out += d;
          ++i;
          if ((d == 'e' || d == 'E') && i < text.size() && (text[i] == '+' || text[i] == '-')) out += text[i++];
        } else {
          break;
        }
      }
    } else if (name_start(c)) {
      while (i < text.size()) {
        if (name_char(text[i])) {
          out += text[i++];
        } else if (text[i] == '.' && i + 1 < text.size() && name_start(text[i + 1])) {
          out += '_';
          ++i;
        } else {
          break;
        }
      }
    } else {
      out += c;
      ++i;
    }
  }
  return out;
}

struct Expression::Impl {
  mu::Parser parser;
  std::string text, key;
  std::vector<std::string> used;
};

Expression::Expression() = default;
Expression::~Expression() = default;
Expression::Expression(Expression&&) noexcept = default;
Expression& Expression::operator=(Expression&&) noexcept = default;

namespace {
std::string known_list(const ExpressionVariables& vars) {
  std::string s;
  for (const auto& n : vars.names()) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? std::string("(none)") : s;
}
}  // namespace

Expression::Expression(const std::string& text, const std::string& key, ExpressionVariables& vars)
    : impl_(std::make_unique<Impl>()) {
  impl_->text = text;
  impl_->key = key;
  const std::string norm = normalise_expression_names(text);
  try {
    for (const auto& name : vars.names()) impl_->parser.DefineVar(name, vars.define(name, vars.get(name)));
    impl_->parser.SetExpr(norm);
    impl_->parser.Eval();  // muparser parses at the first evaluation: report errors now
    for (const auto& kv : impl_->parser.GetUsedVar()) impl_->used.push_back(kv.first);
  } catch (const mu::Parser::exception_type& e) {
    std::string msg = key + ": cannot read expression \"" + text + "\": " + e.GetMsg();
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN || e.GetCode() == mu::ecUNEXPECTED_VAR)
      msg += " (known variables: " + known_list(vars) + ")";
    throw InputError(msg);
  }
}

const std::string& Expression::text() const { return impl_->text; }
const std::string& Expression::key() const { return impl_->key; }
const std::vector<std::string>& Expression::used_variables() const { return impl_->used; }

double Expression::eval() const {
  try {
    return impl_->parser.Eval();
  } catch (const mu::Parser::exception_type& e) {
    throw InputError(impl_->key + ": cannot evaluate expression \"" + impl_->text + "\": " + e.GetMsg());
  }
}

}  // namespace kdem
