// The TOML scene reader: the root table and its main sections; the other sections are read by
// io/scene_walls.cpp, io/scene_cell.cpp and io/scene_membrane.hpp through the same TomlAccess
// (io/toml_access.hpp). toml++ is header-only and private to these sources, so the kdem
// libraries carry no link or package dependency on it.
#include "io/scene_reader.hpp"
#include "io/series.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "io/toml_access.hpp"

#include "boundary/scene_variables.hpp"
#include "core/error.hpp"
#include "io/grain_hdf5.hpp"
#include "io/grain_sources.hpp"
#include "io/input_limits.hpp"
#include "io/number_format.hpp"
#include "io/scene_bonds.hpp"
#include "io/scene_cell.hpp"
#include "io/scene_grading.hpp"
#include "io/scene_group_motion.hpp"
#include "io/scene_membrane.hpp"
#include "io/scene_walls.hpp"

namespace kdem {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

using Section = TomlSection;

// The sections of the main reader; typed access, locations and --set provenance are
// TomlAccess's (io/toml_access.hpp).
class Reader : public TomlAccess {
 public:
  Reader(const std::string& file, const std::string& text) : TomlAccess(file, text) {
    dir_ = std::filesystem::path(file).parent_path();
  }

  std::string resolve(const std::string& p) const {
    std::filesystem::path fp(p);
    if (fp.is_absolute() || dir_.empty()) return fp.lexically_normal().string();
    return (dir_ / fp).lexically_normal().string();
  }

  // ---- sections ---------------------------------------------------------------------------
  void read(const toml::table& root, Scene& s);
  // Before the overrides: the names the file's [variables] defines (--set may change only those).
  void note_file_variables(const toml::table& root) {
    if (const toml::table* v = root["variables"].as_table())
      for (auto&& kv : *v) file_variables_.insert(std::string(kv.first.str()));
  }

 private:
  void read_run(const Section& sec, Scene& s);
  void read_domain(const Section& sec, Scene& s);
  void read_materials(const toml::node& n, Scene& s);
  void read_contact(const Section& sec, Scene& s);
  void read_damping(const Section& sec, Scene& s);
  void read_grains(const Section& sec, Scene& s);
  void read_generate(const toml::node& n, const std::string& key, Scene& s, int material);
  void read_groups(const toml::node& n, Scene& s);
  void read_output(const Section& sec, Scene& s);
  void read_sample(const Section& sec, Scene& s);
  void read_variables(const Section& sec, Scene& s);
  void read_user_columns(const toml::node& n, Scene& s);

