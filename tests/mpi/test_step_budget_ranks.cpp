// What one step costs the host under MPI: between two neighbour rebuilds a step of a periodic
// gas split over the ranks allocates no memory (the ghost update buffers are sized at the
// rebuild) and, on a host backend, copies nothing between memory spaces (the MPI messages
// are sent from and received into those buffers). tests/verification/test_step_budget.cpp
// checks the kernels of one rank.
#include <catch2/catch_test_macros.hpp>

#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scene_texts.hpp"
#include "tests/support/step_events.hpp"

using namespace kdem;

TEST_CASE("periodic gas over the ranks: no allocation or copy in a step", "[mpi][step_budget]") {
  test::GasScene g;
  g.steps = 1000;
  auto sim = build_simulation(read_scene_text(test::periodic_gas(g), "gas.toml"));
  sim->run(50);
  int counted = 0;
  const test::StepEvents e = test::quiet_step_events(*sim, 10, &counted);
  REQUIRE(counted == 10);
  CHECK(e.allocations == 0);
  CHECK(e.deep_copies == 0);
  // With more than one rank some swaps go to the other rank: packed, sent, unpacked.
  if (sim->domain().comm().size() > 1) CHECK(e.kernels.count("kdem::core::ghost_pack") == 1);
}
