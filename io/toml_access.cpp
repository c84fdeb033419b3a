#include "io/toml_access.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

std::string join_key(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::string list_names(std::initializer_list<const char*> names) {
  std::string s;
  for (const char* n : names) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// A short rendering of a value for "got ..." in messages: numbers in their shortest exact
// form, strings in double quotes, on one line.
std::string render(const toml::node& n) {
  if (n.is_table()) return "a table";
  if (auto* i = n.as_integer()) return std::to_string(i->get());
  if (auto* f = n.as_floating_point()) return format_double(f->get());
  if (auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto* s = n.as_string()) return "\"" + s->get() + "\"";
  if (auto* a = n.as_array()) {
    std::string r = "[";
    for (std::size_t k = 0; k < a->size(); ++k) {
      r += (k ? ", " : "") + render(*a->get(k));
      if (r.size() > 60) return r.substr(0, 57) + "...";
    }
    return r + "]";
  }
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  std::string r = os.str();
  std::replace(r.begin(), r.end(), '\n', ' ');
  return r.size() > 60 ? r.substr(0, 57) + "..." : r;
}

}  // namespace

TomlAccess::TomlAccess(std::string file, const std::string& text) : file_(std::move(file)) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines_.push_back(l);
}

// ---- locations and errors -------------------------------------------------------------------

std::string TomlAccess::where(const toml::node* n, const toml::source_region* src) const {
  if (n) {
    auto it = origin_.find(n);
    if (it != origin_.end()) return it->second;
  }
  static const toml::source_region no_source{};
  const toml::source_region& r = src ? *src : (n ? n->source() : no_source);
  // A value parsed from an override carries "--set KEY=VALUE" as its source path.
  if (r.path && r.path->rfind("--set ", 0) == 0) return *r.path;
  if (r.begin.line > 0) return file_ + ":" + std::to_string(r.begin.line) + ":" + std::to_string(r.begin.column);
  return file_;
}

std::string TomlAccess::describe(const toml::node& n) const {
  if (n.is_table()) return "a table";
  const auto& src = n.source();
  if (!origin_.count(&n) && src.path && *src.path == file_ && src.begin.line > 0 && src.begin.line == src.end.line &&
      src.begin.line <= lines_.size()) {
    const std::string& l = lines_[src.begin.line - 1];
    const std::size_t a = src.begin.column - 1, b = src.end.column - 1;
    if (a < b && b <= l.size()) {
      std::string t = l.substr(a, b - a);
      if (t.size() > 60) t = t.substr(0, 57) + "...";
      return t;
    }
  }
  return render(n);
}

void TomlAccess::fail(const toml::node* n, const std::string& key, const std::string& msg,
                      const toml::source_region* src) const {
  throw InputError(where(n, src) + ": " + key + ": " + msg);
}

void TomlAccess::fail_missing(const TomlSection& s, const std::string& key, const std::string& what) const {
  const toml::node* at = s.path.empty() ? nullptr : s.tbl;
  throw InputError(where(at) + ": " + join_key(s.path, key) + ": " + what);
}

// ---- --set overrides --------------------------------------------------------------------------

void TomlAccess::mark_origin(const toml::node* n, const std::string& origin) {
  origin_[n] = origin;
  if (auto* t = n->as_table())
    for (auto&& kv : *t) mark_origin(&kv.second, origin);
  if (auto* a = n->as_array())
    for (auto& e : *a) mark_origin(&e, origin);
}

