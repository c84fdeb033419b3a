#pragma once
// Typed access to a parsed scene file, shared by every section reader (io/scene_reader.cpp,
// io/scene_walls.cpp, io/scene_cell.cpp, io/scene_membrane.hpp, and the templates
// io/scene_bonds.hpp, io/scene_grading.hpp, io/scene_phase_contact.hpp).
//
// Every error is an InputError "WHERE: KEY: MESSAGE" where WHERE is "FILE:LINE:COL" of the node
// (or of its key), the file alone for a node without a position, or "--set KEY=VALUE" for a
// node that an override (apply_override) set or created. Values in messages are shown as the
// user wrote them when they sit on one line of the scene file (describe).
//
// Private to the scene reader's translation units (it includes toml++: list every .cpp that
// includes it in KDEM_TOML_SOURCES, io/CMakeLists.txt).
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

#include "io/toml.hpp"  // toml++ with the fuzzer-found workarounds

#include "contact/material.hpp"
#include "core/vec3.hpp"

namespace kdem {

// A table of the scene and its dotted key ("" = the root table; "wall[0]", "phase[1].grow").
struct TomlSection {
  const toml::table* tbl = nullptr;
  std::string path;
};

class TomlAccess {
 public:
  // `file` names the scene in messages; `text` is the scene's text (describe quotes from it).
  TomlAccess(std::string file, const std::string& text);

  const std::string& file() const { return file_; }

  // ---- locations and errors ---------------------------------------------------------------
  // Where n is ("FILE:LINE:COL", FILE, or "--set KEY=VALUE"); src, when given, is the position
  // used for a node that no override set (e.g. a key's own position).
  std::string where(const toml::node* n, const toml::source_region* src = nullptr) const;
  // The value as written in the scene file when it sits on one line there (at most 60
  // characters), else a short rendering: numbers in their shortest exact form, strings quoted.
  std::string describe(const toml::node& n) const;
  [[noreturn]] void fail(const toml::node* n, const std::string& key, const std::string& msg,
                         const toml::source_region* src = nullptr) const;
  // A key missing from s, reported at the table's header (the file itself for the root).
  [[noreturn]] void fail_missing(const TomlSection& s, const std::string& key, const std::string& what) const;

  // ---- --set overrides ----------------------------------------------------------------------
  // Applies "KEY=VALUE" to root (dotted keys, [N] or .N indices; VALUE parsed as TOML, else a
  // string) and marks every node it sets or creates as coming from "--set KEY=VALUE".
  void apply_override(toml::table& root, const std::string& text);
  // true for a node that an override set or created.
  bool from_override(const toml::node* n) const { return origin_.count(n) != 0; }

  // ---- structure ------------------------------------------------------------------------------
  const toml::node* get(const TomlSection& s, const char* key) const { return s.tbl->get(key); }
  // Fails on the first key of s not in allowed ("unknown section" for the root), at that key.
  void check_keys(const TomlSection& s, std::initializer_list<const char*> allowed) const;
  // parent.key as a table ({nullptr, ""} when absent and not required).
  TomlSection table(const TomlSection& parent, const char* key, bool required) const;

  // ---- typed values (key: the dotted key named in the message) -------------------------------
  double number(const toml::node& n, const std::string& key) const;        // finite
  double positive(const toml::node& n, const std::string& key) const;      // > 0
  double non_negative(const toml::node& n, const std::string& key) const;  // >= 0
  // An integer, or a float with an integral value below 9e15 (steps = 2e4).
  long long integer(const toml::node& n, const std::string& key) const;
  bool boolean(const toml::node& n, const std::string& key) const;
  std::string string(const toml::node& n, const std::string& key) const;
  // An array; `what` completes "expected WHAT, got ..." otherwise.
  const toml::array& array(const toml::node& n, const std::string& key, const std::string& what) const;
  Vec3 vec3(const toml::node& n, const std::string& key) const;  // [x, y, z], finite
  std::string choice(const toml::node& n, const std::string& key, std::initializer_list<const char*> options) const;
  // An expression: a string with a non-blank character, or a number, returned in its shortest
  // exact form and stored in *constant when constant is given.
  std::string expression(const toml::node& n, const std::string& key, double* constant = nullptr) const;
  // The index of the material named by the string n.
  int material(const toml::node& n, const std::string& key, const std::vector<Material>& materials) const;

 private:
  void mark_origin(const toml::node* n, const std::string& origin);

  std::string file_;
  std::vector<std::string> lines_;
  std::map<const toml::node*, std::string> origin_;
};

}  // namespace kdem
