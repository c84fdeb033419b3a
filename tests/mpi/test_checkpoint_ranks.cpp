// A checkpoint written on 2 ranks restarts on 1 and on 4 ranks: the thermo rows after the
// restart agree with the 2-rank run that went on to 1e-10 (relative). ctest runs this program
// at np2 first (it writes the checkpoint and the reference rows: fixture kdem_checkpoint_np2),
// then at np1 and np4 (they restart from it). Writes are collective (parallel HDF5, MPI-IO);
// every restarting rank reads the whole file and keeps its sub-domain's grains and pairs.
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/comm.hpp"
#include "io/build_simulation.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "io/vtk_output.hpp"
#include "tests/support/scene_texts.hpp"

#ifndef KDEM_CHECKPOINT_DIR
#error "KDEM_CHECKPOINT_DIR must name a directory shared by the np2/np1/np4 runs"
#endif

using namespace kdem;
namespace fs = std::filesystem;

namespace {

// 200 grains in a dense, agitated periodic gas (tests/support/scene_texts.hpp).
const std::string scene_text = test::periodic_gas({200, 21, "0.008", "-9.81", 200});

const long N = 40;

std::vector<std::vector<double>> rows_after(Simulation& sim, long steps) {
  std::vector<std::vector<double>> rows;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    std::vector<double> r;
    for (const auto& [name, v] : sim.thermo_values()) r.push_back(v);
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("checkpoint written on 2 ranks restarts on 1 and 4 ranks", "[mpi][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  const Comm comm = Comm::world();
  const fs::path dir = KDEM_CHECKPOINT_DIR;
  const std::string ckpt = (dir / "np2.h5").string(), ref = (dir / "np2_rows.txt").string();
  Scene scene = read_scene_text(scene_text, "ranks.toml");
  auto sim = build_simulation(scene);
  if (comm.size() == 2) {
    if (comm.is_root()) {
      fs::create_directories(dir);
      fs::remove(ckpt);
      fs::remove(ref);
    }
    comm.barrier();
    sim->setup();
    sim->run(N);
    sim->rebuild_now();
    write_checkpoint(ckpt, *sim, scene);
    const auto rows = rows_after(*sim, N);
    if (comm.is_root()) {
      std::ofstream out(ref);
      out.precision(17);
      for (const auto& r : rows) {
        for (double v : r) out << v << " ";
        out << "\n";
      }
    }
    comm.barrier();
    const CheckpointInfo info = inspect_checkpoint(ckpt);
    CHECK(info.ranks == 2);
    CHECK(info.grains == 200);
    // The same rank count restarts bit for bit (each rank gets its grains back in order).
    auto again = build_simulation(scene);
    read_checkpoint(ckpt, *again, scene);
    const auto rows2 = rows_after(*again, N);
    REQUIRE(rows2.size() == rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
      INFO("step " << N + 1 + static_cast<long>(k));
      REQUIRE(rows2[k] == rows[k]);
    }
    // VTK under MPI: VTK's parallel writer, one piece per rank and the .pvtp naming them.
    VtkWriter vtk((dir / "vtk_np2").string(), *again);
    vtk.write(*again);
    comm.barrier();
    const std::string stem = (dir / "vtk_np2" / "vtk" / ("grains_" + std::to_string(again->current_step()))).string();
    CHECK(fs::exists(stem + ".pvtp"));
    CHECK(fs::exists(stem + "_0.vtp"));
    CHECK(fs::exists(stem + "_1.vtp"));
    return;
  }
  if (!fs::exists(ckpt) || !fs::exists(ref)) SKIP("run the np2 case first (ctest does: fixture kdem_checkpoint_np2)");
  const CheckpointInfo info = read_checkpoint(ckpt, *sim, scene);
  REQUIRE(info.step == N);
  REQUIRE(sim->grain_count() == 200);
  if (std::getenv("KDEM_DEBUG_CKPT")) {
    const auto row = sim->thermo_values();
    if (comm.is_root()) {
      std::printf("restored on %d ranks:", comm.size());
      for (const auto& [n, v] : row) std::printf(" %s=%.17g", n.c_str(), v);
      std::printf("\n");
    }
  }
  const auto rows = rows_after(*sim, N);
  std::ifstream in(ref);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    std::string line;
    REQUIRE(std::getline(in, line));
    std::istringstream ls(line);
    for (std::size_t c = 0; c < rows[k].size(); ++c) {
      double want = 0;
      ls >> want;
      INFO("ranks " << comm.size() << ", step " << N + 1 + static_cast<long>(k) << ", column " << c);
      CHECK(std::fabs(rows[k][c] - want) <= 1e-10 * std::max(1e-300, std::fabs(want)) + 1e-300);
    }
  }
}