  std::filesystem::path dir_;
  bool thermo_every_given_ = false;
  std::set<std::string> file_variables_;
};

// ---------------------------------------------------------------------------------------------

void Reader::read(const toml::table& root, Scene& s) {
  const Section top{&root, ""};
  check_keys(top, {"run", "domain", "material", "contact", "damping", "bond", "grains", "group", "output", "wall",
                   "phase", "membrane", "sample", "periodic_cell", "variables"});
  if (const Section v = table(top, "variables", false); v.tbl) read_variables(v, s);
  read_run(table(top, "run", true), s);
  read_domain(table(top, "domain", true), s);
  read_periodic_cell(*this, root, s);  // [periodic_cell] (io/scene_cell.cpp)
  const toml::node* mats = root.get("material");
  if (!mats) fail_missing(top, "material", "required section missing: add at least one [[material]]");
  read_materials(*mats, s);
  read_contact(table(top, "contact", true), s);
  if (const Section d = table(top, "damping", false); d.tbl) read_damping(d, s);
  if (const Section b = table(top, "bond", false); b.tbl) read_bond_section(*this, b, s);
  read_grains(table(top, "grains", true), s);
  if (const toml::node* g = root.get("group")) read_groups(*g, s);
  read_walls_and_phases(*this, root, s);  // [[wall]], [[phase]]
  read_membrane(*this, root, s);          // [membrane] (io/scene_membrane.hpp)
  s.output.dir = resolve("out");
  if (const Section o = table(top, "output", false); o.tbl) read_output(o, s);
  if (const Section m = table(top, "sample", false); m.tbl) read_sample(m, s);
}

// [variables]: NAME = number | "expression of other variables" (boundary/scene_variables.hpp).
void Reader::read_variables(const Section& sec, Scene& s) {
  std::vector<SceneVariableInput> in;
  for (auto&& kv : *sec.tbl) {
    const std::string name(kv.first.str());
    const std::string key = "variables." + name;
    const toml::node& n = kv.second;
    if (from_override(&n) && !file_variables_.count(name)) {
      std::string known;
      for (const auto& f : file_variables_) known += (known.empty() ? "" : ", ") + f;
      fail(&n, key,
           "the scene defines no variable \"" + name +
               "\" (its [variables]: " + (known.empty() ? std::string("none") : known) + ")");
    }
    SceneVariableInput v;
    v.name = name;
    v.where = where(&n);
    if (const auto* str = n.as_string()) {
      v.is_expression = true;
      v.text = trim(str->get());
      if (v.text.empty()) fail(&n, key, "expected a number or an expression, got an empty string");
    } else if (n.is_integer() || n.is_floating_point()) {
      v.value = number(n, key);
    } else {
      fail(&n, key, "expected a number or an expression string, got " + describe(n));
    }
    in.push_back(std::move(v));
  }
  s.variables = resolve_scene_variables(in);
}

void Reader::read_sample(const Section& sec, Scene& s) {
  check_keys(sec, {"axial_axis"});
  if (const toml::node* n = get(sec, "axial_axis")) {
    const std::string a = string(*n, "sample.axial_axis");
    if (a != "x" && a != "y" && a != "z")
      fail(n, "sample.axial_axis", "expected \"x\", \"y\" or \"z\", got \"" + a + "\"");
    s.sample_axial_axis = a[0] - 'x';
  }
}

void Reader::read_run(const Section& sec, Scene& s) {
  check_keys(sec, {"dt", "steps", "thermo_every", "seed", "skin", "dt_safety", "force_dt", "overlap_limit",
                   "overlap_check_every", "energy_audit"});
  RunSettings& r = s.run;
  const std::string p = sec.path;
  if (const toml::node* n = get(sec, "dt")) {
    s.locations["run.dt"] = where(n);
    if (n->is_string()) {
      if (string(*n, p + ".dt") != "auto")
        fail(n, p + ".dt", "expected a positive number or \"auto\", got " + describe(*n));
      s.dt_auto = true;
    } else {
      const double v = number(*n, p + ".dt");
      if (!(v > 0)) fail(n, p + ".dt", "expected a positive number or \"auto\", got " + describe(*n));
      r.dt = v;
      s.dt_auto = false;
    }
  } else {
    s.dt_auto = true;
  }
  const toml::node* st = get(sec, "steps");
  if (!st) fail_missing(sec, "steps", "required key missing (number of time steps)");
  const long long steps = integer(*st, p + ".steps");
  if (steps < 0) fail(st, p + ".steps", "expected an integer >= 0, got " + describe(*st));
  r.steps = static_cast<long>(steps);
  if (const toml::node* n = get(sec, "thermo_every")) {
    const long long t = integer(*n, p + ".thermo_every");
    if (t <= 0) fail(n, p + ".thermo_every", "expected a positive integer, got " + describe(*n));
    r.thermo_every = static_cast<int>(std::min<long long>(t, 2000000000LL));
    thermo_every_given_ = true;
  } else {
    r.thermo_every = static_cast<int>(std::max<long>(1, std::min<long>(r.steps / 100, 2000000000L)));
  }
  if (const toml::node* n = get(sec, "seed")) {
    const long long v = integer(*n, p + ".seed");
    if (v < 0) fail(n, p + ".seed", "expected an integer >= 0, got " + describe(*n));
    s.seed = static_cast<std::uint64_t>(v);
  }
  if (const toml::node* n = get(sec, "skin")) r.skin = positive(*n, p + ".skin");
  if (const toml::node* n = get(sec, "dt_safety")) {
    const double v = number(*n, p + ".dt_safety");
    if (!(v > 0 && v <= 1)) fail(n, p + ".dt_safety", "expected a number in (0, 1], got " + describe(*n));
    s.dt_safety = v;
  }
  if (const toml::node* n = get(sec, "force_dt")) s.locations["run.force_dt"] = where(n);
  if (const toml::node* n = get(sec, "force_dt")) s.force_dt = boolean(*n, p + ".force_dt");
  if (const toml::node* n = get(sec, "overlap_limit")) {
    const double v = number(*n, p + ".overlap_limit");
    if (!(v >= 0)) fail(n, p + ".overlap_limit", "expected a number >= 0 (0 = off), got " + describe(*n));
    r.overlap_limit = v;
  }
  if (const toml::node* n = get(sec, "overlap_check_every")) {
    const long long v = integer(*n, p + ".overlap_check_every");
    if (v < 0)
      fail(n, p + ".overlap_check_every", "expected an integer >= 0 (0 = thermo rows only), got " + describe(*n));
    r.overlap_check_every = static_cast<int>(std::min<long long>(v, 2000000000LL));
  }
  if (const toml::node* n = get(sec, "energy_audit")) {
    r.energy_audit = boolean(*n, p + ".energy_audit");
    s.locations["run.energy_audit"] = where(n);
  }
}

void Reader::read_domain(const Section& sec, Scene& s) {
  check_keys(sec, {"box", "periodic", "gravity", "grid"});
  DomainSettings& d = s.domain;
  const toml::node* b = get(sec, "box");
  if (!b) fail_missing(sec, "box", "required key missing: box = [[x0, x1], [y0, y1], [z0, z1]]");
  const toml::array* a = b->as_array();
  if (!a || a->size() != 3) fail(b, "domain.box", "expected [[x0, x1], [y0, y1], [z0, z1]], got " + describe(*b));
  for (int k = 0; k < 3; ++k) {
    const std::string key = "domain.box[" + std::to_string(k) + "]";
    const toml::array* r = a->get(static_cast<std::size_t>(k))->as_array();
    if (!r || r->size() != 2)
      fail(a->get(static_cast<std::size_t>(k)), key,
           "expected [lo, hi], got " + describe(*a->get(static_cast<std::size_t>(k))));
    d.lo[k] = number(*r->get(0), key + "[0]");
    d.hi[k] = number(*r->get(1), key + "[1]");
    if (!(d.hi[k] > d.lo[k])) fail(r, key, "the upper bound must be above the lower bound, got " + describe(*r));
    // Bins, sub-domains and the solid fraction divide the box: its lengths and volume must be
    // finite numbers.
    if (!std::isfinite(d.hi[k] - d.lo[k]) || std::fabs(d.lo[k]) > 1e100 || std::fabs(d.hi[k]) > 1e100)
      fail(r, key, "the box bounds must lie within +-1e100 m, got " + describe(*r));
  }
  if (const toml::node* n = get(sec, "periodic")) {
    if (n->is_boolean()) {
      const bool v = boolean(*n, "domain.periodic");
      d.periodic = {v, v, v};
    } else {
      const toml::array* pa = n->as_array();
      if (!pa || pa->size() != 3)
        fail(n, "domain.periodic", "expected [bool, bool, bool] (x, y, z), got " + describe(*n));
      for (int k = 0; k < 3; ++k)
        d.periodic[k] = boolean(*pa->get(static_cast<std::size_t>(k)), "domain.periodic[" + std::to_string(k) + "]");
    }
  }
  if (const toml::node* n = get(sec, "gravity")) d.gravity = vec3(*n, "domain.gravity");
  if (const toml::node* n = get(sec, "grid")) {
    // MPI ranks per axis (0 = chosen); checked against the rank count when the run starts.
    const toml::array* ga = n->as_array();
    if (!ga || ga->size() != 3)
      fail(n, "domain.grid", "expected [nx, ny, nz] (ranks per axis, 0 = automatic), got " + describe(*n));
    for (int k = 0; k < 3; ++k) {
      const std::string key = "domain.grid[" + std::to_string(k) + "]";
      const long long v = integer(*ga->get(static_cast<std::size_t>(k)), key);
      if (v < 0 || v > 1000000)
        fail(ga->get(static_cast<std::size_t>(k)), key,
             "expected an integer >= 0, got " + describe(*ga->get(static_cast<std::size_t>(k))));
      d.grid[k] = static_cast<int>(v);
    }
  }
}

void Reader::read_materials(const toml::node& n, Scene& s) {
  const toml::array* arr = n.as_array();
  if (!arr || !arr->is_array_of_tables() || arr->empty())
    fail(&n, "material", "expected an array of tables: write each material as a [[material]] section");
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const Section sec{arr->get(i)->as_table(), "material[" + std::to_string(i) + "]"};
    check_keys(sec, {"name", "density", "shear_modulus", "youngs_modulus", "poisson_ratio", "friction", "restitution",
                     "rolling_friction", "rolling_damping", "twisting_friction", "twisting_damping"});
    Material m;
    const std::string p = sec.path;
    const toml::node* name = get(sec, "name");
    if (!name) fail_missing(sec, "name", "required key missing");
    m.name = string(*name, p + ".name");
    if (m.name.empty()) fail(name, p + ".name", "must not be empty");
    for (const auto& other : s.materials)
      if (other.name == m.name) fail(name, p + ".name", "material \"" + m.name + "\" is defined twice");
    const toml::node* dens = get(sec, "density");
    if (!dens) fail_missing(sec, "density", "required key missing (kg/m^3)");
    m.density = positive(*dens, p + ".density");
    const toml::node* G = get(sec, "shear_modulus");
    const toml::node* E = get(sec, "youngs_modulus");
    const toml::node* nu = get(sec, "poisson_ratio");
    if (G && E) fail(E, p + ".youngs_modulus", "give shear_modulus or youngs_modulus, not both");
    if (nu) {
      m.poisson_ratio = number(*nu, p + ".poisson_ratio");
      if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5))
        fail(nu, p + ".poisson_ratio", "expected a number in (-1, 0.5), got " + describe(*nu));
    }
    if (G || E) {
      if (!nu)
        fail_missing(sec, "poisson_ratio", "required with " + std::string(G ? "shear_modulus" : "youngs_modulus"));
      if (G) {
        m.shear_modulus = positive(*G, p + ".shear_modulus");
        m.youngs_modulus = 2 * m.shear_modulus * (1 + m.poisson_ratio);
      } else {
        m.youngs_modulus = positive(*E, p + ".youngs_modulus");
        m.shear_modulus = m.youngs_modulus / (2 * (1 + m.poisson_ratio));
      }
    }
    const toml::node* mu = get(sec, "friction");
    if (!mu) fail_missing(sec, "friction", "required key missing (Coulomb coefficient, >= 0)");
    m.friction = non_negative(*mu, p + ".friction");
    if (const toml::node* e = get(sec, "restitution")) {
      m.restitution = number(*e, p + ".restitution");
      if (!(m.restitution > 0 && m.restitution <= 1))
        fail(e, p + ".restitution", "expected a number in (0, 1], got " + describe(*e));
    }
    if (const toml::node* e = get(sec, "rolling_friction"))
      m.rolling_friction = non_negative(*e, p + ".rolling_friction");
    if (const toml::node* e = get(sec, "twisting_friction"))
      m.twisting_friction = non_negative(*e, p + ".twisting_friction");
    for (const char* k : {"rolling_damping", "twisting_damping"})
      if (const toml::node* e = get(sec, k)) {
        const double v = number(*e, p + "." + k);
        if (!(v >= 0 && v <= 1)) fail(e, p + "." + k, "expected a number in [0, 1], got " + describe(*e));
        (k[0] == 'r' ? m.rolling_damping : m.twisting_damping) = v;
      }
    s.materials.push_back(m);
  }
}

