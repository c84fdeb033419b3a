#include "io/scene_walls.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "io/number_format.hpp"
#include "io/scene_cell.hpp"           // [[phase]] periodic_cell = { ... }
#include "io/scene_group_motion.hpp"   // [[phase.group]] motion keys
#include "io/scene_membrane.hpp"       // [[phase]] membrane = { ... }
#include "io/scene_phase_contact.hpp"  // [[phase.material]], [[phase.friction]]

namespace kdem {

namespace {

class WallReader {
 public:
  WallReader(const TomlAccess& in, Scene& s) : in_(in), s_(s) {}

  // translate / servo / fixed keys of a wall or a phase's wall change.
  bool motion(const toml::table& t, const std::string& path, WallMotion& m) const {
    const toml::node* tr = t.get("translate");
    const toml::node* sv = t.get("servo");
    const toml::node* fx = t.get("fixed");
    const int given = (tr != nullptr) + (sv != nullptr) + (fx != nullptr);
    if (given == 0) return false;
    if (given > 1) in_.fail(&t, path, "give at most one of translate, servo and fixed");
    if (fx) {
      if (!in_.boolean(*fx, path + ".fixed")) in_.fail(fx, path + ".fixed", "only fixed = true is meaningful");
      m = WallMotion();
    } else if (tr) {
      if (tr->is_string()) {
        if (in_.string(*tr, path + ".translate") != "off")
          in_.fail(tr, path + ".translate", "expected [vx, vy, vz] or \"off\", got " + in_.describe(*tr));
        m = WallMotion();
      } else {
        m = WallMotion();
        m.mode = WallMode::translate;
        m.velocity = in_.vec3(*tr, path + ".translate");
      }
    } else {
      const std::string key = path + ".servo";
      const toml::table* st = sv->as_table();
      if (!st) in_.fail(sv, key, "expected a table: servo = { stress = \"...\", gain = \"auto\", max_speed = ... }");
      in_.check_keys({st, key}, {"force", "stress", "area", "gain", "alpha", "max_speed", "feed_forward"});
      m = WallMotion();
      m.mode = WallMode::servo;
      ServoSpec& s = m.servo;
      if (const toml::node* n = st->get("force")) {
        s.force = in_.expression(*n, key + ".force");
        s.force_at = in_.where(n) + ": " + key + ".force";
      }
      if (const toml::node* n = st->get("stress")) {
        s.stress = in_.expression(*n, key + ".stress");
        s.stress_at = in_.where(n) + ": " + key + ".stress";
      }
      if (const toml::node* n = st->get("area")) {
        s.area = in_.expression(*n, key + ".area");
        s.area_at = in_.where(n) + ": " + key + ".area";
      }
      if (s.force.empty() == s.stress.empty()) in_.fail(sv, key, "give exactly one of force (N) and stress (Pa)");
      if (!s.area.empty() && s.stress.empty()) in_.fail(st->get("area"), key + ".area", "only with stress");
      if (const toml::node* n = st->get("gain")) {
        if (n->is_string()) {
          if (in_.string(*n, key + ".gain") != "auto")
            in_.fail(n, key + ".gain", "expected a positive number or \"auto\", got " + in_.describe(*n));
          s.gain_auto = true;
        } else {
          s.gain_auto = false;
          s.gain = in_.number(*n, key + ".gain");
          if (!(s.gain > 0))
            in_.fail(n, key + ".gain", "expected a positive number or \"auto\", got " + in_.describe(*n));
        }
      }
      if (const toml::node* n = st->get("alpha")) {
        if (!s.gain_auto) in_.fail(n, key + ".alpha", "only with gain = \"auto\"");
        s.alpha = in_.number(*n, key + ".alpha");
        if (!(s.alpha > 0 && s.alpha < 2))
          in_.fail(n, key + ".alpha", "expected a number in (0, 2), got " + in_.describe(*n));
      }
      if (const toml::node* n = st->get("max_speed")) {
        s.max_speed = in_.number(*n, key + ".max_speed");
        if (!(s.max_speed > 0)) in_.fail(n, key + ".max_speed", "expected a positive number, got " + in_.describe(*n));
      } else if (s.gain_auto) {
        in_.fail(sv, key + ".max_speed", "required with gain = \"auto\" (the speed of a wall that touches no grain)");
      }
      if (const toml::node* n = st->get("feed_forward")) s.feed_forward = in_.boolean(*n, key + ".feed_forward");
    }
    return true;
  }

