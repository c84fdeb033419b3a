// The membrane over MPI (issue 8): the same membrane-confined sample on this run's ranks and on
// one rank (every rank also runs the serial reference with Comm::self()) gives the same thermo
// row to round-off: membrane force per side, faces, boundary grains, and the average stress
// (stress_xx .. mean_stress, sample_volume). ctest runs this program on 1, 2 and 4 ranks; the
// block straddles every sub-domain face, so membrane cells are cut by sub-domain faces and the
// reach limit (the seed's distx/y/z) keeps inner faces out.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "boundary/membrane_stage.hpp"
#include "boundary/sample_stress.hpp"
#include "core/simulation.hpp"
#include "tests/support/hooke_stage.hpp"

using namespace kdem;

namespace {

std::unique_ptr<Simulation> make_block(const Comm& comm) {
  const int n = 9;
  const real a = 1.0e-3;  // lattice spacing; radii 0.49..0.52 mm: overlapping neighbours
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(n * n * n));
  int k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) {
        g.x[k] = (i + 0.5) * a + 0.05 * a * u(rng);
        g.y[k] = (j + 0.5) * a + 0.05 * a * u(rng);
        g.z[k] = (l + 0.5) * a + 0.05 * a * u(rng);
        g.radius[k] = 0.5e-3 * (1.0 + 0.03 * u(rng));
        g.vx[k] = 0.05 * u(rng);
        g.vy[k] = 0.05 * u(rng);
        g.vz[k] = 0.05 * u(rng);
        g.tag[k] = k;
      }
  DomainSettings ds;
  ds.lo = {-3e-3, -3e-3, -3e-3};
  ds.hi = {n * a + 3e-3, n * a + 3e-3, n * a + 3e-3};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 2e-7;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(5e4, 2e4, 2e3, 1e3, 0.5));
  MembraneSettings m;
  m.container_auto = true;
  m.pressure[0] = {MembranePressure::Kind::value, 2.0e4, ""};
  m.pressure[1] = {MembranePressure::Kind::expression, 0, "1.5e4 + 1e9 * time"};
  m.pressure[2] = {MembranePressure::Kind::value, 1.0e4, ""};
  m.reach = {2.2e-3, 2.2e-3, 2.2e-3};
  m.update_every = 3;
  m.where = "test";
  sim->add_stage(make_membrane_stage(m));
  sim->add_stage(make_sample_stress_stage());
  return sim;
}

void require_close(double a, double b, double rel, const std::string& what, long step) {
  INFO(what << " at step " << step << ": " << a << " vs " << b);
  REQUIRE(std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)) + 1e-300);
}

}  // namespace

TEST_CASE("membrane forces and the average stress agree with the one-rank run", "[mpi][membrane]") {
  auto par = make_block(Comm::world());
  auto ref = make_block(Comm::self());
  bool some_force = false;
  long uncertified = 0;
  for (int block = 0; block <= 8; ++block) {
    if (block > 0) {
      par->run(10);
      ref->run(10);
    }
    const ThermoValues a = par->thermo_values();
    const ThermoValues b = ref->thermo_values();
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      REQUIRE(a[k].first == b[k].first);
      require_close(a[k].second, b[k].second, 1e-10, a[k].first, par->current_step());
      if (a[k].first == "membrane_xhi_force" && a[k].second > 0) some_force = true;
    }
    const auto* mp = par->find_stage<MembraneStage>();
    const auto* mr = ref->find_stage<MembraneStage>();
    REQUIRE(mp->faces() == mr->faces());
    REQUIRE(mp->boundary_grains() == mr->boundary_grains());
    // (Cells whose certificate ball leaves the ghost layer are flagged uncertified; the agreement
    // above shows their faces are right. Reported, not required.)
    uncertified = std::max(uncertified, mp->uncertified_cells());
    require_close(mp->sample_volume(), mr->sample_volume(), 1e-10, "sample_volume", par->current_step());
    for (int c = 0; c < 3; ++c) {
      require_close(mp->net_force()[c] + 1.0, mr->net_force()[c] + 1.0, 1e-10, "net force", par->current_step());
    }
  }
  REQUIRE(some_force);
  if (Comm::world().rank() == 0)
    std::printf("membrane on %d ranks: thermo = one-rank run to 1e-10 over 80 steps; uncertified cells (max) %ld\n",
                Comm::world().size(), uncertified);
}