void Reader::read_contact(const Section& sec, Scene& s) {
  check_keys(sec, {"law", "kn", "kt", "gamma_n", "gamma_t", "friction", "tangential_limit", "rolling_stiffness_factor",
                   "twisting_stiffness_factor"});
  ContactSettings& c = s.contact;
  const toml::node* law = get(sec, "law");
  if (!law) fail_missing(sec, "law", "required key missing: hooke, hertz or hertz-mindlin");
  const std::string l = choice(*law, "contact.law", {"hooke", "hooke-no-history", "hertz", "hertz-mindlin"});
  c.law = l == "hooke"              ? ContactLawKind::hooke
          : l == "hooke-no-history" ? ContactLawKind::hooke_no_history
          : l == "hertz"            ? ContactLawKind::hertz
                                    : ContactLawKind::hertz_mindlin;
  s.locations["contact.law"] = where(law);
  const bool spring = c.law != ContactLawKind::hertz_mindlin;
  for (const char* k : {"kn", "kt", "gamma_n", "gamma_t"}) {
    const toml::node* n = get(sec, k);
    const std::string key = std::string("contact.") + k;
    if (!spring) {
      if (n)
        fail(n, key,
             "not used by law \"hertz-mindlin\" (its stiffness comes from the materials' elastic "
             "constants; damping is the [damping] section)");
      continue;
    }
    const bool stiffness = k[0] == 'k';
    if (!n) {
      if (stiffness)
        fail_missing(sec, k,
                     std::string("required key missing for law \"") + l + "\" (" +
                         (k[1] == 'n' ? "normal" : "tangential") + " spring constant, N/m)");
      continue;
    }
    const double v = std::string(k) == "kn" ? positive(*n, key) : non_negative(*n, key);
    if (std::string(k) == "kn") c.kn = v;
    if (std::string(k) == "kt") c.kt = v;
    if (std::string(k) == "gamma_n") c.gamma_n = v;
    if (std::string(k) == "gamma_t") c.gamma_t = v;
  }
  if (const toml::node* n = get(sec, "tangential_limit"))
    c.tangential_limit = choice(*n, "contact.tangential_limit", {"passive", "lammps"}) == "lammps"
                             ? TangentialLimit::lammps
                             : TangentialLimit::passive;
  if (const toml::node* n = get(sec, "rolling_stiffness_factor"))
    c.rolling_stiffness_factor = positive(*n, "contact.rolling_stiffness_factor");
  if (const toml::node* n = get(sec, "twisting_stiffness_factor"))
    c.twisting_stiffness_factor = positive(*n, "contact.twisting_stiffness_factor");
  if (c.law == ContactLawKind::hertz_mindlin) {
    for (std::size_t i = 0; i < s.materials.size(); ++i)
      if (!(s.materials[i].shear_modulus > 0))
        throw InputError(where(law) + ": contact.law: law \"hertz-mindlin\" needs material[" + std::to_string(i) +
                         "] (\"" + s.materials[i].name +
                         "\") to give shear_modulus or youngs_modulus, and poisson_ratio");
  }
  if (const toml::node* f = get(sec, "friction")) {
    const toml::array* arr = f->as_array();
    if (!arr || !arr->is_array_of_tables())
      fail(f, "contact.friction",
           "expected an array of tables: [[contact.friction]] materials = [\"a\", \"b\"], value = 0.3");
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const Section fs{arr->get(i)->as_table(), "contact.friction[" + std::to_string(i) + "]"};
      check_keys(fs, {"materials", "value"});
      const toml::node* mats = get(fs, "materials");
      if (!mats) fail_missing(fs, "materials", "required key missing: materials = [\"a\", \"b\"]");
      const toml::array* ma = mats->as_array();
      if (!ma || ma->size() != 2)
        fail(mats, fs.path + ".materials", "expected two material names, got " + describe(*mats));
      const toml::node* v = get(fs, "value");
      if (!v) fail_missing(fs, "value", "required key missing (friction coefficient)");
      FrictionOverride o;
      o.material_a = material(*ma->get(0), fs.path + ".materials[0]", s.materials);
      o.material_b = material(*ma->get(1), fs.path + ".materials[1]", s.materials);
      o.friction = non_negative(*v, fs.path + ".value");
      for (const auto& prev : c.friction_overrides)
        if ((prev.material_a == o.material_a && prev.material_b == o.material_b) ||
            (prev.material_a == o.material_b && prev.material_b == o.material_a))
          fail(mats, fs.path + ".materials", "this pair of materials already has a friction override");
      c.friction_overrides.push_back(o);
    }
  }
}

