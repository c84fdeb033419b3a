// The seed's membrane checks, on the scenes users run (scenes/membrane/):
//  - walls_to_membrane.toml: a sample consolidated between six servo walls at 100 kPa; at rest its
//    average stress (mean_stress, contacts and boundary forces) equals the walls' stress; the
//    walls are then replaced by a membrane at 100 kPa and the mean stress stays within 2 % of
//    its value before the switch over the 10,000 membrane steps (after the switch's transient:
//    measured from 2,000 steps on; the transient's dip is reported);
//  - triaxial_small.toml (hidden case, run on demand): membrane-confined compression (rough platens, membrane sides, top
//    platen strain-controlled) to 10 % axial strain; the sample bulges: the lateral extent of
//    the mid-height grains grows more than that of the grains at either end.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "boundary/membrane_stage.hpp"
#include "boundary/phase.hpp"
#include "boundary/wall_stage.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

using namespace kdem;

namespace {

double column(const ThermoValues& row, const std::string& name) {
  for (const auto& kv : row)
    if (kv.first == name) return kv.second;
  FAIL("no thermo column " << name);
  return 0;
}

struct Row {
  long step;
  std::string phase;
  double mean_stress, mean_wall_stress, kinetic_energy, volume;
};

// Grain centre and radius by tag.
std::map<tag_t, std::array<double, 4>> grains_by_tag(const Simulation& sim) {
  const auto& p = sim.particles();
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::map<tag_t, std::array<double, 4>> out;
  for (int i = 0; i < p.n_local; ++i) out[tag(i)] = {x(i, 0), x(i, 1), x(i, 2), r(i)};
  return out;
}

}  // namespace

TEST_CASE("seed's test: walls replaced by a membrane at 100 kPa keep the mean stress within 2 %",
          "[membrane][verification]") {
  const Scene scene = read_scene(std::string(KDEM_SOURCE_DIR) + "/scenes/membrane/walls_to_membrane.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  PhaseRunner runner(*sim, sim->find_stage<WallStageBase>(), scene.phases);
  std::vector<Row> rows;
  while (runner.before_step()) {
    sim->step();
    const bool ended = runner.after_step();
    if (sim->current_step() % 100 == 0 || ended) {
      const ThermoValues t = sim->thermo_values();
      rows.push_back({sim->current_step(), runner.records().back().name, column(t, "mean_stress"),
                      column(t, "mean_wall_stress"), column(t, "kinetic_energy"), column(t, "sample_volume")});
    }
  }
  REQUIRE(runner.records().size() == 2);
  const PhaseRecord& cons = runner.records()[0];  // ended by its `until` or its 25,000 steps
  const long switch_step = cons.end_step;
  const auto at_switch = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.step == switch_step; });
  REQUIRE(at_switch != rows.end());
  const double s0 = at_switch->mean_stress;
  // At rest between the walls the sample's average stress is the walls' stress (100 kPa).
  CHECK(std::fabs(at_switch->mean_wall_stress / 100e3 - 1) < 0.01);
  CHECK(std::fabs(s0 / at_switch->mean_wall_stress - 1) < 0.005);
  REQUIRE(runner.records()[1].end_step - switch_step == 10000);
  double worst = 0, dip = 0;
  for (const Row& r : rows) {
    if (r.step <= switch_step) continue;
    const double dev = r.mean_stress / s0 - 1;
    dip = std::min(dip, dev);
    if (r.step >= switch_step + 2000) worst = std::max(worst, std::fabs(dev));
  }
  const Row& last = rows.back();
  std::printf(
      "seed's test: mean stress %.1f Pa at the switch (step %ld), %.1f Pa after 10,000 membrane steps "
      "(%+.2f %%); max |deviation| from 2,000 steps on %.2f %%; transient dip %.2f %%; "
      "sample volume %.4f -> %.4f m^3; kinetic energy %.3g J\n",
      s0, switch_step, last.mean_stress, 100 * (last.mean_stress / s0 - 1), 100 * worst, 100 * dip, at_switch->volume,
      last.volume, last.kinetic_energy);
  CHECK(worst < 0.02);
  CHECK(std::fabs(last.mean_stress / s0 - 1) < 0.02);
}

// Hidden from test discovery ([.]): ~7 CPU s (6,540 steps). ctest runs it as
// test_membrane_seed:bulge (label long, -DKDEM_LONG_TESTS=ON); by hand: test_membrane_seed "[bulge]".
TEST_CASE("membrane-confined compression to 10 % axial strain: the sample bulges", "[.][bulge][membrane]") {
  const Scene scene = read_scene(std::string(KDEM_SOURCE_DIR) + "/scenes/membrane/triaxial_small.toml");
  auto sim = build_simulation(scene);
  sim->setup();
  auto* walls = sim->find_stage<WallStageBase>();
  PhaseRunner runner(*sim, walls, scene.phases);
  std::map<tag_t, std::array<double, 4>> start;
  double h0 = 0;
  while (runner.before_step()) {
    if (start.empty() && runner.current_name() == "compress") {
      start = grains_by_tag(*sim);
      h0 = walls->position(walls->find("top")) - walls->position(walls->find("bottom"));
    }
    sim->step();
    runner.after_step();
  }
  REQUIRE(runner.records().size() == 2);
  CHECK(runner.records()[1].reason == "until");
  REQUIRE(!start.empty());
  const double h = walls->position(walls->find("top")) - walls->position(walls->find("bottom"));
  const double strain = 1 - h / h0;
  CHECK(strain >= 0.099);
  CHECK(strain < 0.11);
  // Bands by the grains' height at the start of the compression: bottom, middle, top fifth.
  const auto end = grains_by_tag(*sim);
  REQUIRE(end.size() == start.size());
  double zmin = 1e300, zmax = -1e300;
  for (auto& kv : start) {
    zmin = std::min(zmin, kv.second[2]);
    zmax = std::max(zmax, kv.second[2]);
  }
  auto lateral = [&](const std::map<tag_t, std::array<double, 4>>& g, double f0, double f1) {
    // Mean over x and y of the band's sphere extent (max(x + R) - min(x - R)).
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (auto& kv : start) {
      const double f = (kv.second[2] - zmin) / (zmax - zmin);
      if (f < f0 || f > f1) continue;
      const auto& q = g.at(kv.first);
      for (int d = 0; d < 2; ++d) {
        lo[d] = std::min(lo[d], q[d] - q[3]);
        hi[d] = std::max(hi[d], q[d] + q[3]);
      }
    }
    return 0.5 * ((hi[0] - lo[0]) + (hi[1] - lo[1]));
  };
  const double bands[3][2] = {{0.0, 0.2}, {0.4, 0.6}, {0.8, 1.0}};
  double growth[3];
  for (int b = 0; b < 3; ++b)
    growth[b] = lateral(end, bands[b][0], bands[b][1]) / lateral(start, bands[b][0], bands[b][1]) - 1;
  std::printf(
      "membrane compression: axial strain %.2f %% (%ld steps); lateral growth bottom %+.2f %%, "
      "middle %+.2f %%, top %+.2f %%\n",
      100 * strain, runner.records()[1].end_step - runner.records()[1].start_step, 100 * growth[0], 100 * growth[1],
      100 * growth[2]);
  CHECK(growth[1] > growth[0]);
  CHECK(growth[1] > growth[2]);
  CHECK(growth[1] > 0.01);  // a visible bulge: the middle spreads by more than 1 %
}