void TomlAccess::apply_override(toml::table& root, const std::string& text) {
  const std::string origin = "--set " + text;
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(origin + ": expected key=value with a dotted key, e.g. --set run.steps=100");
  const std::string key = trim(text.substr(0, eq));
  const std::string value = trim(text.substr(eq + 1));
  // Segments: names, [N] indices, or all-digit names (material.0.density).
  struct Seg {
    std::string name;
    long index = -1;
  };
  std::vector<Seg> segs;
  // An index of all digits; one too large for a long is out of range of any array.
  auto index_of = [](const std::string& digits) {
    return digits.size() > 18 ? std::numeric_limits<long>::max() : std::stol(digits);
  };
  {
    std::string cur;
    auto flush = [&](bool required) {
      if (cur.empty()) {
        if (required) throw InputError(origin + ": malformed key '" + key + "'");
        return;
      }
      const bool digits = std::all_of(cur.begin(), cur.end(), [](char c) { return c >= '0' && c <= '9'; });
      segs.push_back(digits ? Seg{cur, index_of(cur)} : Seg{cur, -1});
      cur.clear();
    };
    for (std::size_t i = 0; i < key.size(); ++i) {
      const char c = key[i];
      if (c == '.') {
        flush(segs.empty() || key[i - 1] != ']');
      } else if (c == '[') {
        flush(true);
        const auto close = key.find(']', i);
        if (close == std::string::npos) throw InputError(origin + ": malformed key '" + key + "'");
        const std::string idx = key.substr(i + 1, close - i - 1);
        if (idx.empty() || !std::all_of(idx.begin(), idx.end(), [](char d) { return d >= '0' && d <= '9'; }))
          throw InputError(origin + ": malformed index in key '" + key + "'");
        segs.push_back(Seg{idx, index_of(idx)});
        i = close;
      } else {
        cur += c;
      }
    }
    flush(key.back() != ']');
  }
  if (segs.empty()) throw InputError(origin + ": empty key");
  // The value, parsed as TOML; a bare word that is not TOML is a string (--set output.dir=run1).
  // The source path of the parsed value is the override itself ("--set KEY=VALUE"): where()
  // names the override for it even where a node escapes mark_origin.
  toml::table holder;
  try {
    const std::string doc = "v = " + value;
    holder = toml::parse(std::string_view(doc), std::string_view(origin));
  } catch (const toml::parse_error&) {
    std::string quoted = "v = \"";
    for (char c : value) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    quoted += "\"";
    try {
      holder = toml::parse(std::string_view(quoted), std::string_view(origin));
    } catch (const toml::parse_error&) {
      holder = toml::table{};
      holder.insert_or_assign("v", value);
    }
  }
  toml::node* newval = holder.get("v");
  if (!newval) {  // "v = 1 \n w = 2" style injections
    holder = toml::table{};
    holder.insert_or_assign("v", value);
    newval = holder.get("v");
  }
  if (holder.size() != 1) throw InputError(origin + ": the value must be a single TOML value");

  toml::node* cur = &root;
  std::string path;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const Seg& s = segs[k];
    const bool last = k + 1 == segs.size();
    path = s.index >= 0 ? path + "[" + s.name + "]" : join_key(path, s.name);
    if (s.index >= 0 && cur->is_array()) {
      toml::array& arr = *cur->as_array();
      if (static_cast<std::size_t>(s.index) >= arr.size())
        throw InputError(origin + ": " + path + ": index out of range (the array has " + std::to_string(arr.size()) +
                         " elements)");
      if (last) {
        newval->visit([&](auto&& v) { arr.replace(arr.cbegin() + s.index, std::move(v)); });
        mark_origin(arr.get(static_cast<std::size_t>(s.index)), origin);
        return;
      }
      cur = arr.get(static_cast<std::size_t>(s.index));
      continue;
    }
    toml::table* tbl = cur->as_table();
    if (!tbl) throw InputError(origin + ": " + path + ": cannot set a key inside " + describe(*cur));
    if (last) {
      newval->visit([&](auto&& v) { tbl->insert_or_assign(s.name, std::move(v)); });
      mark_origin(tbl->get(s.name), origin);
      return;
    }
    toml::node* child = tbl->get(s.name);
    if (!child) {
      tbl->insert_or_assign(s.name, toml::table{});
      child = tbl->get(s.name);
      mark_origin(child, origin);
    }
    cur = child;
  }
}

// ---- structure ----------------------------------------------------------------------------------

void TomlAccess::check_keys(const TomlSection& s, std::initializer_list<const char*> allowed) const {
  for (auto&& kv : *s.tbl) {
    const std::string k(kv.first.str());
    if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; }) != allowed.end()) continue;
    const std::string dotted = join_key(s.path, k);
    if (s.path.empty())
      fail(&kv.second, dotted, "unknown section; allowed: " + list_names(allowed), &kv.first.source());
    fail(&kv.second, dotted, "unknown key; allowed: " + list_names(allowed), &kv.first.source());
  }
}