void Reader::read_damping(const Section& sec, Scene& s) {
  check_keys(sec, {"viscous", "viscous_rotational", "local"});
  s.locations["damping"] = where(sec.tbl);
  DampingSettings d;
  if (const toml::node* n = get(sec, "viscous")) d.viscous = non_negative(*n, "damping.viscous");
  if (const toml::node* n = get(sec, "viscous_rotational"))
    d.viscous_rotational = non_negative(*n, "damping.viscous_rotational");
  if (const toml::node* n = get(sec, "local")) {
    d.local = number(*n, "damping.local");
    if (!(d.local >= 0 && d.local < 1)) fail(n, "damping.local", "expected a number in [0, 1), got " + describe(*n));
  }
  s.damping = d;
}

void Reader::read_generate(const toml::node& n, const std::string& key, Scene& s, int material) {
  if (!n.is_table()) fail(&n, key, "expected a table: generate = { count = ..., radius = ..., method = ... }");
  const Section sec{n.as_table(), key};
  check_keys(sec, {"count", "radius", "region", "method", "lattice", "spacing", "velocity_rms", "max_attempts"});
  GenerateSpec g;
  g.seed = s.seed;
  g.material = material;
  const toml::node* c = get(sec, "count");
  if (!c) fail_missing(sec, "count", "required key missing (number of grains)");
  const long long count = integer(*c, key + ".count");
  if (count <= 0) fail(c, key + ".count", "expected a positive integer, got " + describe(*c));
  g.count = static_cast<long>(count);
  const toml::node* r = get(sec, "radius");
  if (!r) fail_missing(sec, "radius", "required key missing: a number, or { distribution = \"uniform\", min, max }");
  if (r->is_table()) {
    const Section rs{r->as_table(), key + ".radius"};
    const toml::node* dist = get(rs, "distribution");
    const std::string dname =
        dist ? choice(*dist, rs.path + ".distribution", {"uniform", "constant", "sieve", "lognormal"}) : "uniform";
    if (dname == "sieve" || dname == "lognormal") {
      read_grading(*this, rs, dname, g.radius);  // io/scene_grading.hpp
    } else if (dname == "constant") {
      check_keys(rs, {"distribution", "min", "max", "value"});
      const toml::node* v = get(rs, "value");
      if (!v) fail_missing(rs, "value", "required for distribution \"constant\"");
      if (get(rs, "min") || get(rs, "max")) fail(r, rs.path, "distribution \"constant\" takes value, not min/max");
      g.radius.kind = RadiusSpec::Kind::constant;
      g.radius.min = g.radius.max = positive(*v, rs.path + ".value");
    } else {
      check_keys(rs, {"distribution", "min", "max", "value"});
      const toml::node* mn = get(rs, "min");
      const toml::node* mx = get(rs, "max");
      if (!mn) fail_missing(rs, "min", "required for distribution \"uniform\"");
      if (!mx) fail_missing(rs, "max", "required for distribution \"uniform\"");
      if (get(rs, "value")) fail(get(rs, "value"), rs.path + ".value", "distribution \"uniform\" takes min and max");
      g.radius.kind = RadiusSpec::Kind::uniform;
      g.radius.min = positive(*mn, rs.path + ".min");
      g.radius.max = positive(*mx, rs.path + ".max");
      if (g.radius.max < g.radius.min)
        fail(mx, rs.path + ".max", "must be >= min (" + format_double(g.radius.min) + "), got " + describe(*mx));
    }
  } else {
    g.radius.kind = RadiusSpec::Kind::constant;
    g.radius.min = g.radius.max = positive(*r, key + ".radius");
  }
  g.lo = s.domain.lo;
  g.hi = s.domain.hi;
  if (const toml::node* rg = get(sec, "region")) {
    if (rg->is_string()) {
      choice(*rg, key + ".region", {"box"});
    } else {
      const toml::array* a = rg->as_array();
      if (!a || a->size() != 3)
        fail(rg, key + ".region", "expected \"box\" or [[x0, x1], [y0, y1], [z0, z1]], got " + describe(*rg));
      for (int k = 0; k < 3; ++k) {
        const std::string rk = key + ".region[" + std::to_string(k) + "]";
        const toml::array* ra = a->get(static_cast<std::size_t>(k))->as_array();
        if (!ra || ra->size() != 2) fail(a->get(static_cast<std::size_t>(k)), rk, "expected [lo, hi]");
        g.lo[k] = number(*ra->get(0), rk + "[0]");
        g.hi[k] = number(*ra->get(1), rk + "[1]");
        if (!(g.hi[k] > g.lo[k])) fail(ra, rk, "the upper bound must be above the lower bound, got " + describe(*ra));
        if (g.lo[k] < s.domain.lo[k] || g.hi[k] > s.domain.hi[k])
          fail(ra, rk,
               "the region must lie inside domain.box (" + format_double(s.domain.lo[k]) + ", " +
                   format_double(s.domain.hi[k]) + "), got " + describe(*ra));
      }
    }
  }
  const toml::node* meth = get(sec, "method");
  const std::string m = meth ? choice(*meth, key + ".method", {"random-loose", "lattice"}) : "random-loose";
  g.method = m == "lattice" ? GenerateSpec::Method::lattice : GenerateSpec::Method::random_loose;
  if (const toml::node* lt = get(sec, "lattice")) {
    if (g.method != GenerateSpec::Method::lattice) fail(lt, key + ".lattice", "only with method = \"lattice\"");
    g.lattice = choice(*lt, key + ".lattice", {"simple-cubic", "hcp"}) == "hcp" ? GenerateSpec::Lattice::hcp
                                                                                : GenerateSpec::Lattice::simple_cubic;
  }
  if (const toml::node* sp = get(sec, "spacing")) {
    if (g.method != GenerateSpec::Method::lattice) fail(sp, key + ".spacing", "only with method = \"lattice\"");
    g.spacing = positive(*sp, key + ".spacing");
    if (g.spacing < 2 * g.radius.max)
      fail(sp, key + ".spacing",
           "must be at least the largest diameter " + format_double(2 * g.radius.max) +
               " (grains would overlap), got " + describe(*sp));
  }
  if (const toml::node* v = get(sec, "velocity_rms")) g.velocity_rms = non_negative(*v, key + ".velocity_rms");
  if (const toml::node* ma = get(sec, "max_attempts")) {
    if (g.method != GenerateSpec::Method::random_loose)
      fail(ma, key + ".max_attempts", "only with method = \"random-loose\"");
    const long long v = integer(*ma, key + ".max_attempts");
    if (v <= 0 || v > 100000000)
      fail(ma, key + ".max_attempts", "expected an integer in [1, 1e8], got " + describe(*ma));
    g.max_attempts = static_cast<int>(v);
  }
  try {
    s.grains = generate_grains(g, s.domain);
  } catch (const InputError& e) {
    fail(&n, key, e.what());
  }
  s.grains_source = std::string("generated (") + m +
                    (g.method == GenerateSpec::Method::lattice
                         ? (g.lattice == GenerateSpec::Lattice::hcp ? ", hcp" : ", simple-cubic")
                         : "") +
                    ", seed " + std::to_string(g.seed) + ")";
}

