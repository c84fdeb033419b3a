// Grain-wall contact against closed forms: a wall is a grain of infinite radius and
// mass (R* = R, m* = m), so the single-sphere-on-a-wall cases below are the two-grain closed
// forms with those substitutions.
//  - Hertz-Mindlin (undamped): restitution 1 and contact time t_c = 2.868 (m^2/(R E*^2 v0))^(1/5)
//  - Hooke with a dashpot: restitution e = exp(-beta pi / omega_d), beta = gamma_n / 2,
//    omega_d = sqrt(k_n/m - beta^2)
//  - a sphere sliding without spin on a floor ends rolling without slip at v = 5/7 v0
//  - per-grain-per-wall history survives neighbour rebuilds bit for bit
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <cstring>
#include <map>

#include "wall_harness.hpp"

using namespace kdem;
using namespace kdem::walltest;
using Catch::Approx;

namespace {

DomainSettings open_box(real L) {
  DomainSettings d;
  d.lo = {-L, -L, -0.2 * L};
  d.hi = {L, L, L};
  return d;
}

struct Bounce {
  double v_after = 0;   // z velocity after separation
  double duration = 0;  // contact time (interpolated at overlap 0)
  double peak_force = 0;
};

// Grain touching a floor wall (z = 0) at t = 0, moving down at v0.
Bounce bounce(const ContactSettings& c, const MaterialList& mats, real R, real v0, real dt) {
  auto ws = make_wall_sim(open_box(20 * R), dt, single_grain({0, 0, R}, R, {0, 0, -v0}), c, mats,
                          {wall("floor", 2, WallSide::lo, 0.0)});
  Simulation& sim = *ws.sim;
  Bounce b;
  double prev = 0;
  for (long s = 1; s < 10000000; ++s) {
    sim.step();
    Host h(sim.particles());
    const double delta = R - h.x(0, 2);
    b.peak_force = std::max(b.peak_force, static_cast<double>(ws.walls->normal_force(0)));
    if (prev > 0 && delta <= 0) {
      b.duration = (s - 1) * dt + dt * prev / (prev - delta);
      sim.step();  // out of contact: the velocity no longer changes
      Host h2(sim.particles());
      b.v_after = h2.v(0, 2);
      break;
    }
    prev = delta;
  }
  return b;
}

}  // namespace

