// Damping stages against closed forms on free grains (no contacts):
//  - viscous: v(t) = v0 exp(-c_v t), w(t) = w0 exp(-c_w t);
//  - local (PFC): under gravity a falling grain accelerates at (1 - alpha) g, a rising one
//    decelerates at (1 + alpha) g (F += -alpha |F| sign(v)).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include "contact/contact_factory.hpp"
#include "contact/damping_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

MaterialList one_material() {
  Material m;
  m.name = "grain";
  m.density = 2500;
  m.friction = 0.5;
  return {m};
}

ContactSettings hooke() {
  ContactSettings c;
  c.kn = 1e5;
  return c;
}

}  // namespace

TEST_CASE("viscous damping: exponential decay of velocity and spin", "[verification][damping]") {
  DomainSettings dom;
  dom.lo = {-10, -10, -10};
  dom.hi = {10, 10, 10};
  RunSettings run;
  run.dt = 2e-5;  // c_v dt = 1e-3: the velocity-Verlet lag of the dashpot costs ~ c t c dt / 2
  Simulation sim(dom, run);
  GrainSet g;
  g.resize(1);
  g.radius[0] = 0.01;
  g.vx[0] = 1.0;
  g.wz[0] = 10.0;
  load_grains(sim.particles(), g, {2500});
  sim.add_stage(make_pair_stage(hooke(), one_material()));
  DampingSettings d;
  d.viscous = 50;
  d.viscous_rotational = 20;
  sim.add_stage(make_damping_stage(d));
  const long n = 1000;  // t = 0.02: c_v t = 1, c_w t = 0.4
  sim.run(n);
  auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().v);
  auto hw = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().w);
  const real t = n * run.dt;
  CHECK(hv(0, 0) == Approx(std::exp(-50 * t)).epsilon(1e-3));
  CHECK(hw(0, 2) == Approx(10 * std::exp(-20 * t)).epsilon(1e-3));
}

TEST_CASE("local damping: (1 -/+ alpha) g for falling / rising grains", "[verification][damping]") {
  DomainSettings dom;
  dom.lo = {-10, -10, -10};
  dom.hi = {10, 10, 10};
  dom.gravity = Vec3{0, 0, -9.81};
  RunSettings run;
  run.dt = 1e-4;
  Simulation sim(dom, run);
  GrainSet g;
  g.resize(2);
  g.radius[0] = g.radius[1] = 0.01;
  g.x[1] = 1.0;
  g.vz[0] = -0.1;  // falling
  g.vz[1] = 2.0;   // rising (stays rising for the whole run)
  g.tag[1] = 1;
  load_grains(sim.particles(), g, {2500});
  sim.add_stage(make_pair_stage(hooke(), one_material()));
  DampingSettings d;
  d.local = 0.3;
  sim.add_stage(make_damping_stage(d));
  const long n = 1000;
  sim.run(n);
  auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().v);
  const real t = n * run.dt;
  CHECK(hv(0, 2) == Approx(-0.1 - 0.7 * 9.81 * t).epsilon(1e-9));
  CHECK(hv(1, 2) == Approx(2.0 - 1.3 * 9.81 * t).epsilon(1e-9));
}

TEST_CASE("damping settings are validated", "[verification][damping]") {
  DampingSettings d;
  d.local = 1.0;
  CHECK_THROWS_AS(DampingStage(d), InputError);
  d.local = 0;
  d.viscous = -1;
  CHECK_THROWS_AS(DampingStage(d), InputError);
}