void Reader::read_grains(const Section& sec, Scene& s) {
  check_keys(sec,
             {"material", "generate", "file", "positions", "radii", "velocities", "angular_velocities", "materials"});
  const std::string p = sec.path;
  // Default material: the named one, or the only one.
  int material = 0;
  if (const toml::node* m = get(sec, "material")) {
    material = TomlAccess::material(*m, p + ".material", s.materials);
  } else if (s.materials.size() > 1) {
    fail_missing(sec, "material", "required key missing: the scene defines several materials");
  }
  s.locations["grains"] = where(sec.tbl);
  const toml::node* gen = get(sec, "generate");
  const toml::node* file = get(sec, "file");
  const toml::node* pos = get(sec, "positions");
  const int sources = (gen != nullptr) + (file != nullptr) + (pos != nullptr);
  if (sources == 0)
    fail_missing(sec, "generate", "give exactly one grain source: generate, file or positions (with radii)");
  if (sources > 1) {
    const toml::node* second = pos ? pos : file;
    fail(second, p,
         "give exactly one grain source: generate, file or positions (with radii); this scene gives " +
             std::string(gen ? "generate" : "") + (gen && file ? " and file" : "") +
             (pos ? std::string(gen || file ? " and " : "") + "positions" : ""));
  }
  if (!pos)
    for (const char* k : {"radii", "velocities", "angular_velocities", "materials"})
      if (const toml::node* n = get(sec, k)) fail(n, p + "." + k, "only with explicit positions");

  std::function<std::string(std::size_t)> where_grain;
  std::vector<int> csv_lines;
  std::string csv_path;
  if (gen) {
    read_generate(*gen, p + ".generate", s, material);
    where_grain = [this, gen, p](std::size_t) { return where(gen) + ": " + p + ".generate"; };
  } else if (file) {
    const std::string given = string(*file, p + ".file");
    csv_path = resolve(given);
    const std::string ext = std::filesystem::path(given).extension().string();
    if (ext == ".h5" || ext == ".hdf5") {
      GrainFileHdf5 h;
      try {
        h = read_grain_hdf5(csv_path, s.materials, material);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + " (" + p + ".file at " + where(file) + ")");
      }
      s.grains = std::move(h.grains);
      s.grains_source = "file " + h.source;
      where_grain = [csv_path](std::size_t i) { return csv_path + ": row " + std::to_string(i); };
    } else {
      try {
        s.grains = read_grain_csv(csv_path, s.materials, material, &csv_lines);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + " (" + p + ".file at " + where(file) + ")");
      }
      s.grains_source = "file " + csv_path;
      where_grain = [&csv_lines, csv_path](std::size_t i) { return csv_path + ":" + std::to_string(csv_lines.at(i)); };
    }
  } else {
    const toml::array& pa = array(*pos, p + ".positions", "an array of [x, y, z] positions");
    const toml::node* rad = get(sec, "radii");
    if (!rad) fail_missing(sec, "radii", "required with positions (one radius per grain)");
    const toml::array& ra = array(*rad, p + ".radii", "an array of radii");
    const std::size_t n = pa.size();
    if (n == 0) fail(pos, p + ".positions", "no grains: the list is empty");
    if (ra.size() != n)
      fail(rad, p + ".radii", "has " + std::to_string(ra.size()) + " entries, positions has " + std::to_string(n));
    GrainSet& g = s.grains;
    g.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::string pk = p + ".positions[" + std::to_string(i) + "]";
      const Vec3 x = vec3(*pa.get(i), pk);
      g.x[i] = x.x;
      g.y[i] = x.y;
      g.z[i] = x.z;
      const std::string rk = p + ".radii[" + std::to_string(i) + "]";
      const double r = number(*ra.get(i), rk);
      if (!(r > 0))
        fail(ra.get(i), rk, "grain " + std::to_string(i) + ": radius must be positive, got " + describe(*ra.get(i)));
      g.radius[i] = r;
      g.tag[i] = static_cast<tag_t>(i);
      g.material[i] = material;
    }
    auto optional_vectors = [&](const char* k, std::vector<real>& a, std::vector<real>& b, std::vector<real>& c) {
      const toml::node* vn = get(sec, k);
      if (!vn) return;
      const toml::array& va = array(*vn, p + "." + k, "an array of [x, y, z] vectors");
      if (va.size() != n)
        fail(vn, p + "." + k, "has " + std::to_string(va.size()) + " entries, positions has " + std::to_string(n));
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 v = vec3(*va.get(i), p + "." + k + "[" + std::to_string(i) + "]");
        a[i] = v.x;
        b[i] = v.y;
        c[i] = v.z;
      }
    };
    optional_vectors("velocities", g.vx, g.vy, g.vz);
    optional_vectors("angular_velocities", g.wx, g.wy, g.wz);
    if (const toml::node* mn = get(sec, "materials")) {
      const toml::array& ma = array(*mn, p + ".materials", "an array of material names (one per grain)");
      if (ma.size() != n)
        fail(mn, p + ".materials", "has " + std::to_string(ma.size()) + " entries, positions has " + std::to_string(n));
      for (std::size_t i = 0; i < n; ++i)
        g.material[i] = TomlAccess::material(*ma.get(i), p + ".materials[" + std::to_string(i) + "]", s.materials);
    }
    s.grains_source = "explicit lists";
    where_grain = [this, &pa, p](std::size_t i) {
      return where(pa.get(i)) + ": " + p + ".positions[" + std::to_string(i) + "]";
    };
  }
  validate_grains(s.grains, s.domain, static_cast<int>(s.materials.size()), max_initial_overlap_ratio, where_grain);
}

