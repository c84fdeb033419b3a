#include "io/scene_walls.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "io/number_format.hpp"
#include "io/scene_cell.hpp"      // [[phase]] periodic_cell = { ... }
#include "io/scene_membrane.hpp"  // [[phase]] membrane = { ... }
#include "io/scene_phase_contact.hpp"  // [[phase.material]], [[phase.friction]]

namespace kdem {

namespace {

class WallReader {
 public:
  WallReader(const std::string& file, Scene& s) : file_(file), s_(s) {}

  std::string where(const toml::node* n) const { return n ? membrane_reader::at(file_, *n) : file_; }
  [[noreturn]] void fail(const toml::node* n, const std::string& key, const std::string& msg) const {
    throw InputError(where(n) + ": " + key + ": " + msg);
  }
  // The value as written in the scene file when it sits on one line there (docs/scenes.md:
  // "values in messages are shown as written"), else toml++'s rendering (e.g. a --set value).
  std::string describe(const toml::node& n) const {
    const auto& src = n.source();
    if (src.path && *src.path == file_ && src.begin.line > 0 && src.begin.line == src.end.line) {
      std::istringstream in(s_.source_text);
      std::string l;
      for (std::size_t k = 0; k < src.begin.line && std::getline(in, l); ++k) {
      }
      const std::size_t a = src.begin.column - 1, b = src.end.column - 1;
      if (in && a < b && b <= l.size()) {
        const std::string t = l.substr(a, b - a);
        return t.size() > 60 ? t.substr(0, 57) + "..." : t;
      }
    }
    std::string s = render(n);
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s.size() > 60 ? s.substr(0, 57) + "..." : s;
  }
  // Numbers in their shortest exact form (0.05, not 0.050000000000000003), as the main reader.
  static std::string render(const toml::node& n) {
    if (auto* f = n.as_floating_point()) return format_double(f->get());
    if (auto* str = n.as_string()) return "\"" + str->get() + "\"";
    if (auto* a = n.as_array()) {
      std::string r = "[";
      for (std::size_t k = 0; k < a->size(); ++k) r += (k ? ", " : "") + render(*a->get(k));
      return r + "]";
    }
    std::ostringstream os;
    n.visit([&](auto&& v) { os << v; });
    return os.str();
  }