  void walls(const toml::node& n) {
    const toml::array* arr = n.as_array();
    if (!arr || !arr->is_array_of_tables())
      in_.fail(&n, "wall", "expected an array of tables: write each wall as [[wall]]");
    for (std::size_t k = 0; k < arr->size(); ++k) {
      const toml::table& t = *arr->get(k)->as_table();
      const std::string p = "wall[" + std::to_string(k) + "]";
      in_.check_keys({&t, p}, {"name", "axis", "side", "position", "material", "translate", "servo", "fixed"});
      WallSpec w;
      w.where = in_.where(&t) + ": " + p;
      const toml::node* name = t.get("name");
      if (!name) in_.fail(&t, p + ".name", "required key missing");
      w.name = in_.string(*name, p + ".name");
      for (const auto& o : s_.walls)
        if (o.name == w.name) in_.fail(name, p + ".name", "wall \"" + w.name + "\" is defined twice");
      const toml::node* axis = t.get("axis");
      if (!axis) in_.fail(&t, p + ".axis", "required key missing (\"x\", \"y\" or \"z\")");
      const std::string a = in_.string(*axis, p + ".axis");
      if (a != "x" && a != "y" && a != "z")
        in_.fail(axis, p + ".axis", "expected \"x\", \"y\" or \"z\", got \"" + a + "\"");
      w.axis = a[0] - 'x';
      const toml::node* side = t.get("side");
      if (!side) in_.fail(&t, p + ".side", "required key missing (\"lo\" or \"hi\": where the wall is, grains inside)");
      const std::string sd = in_.string(*side, p + ".side");
      if (sd != "lo" && sd != "hi") in_.fail(side, p + ".side", "expected \"lo\" or \"hi\", got \"" + sd + "\"");
      w.side = sd == "lo" ? WallSide::lo : WallSide::hi;
      const toml::node* pos = t.get("position");
      if (!pos) in_.fail(&t, p + ".position", "required key missing");
      w.position = in_.number(*pos, p + ".position");
      if (w.position < s_.domain.lo[w.axis] || w.position > s_.domain.hi[w.axis])
        in_.fail(pos, p + ".position",
                 "must lie inside domain.box along " + a + " [" + describe_num(s_.domain.lo[w.axis]) + ", " +
                     describe_num(s_.domain.hi[w.axis]) + "], got " + in_.describe(*pos));
      if (const toml::node* m = t.get("material")) {
        w.material = in_.material(*m, p + ".material", s_.materials);
      } else if (s_.materials.size() > 1) {
        in_.fail(&t, p + ".material", "required key missing: the scene defines several materials");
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
    if (!g) in_.fail(&n, key, "expected a table: grow = { rate = 0.5 } (relative radius growth per second)");
    in_.check_keys({g, key}, {"rate"});
    const toml::node* r = g->get("rate");
    if (!r) in_.fail(g, key + ".rate", "required key missing (relative radius growth per second, 1/s)");
    ph.grow_rate = in_.number(*r, key + ".rate");
    if (!(ph.grow_rate > 0)) in_.fail(r, key + ".rate", "expected a positive number (1/s), got " + in_.describe(*r));
    ph.grow_where = in_.where(r) + ": " + key + ".rate";
  }

  // [[phase.group]]: name and the motion keys of [[group]] (io/scene_group_motion.hpp).
  void groups(const toml::node& n, const std::string& p, PhaseSpec& ph) {
    const toml::array* ga = n.as_array();
    if (!ga || !ga->is_array_of_tables())
      in_.fail(&n, p + ".group", "expected an array of tables: write each change as [[phase.group]]");
    for (std::size_t j = 0; j < ga->size(); ++j) {
      const toml::table& gt = *ga->get(j)->as_table();
      const std::string gp = p + ".group[" + std::to_string(j) + "]";
      in_.check_keys({&gt, gp}, {"name", "velocity", "displacement", "angular_velocity"});
      const toml::node* nm = gt.get("name");
      if (!nm) in_.fail(&gt, gp + ".name", "required key missing (a [[group]] name)");
      GroupChange gc;
      gc.group = in_.string(*nm, gp + ".name");
      if (std::none_of(s_.groups.begin(), s_.groups.end(), [&](const GroupSpec& g) { return g.name == gc.group; }))
        in_.fail(nm, gp + ".name", "no [[group]] is named \"" + gc.group + "\"");
      read_group_motion(in_, gt, gp, gc);
      if (!gc.fixed && !gc.velocity && !gc.drive && !gc.angular_velocity)
        in_.fail(&gt, gp, "give one of velocity, displacement and angular_velocity");
      gc.where = in_.where(&gt) + ": " + gp;
      ph.groups.push_back(gc);
    }
  }

  void phases(const toml::node& n) {
    const toml::array* arr = n.as_array();
    if (!arr || !arr->is_array_of_tables())
      in_.fail(&n, "phase", "expected an array of tables: write each phase as [[phase]]");
    const PairTableSettings scene{s_.contact, s_.materials};
    PairTableSettings contact_state = scene;  // after the contact changes of the phases so far
    for (std::size_t k = 0; k < arr->size(); ++k) {
      const toml::table& t = *arr->get(k)->as_table();
      const std::string p = "phase[" + std::to_string(k) + "]";
      in_.check_keys({&t, p}, {"name", "steps", "until", "check_every", "gravity", "dt", "damping", "remove_grains",
                               "wall", "reset_strain", "membrane", "install_bonds", "material", "friction",
                               "periodic_cell", "grow", "group"});
      PhaseSpec ph;
      ph.where = in_.where(&t) + ": " + p;
      ph.name = "phase" + std::to_string(k);
      if (const toml::node* nm = t.get("name")) ph.name = in_.string(*nm, p + ".name");
      const toml::node* st = t.get("steps");
      if (!st) in_.fail(&t, p + ".steps", "required key missing (the most steps the phase runs)");
      ph.steps = static_cast<long>(in_.integer(*st, p + ".steps"));
      if (ph.steps <= 0) in_.fail(st, p + ".steps", "expected a positive integer, got " + in_.describe(*st));
      if (const toml::node* u = t.get("until")) ph.until = in_.string(*u, p + ".until");
      if (const toml::node* c = t.get("check_every")) {
        if (ph.until.empty()) in_.fail(c, p + ".check_every", "only with until");
        ph.check_every = static_cast<long>(in_.integer(*c, p + ".check_every"));
        if (ph.check_every <= 0)
          in_.fail(c, p + ".check_every", "expected a positive integer, got " + in_.describe(*c));
      }
      if (const toml::node* g = t.get("gravity")) ph.gravity = in_.vec3(*g, p + ".gravity");
      if (const toml::node* d = t.get("dt")) {
        ph.dt = in_.number(*d, p + ".dt");
        if (!(*ph.dt > 0)) in_.fail(d, p + ".dt", "expected a positive number, got " + in_.describe(*d));
      }
      if (const toml::node* d = t.get("damping")) {
        const toml::table* dt = d->as_table();
        if (!dt) in_.fail(d, p + ".damping", "expected a table: damping = { local = 0.1 } or { viscous = ... }");
        in_.check_keys({dt, p + ".damping"}, {"viscous", "viscous_rotational", "local"});
        DampingSettings ds;
        if (const toml::node* v = dt->get("viscous")) ds.viscous = in_.number(*v, p + ".damping.viscous");
        if (const toml::node* v = dt->get("viscous_rotational")) {
          ds.viscous_rotational = in_.number(*v, p + ".damping.viscous_rotational");
          // Given, it must be >= 0 as in [damping] (the default -1 means "= viscous").
          if (ds.viscous_rotational < 0) in_.fail(v, p + ".damping.viscous_rotational", "expected a number >= 0");
        }
        if (const toml::node* v = dt->get("local")) {
          ds.local = in_.number(*v, p + ".damping.local");
          if (!(ds.local >= 0 && ds.local < 1)) in_.fail(v, p + ".damping.local", "expected a number in [0, 1)");
        }
        if (ds.viscous < 0) in_.fail(dt->get("viscous"), p + ".damping.viscous", "expected a number >= 0");
        ph.damping = ds;
      }
      if (const toml::node* r = t.get("remove_grains")) {
        const std::string key = p + ".remove_grains";
        const toml::array* a = r->as_array();
        if (!a || a->size() != 3)
          in_.fail(r, key, "expected a box [[x0, x1], [y0, y1], [z0, z1]], got " + in_.describe(*r));
        for (int d = 0; d < 3; ++d) {
          const toml::array* ra = a->get(static_cast<std::size_t>(d))->as_array();
          const std::string dk = key + "[" + std::to_string(d) + "]";
          if (!ra || ra->size() != 2) in_.fail(a->get(static_cast<std::size_t>(d)), dk, "expected [lo, hi]");
          ph.remove_lo[d] = in_.number(*ra->get(0), dk + "[0]");
          ph.remove_hi[d] = in_.number(*ra->get(1), dk + "[1]");
          if (!(ph.remove_hi[d] >= ph.remove_lo[d]))
            in_.fail(ra, dk, "the upper bound must not be below the lower bound");
        }
        ph.remove_grains = true;
      }
      if (const toml::node* rs = t.get("reset_strain")) ph.reset_strain = in_.boolean(*rs, p + ".reset_strain");
      if (const toml::node* ib = t.get("install_bonds")) {
        ph.install_bonds = in_.boolean(*ib, p + ".install_bonds");
        if (ph.install_bonds && !s_.bond) in_.fail(ib, p + ".install_bonds", "the scene has no [bond] section");
        if (s_.bond) {
          ph.bond_gap = s_.bond->install_gap;
          ph.bond_group = s_.bond->install_group;
        }
      }
      if (const toml::node* g = t.get("grow")) grow(*g, p + ".grow", ph);
      if (const toml::node* m = t.get("membrane")) ph.membrane = read_phase_membrane(in_, *m, p + ".membrane");
      if (const toml::node* c = t.get("periodic_cell"))
        ph.periodic_cell = read_phase_periodic_cell(in_, *c, p + ".periodic_cell", s_);
      if (const toml::node* wn = t.get("wall")) {
        const toml::array* wa = wn->as_array();
        if (!wa || !wa->is_array_of_tables())
          in_.fail(wn, p + ".wall", "expected an array of tables: write each change as [[phase.wall]]");
        for (std::size_t j = 0; j < wa->size(); ++j) {
          const toml::table& wt = *wa->get(j)->as_table();
          const std::string wp = p + ".wall[" + std::to_string(j) + "]";
          in_.check_keys({&wt, wp}, {"name", "translate", "servo", "fixed", "position"});
          const toml::node* nm = wt.get("name");
          if (!nm) in_.fail(&wt, wp + ".name", "required key missing (a wall name or a list of names)");
          std::vector<std::string> names;
          if (const toml::array* na = nm->as_array()) {
            for (std::size_t q = 0; q < na->size(); ++q) names.push_back(in_.string(*na->get(q), wp + ".name"));
          } else {
            names.push_back(in_.string(*nm, wp + ".name"));
          }
          WallChange wc;
          if (const toml::node* pn = wt.get("position")) wc.position = in_.number(*pn, wp + ".position");
          wc.set_motion = motion(wt, wp, wc.motion);
          if (!wc.set_motion && !wc.position)
            in_.fail(&wt, wp, "give one of translate, servo and fixed, or a position");
          for (const auto& name : names) {
            if (std::none_of(s_.walls.begin(), s_.walls.end(), [&](const WallSpec& w) { return w.name == name; }))
              in_.fail(nm, wp + ".name", "no [[wall]] is named \"" + name + "\"");
            wc.wall = name;
            wc.where = in_.where(&wt) + ": " + wp;
            ph.walls.push_back(wc);
          }
        }
      }
      if (const toml::node* gn = t.get("group")) groups(*gn, p, ph);
      read_phase_contact(in_, t, p, scene, contact_state, ph);  // io/scene_phase_contact.hpp
      s_.phases.push_back(ph);
    }
  }

 private:
  const TomlAccess& in_;
  Scene& s_;
};

}  // namespace

void read_walls_and_phases(const TomlAccess& in, const toml::table& root, Scene& scene) {
  WallReader r(in, scene);
  if (const toml::node* w = root.get("wall")) r.walls(*w);
  if (const toml::node* p = root.get("phase")) r.phases(*p);
}

}  // namespace kdem