void Reader::read_groups(const toml::node& n, Scene& s) {
  const toml::array* arr = n.as_array();
  if (!arr || !arr->is_array_of_tables())
    fail(&n, "group", "expected an array of tables: write each group as [[group]]");
  if (arr->size() > 32) fail(&n, "group", "at most 32 groups, got " + std::to_string(arr->size()));
  std::set<tag_t> tags(s.grains.tag.begin(), s.grains.tag.end());
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const Section sec{arr->get(i)->as_table(), "group[" + std::to_string(i) + "]"};
    const std::string p = sec.path;
    check_keys(sec, {"name", "ids", "velocity", "displacement", "angular_velocity"});
    GroupSpec g;
    const toml::node* name = get(sec, "name");
    if (!name) fail_missing(sec, "name", "required key missing");
    g.name = string(*name, p + ".name");
    if (g.name.empty()) fail(name, p + ".name", "must not be empty");
    for (const auto& o : s.groups)
      if (o.name == g.name) fail(name, p + ".name", "group \"" + g.name + "\" is defined twice");
    const toml::node* ids = get(sec, "ids");
    if (!ids) fail_missing(sec, "ids", "required key missing (grain tags)");
    const toml::array& ia = array(*ids, p + ".ids", "an array of grain tags");
    if (ia.empty()) fail(ids, p + ".ids", "the group has no grains");
    for (std::size_t k = 0; k < ia.size(); ++k) {
      const std::string key = p + ".ids[" + std::to_string(k) + "]";
      const long long t = integer(*ia.get(k), key);
      if (!tags.count(static_cast<tag_t>(t))) fail(ia.get(k), key, "no grain has tag " + std::to_string(t));
      g.ids.push_back(static_cast<tag_t>(t));
    }
    read_group_motion(*this, *sec.tbl, p, g);  // io/scene_group_motion.hpp
    s.groups.push_back(g);
  }
}