  void check_keys(const toml::table& t, const std::string& path, std::initializer_list<const char*> allowed) const {
    for (auto&& kv : t) {
      const std::string k(kv.first.str());
      if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return k == a; }) != allowed.end())
        continue;
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      fail(&kv.second, path + "." + k, "unknown key; allowed: " + list);
    }
  }
  double number(const toml::node& n, const std::string& key) const {
    if (auto* i = n.as_integer()) return static_cast<double>(i->get());
    if (auto* f = n.as_floating_point()) {
      if (!std::isfinite(f->get())) fail(&n, key, "expected a finite number, got " + describe(n));
      return f->get();
    }
    fail(&n, key, "expected a number, got " + describe(n));
  }
  long long integer(const toml::node& n, const std::string& key) const {
    if (auto* i = n.as_integer()) return i->get();
    if (auto* f = n.as_floating_point())
      if (std::isfinite(f->get()) && f->get() == std::floor(f->get()) && std::fabs(f->get()) < 9e15)
        return static_cast<long long>(f->get());
    fail(&n, key, "expected an integer, got " + describe(n));
  }
  std::string string(const toml::node& n, const std::string& key) const {
    if (auto* s = n.as_string()) return s->get();
    fail(&n, key, "expected a string, got " + describe(n));
  }
  bool boolean(const toml::node& n, const std::string& key) const {
    if (auto* b = n.as_boolean()) return b->get();
    fail(&n, key, "expected true or false, got " + describe(n));
  }
  Vec3 vec3(const toml::node& n, const std::string& key) const {
    const auto* a = n.as_array();
    if (!a || a->size() != 3) fail(&n, key, "expected an array of 3 numbers, got " + describe(n));
    return Vec3{number(*a->get(0), key + "[0]"), number(*a->get(1), key + "[1]"), number(*a->get(2), key + "[2]")};
  }
  // An expression: a string, or a number (a constant).
  std::string expression(const toml::node& n, const std::string& key) const {
    if (n.is_string()) {
      const std::string e = string(n, key);
      if (e.find_first_not_of(" \t") == std::string::npos) fail(&n, key, "empty expression");
      return e;
    }
    std::ostringstream o;
    o.precision(17);
    o << number(n, key);
    return o.str();
  }
  int material(const toml::node& n, const std::string& key) const {
    const std::string name = string(n, key);
    for (std::size_t k = 0; k < s_.materials.size(); ++k)
      if (s_.materials[k].name == name) return static_cast<int>(k);
    std::string list;
    for (const auto& m : s_.materials) list += (list.empty() ? "" : ", ") + m.name;
    fail(&n, key, "no [[material]] is named \"" + name + "\" (materials: " + list + ")");
  }

  // translate / servo / fixed keys of a wall or a phase's wall change.
  bool motion(const toml::table& t, const std::string& path, WallMotion& m) const {
    const toml::node* tr = t.get("translate");
    const toml::node* sv = t.get("servo");
    const toml::node* fx = t.get("fixed");
    const int given = (tr != nullptr) + (sv != nullptr) + (fx != nullptr);
    if (given == 0) return false;
    if (given > 1) fail(&t, path, "give at most one of translate, servo and fixed");
    if (fx) {
      if (!boolean(*fx, path + ".fixed")) fail(fx, path + ".fixed", "only fixed = true is meaningful");
      m = WallMotion();
    } else if (tr) {
      if (tr->is_string()) {
        if (string(*tr, path + ".translate") != "off")
          fail(tr, path + ".translate", "expected [vx, vy, vz] or \"off\", got " + describe(*tr));
        m = WallMotion();
      } else {
        m = WallMotion();
        m.mode = WallMode::translate;
        m.velocity = vec3(*tr, path + ".translate");
      }
    } else {
      const std::string key = path + ".servo";
      const toml::table* st = sv->as_table();
      if (!st) fail(sv, key, "expected a table: servo = { stress = \"...\", gain = \"auto\", max_speed = ... }");
      check_keys(*st, key, {"force", "stress", "area", "gain", "alpha", "max_speed", "feed_forward"});
      m = WallMotion();
      m.mode = WallMode::servo;
      ServoSpec& s = m.servo;
      if (const toml::node* n = st->get("force")) {
        s.force = expression(*n, key + ".force");
        s.force_at = where(n) + ": " + key + ".force";
      }
      if (const toml::node* n = st->get("stress")) {
        s.stress = expression(*n, key + ".stress");
        s.stress_at = where(n) + ": " + key + ".stress";
      }
      if (const toml::node* n = st->get("area")) {
        s.area = expression(*n, key + ".area");
        s.area_at = where(n) + ": " + key + ".area";
      }
      if (s.force.empty() == s.stress.empty()) fail(sv, key, "give exactly one of force (N) and stress (Pa)");
      if (!s.area.empty() && s.stress.empty()) fail(st->get("area"), key + ".area", "only with stress");
      if (const toml::node* n = st->get("gain")) {
        if (n->is_string()) {
          if (string(*n, key + ".gain") != "auto")
            fail(n, key + ".gain", "expected a positive number or \"auto\", got " + describe(*n));
          s.gain_auto = true;
        } else {
          s.gain_auto = false;
          s.gain = number(*n, key + ".gain");
          if (!(s.gain > 0)) fail(n, key + ".gain", "expected a positive number or \"auto\", got " + describe(*n));
        }
      }
      if (const toml::node* n = st->get("alpha")) {
        if (!s.gain_auto) fail(n, key + ".alpha", "only with gain = \"auto\"");
        s.alpha = number(*n, key + ".alpha");
        if (!(s.alpha > 0 && s.alpha < 2)) fail(n, key + ".alpha", "expected a number in (0, 2), got " + describe(*n));
      }
      if (const toml::node* n = st->get("max_speed")) {
        s.max_speed = number(*n, key + ".max_speed");
        if (!(s.max_speed > 0)) fail(n, key + ".max_speed", "expected a positive number, got " + describe(*n));
      } else if (s.gain_auto) {
        fail(sv, key + ".max_speed", "required with gain = \"auto\" (the speed of a wall that touches no grain)");
      }
      if (const toml::node* n = st->get("feed_forward")) s.feed_forward = boolean(*n, key + ".feed_forward");
    }
    return true;
  }

  void walls(const toml::node& n) {
    const toml::array* arr = n.as_array();
    if (!arr || !arr->is_array_of_tables()) fail(&n, "wall", "expected an array of tables: write each wall as [[wall]]");
    for (std::size_t k = 0; k < arr->size(); ++k) {
      const toml::table& t = *arr->get(k)->as_table();
      const std::string p = "wall[" + std::to_string(k) + "]";
      check_keys(t, p, {"name", "axis", "side", "position", "material", "translate", "servo", "fixed"});
      WallSpec w;
      w.where = where(&t) + ": " + p;
      const toml::node* name = t.get("name");
      if (!name) fail(&t, p + ".name", "required key missing");
      w.name = string(*name, p + ".name");
      for (const auto& o : s_.walls)
        if (o.name == w.name) fail(name, p + ".name", "wall \"" + w.name + "\" is defined twice");
      const toml::node* axis = t.get("axis");
      if (!axis) fail(&t, p + ".axis", "required key missing (\"x\", \"y\" or \"z\")");
      const std::string a = string(*axis, p + ".axis");
      if (a != "x" && a != "y" && a != "z") fail(axis, p + ".axis", "expected \"x\", \"y\" or \"z\", got \"" + a + "\"");
      w.axis = a[0] - 'x';
      const toml::node* side = t.get("side");
      if (!side) fail(&t, p + ".side", "required key missing (\"lo\" or \"hi\": where the wall is, grains inside)");
      const std::string sd = string(*side, p + ".side");
      if (sd != "lo" && sd != "hi") fail(side, p + ".side", "expected \"lo\" or \"hi\", got \"" + sd + "\"");
      w.side = sd == "lo" ? WallSide::lo : WallSide::hi;
      const toml::node* pos = t.get("position");
      if (!pos) fail(&t, p + ".position", "required key missing");
      w.position = number(*pos, p + ".position");
      if (w.position < s_.domain.lo[w.axis] || w.position > s_.domain.hi[w.axis])
        fail(pos, p + ".position", "must lie inside domain.box along " + a + " [" + describe_num(s_.domain.lo[w.axis]) +
                                      ", " + describe_num(s_.domain.hi[w.axis]) + "], got " + describe(*pos));
      if (const toml::node* m = t.get("material")) {
        w.material = material(*m, p + ".material");
      } else if (s_.materials.size() > 1) {
        fail(&t, p + ".material", "required key missing: the scene defines several materials");
      }
      motion(t, p, w.motion);
      s_.walls.push_back(w);
    }
  }

  static std::string describe_num(double v) {
    std::ostringstream o;
    o.precision(10);
    o << v;
    return o.str();
  }

  // grow = { rate = ... } (radius expansion, boundary/phase.hpp): rate > 0 in 1/s; its limit
  // against dt is checked by the phase runner, which knows the resolved dt.
  void grow(const toml::node& n, const std::string& key, PhaseSpec& ph) {
    const toml::table* g = n.as_table();
    if (!g) fail(&n, key, "expected a table: grow = { rate = 0.5 } (relative radius growth per second)");
    check_keys(*g, key, {"rate"});
    const toml::node* r = g->get("rate");
    if (!r) fail(g, key + ".rate", "required key missing (relative radius growth per second, 1/s)");
    ph.grow_rate = number(*r, key + ".rate");
    if (!(ph.grow_rate > 0)) fail(r, key + ".rate", "expected a positive number (1/s), got " + describe(*r));
    ph.grow_where = where(r) + ": " + key + ".rate";
  }

  void phases(const toml::node& n) {
    const toml::array* arr = n.as_array();
    if (!arr || !arr->is_array_of_tables()) fail(&n, "phase", "expected an array of tables: write each phase as [[phase]]");
    const PairTableSettings scene{s_.contact, s_.materials};
    PairTableSettings contact_state = scene;  // after the contact changes of the phases so far
    for (std::size_t k = 0; k < arr->size(); ++k) {
      const toml::table& t = *arr->get(k)->as_table();
      const std::string p = "phase[" + std::to_string(k) + "]";
      check_keys(t, p, {"name", "steps", "until", "check_every", "gravity", "dt", "damping", "remove_grains", "wall",
                        "reset_strain", "membrane", "install_bonds", "material", "friction", "periodic_cell",
                        "grow"});
      PhaseSpec ph;
      ph.where = where(&t) + ": " + p;
      ph.name = "phase" + std::to_string(k);
      if (const toml::node* nm = t.get("name")) ph.name = string(*nm, p + ".name");
      const toml::node* st = t.get("steps");
      if (!st) fail(&t, p + ".steps", "required key missing (the most steps the phase runs)");
      ph.steps = static_cast<long>(integer(*st, p + ".steps"));
      if (ph.steps <= 0) fail(st, p + ".steps", "expected a positive integer, got " + describe(*st));
      if (const toml::node* u = t.get("until")) ph.until = string(*u, p + ".until");
      if (const toml::node* c = t.get("check_every")) {
        if (ph.until.empty()) fail(c, p + ".check_every", "only with until");
        ph.check_every = static_cast<long>(integer(*c, p + ".check_every"));
        if (ph.check_every <= 0) fail(c, p + ".check_every", "expected a positive integer, got " + describe(*c));
      }
      if (const toml::node* g = t.get("gravity")) ph.gravity = vec3(*g, p + ".gravity");
      if (const toml::node* d = t.get("dt")) {
        ph.dt = number(*d, p + ".dt");
        if (!(*ph.dt > 0)) fail(d, p + ".dt", "expected a positive number, got " + describe(*d));
      }
      if (const toml::node* d = t.get("damping")) {
        const toml::table* dt = d->as_table();
        if (!dt) fail(d, p + ".damping", "expected a table: damping = { local = 0.1 } or { viscous = ... }");
        check_keys(*dt, p + ".damping", {"viscous", "viscous_rotational", "local"});
        DampingSettings ds;
        if (const toml::node* v = dt->get("viscous")) ds.viscous = number(*v, p + ".damping.viscous");
        if (const toml::node* v = dt->get("viscous_rotational")) {
          ds.viscous_rotational = number(*v, p + ".damping.viscous_rotational");
          // Given, it must be >= 0 as in [damping] (the default -1 means "= viscous").
          if (ds.viscous_rotational < 0) fail(v, p + ".damping.viscous_rotational", "expected a number >= 0");
        }
        if (const toml::node* v = dt->get("local")) {
          ds.local = number(*v, p + ".damping.local");
          if (!(ds.local >= 0 && ds.local < 1)) fail(v, p + ".damping.local", "expected a number in [0, 1)");
        }
        if (ds.viscous < 0) fail(dt->get("viscous"), p + ".damping.viscous", "expected a number >= 0");
        ph.damping = ds;
      }
      if (const toml::node* r = t.get("remove_grains")) {
        const std::string key = p + ".remove_grains";
        const toml::array* a = r->as_array();
        if (!a || a->size() != 3) fail(r, key, "expected a box [[x0, x1], [y0, y1], [z0, z1]], got " + describe(*r));
        for (int d = 0; d < 3; ++d) {
          const toml::array* ra = a->get(static_cast<std::size_t>(d))->as_array();
          const std::string dk = key + "[" + std::to_string(d) + "]";
          if (!ra || ra->size() != 2) fail(a->get(static_cast<std::size_t>(d)), dk, "expected [lo, hi]");
          ph.remove_lo[d] = number(*ra->get(0), dk + "[0]");
          ph.remove_hi[d] = number(*ra->get(1), dk + "[1]");
          if (!(ph.remove_hi[d] >= ph.remove_lo[d])) fail(ra, dk, "the upper bound must not be below the lower bound");
        }
        ph.remove_grains = true;
      }
      if (const toml::node* rs = t.get("reset_strain")) ph.reset_strain = boolean(*rs, p + ".reset_strain");
      if (const toml::node* ib = t.get("install_bonds")) {
        ph.install_bonds = boolean(*ib, p + ".install_bonds");
        if (ph.install_bonds && !s_.bond) fail(ib, p + ".install_bonds", "the scene has no [bond] section");
        if (s_.bond) {
          ph.bond_gap = s_.bond->install_gap;
          ph.bond_group = s_.bond->install_group;
        }
      }
      if (const toml::node* g = t.get("grow")) grow(*g, p + ".grow", ph);
      if (const toml::node* m = t.get("membrane")) ph.membrane = read_phase_membrane(file_, *m, p + ".membrane");
      if (const toml::node* c = t.get("periodic_cell"))
        ph.periodic_cell = read_phase_periodic_cell(file_, *c, p + ".periodic_cell", s_);
      if (const toml::node* wn = t.get("wall")) {
        const toml::array* wa = wn->as_array();
        if (!wa || !wa->is_array_of_tables())
          fail(wn, p + ".wall", "expected an array of tables: write each change as [[phase.wall]]");
        for (std::size_t j = 0; j < wa->size(); ++j) {
          const toml::table& wt = *wa->get(j)->as_table();
          const std::string wp = p + ".wall[" + std::to_string(j) + "]";
          check_keys(wt, wp, {"name", "translate", "servo", "fixed", "position"});
          const toml::node* nm = wt.get("name");
          if (!nm) fail(&wt, wp + ".name", "required key missing (a wall name or a list of names)");
          std::vector<std::string> names;
          if (const toml::array* na = nm->as_array()) {
            for (std::size_t q = 0; q < na->size(); ++q) names.push_back(string(*na->get(q), wp + ".name"));
          } else {
            names.push_back(string(*nm, wp + ".name"));
          }
          WallChange wc;
          if (const toml::node* pn = wt.get("position")) wc.position = number(*pn, wp + ".position");
          wc.set_motion = motion(wt, wp, wc.motion);
          if (!wc.set_motion && !wc.position) fail(&wt, wp, "give one of translate, servo and fixed, or a position");
          for (const auto& name : names) {
            if (std::none_of(s_.walls.begin(), s_.walls.end(), [&](const WallSpec& w) { return w.name == name; }))
              fail(nm, wp + ".name", "no [[wall]] is named \"" + name + "\"");
            wc.wall = name;
            wc.where = where(&wt) + ": " + wp;
            ph.walls.push_back(wc);
          }
        }
      }
      read_phase_contact(*this, t, p, scene, contact_state, ph);  // io/scene_phase_contact.hpp
      s_.phases.push_back(ph);
    }
  }

 private:
  std::string file_;
  Scene& s_;
};

}  // namespace

void read_walls_and_phases(const toml::table& root, Scene& scene, const std::string& file) {
  WallReader r(file, scene);
  if (const toml::node* w = root.get("wall")) r.walls(*w);
  if (const toml::node* p = root.get("phase")) r.phases(*p);
}

}  // namespace kdem
