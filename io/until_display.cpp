#include "io/until_display.hpp"

#include <cmath>
#include <cstdio>

#include "boundary/expression.hpp"
#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

struct UntilDisplay::Part {
  std::string label;  // the left-hand side as written (trimmed)
  Expression lhs, rhs;
};

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Removes parentheses that enclose the whole text: "((a < b))" -> "a < b".
std::string strip_parens(std::string s) {
  while (s.size() >= 2 && s.front() == '(' && s.back() == ')') {
    int depth = 0;
    bool encloses = true;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '(') ++depth;
      if (s[i] == ')' && --depth == 0 && i + 1 < s.size()) {
        encloses = false;
        break;
      }
    }
    if (!encloses) break;
    s = trim(s.substr(1, s.size() - 2));
  }
  return s;
}

// Splits at top-level (depth 0) occurrences of && and ||; a top-level '?' or ':' (a ternary)
// makes the text unsplittable (returns nothing).
std::vector<std::string> split_logical(const std::string& s) {
  std::vector<std::string> out;
  int depth = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '(')
      ++depth;
    else if (c == ')')
      --depth;
    else if (depth == 0 && (c == '?' || c == ':'))
      return {};
    else if (depth == 0 && i + 1 < s.size() && ((c == '&' && s[i + 1] == '&') || (c == '|' && s[i + 1] == '|'))) {
      out.push_back(s.substr(start, i - start));
      start = i + 2;
      ++i;
    }
  }
  out.push_back(s.substr(start));
  return out;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> UntilDisplay::split_comparisons(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const std::string& raw : split_logical(strip_parens(trim(text)))) {
    const std::string part = strip_parens(trim(raw));
    int depth = 0;
    std::size_t at = std::string::npos, len = 0;
    int found = 0;
    for (std::size_t i = 0; i < part.size(); ++i) {
      const char c = part[i];
      if (c == '(')
        ++depth;
      else if (c == ')')
        --depth;
      if (depth != 0) continue;
      const char n = i + 1 < part.size() ? part[i + 1] : '\0';
      std::size_t l = 0;
      if ((c == '<' || c == '>' || c == '=' || c == '!') && n == '=')
        l = 2;
      else if (c == '<' || c == '>')
        l = 1;
      if (l == 0) continue;
      ++found;
      at = i;
      len = l;
      i += l - 1;
    }
    if (found != 1) return {};
    const std::string lhs = trim(part.substr(0, at)), rhs = trim(part.substr(at + len));
    if (lhs.empty() || rhs.empty()) return {};
    out.emplace_back(lhs, rhs);
  }
  return out;
}

UntilDisplay::UntilDisplay() = default;
UntilDisplay::~UntilDisplay() = default;
UntilDisplay::UntilDisplay(UntilDisplay&&) noexcept = default;
UntilDisplay& UntilDisplay::operator=(UntilDisplay&&) noexcept = default;

UntilDisplay::UntilDisplay(const std::string& text, const std::vector<std::string>& columns,
                           const SceneVariables& scene_vars)
    : text_(trim(text)), vars_(std::make_unique<ExpressionVariables>()) {
  if (text_.empty()) return;
  for (const auto& c : columns) vars_->define(c);
  for (const char* v : {"phase_time", "phase_step"}) vars_->define(v);
  for (const SceneVariable& v : scene_vars)
    if (!vars_->has(v.name)) vars_->define(v.name, v.value);  // a clash is the phase runner's error
  try {
    for (const auto& [lhs, rhs] : split_comparisons(text_))
      parts_.push_back({lhs, Expression(lhs, "until", *vars_), Expression(rhs, "until", *vars_)});
  } catch (const InputError&) {
    parts_.clear();  // the phase runner reports a bad expression; here only the text is shown
  }
}

std::string UntilDisplay::format(const ThermoValues& row, double phase_time, double phase_step) const {
  if (text_.empty()) return "";
  if (parts_.empty() || row.empty()) return "";
  for (const auto& kv : row)
    if (vars_->has(kv.first)) vars_->set(kv.first, kv.second);
  vars_->set("phase_time", phase_time);
  vars_->set("phase_step", phase_step);
  std::string s;
  try {
    for (const Part& p : parts_)
      s += (s.empty() ? "" : ", ") + p.label + " " + format_short(p.lhs.eval()) + " / " + format_short(p.rhs.eval());
  } catch (const InputError&) {
    return "";
  }
  return s;
}

}  // namespace kdem