void Reader::read_output(const Section& sec, Scene& s) {
  check_keys(sec, {"dir", "vtk_every", "series_every", "series_fields", "checkpoint_every", "checkpoint_keep",
                   "progress_columns", "progress_interval", "column", "receivers", "receivers_every"});
  if (const toml::node* d = get(sec, "dir")) {
    const std::string dir = string(*d, "output.dir");
    if (dir.empty()) fail(d, "output.dir", "must not be empty");
    s.output.dir = resolve(dir);
  }
  // Output intervals (io/checkpoint, io/series, io/vtk_output).
  auto every = [&](const char* key, long& out, long min) {
    if (const toml::node* n = get(sec, key)) {
      const long long v = integer(*n, std::string("output.") + key);
      if (v < min)
        fail(n, std::string("output.") + key,
             "expected an integer >= " + std::to_string(min) + ", got " + describe(*n));
      out = static_cast<long>(v);
    }
  };
  every("checkpoint_every", s.output.checkpoint_every, 0);
  every("series_every", s.output.series_every, 0);
  every("vtk_every", s.output.vtk_every, 0);
  every("receivers_every", s.output.receivers_every, 1);
  // Receivers: [[group]] names (the groups are read before [output]).
  if (const toml::node* n = get(sec, "receivers")) {
    const toml::array& a = array(*n, "output.receivers", "an array of [[group]] names");
    for (std::size_t k = 0; k < a.size(); ++k) {
      const std::string key = "output.receivers[" + std::to_string(k) + "]";
      const std::string name = string(*a.get(k), key);
      if (std::none_of(s.groups.begin(), s.groups.end(), [&](const GroupSpec& g) { return g.name == name; })) {
        std::string known;
        for (const GroupSpec& g : s.groups) known += (known.empty() ? "\"" : ", \"") + g.name + "\"";
        fail(a.get(k), key,
             "no [[group]] is named \"" + name + "\" (groups: " + (known.empty() ? std::string("none") : known) + ")");
      }
      if (std::find(s.output.receivers.begin(), s.output.receivers.end(), name) != s.output.receivers.end())
        fail(a.get(k), key, "receiver \"" + name + "\" is given twice");
      s.output.receivers.push_back(name);
      s.output.receivers_where.push_back(where(a.get(k)) + ": " + key);
    }
  }
  if (get(sec, "receivers_every") && s.output.receivers.empty())
    fail(get(sec, "receivers_every"), "output.receivers_every", "only with output.receivers");
  long keep = s.output.checkpoint_keep;
  every("checkpoint_keep", keep, 1);
  s.output.checkpoint_keep = static_cast<int>(std::min<long>(keep, 1000000));
  if (const toml::node* n = get(sec, "series_fields")) {
    const toml::array& a = array(*n, "output.series_fields", "an array of field names");
    const auto& known = series_field_names();
    for (std::size_t k = 0; k < a.size(); ++k) {
      const std::string key = "output.series_fields[" + std::to_string(k) + "]";
      const std::string f = string(*a.get(k), key);
      if (std::find(known.begin(), known.end(), f) == known.end()) {
        std::string list;
        for (const auto& kn : known) list += (list.empty() ? "" : ", ") + kn;
        fail(a.get(k), key, "unknown field \"" + f + "\"; known: " + list);
      }
      s.output.series_fields.push_back(f);
    }
  }
  // Progress columns are thermo column names, checked against the stages when the simulation
  // is built (ProgressColumns): here their type and where they were given.
  if (const toml::node* n = get(sec, "progress_columns")) {
    const toml::array& a = array(*n, "output.progress_columns", "an array of thermo column names");
    s.output.progress_columns_given = true;
    for (std::size_t k = 0; k < a.size(); ++k) {
      s.output.progress_columns.push_back(string(*a.get(k), "output.progress_columns[" + std::to_string(k) + "]"));
      s.output.progress_columns_where.push_back(where(a.get(k)));
    }
  }
  if (const toml::node* n = get(sec, "progress_interval"))
    s.output.progress_interval = positive(*n, "output.progress_interval");
  if (const toml::node* n = get(sec, "column")) read_user_columns(*n, s);
}

