// PairBlockKernel (the host backends' pair kernel: contacts gathered into SIMD scratch, the law
// vectorised across contacts, contact/pair_stage.hpp) against PairKernel (one row per work item,
// the device backends' kernel): the same trajectories, bit for bit, for every contact law, with
// two materials, periodic ghosts, sliding contacts, rows longer than the block's scratch, and
// both the SSE2 and the AVX2 copy of the block kernel.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "contact/contact_factory.hpp"
#include "contact/pair_stage.hpp"
#include "core/simulation.hpp"

using namespace kdem;

namespace {

// A jittered, overlapping lattice of two materials with random velocities and spins.
GrainSet jittered_lattice(int per_side, real spacing, real radius) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(per_side * per_side * per_side));
  int n = 0;
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b)
      for (int c = 0; c < per_side; ++c, ++n) {
        g.x[n] = (a + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.y[n] = (b + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.z[n] = (c + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.radius[n] = radius * (1 + 0.05 * u(rng));
        g.vx[n] = 0.3 * u(rng);
        g.vy[n] = 0.3 * u(rng);
        g.vz[n] = 0.3 * u(rng);
        g.wx[n] = 100 * u(rng);
        g.wy[n] = 100 * u(rng);
        g.wz[n] = 100 * u(rng);
        g.material[n] = n % 3 == 0 ? 1 : 0;
        g.tag[n] = n;
      }
  return g;
}

MaterialList two_materials(bool restitution) {
  Material a, b;
  a.name = "a";
  a.density = 2500;
  a.youngs_modulus = 5e6;
  a.poisson_ratio = 0.3;
  a.friction = 0.3;  // low: many contacts reach the Coulomb limit
  b = a;
  b.name = "b";
  b.density = 3000;
  b.youngs_modulus = 2e7;
  b.poisson_ratio = 0.25;
  b.friction = 0.6;
  if (restitution) {
    a.restitution = 0.5;
    b.restitution = 0.7;
  }
  return {a, b};
}

std::unique_ptr<Simulation> make_sim(const ContactSettings& c, bool restitution, real skin) {
  const int per_side = 8;
  const real spacing = 1.9e-3, radius = 1e-3, L = per_side * spacing;
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {true, true, true};
  RunSettings rs;
  rs.dt = 5e-7;
  rs.skin = skin;
  auto sim = std::make_unique<Simulation>(ds, rs);
  const MaterialList mats = two_materials(restitution);
  load_grains(sim->particles(), jittered_lattice(per_side, spacing, radius), {mats[0].density, mats[1].density});
  sim->add_stage(make_pair_stage(c, mats));
  return sim;
}

// Positions, velocities, spins, forces and torques of two runs, grain by grain (by tag).
bool same_state(const Simulation& a, const Simulation& b) {
  const Particles &pa = a.particles(), &pb = b.particles();
  if (pa.n_local != pb.n_local) return false;
  auto ta = Kokkos::create_mirror_view_and_copy(HostSpace(), pa.tag);
  auto tb = Kokkos::create_mirror_view_and_copy(HostSpace(), pb.tag);
  const int n = pa.n_local;
  std::vector<int> ia(n), ib(n);
  for (int i = 0; i < n; ++i) ia[i] = ib[i] = i;
  std::sort(ia.begin(), ia.end(), [&](int p, int q) { return ta(p) < ta(q); });
  std::sort(ib.begin(), ib.end(), [&](int p, int q) { return tb(p) < tb(q); });
  for (VecView Particles::*field : {&Particles::x, &Particles::v, &Particles::w, &Particles::f, &Particles::torque}) {
    auto ha = Kokkos::create_mirror_view_and_copy(HostSpace(), pa.*field);
    auto hb = Kokkos::create_mirror_view_and_copy(HostSpace(), pb.*field);
    for (int k = 0; k < n; ++k) {
      if (ta(ia[k]) != tb(ib[k])) return false;
      for (int d = 0; d < 3; ++d)
        if (std::memcmp(&ha(ia[k], d), &hb(ib[k], d), sizeof(real)) != 0) return false;
    }
  }
  return true;
}

struct RestoreChoice {
  ~RestoreChoice() { pair_kernel_choice() = PairKernelChoice::automatic; }
};

}  // namespace

TEST_CASE("the block pair kernel gives PairKernel's trajectory bit for bit", "[pair][block]") {
  RestoreChoice restore;
  struct Case {
    const char* name;
    ContactLawKind law;
    bool restitution;
  };
  const Case cases[] = {{"hooke", ContactLawKind::hooke, false},
                        {"hooke-no-history", ContactLawKind::hooke_no_history, false},
                        {"hertz", ContactLawKind::hertz, false},
                        {"hertz-mindlin (undamped)", ContactLawKind::hertz_mindlin, false},
                        {"hertz-mindlin-damped", ContactLawKind::hertz_mindlin, true}};
  // skin 1e-4: ~4-8 listed pairs per row; skin 4e-3: rows of 0 to ~130 (a half list: the
  // smaller tag holds the pair), many longer than the block's scratch (64), which PairKernel
  // computes inside the block kernel.
  for (real skin : {1e-4, 4e-3}) {
    for (const Case& cs : cases) {
      INFO(cs.name << ", skin " << skin);
      ContactSettings c;
      c.law = cs.law;
      const bool hertz = cs.law == ContactLawKind::hertz;
      c.kn = hertz ? 2e7 : 2e4;
      c.kt = hertz ? 1e7 : 1e4;
      c.gamma_n = 2e3;
      c.gamma_t = 1e3;
      std::unique_ptr<Simulation> run[3];
      const PairKernelChoice choices[3] = {PairKernelChoice::row, PairKernelChoice::block_sse2,
                                           PairKernelChoice::automatic};
      for (int r = 0; r < 3; ++r) {
        pair_kernel_choice() = choices[r];
        run[r] = make_sim(c, cs.restitution, skin);
        for (int step = 0; step < 80; ++step) {
          if (step % 25 == 10) run[r]->request_rebuild();  // history carried over rebuilds
          run[r]->step();
        }
      }
      REQUIRE(run[0]->rebuild_count() >= 4);
      CHECK(same_state(*run[0], *run[1]));
      CHECK(same_state(*run[0], *run[2]));
      // Something happened: the grains moved and carried forces.
      const double ke = run[0]->kinetic_energy();
      CHECK(ke > 0);
    }
  }
}