TomlSection TomlAccess::table(const TomlSection& parent, const char* key, bool required) const {
  const toml::node* n = get(parent, key);
  const std::string dotted = join_key(parent.path, key);
  if (!n) {
    if (required) fail_missing(parent, key, parent.path.empty() ? "required section missing" : "required key missing");
    return {};
  }
  if (!n->is_table()) fail(n, dotted, "expected a table ([" + dotted + "] or { ... }), got " + describe(*n));
  return {n->as_table(), dotted};
}

// ---- typed values -------------------------------------------------------------------------------

double TomlAccess::number(const toml::node& n, const std::string& key) const {
  if (auto* i = n.as_integer()) return static_cast<double>(i->get());
  if (auto* f = n.as_floating_point()) {
    if (!std::isfinite(f->get())) fail(&n, key, "expected a finite number, got " + describe(n));
    return f->get();
  }
  fail(&n, key, "expected a number, got " + describe(n));
}

double TomlAccess::positive(const toml::node& n, const std::string& key) const {
  const double v = number(n, key);
  if (!(v > 0)) fail(&n, key, "expected a positive number, got " + describe(n));
  return v;
}

double TomlAccess::non_negative(const toml::node& n, const std::string& key) const {
  const double v = number(n, key);
  if (!(v >= 0)) fail(&n, key, "expected a number >= 0, got " + describe(n));
  return v;
}

long long TomlAccess::integer(const toml::node& n, const std::string& key) const {
  if (auto* i = n.as_integer()) return i->get();
  if (auto* f = n.as_floating_point()) {
    const double v = f->get();
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9.0e15) return static_cast<long long>(v);
  }
  fail(&n, key, "expected an integer, got " + describe(n));
}

bool TomlAccess::boolean(const toml::node& n, const std::string& key) const {
  if (auto* b = n.as_boolean()) return b->get();
  fail(&n, key, "expected true or false, got " + describe(n));
}

std::string TomlAccess::string(const toml::node& n, const std::string& key) const {
  if (auto* s = n.as_string()) return s->get();
  fail(&n, key, "expected a string, got " + describe(n));
}

const toml::array& TomlAccess::array(const toml::node& n, const std::string& key, const std::string& what) const {
  if (auto* a = n.as_array()) return *a;
  fail(&n, key, "expected " + what + ", got " + describe(n));
}

Vec3 TomlAccess::vec3(const toml::node& n, const std::string& key) const {
  const auto* a = n.as_array();
  if (!a || a->size() != 3) fail(&n, key, "expected an array of 3 numbers, got " + describe(n));
  Vec3 v;
  v.x = number(*a->get(0), key + "[0]");
  v.y = number(*a->get(1), key + "[1]");
  v.z = number(*a->get(2), key + "[2]");
  return v;
}

std::string TomlAccess::choice(const toml::node& n, const std::string& key,
                               std::initializer_list<const char*> options) const {
  const std::string v = string(n, key);
  for (const char* o : options)
    if (v == o) return v;
  fail(&n, key, "expected one of " + list_names(options) + ", got \"" + v + "\"");
}

std::string TomlAccess::expression(const toml::node& n, const std::string& key, double* constant) const {
  if (auto* s = n.as_string()) {
    if (s->get().find_first_not_of(" \t") == std::string::npos) fail(&n, key, "empty expression");
    return s->get();
  }
  const double v = number(n, key);
  if (constant) *constant = v;
  return format_double(v);
}

int TomlAccess::material(const toml::node& n, const std::string& key, const std::vector<Material>& materials) const {
  const std::string name = string(n, key);
  for (std::size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return static_cast<int>(i);
  std::string names;
  for (const auto& m : materials) names += (names.empty() ? "\"" : ", \"") + m.name + "\"";
  fail(&n, key, "no material named \"" + name + "\" (defined: " + names + ")");
}

}  // namespace kdem