// [[output.column]] name = "...", expression = "..." (boundary/user_columns.hpp checks the names
// against the thermo columns and compiles the expressions when the simulation is built).
void Reader::read_user_columns(const toml::node& n, Scene& s) {
  const toml::array* arr = n.as_array();
  if (!arr || !arr->is_array_of_tables())
    fail(&n, "output.column", "expected an array of tables: write each column as [[output.column]]");
  for (std::size_t k = 0; k < arr->size(); ++k) {
    const Section sec{arr->get(k)->as_table(), "output.column[" + std::to_string(k) + "]"};
    check_keys(sec, {"name", "expression"});
    UserColumnSpec c;
    const toml::node* name = get(sec, "name");
    if (!name) fail_missing(sec, "name", "required key missing (the column's name in thermo.csv)");
    c.name = string(*name, sec.path + ".name");
    c.name_at = where(name) + ": " + sec.path + ".name";
    const toml::node* expr = get(sec, "expression");
    if (!expr)
      fail_missing(sec, "expression", "required key missing (an expression of thermo columns and [variables])");
    c.expression = trim(string(*expr, sec.path + ".expression"));
    if (c.expression.empty()) fail(expr, sec.path + ".expression", "must not be empty");
    c.expression_at = where(expr) + ": " + sec.path + ".expression";
    s.output.columns.push_back(std::move(c));
  }
}

}  // namespace

Scene read_scene_text(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw InputError(path + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column) +
                     ": TOML syntax error: " + std::string(e.description()));
  }
  Reader reader(path, text);
  reader.note_file_variables(root);
  for (const auto& o : overrides) reader.apply_override(root, o);
  Scene s;
  s.source_path = path;
  s.source_text = text;
  reader.read(root, s);
  return s;
}

Scene read_scene(const std::string& path, const std::vector<std::string>& overrides) {
  // Grains of any number belong in a grain file: a scene above this size is not a scene.
  constexpr std::int64_t max_scene_bytes = 64LL << 20;
  return read_scene_text(read_text_file(path, "scene file", max_scene_bytes), path, overrides);
}

}  // namespace kdem
