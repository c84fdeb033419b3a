// Grains placed exactly on sub-domain boundaries (and on the periodic seam): a lattice whose
// planes x, y, z = lo + L k / 8 contain every sub-domain face of the 1-, 2- and 4-rank grids
// (lo + L k / dims, the same floating-point value: dims is a power of two). Half the grains rest
// exactly there, half move. Every grain must be owned by exactly one rank from setup on, and the
// run must agree with the one-rank run (every rank also runs the serial reference). ctest runs
// this program on 1, 2 and 4 ranks.
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <random>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "core/simulation.hpp"
#include "tests/support/hooke_stage.hpp"

using namespace kdem;

namespace {

constexpr int per_side = 8;
constexpr real L = 0.04;

std::unique_ptr<Simulation> make(const Comm& comm, bool periodic) {
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {periodic, periodic, periodic};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 2e-6;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  // Non-periodic: keep the lattice off the global faces (planes k = 1..7 only).
  const int first = periodic ? 0 : 1;
  const int n_side = per_side - first;
  g.resize(static_cast<std::size_t>(n_side * n_side * n_side));
  int n = 0;
  for (int a = first; a < per_side; ++a)
    for (int b = first; b < per_side; ++b)
      for (int c = first; c < per_side; ++c, ++n) {
        g.x[n] = ds.lo[0] + L * a / per_side;
        g.y[n] = ds.lo[1] + L * b / per_side;
        g.z[n] = ds.lo[2] + L * c / per_side;
        g.radius[n] = 0.00252;  // spacing 0.005: every neighbour pair overlaps by 4e-5 m
        if (n % 2 == 1) {
          g.vx[n] = 0.3 * u(rng);
          g.vy[n] = 0.3 * u(rng);
          g.vz[n] = 0.3 * u(rng);
        }
        g.tag[n] = n;
      }
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(5e4, 2e4, 50, 20, 0.5));
  return sim;
}

}  // namespace

namespace {

void run_case(bool periodic) {
  const Comm world = Comm::world();
  {
    INFO("periodic " << periodic << ", ranks " << world.size());
    auto par = make(world, periodic);
    auto ref = make(Comm::self(), periodic);
    par->setup();
    ref->setup();
    // The lattice is in contact across every boundary from step 0 (the test would be empty otherwise).
    const ThermoValues r0 = ref->thermo_values();
    REQUIRE(r0[3].first == "contacts");
    REQUIRE(r0[3].second > 300);
    // Ownership right after setup: no grain dropped or doubled.
    REQUIRE(par->grain_count() == ref->grain_count());
    const auto& dec = par->domain().decomposition();
    // The grid does split this box on several ranks (the test would be empty otherwise).
    if (world.size() > 1) REQUIRE(dec.dims[0] * dec.dims[1] * dec.dims[2] == world.size());
    for (int block = 0; block <= 8; ++block) {
      if (block > 0) {
        par->run(25);
        ref->run(25);
      }
      const ThermoValues a = par->thermo_values();
      const ThermoValues b = ref->thermo_values();
      REQUIRE(a.size() == b.size());
      for (std::size_t k = 0; k < a.size(); ++k) {
        INFO(a[k].first << " at step " << par->current_step() << ": " << a[k].second << " vs " << b[k].second);
        REQUIRE(std::abs(a[k].second - b[k].second) <=
                1e-10 * std::max(std::abs(a[k].second), std::abs(b[k].second)) + 1e-300);
      }
      REQUIRE(par->grain_count() == ref->grain_count());
    }
  }
}

}  // namespace

TEST_CASE("grains exactly on sub-domain boundaries, periodic box: each owned once, same run as one rank", "[mpi]") {
  run_case(true);
}

// Fails when migration keeps an owned pair's history only in the smaller-tag row (the partner's
// rank then loses it when that grain moves): the 2- and 4-rank runs would leave the one-rank run
// at the first rebuild with migration.
TEST_CASE("grains exactly on sub-domain boundaries, closed box: same run as one rank", "[mpi]") { run_case(false); }
