#pragma once
// The names that expression variables, walls and user thermo columns may take: letters, digits
// and '_', not empty and not starting with a digit (what muparser takes as a variable name).
#include <cctype>
#include <string>

namespace kdem {

inline bool is_expression_name(const std::string& n) {
  if (n.empty() || std::isdigit(static_cast<unsigned char>(n[0]))) return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

}  // namespace kdem
