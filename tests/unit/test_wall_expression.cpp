// Wall-related units: target expressions (muparser), their errors, wall stage validation, grain
// removal and phase sequencing.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include "../verification/wall_harness.hpp"
#include "boundary/expression.hpp"
#include "boundary/grain_removal.hpp"
#include "boundary/phase.hpp"
#include "core/error.hpp"
#include "core/state_io.hpp"

#include <map>

using namespace kdem;
using namespace kdem::walltest;
using Catch::Approx;
using Catch::Matchers::ContainsSubstring;

TEST_CASE("expressions read variables by name; dots inside names read as '_'", "[unit][walls]") {
  CHECK(normalise_expression_names("(yhi.pos - ylo.pos) * 1.5e-3 + x.y.z") == "(yhi_pos - ylo_pos) * 1.5e-3 + x_y_z");
  CHECK(normalise_expression_names("2.5*time+.5") == "2.5*time+.5");
  ExpressionVariables v;
  v.define("time", 0.5);
  v.define("xhi_pos", 0.02);
  v.define("xlo_pos", 0.01);
  Expression e("200e3 * time * (xhi.pos - xlo_pos)", "wall[0].servo.stress", v);
  CHECK(e.eval() == Approx(200e3 * 0.5 * 0.01));
  v.set("time", 1.0);
  CHECK(e.eval() == Approx(200e3 * 1.0 * 0.01));
  Expression cond("time >= 1 && xhi_pos < 0.03", "phase[0].until", v);
  CHECK(cond.eval() == 1.0);
  v.set("time", 0.9);
  CHECK(cond.eval() == 0.0);
}

TEST_CASE("expression errors are InputErrors naming the key and muparser's message", "[unit][walls]") {
  ExpressionVariables v;
  v.define("time");
  try {
    Expression("200e3 * tme", "wall[2].servo.stress", v);
    FAIL("no error");
  } catch (const InputError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK_THAT(m, ContainsSubstring("wall[2].servo.stress") && ContainsSubstring("tme") &&
                      ContainsSubstring("known variables: time"));
  }
  CHECK_THROWS_AS(Expression("(1 + ", "k", v), InputError);
}

TEST_CASE("wall stage validation names the wall and key", "[unit][walls]") {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e4;
  auto bad = [&](std::vector<WallSpec> w, const std::string& needle) {
    try {
      make_wall_stage(c, mats, w);
      FAIL("no error");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK_THAT(std::string(e.what()), ContainsSubstring(needle));
    }
  };
  bad({wall("a", 2, WallSide::lo, 0), wall("a", 2, WallSide::hi, 1)}, "defined twice");
  bad({wall("1a", 2, WallSide::lo, 0)}, "not a valid wall name");
  WallSpec s = wall("top", 2, WallSide::hi, 1);
  s.motion.mode = WallMode::servo;
  s.motion.servo.stress = "1e3 * time";
  bad({s}, "max_speed: required");
  s.motion.servo.max_speed = 0.1;
  s.motion.servo.force = "3";
  bad({s}, "exactly one of force and stress");
  s.motion.servo.force = "";
  s.motion.servo.stress = "1e3 * bottom_pos";
  bad({s}, "test: wall top.servo.stress");
  s.motion.servo.stress = "1e3 * time";
  s.motion.servo.gain_auto = false;
  s.motion.servo.gain = -1;
  bad({s}, "gain");
  WallSpec m = wall("top", 2, WallSide::hi, 1, 3);
  bad({m}, "material");
}

TEST_CASE("remove_grains_in_box keeps the other grains, in order, with their aux columns", "[unit][walls]") {
  DomainSettings dom;
  dom.lo = {0, 0, 0};
  dom.hi = {1, 1, 1};
  RunSettings run;
  Simulation sim(dom, run);
  GrainSet g;
  g.resize(10);
  for (int i = 0; i < 10; ++i) {
    g.x[i] = 0.5;
    g.y[i] = 0.5;
    g.z[i] = 0.05 + 0.1 * i;
    g.radius[i] = 0.01;
    g.tag[i] = 100 + i;
  }
  load_grains(sim.particles(), g, {1000.0});
  Particles& p = sim.particles();
  const int col = p.add_aux("test", 2);
  auto aux = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
  for (int i = 0; i < 10; ++i) aux(i, col + 1) = i;
  Kokkos::deep_copy(p.aux, aux);
  const int removed = remove_grains_in_box(p, {0, 0, 0.52}, {1, 1, 1});
  CHECK(removed == 5);
  CHECK(p.n_local == 5);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  auto z = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  aux = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
  for (int i = 0; i < 5; ++i) {
    CHECK(tag(i) == 100 + i);
    CHECK(z(i, 2) == Approx(0.05 + 0.1 * i));
    CHECK(aux(i, col + 1) == i);
  }
  CHECK(remove_grains_in_box(p, {0, 0, 0.9}, {1, 1, 1}) == 0);
}

