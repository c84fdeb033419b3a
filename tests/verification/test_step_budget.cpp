// What one step costs the host: between two neighbour rebuilds a step allocates no memory,
// copies nothing between memory spaces and launches a fixed, small set of kernels, whatever the
// scene (six walls with gravity and damping; a periodic gas with contact history, with or without
// a [[group]] that prescribes no motion). Observed with
// the Kokkos Tools callbacks (allocations, deep copies, parallel_for/reduce/scan launches) over
// steps that do not rebuild, write no thermo row and no output: the step loop a GPU runs
// without waiting for the host, except for the reductions it reads (tests/mpi/
// test_step_budget_ranks.cpp: the same on two ranks).
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <map>
#include <string>

#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scene_texts.hpp"
#include "tests/support/step_events.hpp"

#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree"
#endif

using namespace kdem;
using kdem::test::quiet_step_events;
using kdem::test::StepEvents;

namespace {

// The kernels of a step between rebuilds, each with its launches per step, compared exactly:
// a kernel more in the step loop is a decision, made by changing the list here and in
// docs/performance.md ("Host work per step"). The overlap checks (`*overlap_ratio`) run every
// run.overlap_check_every steps instead.
void check_budget(Simulation& sim, const std::map<std::string, long>& per_step) {
  sim.run(50);  // past set-up and the first rebuilds
  int counted = 0;
  const int wanted = 10;
  const StepEvents e = quiet_step_events(sim, wanted, &counted);
  REQUIRE(counted == wanted);
  std::string labels;
  for (const auto& kv : e.kernels) labels += "\n  " + kv.first + " x" + std::to_string(kv.second);
  INFO("kernels over " << counted << " steps:" << labels);
  CHECK(e.allocations == 0);
  CHECK(e.deep_copies == 0);
  const long every = std::max(1, sim.run_settings().overlap_check_every);
  for (const auto& kv : e.kernels) {
    INFO(kv.first);
    // Every launch is labelled with kdem's prefix (profiles and this budget name each kernel).
    CHECK(kv.first.rfind("kdem::", 0) == 0);
    const std::string suffix = "overlap_ratio";
    if (kv.first.size() > suffix.size() &&
        kv.first.compare(kv.first.size() - suffix.size(), suffix.size(), suffix) == 0) {
      CHECK(kv.second <= counted / every + 1);
      continue;
    }
    const auto it = per_step.find(kv.first);
    CHECK(it != per_step.end());
    if (it != per_step.end()) CHECK(kv.second == it->second * counted);
  }
  for (const auto& kv : per_step) {
    INFO(kv.first);
    CHECK(e.kernels.count(kv.first) == 1);
  }
}

}  // namespace

TEST_CASE("six walls, gravity, damping (the default scene): no allocation or copy in a step",
          "[verification][step_budget]") {
  Scene scene = read_scene(std::string(KDEM_SOURCE_DIR) + "/scenes/default.toml", {"grains.generate.count=300"});
  auto sim = build_simulation(scene);
  // Seven kernels, three of them reductions read on the host (the wall force sums, the
  // non-finite check of the kick, the largest displacement of the drift).
  check_budget(*sim, {{"kdem::contact::pair_hooke", 1},
                      {"kdem::contact::pair_gather", 1},
                      {"kdem::contact::damping_local", 1},
                      {"kdem::boundary::walls_hooke", 1},
                      {"kdem::boundary::wall_sums_hooke", 1},
                      {"kdem::core::half_kick_checked", 1},
                      {"kdem::core::kick_drift", 1}});
}

TEST_CASE("a [[group]] that prescribes no motion keeps the fused kick-drift", "[verification][step_budget]") {
  test::GasScene g;
  g.steps = 1000;
  // A group used only to name grains (e.g. for removal or receivers): no kernel more.
  const std::string text = test::periodic_gas(g) + "\n[[group]]\nname = \"probe\"\nids = [0, 1, 2]\n";
  auto sim = build_simulation(read_scene_text(text, "gas_group.toml"));
  check_budget(*sim, {{"kdem::contact::pair_hooke", 1},
                      {"kdem::contact::pair_gather", 1},
                      {"kdem::core::ghost_copy", 6},
                      {"kdem::core::half_kick_checked", 1},
                      {"kdem::core::kick_drift", 1}});
}

TEST_CASE("periodic gas with tangential history: no allocation or copy in a step", "[verification][step_budget]") {
  test::GasScene g;
  g.steps = 1000;
  // Pair force and gather, six periodic image copies (one per face), kick and kick-drift.
  auto sim = build_simulation(read_scene_text(test::periodic_gas(g), "gas.toml"));
  check_budget(*sim, {{"kdem::contact::pair_hooke", 1},
                      {"kdem::contact::pair_gather", 1},
                      {"kdem::core::ghost_copy", 6},
                      {"kdem::core::half_kick_checked", 1},
                      {"kdem::core::kick_drift", 1}});
}
