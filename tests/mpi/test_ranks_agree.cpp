// The same scene on this run's ranks and on one rank (every rank also runs the serial
// reference with Comm::self()): thermo figures agree to round-off, contact history follows
// grains across sub-domains. ctest runs this program on 1, 2 and 4 ranks.
#include <catch2/catch_test_macros.hpp>
#include <catch2/generators/catch_generators.hpp>

#include <cmath>
#include <random>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "core/simulation.hpp"
#include "tests/support/hooke_stage.hpp"

using namespace kdem;

namespace {

using test::hooke_stage;

// A dense, agitated periodic packing: jittered lattice with overlaps and random motion.
GrainSet dense_grains(int per_side, real spacing, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(per_side * per_side * per_side));
  int n = 0;
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b)
      for (int c = 0; c < per_side; ++c, ++n) {
        g.x[n] = (a + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.y[n] = (b + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.z[n] = (c + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.radius[n] = 0.5e-3 * (1 + 0.1 * u(rng));
        g.vx[n] = 0.5 * u(rng);
        g.vy[n] = 0.5 * u(rng);
        g.vz[n] = 0.5 * u(rng);
        g.wx[n] = 20 * u(rng);
        g.tag[n] = n;
      }
  return g;
}

struct Case {
  std::unique_ptr<Simulation> sim;
};

std::unique_ptr<Simulation> make_dense(const Comm& comm, bool periodic) {
  const int per_side = 12;
  const real spacing = 1.02e-3;
  const real L = per_side * spacing;
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {periodic, periodic, periodic};
  if (!periodic) {
    ds.lo = {-L, -L, -L};
    ds.hi = {2 * L, 2 * L, 2 * L};
  }
  ds.gravity = {0, 0, periodic ? 0.0 : -9.81};
  RunSettings rs;
  rs.dt = 2e-7;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  load_grains(sim->particles(), dense_grains(per_side, spacing, 11), {2500.0});
  sim->add_stage(hooke_stage(5e4, 2e4, 2e3, 1e3, 0.5));
  return sim;
}

void require_close(double a, double b, double rel, const char* what, long step) {
  INFO(what << " at step " << step << ": " << a << " vs " << b);
  REQUIRE(std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)) + 1e-300);
}

}  // namespace

TEST_CASE("thermo figures agree with the one-rank run over 200 steps", "[mpi]") {
  for (bool periodic : {true, false}) {
    auto par = make_dense(Comm::world(), periodic);
    auto ref = make_dense(Comm::self(), periodic);
    for (int block = 0; block <= 10; ++block) {
      if (block > 0) {
        par->run(20);
        ref->run(20);
      }
      const ThermoValues a = par->thermo_values();
      const ThermoValues b = ref->thermo_values();
      REQUIRE(a.size() == b.size());
      for (std::size_t k = 0; k < a.size(); ++k) {
        REQUIRE(a[k].first == b[k].first);
        require_close(a[k].second, b[k].second, 1e-10, a[k].first.c_str(), par->current_step());
      }
      REQUIRE(par->grain_count() == ref->grain_count());
    }
    REQUIRE(par->rebuild_count() > 2);  // grains moved: migration and ghost rebuilds happened
  }
}

TEST_CASE("contact history follows a grain across sub-domains", "[mpi]") {
  // Grain 1 rides on top of grain 0 (both spinning-free, moving together in x through the
  // periodic box) while sliding slowly in y: the shear history builds up across many
  // sub-domain crossings and must equal the one-rank run's. Stacked (dx = 0), both grains
  // cross together; staggered, grain 0 (the smaller tag, whose row holds an owned pair) leads,
  // so at every crossing the pair first straddles the two ranks with the history row gone
  // ahead, then both are owned on the new rank again.
  const double dx = GENERATE(0.0, 0.003);
  CAPTURE(dx);
  auto make = [dx](const Comm& comm) {
    DomainSettings ds;
    ds.lo = {0, 0, 0};
    ds.hi = {0.08, 0.04, 0.04};
    ds.periodic = {true, true, true};
    RunSettings rs;
    rs.dt = 1e-5;
    rs.skin = 2e-3;
    auto sim = std::make_unique<Simulation>(ds, rs, comm);
    GrainSet g;
    g.resize(2);
    g.radius = {0.005, 0.005};
    g.x = {0.001 + dx, 0.001};
    g.y = {0.02, 0.02};
    g.z = {0.02, dx > 0 ? 0.029 : 0.0299};
    g.tag = {0, 1};
    load_grains(sim->particles(), g, {2500.0});
    GroupMotion a{"A", 0, true, {4.0, 0, 0}, true, {0, 0, 0}};
    GroupMotion b{"B", 0, true, {4.0, 0.01, 0}, true, {0, 0, 0}};
    sim->add_group(a, {0});
    sim->add_group(b, {1});
    sim->add_stage(hooke_stage(1e5, 5e4, 0, 0, 10.0));
    return sim;
  };
  auto par = make(Comm::world());
  auto ref = make(Comm::self());
  // 4 m/s x 1e-5 s x 6000 steps = 0.24 m: three trips around the 0.08 m box. The staggered
  // pair stops 60 steps earlier, straddling the seam x = 0.08 (grain 1 at 78.6 mm, grain 0 at
  // 1.6 mm), where each of the two owners holds a copy of the history.
  const long steps = dx > 0 ? 5940 : 6000;
  par->run(steps);
  ref->run(steps);
  auto* ps = par->find_stage<PairStage<HookeLaw>>();
  auto* rs = ref->find_stage<PairStage<HookeLaw>>();
  REQUIRE(ps != nullptr);
  REQUIRE(rs != nullptr);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), rs->history().values);
  REQUIRE(rs->history().entries() >= 1);
  // Shear displacement of the canonical pair (0 is i): about -(0.01 m/s)(6000)(1e-5 s) in y
  // (the contact normal tilts as grain 1 slides, so only approximately).
  // Across the periodic seam the one-rank run holds the pair twice (each grain's row with the
  // other's image): both copies must agree.
  double ref_sy = 0;
  for (int k = 0; k < rs->history().entries(); ++k) {
    if (hr(k, 1) == 0) continue;
    if (ref_sy == 0) ref_sy = hr(k, 1);
    require_close(hr(k, 1), ref_sy, 1e-12, "shear history of the one-rank run's copies", steps);
  }
  REQUIRE(std::abs(ref_sy - (-0.01 * steps * 1e-5)) < 0.01 * 6e-4);
  // On several ranks: the rank that owns grain 0 or 1 has the entry; sum of the y shear over
  // ranks every owner's copy (1 row if both grains are on one rank, 2 if split) must equal it.
  auto hp = Kokkos::create_mirror_view_and_copy(HostSpace(), ps->history().values);
  int local_rows = 0;
  for (int k = 0; k < ps->history().entries(); ++k) {
    if (hp(k, 1) != 0) {
      require_close(hp(k, 1), ref_sy, 1e-9, "shear history of an owner's copy", steps);
      ++local_rows;
    }
  }
  const Comm world = Comm::world();
  REQUIRE(world.sum(static_cast<double>(local_rows)) >= 1);
  require_close(par->thermo_values()[2].second, ref->thermo_values()[2].second, 1e-12, "kinetic_energy", steps);
}
