// End to end: `kdem run` on the closed-form bond scenes of scenes/verification/ must write
// DIR/bond_events.csv with the predicted breakage step and mode, and count the break in
// thermo.csv (bonds_broken_<mode>) and summary.json.
#include <catch2/catch_test_macros.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include "tests/support/scratch.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif
#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree"
#endif

namespace fs = std::filesystem;

namespace {

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST_CASE("kdem run: bond scenes write bond_events.csv with the closed-form step", "[verification][bond][cli]") {
  struct Case {
    const char* scene;
    const char* step;
    const char* mode;
  };
  for (const Case c : {Case{"bond_normal", "3000", "tension"}, Case{"bond_twist", "10000", "torsion"}}) {
    INFO(c.scene);
    const fs::path out = kdem::test::scratch_path(std::string("kdem_test_") + c.scene);  // kdem run creates it
    const std::string cmd = "OMP_NUM_THREADS=1 '" + std::string(KDEM_EXE) + "' run '" + KDEM_SOURCE_DIR +
                            "/scenes/verification/" + c.scene + ".toml' -q --out '" + out.string() + "' > '" +
                            out.string() + ".log' 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const auto ev = read_csv(out / "bond_events.csv");
    REQUIRE(ev.size() == 2);  // header + one event
    CHECK(ev[0] == std::vector<std::string>{"step", "time", "tag_i", "tag_j", "mode", "sigma_max", "tau_max"});
    CHECK(ev[1][0] == c.step);
    CHECK(ev[1][2] == "0");
    CHECK(ev[1][3] == "1");
    CHECK(ev[1][4] == c.mode);
    CHECK(!fs::exists(out / "bond_events.csv.tmp"));
    const auto th = read_csv(out / "thermo.csv");
    REQUIRE(th.size() > 2);
    const auto& head = th.front();
    const auto& last = th.back();
    auto col = [&](const std::string& name) {
      for (std::size_t k = 0; k < head.size(); ++k)
        if (head[k] == name) return last.at(k);
      return std::string("missing");
    };
    CHECK(col("bonds_intact") == "0");
    CHECK(col("bonds_broken") == "1");
    CHECK(col(std::string("bonds_broken_") + c.mode) == "1");
    const std::string summary = slurp(out / "summary.json");
    CHECK(summary.find(std::string("\"bonds_broken_") + c.mode + "\": 1") != std::string::npos);
  }
}
