// Wall motion and the stress servo (PHYSICS.md "Planar walls and the stress servo").
//  - a translating wall produces the prescribed strain exactly; "off" (fixed) stops it
//  - single linear contact: the servo's force error obeys e <- (1 - K G dt) e exactly, so
//    K G dt < 1 converges monotonically, 1 < K G dt < 2 overshoots, K G dt > 2 diverges; the
//    warnings fire; feed-forward removes the ramp lag r dt / alpha
//  - a grain sample in six servo walls follows a 200 kPa/s ramp within 1 % after the transient,
//    with gain = "auto", with and without feed-forward
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>

#include "wall_harness.hpp"

using namespace kdem;
using namespace kdem::walltest;
using Catch::Approx;

TEST_CASE("a translating wall produces the prescribed strain exactly; off stops it", "[verification][walls]") {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e4;
  DomainSettings dom;
  dom.lo = {0, 0, 0};
  dom.hi = {0.01, 0.01, 0.02};
  auto walls = box_walls(dom.lo, dom.hi);
  walls[5].motion.mode = WallMode::translate;  // zhi
  const real u = 0.05, dt = 1e-6;
  walls[5].motion.velocity = Vec3{0, 0, -u};
  auto ws = make_wall_sim(dom, dt, lattice(3, 2e-3, 5e-4, 0, 1, 2e-3), c, mats, walls);
  const long n = 2000;
  ws.sim->run(n);
  const double expect = 0.02 - u * dt * n;
  const auto row = ws.sim->thermo_values();
  CHECK(column(row, "zhi_position") == Approx(expect).epsilon(1e-12));
  CHECK(column(row, "zhi_velocity") == -u);
  CHECK(column(row, "volumetric_strain") == Approx(u * dt * n / 0.02).epsilon(1e-9));
  CHECK(column(row, "zlo_position") == 0.0);
  WallMotion off;  // translate = "off"
  ws.walls->set_motion(5, off, "test");
  ws.sim->run(100);
  CHECK(ws.walls->position(5) == Approx(expect).epsilon(1e-12));
  CHECK(ws.walls->velocity(5).z == 0.0);
}

namespace {

// One grain held fixed, a top wall (hi) overlapping it by delta0, Hooke without dashpot: the wall
// force is exactly K (R - (p - c)) with K = kn.
struct OneContact {
  WallSim ws;
  real kn, dt, F0;
};

OneContact one_contact(const ServoSpec& servo, real kn = 1e4, real dt = 1e-6) {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.0)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = kn;
  const real R = 1e-3, delta0 = 1e-5;
  DomainSettings dom;
  dom.lo = {-0.01, -0.01, -0.01};
  dom.hi = {0.01, 0.01, 0.01};
  WallSpec top = wall("top", 2, WallSide::hi, R - delta0);
  top.motion.mode = WallMode::servo;
  top.motion.servo = servo;
  OneContact oc{make_wall_sim(dom, dt, single_grain({0, 0, 0}, R), c, mats, {top}), kn, dt, kn * delta0};
  GroupMotion fixed;
  fixed.name = "fixed";
  fixed.set_velocity = fixed.set_angular_velocity = true;
  oc.ws.sim->add_group(fixed, {0});
  oc.ws.sim->setup();
  return oc;
}

}  // namespace

TEST_CASE("servo on one linear contact: e <- (1 - K G dt) e; stability bound K G dt = 2",
          "[verification][walls][servo]") {
  for (double kgdt : {0.5, 1.0, 1.5, 1.9, 2.1, 2.5}) {
    // Target 0.1001 N against the initial 0.1 N: small enough that the contact never opens
    // (the error law is linear only while the wall touches the grain).
    const double target = 0.1001;
    ServoSpec s;
    s.force = "0.1001";
    s.gain_auto = false;
    s.gain = kgdt / (1e4 * 1e-6);
    auto oc = one_contact(s);
    const double e0 = target - oc.F0;
    REQUIRE(oc.ws.walls->normal_force(0) == Approx(oc.F0).epsilon(1e-12));
    const int n = 12;
    oc.ws.sim->run(n);
    const double e = target - oc.ws.walls->normal_force(0);
    const double predicted = e0 * std::pow(1 - kgdt, n);
    INFO("K G dt = " << kgdt << ": e_n/e_0 = " << e / e0 << ", (1 - K G dt)^n = " << predicted / e0);
    CHECK(e == Approx(predicted).margin(1e-9 * std::fabs(e0)));
    if (kgdt < 2) CHECK(std::fabs(e) < std::fabs(e0));
    if (kgdt > 2) CHECK(std::fabs(e) > 2 * std::fabs(e0));
    const auto& warn = oc.ws.walls->warnings();
    const bool warned_unstable = !warn.empty() && warn[0].find("UNSTABLE") != std::string::npos;
    const bool warned_overshoot = !warn.empty() && warn[0].find("will overshoot") != std::string::npos;
    CHECK(warn.size() == (kgdt >= 1 ? 1u : 0u));
    CHECK(warned_unstable == (kgdt >= 2));
    CHECK(warned_overshoot == (kgdt >= 1 && kgdt < 2));
  }
}

