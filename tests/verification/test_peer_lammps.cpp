// Peer oracle: the same two-grain oblique collision with spin (friction 0.3, sliding) run by
// LAMMPS (tests/verification/peers/in.two_grain_{hooke,hertz}, LAMMPS 29Sep2021) and by kdem;
// the final positions, velocities and spins must agree.
// This checks the whole LAMMPS gran/{hooke,hertz}/history semantics at once: effective mass,
// dashpots, shear history with its Coulomb rescaling, torques, velocity-Verlet order.
// Known difference: LAMMPS projects the shear history onto the tangent plane, kdem also
// rescales it to keep its length (PHYSICS.md); the normal turns by ~1e-2 rad here, so the
// results differ at ~1e-8 relative (measured: |dv| 3e-9 m/s, |dw| 8e-7 rad/s), far below the
// tolerance.
//
// Grains that overlap when the run starts: LAMMPS computes the setup forces without advancing
// the shear history (shearupdate = 0); kdem's Simulation::setup() calls the laws with an
// increment of 0 (Simulation::increment_dt), which is the same for every kdem law. (Before
// that fix the history got one extra v_t dt and the results differed by ~4e-4.)
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include "contact/contact_factory.hpp"
#include "core/simulation.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

struct State {
  double x[3], v[3], w[3];
};

// Values from LAMMPS' write_dump (id x y z vx vy vz omegax omegay omegaz), grains 10 um apart.
const State lammps_hooke[2] = {{{-0.010280677776784965, 0.00028724791812764398, 2.7006023392193021e-05},
                                {-0.37255043613459854, 0.16603634394867756, 0.022222119867123448},
                                {0.0082385084760114649, -5.8552700970435065, -14.938025614649701}},
                               {{0.010290677776784964, -0.00013724791812764236, 0.00012299397660780372},
                                {0.37255043613459854, -0.066036343948677717, 0.077777880132876426},
                                {5.0082385084760404, -5.8552700970435065, -44.938025614649689}}};
const State lammps_hertz[2] = {{{-0.01033408390197387, 0.00027732565511431667, 2.8650910021588787e-05},
                                {-0.40042075565882279, 0.15913905259592437, 0.023366551784521721},
                                {0.0083227933308196878, -6.1346566251208881, -16.636735564822789}},
                               {{0.010344083901973869, -0.00012732565511431923, 0.00012134908997840809},
                                {0.40042075565882279, -0.059139052595925244, 0.076633448215478212},
                                {5.0083227933308194, -6.1346566251208881, -46.636735564822906}}};

// The same, grains 0.1 mm overlapped at the start (-var x2 0.0099).
const State lammps_hooke_overlapped[2] = {{{-0.010429260667732941, 0.00028898890838863699, 2.6712648494623152e-05},
                                           {-0.43665306881964971, 0.16919055629963053, 0.021700781400284808},
                                           {0.0075785639319825588, -5.6757728760377093, -13.920186067573363}},
                                          {{0.010329260667732942, -0.00013898890838862614, 0.00012328735150538147},
                                           {0.43665306881964971, -0.069190556299630085, 0.078299218599715184},
                                           {5.0075785639319754, -5.6757728760377093, -43.920186067573432}}};

void run_and_compare(const ContactSettings& contact, const State (&ref)[2], real x2 = 0.01001) {
  DomainSettings dom;
  dom.lo = {-0.2, -0.2, -0.2};
  dom.hi = {0.2, 0.2, 0.2};
  RunSettings run;
  run.dt = 1e-6;
  run.skin = 0.002;
  Simulation sim(dom, run);
  GrainSet g;
  g.resize(2);
  g.x[0] = -0.01;
  g.x[1] = x2;  // 0.01001: 10 um apart, contact starts during step 1
  g.radius[0] = g.radius[1] = 0.01;
  g.vx[0] = 0.5;
  g.vy[0] = 0.3;
  g.vx[1] = -0.5;
  g.vy[1] = -0.2;
  g.vz[1] = 0.1;
  g.wz[0] = 20.0;
  g.wx[1] = 5.0;
  g.wz[1] = -10.0;
  g.tag[0] = 0;
  g.tag[1] = 1;
  Material m;
  m.name = "grain";
  m.density = 2500;
  m.friction = 0.3;
  load_grains(sim.particles(), g, {2500});
  sim.add_stage(make_pair_stage(contact, {m}));
  sim.run(1500);
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().x);
  auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().v);
  auto hw = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().w);
  double worst_v = 0, worst_w = 0, worst_x = 0;
  for (int i = 0; i < 2; ++i)
    for (int d = 0; d < 3; ++d) {
      worst_x = std::max(worst_x, std::abs(hx(i, d) - ref[i].x[d]));
      worst_v = std::max(worst_v, std::abs(hv(i, d) - ref[i].v[d]));
      worst_w = std::max(worst_w, std::abs(hw(i, d) - ref[i].w[d]));
    }
  INFO("worst |dx| = " << worst_x << " m, |dv| = " << worst_v << " m/s, |dw| = " << worst_w << " rad/s");
  // Scales: speeds ~0.5 m/s, spins ~10-40 rad/s, positions ~1e-2 m.
  CHECK(worst_v < 1e-6 * 0.5);
  CHECK(worst_w < 1e-6 * 40);
  CHECK(worst_x < 1e-9);
}

}  // namespace

TEST_CASE("peer LAMMPS: gran/hooke/history two-grain oblique collision with spin", "[verification][peer][hooke]") {
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.tangential_limit = TangentialLimit::lammps;  // LAMMPS-identical tangential history
  c.kn = 1.0e5;
  c.kt = 2.857142857142857e4;
  c.gamma_n = 800;
  c.gamma_t = 400;
  run_and_compare(c, lammps_hooke);
}

TEST_CASE("peer LAMMPS: gran/hertz/history two-grain oblique collision with spin", "[verification][peer][hertz]") {
  ContactSettings c;
  c.law = ContactLawKind::hertz;
  c.tangential_limit = TangentialLimit::lammps;  // LAMMPS-identical tangential history
  c.kn = 1.4e8;
  c.kt = 4.0e7;
  c.gamma_n = 1.0e6;
  c.gamma_t = 5.0e5;
  run_and_compare(c, lammps_hertz);
}

TEST_CASE("peer LAMMPS: gran/hooke/history, grains overlapped at the start (setup history)",
          "[verification][peer][hooke]") {
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.tangential_limit = TangentialLimit::lammps;  // LAMMPS-identical tangential history
  c.kn = 1.0e5;
  c.kt = 2.857142857142857e4;
  c.gamma_n = 800;
  c.gamma_t = 400;
  run_and_compare(c, lammps_hooke_overlapped, 0.0099);
}