TEST_CASE("phases run in order, end after their steps or when until holds, and change walls", "[unit][walls]") {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e4;
  DomainSettings dom;
  dom.lo = {0, 0, 0};
  dom.hi = {0.01, 0.01, 0.02};
  auto ws = make_wall_sim(dom, 1e-6, lattice(2, 2e-3, 5e-4, 0, 1, 2e-3), c, mats, box_walls(dom.lo, dom.hi));
  std::vector<PhaseSpec> phases(3);
  phases[0].name = "move";
  phases[0].steps = 1000;
  phases[0].until = "zhi_position <= 0.0199";
  phases[0].check_every = 1;
  WallChange wc;
  wc.wall = "zhi";
  wc.motion.mode = WallMode::translate;
  wc.motion.velocity = Vec3{0, 0, -1.0};
  phases[0].walls = {wc};
  phases[1].name = "stop";
  phases[1].steps = 50;
  wc.motion = WallMotion();
  phases[1].walls = {wc};
  phases[1].gravity = Vec3{0, 0, -9.81};
  phases[2].name = "trim";
  phases[2].steps = 10;
  phases[2].remove_grains = true;
  phases[2].remove_lo = {0, 0, 0};
  phases[2].remove_hi = {0.01, 0.01, 0.0035};
  PhaseRunner runner(*ws.sim, ws.walls, phases);
  long guard = 0;
  while (runner.before_step() && ++guard < 100000) {
    ws.sim->step();
    runner.after_step();
  }
  REQUIRE(runner.finished());
  const auto& rec = runner.records();
  REQUIRE(rec.size() == 3);
  CHECK(rec[0].reason == "until");
  CHECK(rec[0].end_step == 100);  // 1e-4 m at 1 m/s and dt = 1e-6
  CHECK(rec[1].reason == "steps");
  CHECK(rec[1].end_step - rec[1].start_step == 50);
  CHECK(ws.walls->position(5) == Approx(0.0199).epsilon(1e-9));
  CHECK(ws.sim->domain().settings().gravity.z == -9.81);
  CHECK(rec[2].grains_removed == 4);
  CHECK(ws.sim->particles().n_local == 4);

  std::vector<PhaseSpec> wrong(1);
  wrong[0].steps = 1;
  wrong[0].where = "scene.toml:3:1: phase[0]";
  wrong[0].until = "kinetic_enrgy < 1";
  CHECK_THROWS_WITH(PhaseRunner(*ws.sim, ws.walls, wrong), ContainsSubstring("phase[0].until"));
}

namespace {
// In-memory checkpoint storage (the HDF5 one lives in io/checkpoint).
struct MemoryState : StateWriter, StateReader {
  std::map<std::string, std::vector<double>> d;
  std::map<std::string, std::vector<std::int64_t>> n;
  std::map<std::string, std::string> s;
  void write(const std::string& k, const std::vector<double>& v) override { d[k] = v; }
  void write(const std::string& k, const std::vector<std::int64_t>& v) override { n[k] = v; }
  void attribute(const std::string& k, double v) override { d[k] = {v}; }
  void attribute(const std::string& k, std::int64_t v) override { n[k] = {v}; }
  void attribute(const std::string& k, const std::string& v) override { s[k] = v; }
  bool has(const std::string& k) const override { return d.count(k) || n.count(k) || s.count(k); }
  std::vector<double> read_doubles(const std::string& k) const override { return d.at(k); }
  std::vector<std::int64_t> read_ints(const std::string& k) const override { return n.at(k); }
  double attribute_double(const std::string& k) const override { return d.at(k).at(0); }
  std::int64_t attribute_int(const std::string& k) const override { return n.at(k).at(0); }
  std::string attribute_string(const std::string& k) const override { return s.at(k); }
};
}  // namespace

TEST_CASE("wall stage and phase runner state round-trips through save_state / load_state", "[unit][walls]") {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e4;
  DomainSettings dom;
  dom.lo = {0, 0, 0};
  dom.hi = {0.01, 0.01, 0.02};
  auto make = [&] {
    auto ws = make_wall_sim(dom, 1e-6, lattice(2, 2e-3, 9e-4, 0, 1, 1e-4), c, mats, box_walls(dom.lo, dom.hi));
    return ws;
  };
  std::vector<PhaseSpec> phases(2);
  phases[0].steps = 30;
  phases[1].steps = 1000;
  phases[1].reset_strain = true;
  WallChange wc;
  wc.wall = "zhi";
  wc.motion.mode = WallMode::servo;
  wc.motion.servo.force = "0.5 + 10 * phase_time";
  wc.motion.servo.max_speed = 0.1;
  wc.motion.servo.feed_forward = true;
  phases[1].walls = {wc};
  auto a = make();
  PhaseRunner ra(*a.sim, a.walls, phases);
  for (int s = 0; s < 80 && ra.before_step(); ++s) {
    a.sim->step();
    ra.after_step();
  }
  MemoryState walls_state, phase_state;
  a.walls->save_state(walls_state);
  ra.save_state(phase_state);

  auto b = make();
  b.sim->setup();
  PhaseRunner rb(*b.sim, b.walls, phases);
  rb.load_state(phase_state);  // re-applies the motions of the phases begun so far
  b.walls->load_state(walls_state);
  CHECK(rb.current_name() == ra.current_name());
  REQUIRE(rb.records().size() == 2);
  CHECK(rb.records()[0].end_step == 30);
  for (int k = 0; k < 6; ++k) {
    CHECK(b.walls->position(k) == a.walls->position(k));
    CHECK(b.walls->velocity(k).z == a.walls->velocity(k).z);
    CHECK(b.walls->normal_force(k) == a.walls->normal_force(k));
    CHECK(b.walls->target(k) == a.walls->target(k));
    CHECK(b.walls->spec(k).motion.mode == a.walls->spec(k).motion.mode);
  }
  CHECK(b.walls->volumetric_strain() == a.walls->volumetric_strain());
  CHECK(a.walls->spec(5).motion.mode == WallMode::servo);
  // A scene with another number of walls is refused.
  auto other = make_wall_stage(c, mats, {wall("floor", 2, WallSide::lo, 0.0)});
  CHECK_THROWS_AS(other->load_state(walls_state), InputError);
}