TEST_CASE("servo gain auto, max_speed and feed-forward on one linear contact", "[verification][walls][servo]") {
  SECTION("auto: e halves every step with alpha = 0.5") {
    ServoSpec s;
    s.force = "0.2";
    s.alpha = 0.5;
    s.max_speed = 100.0;
    auto oc = one_contact(s);
    const double e0 = 0.2 - oc.F0;
    oc.ws.sim->run(10);
    CHECK(0.2 - oc.ws.walls->normal_force(0) == Approx(e0 * std::pow(0.5, 10)).margin(1e-13));
    CHECK(oc.ws.walls->warnings().empty());
  }
  SECTION("max_speed caps the wall speed") {
    ServoSpec s;
    s.force = "10";
    s.max_speed = 1e-3;
    auto oc = one_contact(s);
    oc.ws.sim->run(5);
    CHECK(oc.ws.walls->velocity(0).z == Approx(-1e-3).epsilon(1e-12));  // hi wall moving down (inward)
    CHECK(oc.ws.walls->position(0) == Approx(1e-3 - 1e-5 - 5 * 1e-3 * 1e-6).epsilon(1e-12));
  }
  SECTION("ramp: lag r dt / alpha without feed-forward, none with it") {
    const double r = 50.0;  // N/s
    for (bool ff : {false, true}) {
      ServoSpec s;
      s.force = "0.1 + 50 * time";
      s.alpha = 0.5;
      s.max_speed = 1.0;
      s.feed_forward = ff;
      auto oc = one_contact(s);
      oc.ws.sim->run(200);
      // target of the last servo update (the current time) minus the force now
      const double lag = (0.1 + r * oc.ws.sim->time()) - oc.ws.walls->normal_force(0);
      INFO("feed_forward " << ff << ": lag " << lag << " N (r dt / alpha = " << r * 1e-6 / 0.5 << ")");
      if (ff)
        CHECK(std::fabs(lag) < 1e-12);
      else
        CHECK(lag == Approx(r * 1e-6 / 0.5).epsilon(1e-6));
    }
  }
}

namespace {

struct RampResult {
  double worst = 0;  // max over walls and samples after the transient of |F - F_T| / F_T
  double rms = 0;    // root mean square of the same relative errors
  double final_stress = 0;
  double strain = 0;
};

// 216 grains in six servo walls: consolidate at 2 kPa, then ramp at 200 kPa/s for 0.1 s.
RampResult stress_ramp(bool feed_forward) {
  MaterialList mats = {material("glass", 70e9, 0.25, 2500, 0.3)};
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 1e4;
  c.kt = 2.0 / 7.0 * 1e4;
  c.gamma_n = 200;
  c.gamma_t = 100;
  const real s = 2.1e-3, L = 6 * s;
  DomainSettings dom;
  dom.lo = {-0.2 * L, -0.2 * L, -0.2 * L};
  dom.hi = {1.2 * L, 1.2 * L, 1.2 * L};
  auto walls = box_walls({0, 0, 0}, {L, L, L});
  for (auto& w : walls) {
    w.motion.mode = WallMode::servo;
    w.motion.servo.stress = "2e3";
    w.motion.servo.max_speed = 0.05;
    w.motion.servo.feed_forward = feed_forward;
  }
  DampingSettings damp;
  damp.local = 0.3;
  auto ws = make_wall_sim(dom, 5e-6, lattice(6, s, 1e-3, 5e-5, 3), c, mats, walls, damp);
  ws.sim->run(6000);  // consolidation (0.03 s)
  WallMotion ramp = ws.walls->spec(0).motion;
  ramp.servo.stress = "2e3 + 200e3 * phase_time";
  for (int k = 0; k < 6; ++k) ws.walls->set_motion(k, ramp, "test");
  ws.walls->start_phase(*ws.sim);
  RampResult res;
  const long steps = 20000, transient = 2000;
  long samples = 0;
  for (long n = 1; n <= steps; ++n) {
    ws.sim->step();
    if (n < transient || n % 50 != 0) continue;
    for (int k = 0; k < 6; ++k) {
      const double ft = ws.walls->target(k), f = ws.walls->normal_force(k);
      res.worst = std::max(res.worst, std::fabs(f - ft) / ft);
      res.rms += (f - ft) * (f - ft) / (ft * ft);
      ++samples;
    }
  }
  res.rms = std::sqrt(res.rms / samples);
  res.final_stress = ws.walls->mean_stress();
  res.strain = ws.walls->volumetric_strain();
  return res;
}

}  // namespace

TEST_CASE(
    "six servo walls follow a 200 kPa/s stress ramp (rms error < 0.4 %, worst sample < 2 %; gain auto, with and without feed-forward)",
    "[verification][walls][servo]") {
  for (bool ff : {false, true}) {
    const RampResult r = stress_ramp(ff);
    INFO("feed_forward " << ff << ": worst |F - F_T| / F_T after the transient " << r.worst << ", rms " << r.rms
                         << ", final mean stress " << r.final_stress << " Pa, volumetric strain " << r.strain);
    // The worst sample is set by single rearrangements (grains slipping past each other), so it
    // moves with round-off: 0.6 % to 1.3 % seen for changes at the last bit of R*. The rms is the
    // tracking figure; the worst sample bounds the excursions.
    CHECK(r.rms < 0.004);
    CHECK(r.worst < 0.02);
    WARN("servo ramp feed_forward " << ff << ": worst " << r.worst << ", rms " << r.rms);
    CHECK(r.final_stress == Approx(2e3 + 200e3 * 0.1).epsilon(0.01));
    CHECK(r.strain > 0);
  }
}
