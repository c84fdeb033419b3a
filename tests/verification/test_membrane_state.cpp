// Membrane and sample-stress features around the membrane stage:
//  - average stress (boundary/sample_stress.hpp): a simple cubic lattice of overlapping grains
//    gives sigma_aa = (contacts along a) k_n delta s / V (closed form), no shear, and the thermo
//    columns stress_xx.. mean_stress, sample_volume;
//  - wall stresses divide by the current contact area: side walls that move change the top
//    wall's area (product of the current wall distances), and on axes a membrane holds, the
//    area is the grains' current extent;
//  - MembraneStage::save_state / load_state: everything to continue bit-for-bit, also between
//    two tessellations (library round trip and, with HDF5, a checkpoint restart mid-cycle);
//  - [[phase]] membrane = { pressure, enabled }: pressures change between phases and follow
//    expressions of phase_time / phase_step; errors name the key.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/membrane_stage.hpp"
#include "boundary/phase.hpp"
#include "boundary/sample_stress.hpp"
#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;
using Catch::Matchers::ContainsSubstring;

namespace {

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
  bool operator==(const MemoryState& o) const { return d == o.d && n == o.n && s == o.s; }
};

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

// A scene with explicit grains (positions, radii), Hooke contacts, no gravity.
std::string scene_text(const std::vector<std::array<double, 3>>& x, const std::vector<double>& r,
                       const std::string& box, const std::string& extra, double gamma_n = 0.0) {
  std::ostringstream s;
  s << "[run]\ndt = 1e-6\nsteps = 100\nthermo_every = 10\n"
    << "[domain]\nbox = " << box << "\nperiodic = [false, false, false]\ngravity = [0.0, 0.0, 0.0]\n"
    << "[[material]]\nname = \"glass\"\ndensity = 2500.0\nyoungs_modulus = 7e10\npoisson_ratio = 0.25\nfriction = 0.3\n"
    << "[contact]\nlaw = \"hooke\"\nkn = 1.0e4\nkt = 2.0e3\ngamma_n = " << num(gamma_n) << "\ngamma_t = 0.0\n"
    << "[grains]\nmaterial = \"glass\"\npositions = [";
  for (std::size_t i = 0; i < x.size(); ++i)
    s << (i ? ", " : "") << "[" << num(x[i][0]) << ", " << num(x[i][1]) << ", " << num(x[i][2]) << "]";
  s << "]\nradii = [";
  for (std::size_t i = 0; i < r.size(); ++i) s << (i ? ", " : "") << num(r[i]);
  s << "]\n" << extra;
  return s.str();
}

std::string wall(const char* name, const char* axis, const char* side, double pos, const std::string& motion = "") {
  return std::string("[[wall]]\nname = \"") + name + "\"\naxis = \"" + axis + "\"\nside = \"" + side +
         "\"\nposition = " + num(pos) + "\n" + motion;
}

double column(const ThermoValues& row, const std::string& name) {
  for (const auto& kv : row)
    if (kv.first == name) return kv.second;
  FAIL("no thermo column " << name);
  return 0;
}

// n^3 simple cubic lattice, spacing s, radius R, shifted by x0.
void cubic(int n, double s, double R, double x0, std::vector<std::array<double, 3>>& x, std::vector<double>& r,
           double shake = 0, std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        x.push_back({x0 + i * s + shake * u(rng), x0 + j * s + shake * u(rng), x0 + k * s + shake * u(rng)});
        r.push_back(R);
      }
}

}  // namespace