TEST_CASE("hertz-mindlin sphere on a wall: restitution 1 and Hertz contact time", "[verification][walls]") {
  const real E = 70e9, nu = 0.25, rho = 2500, R = 0.005, v0 = 1.0;
  MaterialList mats = {material("glass", E, nu, rho, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hertz_mindlin;
  const real m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  const real E_star = 1.0 / (2 * (1 - nu * nu) / E);  // grain and wall of the same material
  const real tc = 2.868 * std::pow(m * m / (R * E_star * E_star * v0), 0.2);
  const Bounce b = bounce(c, mats, R, v0, tc / 2000);
  INFO("v_after " << b.v_after << " duration " << b.duration << " closed form " << tc);
  CHECK(b.v_after / v0 == Approx(1.0).margin(1e-4));
  CHECK(b.duration == Approx(tc).epsilon(0.005));
  // Peak force (4/3) E* sqrt(R) delta_max^1.5 with delta_max = (15 m v0^2 / (16 E* sqrt(R)))^(2/5)
  const real dmax = std::pow(15 * m * v0 * v0 / (16 * E_star * std::sqrt(R)), 0.4);
  CHECK(b.peak_force == Approx(4.0 / 3.0 * E_star * std::sqrt(R) * std::pow(dmax, 1.5)).epsilon(0.005));
}

TEST_CASE("hooke sphere on a wall: damped restitution exp(-beta pi / omega_d)", "[verification][walls]") {
  const real rho = 2500, R = 0.005, v0 = 0.5, kn = 1e5, gamma_n = 2000;
  MaterialList mats = {material("glass", 70e9, 0.25, rho, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = kn;
  c.kt = 2.0 / 7.0 * kn;
  c.gamma_n = gamma_n;
  c.gamma_t = 0;
  const real m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  const real beta = gamma_n / 2, wd = std::sqrt(kn / m - beta * beta);
  const real e = std::exp(-beta * M_PI / wd);
  const Bounce b = bounce(c, mats, R, v0, (M_PI / wd) / 4000);
  INFO("restitution " << b.v_after / v0 << " closed form " << e << "; duration " << b.duration << " vs " << M_PI / wd);
  CHECK(b.v_after / v0 == Approx(e).epsilon(0.01));
  CHECK(b.duration == Approx(M_PI / wd).epsilon(0.01));
}

TEST_CASE("sphere sliding on a wall ends rolling without slip at 5/7 v0", "[verification][walls]") {
  const real rho = 2500, R = 0.005, v0 = 1.0, kn = 1e5, mu = 0.3, g = 9.81;
  MaterialList mats = {material("glass", 70e9, 0.25, rho, mu)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = kn;
  c.kt = 2.0 / 7.0 * kn;
  c.gamma_n = 500;
  c.gamma_t = 100;
  const real m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  DomainSettings dom = open_box(100 * R);
  dom.lo[0] = -0.05;
  dom.hi[0] = 0.5;
  dom.gravity = Vec3{0, 0, -g};
  const real dt = 1e-5;
  auto ws = make_wall_sim(dom, dt, single_grain({0, 0, R - m * g / kn}, R, {v0, 0, 0}), c, mats,
                          {wall("floor", 2, WallSide::lo, 0.0)});
  const real t_roll = 2 * v0 / (7 * mu * g);  // closed form: slip ends at this time
  const long steps = static_cast<long>(2 * t_roll / dt);
  double t_stick = -1;
  const auto& p = ws.sim->particles();
  auto hv = Kokkos::create_mirror_view(p.v);
  auto hw = Kokkos::create_mirror_view(p.w);
  for (long s = 1; s <= steps; ++s) {
    ws.sim->step();
    if (t_stick >= 0 || s % 20 != 0) continue;  // slip end resolved to 20 dt = 0.2 % of t_roll
    Kokkos::deep_copy(hv, p.v);
    Kokkos::deep_copy(hw, p.w);
    if (std::fabs(hv(0, 0) - hw(0, 1) * R) < 1e-3 * v0) t_stick = s * dt;
  }
  Host h(ws.sim->particles());
  INFO("v " << h.v(0, 0) << " (5/7 v0 = " << 5.0 / 7.0 * v0 << "), w R " << h.w(0, 1) * R << ", slip ends at "
            << t_stick << " s (closed form " << t_roll << " s)");
  CHECK(h.v(0, 0) == Approx(5.0 / 7.0 * v0).epsilon(0.01));
  CHECK(h.w(0, 1) * R == Approx(5.0 / 7.0 * v0).epsilon(0.01));
  CHECK(t_stick == Approx(t_roll).epsilon(0.02));
  CHECK(std::fabs(h.v(0, 1)) < 1e-12);
}

namespace {

struct Snapshot {
  std::map<tag_t, std::vector<double>> rows;  // tag -> x, v, w, aux
};

Snapshot snapshot(const Simulation& sim) {
  const Particles& p = sim.particles();
  Host h(p);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  Snapshot s;
  for (int i = 0; i < p.n_local; ++i) {
    std::vector<double> r;
    for (int d = 0; d < 3; ++d) r.push_back(h.x(i, d));
    for (int d = 0; d < 3; ++d) r.push_back(h.v(i, d));
    for (int d = 0; d < 3; ++d) r.push_back(h.w(i, d));
    for (int c = 0; c < p.aux_columns(); ++c) r.push_back(h.aux(i, c));
    s.rows[tag(i)] = r;
  }
  return s;
}

}  // namespace

TEST_CASE("per-grain-per-wall history survives neighbour rebuilds bit for bit", "[verification][walls][history]") {
  for (ContactLawKind law : {ContactLawKind::hooke, ContactLawKind::hertz_mindlin}) {
    MaterialList mats = {material("glass", 5e7, 0.25, 2500, 0.4)};
    ContactSettings c;
    c.law = law;
    c.kn = 2e3;
    c.kt = 2.0 / 7.0 * 2e3;
    c.gamma_n = 50;
    c.gamma_t = 10;
    const real R = 1e-3, L = 6e-3;
    DomainSettings dom;
    dom.lo = {0, 0, 0};
    dom.hi = {L, L, 3 * L};
    dom.gravity = Vec3{0, 0, -9.81};
    GrainSet g = lattice(3, 2e-3, R * 0.9, 1e-4, 7, -0.15e-3);  // outer grains touch the walls
    for (std::size_t i = 0; i < g.size(); ++i) {
      g.vx[i] = 0.05 * ((i % 3) - 1.0);
      g.wz[i] = 20.0 * ((i % 2) - 0.5);
    }
    auto run = [&](bool rebuild_every_step) {
      auto walls = box_walls(dom.lo, {L, L, 3 * L});
      walls[4].motion.mode = WallMode::translate;  // the floor slides under the grains
      walls[4].motion.velocity = Vec3{0.02, 0.01, 0};
      auto ws = make_wall_sim(dom, 2e-6, g, c, mats, walls);
      for (int s = 0; s < 600; ++s) {
        if (rebuild_every_step) ws.sim->request_rebuild();
        ws.sim->step();
      }
      return std::make_pair(snapshot(*ws.sim), ws.sim->rebuild_count());
    };
    const auto a = run(false), b = run(true);
    INFO("law " << static_cast<int>(law) << ": rebuilds " << a.second << " vs " << b.second);
    CHECK(b.second > a.second + 500);
    REQUIRE(a.first.rows.size() == b.first.rows.size());
    int nonzero_history = 0;
    bool same = true;
    for (const auto& kv : a.first.rows) {
      const auto& rb = b.first.rows.at(kv.first);
      REQUIRE(rb.size() == kv.second.size());
      for (std::size_t k = 0; k < rb.size(); ++k)
        same = same && std::memcmp(&rb[k], &kv.second[k], sizeof(double)) == 0;
      for (std::size_t k = 9; k < rb.size(); ++k) nonzero_history += kv.second[k] != 0.0;
    }
    CHECK(same);
    CHECK(nonzero_history > 0);  // the comparison covers live wall history
  }
}

// The wall kernel visits only the grains its candidate list holds (boundary/wall_stage.hpp),
// rebuilt at neighbour rebuilds and when a wall has moved more than skin/4. Oracle: after every
// step, each wall's contact count equals a brute-force count over all grains (R - r > 0 at the
// positions and wall positions the step's forces used).
namespace {
std::vector<int> brute_force_contacts(const Simulation& sim, const WallStageBase& walls) {
  const Particles& p = sim.particles();
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
  std::vector<int> n(static_cast<std::size_t>(walls.wall_count()), 0);
  for (int k = 0; k < walls.wall_count(); ++k) {
    const WallSpec& s = walls.spec(k);
    const real sign = s.side == WallSide::lo ? 1 : -1;
    for (int i = 0; i < p.n_local; ++i) n[k] += r(i) - sign * (x(i, s.axis) - walls.position(k)) > 0;
  }
  return n;
}
}  // namespace

TEST_CASE("the wall kernel's grain list misses no contact with moving walls and resting or fast grains",
          "[verification][walls]") {
  MaterialList mats = {material("glass", 5e7, 0.25, 2500, 0.4)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 2e3;
  c.kt = 2.0 / 7.0 * 2e3;
  c.gamma_n = 50;
  const real R = 1e-3;
  SECTION("a lid moving onto a resting grain: no neighbour rebuild, the wall's own refresh finds it") {
    DomainSettings dom;
    dom.lo = {0, 0, 0};
    dom.hi = {0.01, 0.01, 0.01};
    const real skin = 0.1 * R, zg = 0.004, u = 0.05, dt = 2e-4;  // the lid moves skin/10 per step
    auto walls = std::vector<WallSpec>{wall("lid", 2, WallSide::hi, zg + R + 20 * skin)};
    walls[0].motion.mode = WallMode::translate;
    walls[0].motion.velocity = Vec3{0, 0, -u};
    auto ws = make_wall_sim(dom, dt, single_grain({0.005, 0.005, zg}, R), c, mats, walls, std::nullopt, skin);
    ws.sim->setup();
    const long rebuilds0 = ws.sim->rebuild_count();
    long first = -1;
    for (long s = 1; s <= 260 && first < 0; ++s) {
      ws.sim->step();
      const auto n = brute_force_contacts(*ws.sim, *ws.walls);
      REQUIRE(ws.walls->contacts(0) == n[0]);
      if (n[0] > 0) first = s;
    }
    // The face reaches the grain after 20 skins = 200 steps (201: rounding of the position).
    CHECK(first >= 200);
    CHECK(first <= 201);
    CHECK(ws.sim->rebuild_count() == rebuilds0);  // the list was refreshed by the wall's motion alone
    CHECK(ws.walls->normal_force(0) > 0);
  }
  SECTION("27 fast grains in a box whose lid and side close in") {
    const real L = 6e-3;
    DomainSettings dom;
    dom.lo = {0, 0, 0};
    dom.hi = {L, L, 3 * L};
    dom.gravity = Vec3{0, 0, -9.81};
    GrainSet g = lattice(3, 2e-3, R * 0.9, 1e-4, 11);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<real> v(-0.3, 0.3);
    for (std::size_t i = 0; i < g.size(); ++i) {
      g.vx[i] = v(rng);
      g.vy[i] = v(rng);
      g.vz[i] = v(rng);
    }
    auto walls = box_walls(dom.lo, {L, L, 2.5 * L});
    walls[1].motion.mode = WallMode::translate;  // xhi closes in
    walls[1].motion.velocity = Vec3{-0.02, 0, 0};
    walls[5].motion.mode = WallMode::translate;  // the lid comes down
    walls[5].motion.velocity = Vec3{0, 0, -0.2};
    auto ws = make_wall_sim(dom, 2e-6, g, c, mats, walls);
    long contacts = 0;
    for (int s = 0; s < 20000; ++s) {
      ws.sim->step();
      const auto n = brute_force_contacts(*ws.sim, *ws.walls);
      for (int k = 0; k < ws.walls->wall_count(); ++k) {
        INFO("step " << s + 1 << " wall " << ws.walls->spec(k).name);
        REQUIRE(ws.walls->contacts(k) == n[k]);
        contacts += n[k];
      }
    }
    CHECK(contacts > 1000);  // the comparison covers many wall contacts
    CHECK(ws.sim->rebuild_count() > 5);
  }
}