TEST_CASE("average stress of a simple cubic lattice = closed form (contacts x k_n delta x spacing / V)",
          "[membrane][stress]") {
  const int n = 4;
  const double R = 1e-3, delta = 2e-5, s = 2 * R - delta;
  std::vector<std::array<double, 3>> x;
  std::vector<double> r;
  cubic(n, s, R, 0.01, x, r);
  // Six fixed walls far from the grains: V = the walls' box (0.03 x 0.03 x 0.03).
  std::string walls = wall("xlo", "x", "lo", 0.0) + wall("xhi", "x", "hi", 0.03) + wall("ylo", "y", "lo", 0.0) +
                      wall("yhi", "y", "hi", 0.03) + wall("zlo", "z", "lo", 0.0) + wall("zhi", "z", "hi", 0.03);
  const Scene scene =
      read_scene_text(scene_text(x, r, "[[-0.01, 0.04], [-0.01, 0.04], [-0.01, 0.04]]", walls, 50.0), "stress.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  const auto* stage = sim->find_stage<SampleStressStage>();
  REQUIRE(stage != nullptr);
  double V = 0;
  const auto sig = stage->stress(*sim, &V);
  CHECK(V == Approx(0.03 * 0.03 * 0.03).epsilon(1e-12));
  const double expect = n * n * (n - 1) * 1.0e4 * delta * s / V;  // grains at rest: no dashpot force
  for (int a = 0; a < 3; ++a) {
    CHECK(sig[4 * a] == Approx(expect).epsilon(1e-9));
    for (int b = 0; b < 3; ++b)
      if (a != b) CHECK(std::fabs(sig[3 * a + b]) < 1e-9 * expect);
  }
  const ThermoValues row = sim->thermo_values();
  CHECK(column(row, "stress_xx") == Approx(expect).epsilon(1e-9));
  CHECK(column(row, "mean_stress") == Approx(expect).epsilon(1e-9));
  CHECK(column(row, "sample_volume") == Approx(V).epsilon(1e-12));
  // Stretched along x only (spacing 2R + gap along x: no x contacts): sigma_xx = 0, others equal.
  std::vector<std::array<double, 3>> x2;
  std::vector<double> r2;
  cubic(n, s, R, 0.01, x2, r2);
  for (std::size_t i = 0; i < x2.size(); ++i) x2[i][0] = 0.01 + (x2[i][0] - 0.01) * (2 * R + 1e-5) / s;
  const Scene scene2 =
      read_scene_text(scene_text(x2, r2, "[[-0.01, 0.04], [-0.01, 0.04], [-0.01, 0.04]]", walls), "stress2.toml");
  auto sim2 = build_simulation(scene2);
  sim2->setup();
  const auto sig2 = sim2->find_stage<SampleStressStage>()->stress(*sim2);
  CHECK(std::fabs(sig2[0]) < 1e-12 * expect);
  CHECK(sig2[4] == Approx(expect).epsilon(1e-9));
  CHECK(sig2[8] == Approx(expect).epsilon(1e-9));
}

TEST_CASE("wall stress divides by the current contact area: moving side walls, membrane sides",
          "[membrane][walls][stress]") {
  // One grain pressed against the top wall; the four side walls move outwards at 0.5 m/s.
  const double R = 1e-3;
  std::vector<std::array<double, 3>> x = {{0.01, 0.01, 0.02 - R + 1e-5}};
  std::vector<double> r = {R};
  std::string walls = wall("xlo", "x", "lo", 0.0, "translate = [-2.0, 0.0, 0.0]\n") +
                      wall("xhi", "x", "hi", 0.02, "translate = [2.0, 0.0, 0.0]\n") +
                      wall("ylo", "y", "lo", 0.0, "translate = [0.0, -1.0, 0.0]\n") +
                      wall("yhi", "y", "hi", 0.02, "translate = [0.0, 1.0, 0.0]\n") + wall("zhi", "z", "hi", 0.02);
  const Scene scene =
      read_scene_text(scene_text(x, r, "[[-0.05, 0.07], [-0.05, 0.07], [-0.05, 0.07]]", walls), "area.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  for (int s = 0; s < 30; ++s) sim->step();  // the grain stays in contact (~45 steps)
  auto* w = sim->find_stage<WallStageBase>();
  const int top = w->find("zhi");
  const double t = sim->time();
  // Independent: the walls' positions from their speeds.
  const double lx = 0.02 + 2 * 2.0 * t, ly = 0.02 + 2 * 1.0 * t;
  CHECK(w->face_area(top) == Approx(lx * ly).epsilon(1e-9));
  REQUIRE(w->normal_force(top) > 0);
  CHECK(w->stress(top) == Approx(w->normal_force(top) / (lx * ly)).epsilon(1e-9));
  const ThermoValues row = sim->thermo_values();
  CHECK(column(row, "zhi_stress") == Approx(w->normal_force(top) / (lx * ly)).epsilon(1e-9));
  CHECK(w->face_area(w->find("xhi")) == Approx(ly * 0.12).epsilon(1e-9));  // no z pair: the box height

  // A membrane on x and y: the top wall's area is the grains' extent there (side walls far away).
  std::vector<std::array<double, 3>> x2;
  std::vector<double> r2;
  cubic(3, 2 * R, R, 0.005, x2, r2);
  std::string walls2 = wall("xlo", "x", "lo", -0.04) + wall("xhi", "x", "hi", 0.06) + wall("ylo", "y", "lo", -0.04) +
                       wall("yhi", "y", "hi", 0.06) + wall("zlo", "z", "lo", 0.005 - R) +
                       wall("zhi", "z", "hi", 0.005 + 2 * 2 * R + R - 1e-5);
  const std::string mem = "[membrane]\ncontainer = \"auto\"\npressure = [1000.0, 1000.0, \"none\"]\nupdate_every = 1\n";
  const Scene scene2 =
      read_scene_text(scene_text(x2, r2, "[[-0.05, 0.07], [-0.05, 0.07], [-0.05, 0.07]]", walls2 + mem), "area2.toml");
  auto sim2 = build_simulation(scene2);
  sim2->setup();
  auto* w2 = sim2->find_stage<WallStageBase>();
  auto* m2 = sim2->find_stage<MembraneStage>();
  const int top2 = w2->find("zhi");
  const double ex = m2->grain_extent(0), ey = m2->grain_extent(1);
  CHECK(ex == Approx(2 * 2 * R + 2 * R).epsilon(1e-12));
  CHECK(w2->face_area(top2) == Approx(ex * ey).epsilon(1e-12));
  REQUIRE(w2->normal_force(top2) > 0);
  CHECK(w2->stress(top2) == Approx(w2->normal_force(top2) / (ex * ey)).epsilon(1e-12));
  // The membrane switched off by a phase: the walls' box again.
  m2->set_enabled(false);
  sim2->step();
  CHECK(w2->face_area(top2) == Approx(0.1 * 0.1).epsilon(1e-12));
}

namespace {

// A shaken cubic block of 125 grains under a membrane on all sides, update_every = 7 (or as given).
Scene membrane_scene(const std::string& extra = "", const std::string& membrane_keys = "", int update_every = 7) {
  std::vector<std::array<double, 3>> x;
  std::vector<double> r;
  cubic(5, 1.98e-3, 1e-3, 0.01, x, r, 5e-5, 3);
  for (std::size_t i = 0; i < r.size(); ++i) r[i] *= 1.0 - 0.05 * ((i * 7) % 5) / 5.0;
  const std::string mem =
      "[membrane]\ncontainer = \"auto\"\npressure = [2000.0, \"1500.0 + 1e6 * time\", 1000.0]\n"
      "update_every = " +
      std::to_string(update_every) + "\n" + membrane_keys;
  return read_scene_text(scene_text(x, r, "[[-0.01, 0.04], [-0.01, 0.04], [-0.01, 0.04]]", mem + extra, 20.0),
                         "membrane_state.toml");
}

std::vector<double> grain_state(const Simulation& sim) {
  const auto& p = sim.particles();
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
  auto f = Kokkos::create_mirror_view_and_copy(HostSpace(), p.f);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::vector<std::pair<tag_t, int>> order;
  for (int i = 0; i < p.n_local; ++i) order.push_back({tag(i), i});
  std::sort(order.begin(), order.end());
  std::vector<double> out;
  for (auto& o : order)
    for (int c = 0; c < 3; ++c) out.insert(out.end(), {x(o.second, c), v(o.second, c), f(o.second, c)});
  return out;
}

}  // namespace

TEST_CASE("membrane state round-trips through save_state / load_state between two updates", "[membrane][checkpoint]") {
  const Scene scene = membrane_scene();
  auto a = build_simulation(scene);
  a->setup();
  for (int s = 0; s < 24; ++s) a->step();  // last update at step 21: 3 steps into the cycle
  auto* ma = a->find_stage<MembraneStage>();
  ma->set_pressure(2, MembranePressure{MembranePressure::Kind::expression, 0, "900 + phase_step"}, "test");
  a->step();
  MemoryState sa;
  ma->save_state(sa);
  CHECK(sa.n.at("last_update_step").at(0) == 21);

  auto b = build_simulation(scene);
  b->setup();
  auto* mb = b->find_stage<MembraneStage>();
  mb->load_state(sa);
  MemoryState sb;
  mb->save_state(sb);
  CHECK(sb == sa);
  CHECK(mb->settings().pressure[2].kind == MembranePressure::Kind::expression);
  CHECK(mb->settings().pressure[2].expression == "900 + phase_step");
  for (int side = 0; side < 6; ++side) {
    CHECK(mb->side_force(side) == ma->side_force(side));
    CHECK(mb->projected_area(side) == ma->projected_area(side));
  }
  CHECK(mb->sample_volume() == ma->sample_volume());
  CHECK(mb->faces() == ma->faces());
  // A checkpoint of another kind (a missing dataset) is an InputError.
  MemoryState bad = sa;
  bad.d.erase("figures");
  CHECK_THROWS_AS(mb->load_state(bad), std::exception);
}

TEST_CASE("checkpoint restart between two membrane updates continues bit-for-bit", "[membrane][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5 checkpoints");
  const Scene scene = membrane_scene();
  const std::string path = test::scratch_path("kdem_membrane_restart.h5").string();
  auto a = build_simulation(scene);
  a->setup();
  for (int s = 0; s < 31; ++s) a->step();  // updates at 28 and 35: restart 3 steps into a cycle
  a->rebuild_now();
  write_checkpoint(path, *a, scene);
  const ThermoValues row_a0 = a->thermo_values();
  for (int s = 0; s < 20; ++s) a->step();
  const ThermoValues row_a = a->thermo_values();

  auto b = build_simulation(scene);
  read_checkpoint(path, *b, scene);
  const ThermoValues row_b0 = b->thermo_values();
  CHECK(row_b0 == row_a0);
  for (int s = 0; s < 20; ++s) b->step();
  CHECK(b->current_step() == a->current_step());
  CHECK(grain_state(*b) == grain_state(*a));
  const ThermoValues row_b = b->thermo_values();
  REQUIRE(row_b.size() == row_a.size());
  for (std::size_t c = 0; c < row_a.size(); ++c) {
    INFO(row_a[c].first);
    CHECK(row_b[c].second == row_a[c].second);
  }
  CHECK(b->find_stage<MembraneStage>()->updates() == a->find_stage<MembraneStage>()->updates());
  std::remove(path.c_str());
}

TEST_CASE("membrane at update_every = 1: reusing the first cells' candidates changes nothing (bit for bit)",
          "[membrane]") {
  // MembraneStage::set_reuse (TessellationOptions::reuse_skin): the same run with every first
  // cell searched at every update must give the same grains and side forces, bit for bit.
  const Scene scene = membrane_scene("", "", 1);
  auto a = build_simulation(scene);
  auto b = build_simulation(scene);
  auto* ma = a->find_stage<MembraneStage>();
  auto* mb = b->find_stage<MembraneStage>();
  REQUIRE(ma != nullptr);
  REQUIRE(mb != nullptr);
  mb->set_reuse(false);
  a->setup();
  b->setup();
  for (int s = 0; s < 60; ++s) {
    a->step();
    b->step();
  }
  CHECK(grain_state(*a) == grain_state(*b));
  for (int side = 0; side < 6; ++side) CHECK(ma->side_force(side) == mb->side_force(side));
  CHECK(ma->faces() == mb->faces());
  CHECK(ma->updates() == mb->updates());
  std::printf("update_every = 1, 60 steps: %ld first cells from their cache, %ld caches short, %ld new epochs\n",
              ma->cells_reused(), ma->reuse_fallbacks(), ma->reuse_resets());
  CHECK(ma->cells_reused() > 0);
  CHECK(mb->cells_reused() == 0);
}

TEST_CASE("[[phase]] membrane keys: pressures change between phases and follow expressions", "[membrane][phase]") {
  const std::string phases =
      "[[phase]]\nname = \"off\"\nsteps = 5\n"
      "[[phase]]\nname = \"on\"\nsteps = 6\nmembrane = { enabled = true }\n"
      "[[phase]]\nname = \"ramp\"\nsteps = 8\nmembrane = { pressure = [\"3000 + 100 * phase_step\", 500.0, \"none\"] }\n"
      "[[phase]]\nname = \"release\"\nsteps = 3\nmembrane = { enabled = false }\n";
  const Scene scene = membrane_scene(phases, "enabled = false\n");
  REQUIRE(scene.phases.size() == 4);
  REQUIRE(scene.phases[2].membrane);
  CHECK(scene.phases[2].membrane->pressure);
  CHECK(!scene.phases[2].membrane->enabled);
  CHECK(scene.phases[1].membrane->enabled.value() == true);
  auto sim = build_simulation(scene);
  sim->setup();
  auto* m = sim->find_stage<MembraneStage>();
  PhaseRunner runner(*sim, sim->find_stage<WallStageBase>(), scene.phases);
  std::vector<std::array<double, 3>> p;  // pressures used at each step
  std::vector<double> fx;
  while (runner.before_step()) {
    sim->step();
    p.push_back({m->pressure(0), m->pressure(1), m->pressure(2)});
    fx.push_back(m->side_force(1));
    runner.after_step();
  }
  REQUIRE(p.size() == 22);
  for (int s = 0; s < 5; ++s) CHECK(p[s] == std::array<double, 3>{0, 0, 0});  // off
  for (int s = 5; s < 11; ++s) {                                              // on: the scene's pressures
    CHECK(p[s][0] == 2000.0);
    CHECK(p[s][1] == Approx(1500.0 + 1e6 * (s * 1e-6)).epsilon(1e-12));  // time at the start of step s
    CHECK(p[s][2] == 1000.0);
    CHECK(fx[s] > 0);
  }
  for (int s = 11; s < 19; ++s) {  // ramp: phase_step counts from the phase start
    CHECK(p[s][0] == Approx(3000.0 + 100.0 * (s - 11)).epsilon(1e-12));
    CHECK(p[s][1] == 500.0);
    CHECK(p[s][2] == 0.0);
  }
  CHECK(m->projected_area(4) == 0.0);  // z: "none", no faces after the ramp's update
  for (int s = 19; s < 22; ++s) CHECK(p[s] == std::array<double, 3>{0, 0, 0});

  // Errors name the key.
  CHECK_THROWS_WITH(membrane_scene("[[phase]]\nsteps = 5\nmembrane = { presure = [1.0, 1.0, 1.0] }\n"),
                    ContainsSubstring("phase[0].membrane.presure: unknown key"));
  CHECK_THROWS_WITH(membrane_scene("[[phase]]\nsteps = 5\nmembrane = { pressure = [1.0, 1.0] }\n"),
                    ContainsSubstring("phase[0].membrane.pressure"));
  CHECK_THROWS_WITH(membrane_scene("[[phase]]\nsteps = 5\nmembrane = { enabled = 1 }\n"),
                    ContainsSubstring("phase[0].membrane.enabled: expected true or false"));
  CHECK_THROWS_WITH(membrane_scene("[[phase]]\nsteps = 5\nmembrane = {}\n"),
                    ContainsSubstring("phase[0].membrane: give pressure, enabled or both"));
  // A phase membrane without [membrane]: refused when the phases are set up (kdem check, run).
  std::vector<std::array<double, 3>> x = {{0.01, 0.01, 0.01}};
  const Scene nomem = read_scene_text(scene_text(x, {1e-3}, "[[0.0, 0.02], [0.0, 0.02], [0.0, 0.02]]",
                                                 "[[phase]]\nsteps = 5\nmembrane = { enabled = true }\n"),
                                      "nomem.toml");
  auto s2 = build_simulation(nomem);
  CHECK_THROWS_WITH(
      PhaseRunner(*s2, nullptr, nomem.phases),
      ContainsSubstring("nomem.toml:") && ContainsSubstring("phase[0].membrane: the scene has no [membrane]"));
}
