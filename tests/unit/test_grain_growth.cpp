// End to end with the kdem binary (KDEM_EXE): a [[phase]] with `grow = { rate }` multiplies
// every radius by (1 + rate dt) before each of its steps (mass and moment of inertia at constant
// density) and ends on its `until`. A contact-free simple-cubic lattice follows
// R_k = R0 (1 + rate dt)^k and stops at the first step whose porosity reaches the target; two
// grains farther apart than the skin meet at the closed-form step; a loose sample in a closed box of fixed walls grows until its mean stress reaches a target; a
// restart from a checkpoint written mid-growth gives the same thermo rows bit for bit.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/checkpoint.hpp"
#include "tests/support/io_test_support.hpp"
#include "tests/support/scene_texts.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif

using Catch::Matchers::ContainsSubstring;
namespace fs = std::filesystem;
namespace test = kdem::test;

namespace {

fs::path work;
void use_dir(const std::string& name, const std::string& text) {
  work = test::fresh_dir("kdem_test_grow_" + name);
  std::ofstream(work / "scene.toml") << text;
}
test::KdemResult run_kdem(const std::string& args) { return test::run_kdem(KDEM_EXE, work, args); }

// thermo.csv as a header and rows of numbers.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<std::string> lines;  // the rows as written
  std::size_t col(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    FAIL("thermo.csv has no column " << name);
    return 0;
  }
};
Table read_thermo(const fs::path& csv) {
  Table t;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) t.header.push_back(h);
  while (std::getline(in, line)) {
    t.lines.push_back(line);
    std::stringstream ls(line);
    std::vector<double> row;
    for (std::string v; std::getline(ls, v, ',');) row.push_back(std::stod(v));
    t.rows.push_back(row);
  }
  return t;
}

// 64 grains of radius R0 = 3 mm on a simple-cubic lattice of spacing a = 10 mm filling a fully
// periodic 40 mm cube: no two grains touch until R = a / 2, beyond the target porosity 0.6
// (R* = a (3 (1 - 0.6) / (4 pi))^(1/3) = 4.57 mm).
const std::string lattice_scene = R"(
[run]
dt = 1.0e-6
steps = 100000
thermo_every = 100
seed = 1

[domain]
box = [[0.0, 0.04], [0.0, 0.04], [0.0, 0.04]]
periodic = [true, true, true]
gravity = [0.0, 0.0, 0.0]
)" + test::glass_material() + test::hooke_contact("1.0e6", "2.857e5", "0.0", "0.0") +
                                  R"(
[grains]
material = "glass"
generate = { count = 64, radius = 3.0e-3, method = "lattice", spacing = 1.0e-2 }

[output]
dir = "out"

[[phase]]
name = "grow"
steps = 5000
grow = { rate = 500.0 }
until = "porosity <= 0.6"
check_every = 1
)";

// 100 grains (0.9 .. 1.1 mm, random-loose, solid fraction 0.24) in a closed 12 mm box of six
// fixed walls, damped; growing at 5 /s (1 + 1.2e-5 a step) until the sample's mean stress
// reaches 20 kPa (porosity 0.54, counted in the whole box, with its wall effect).
std::string box_scene(const std::string& extra_output) {
  std::string s = R"(
[run]
dt = "auto"
dt_safety = 0.2
steps = 200000
thermo_every = 50
seed = 5

[domain]
box = [[0.0, 0.012], [0.0, 0.012], [0.0, 0.012]]
periodic = [false, false, false]
gravity = [0.0, 0.0, 0.0]
)" + test::glass_material() +
                  test::hooke_contact("1.0e5", "2.857e4", "200.0", "100.0") + R"(
[damping]
local = 0.3

[grains]
material = "glass"

[grains.generate]
count = 100
radius = { distribution = "uniform", min = 0.9e-3, max = 1.1e-3 }
method = "random-loose"
)";
  const char* walls[6][3] = {{"xlo", "x", "lo"}, {"xhi", "x", "hi"}, {"ylo", "y", "lo"},
                             {"yhi", "y", "hi"}, {"zlo", "z", "lo"}, {"zhi", "z", "hi"}};
  for (auto& w : walls)
    s += std::string("\n[[wall]]\nname = \"") + w[0] + "\"\naxis = \"" + w[1] + "\"\nside = \"" + w[2] +
         "\"\nposition = " + (std::string(w[2]) == "lo" ? "0.0" : "0.012") + "\n";
  s += R"(
[output]
dir = "out"
)" + extra_output +
       R"(
[[phase]]
name = "grow"
steps = 100000
grow = { rate = 5.0 }
until = "mean_stress >= 2.0e4"
check_every = 1

[[phase]]
name = "hold"
steps = 200
)";
  return s;
}

// Two grains of R0 = 1 mm at rest, 0.24 mm apart (1.2 x the default skin 0.1 x 2 R0: not in
// the neighbour list at the start), growing by 1 + 500 x 1e-6 a step: they touch at the first
// step k with 2 R0 f^k > 2.24 mm, found only if the growth counts against the skin (nothing
// moves before they touch, so no displacement triggers a rebuild).
const std::string pair_scene = R"(
[run]
dt = 1.0e-6
steps = 100000
thermo_every = 1000
seed = 1

[domain]
box = [[-0.01, 0.01], [-0.01, 0.01], [-0.01, 0.01]]
periodic = [false, false, false]
gravity = [0.0, 0.0, 0.0]
)" + test::glass_material() + test::hooke_contact("1.0e6", "2.857e5", "0.0", "0.0") +
                               R"(
[grains]
material = "glass"
positions = [[-1.12e-3, 0.0, 0.0], [1.12e-3, 0.0, 0.0]]
radii = [1.0e-3, 1.0e-3]

[output]
dir = "out"

[[phase]]
name = "grow"
steps = 5000
grow = { rate = 500.0 }
until = "contacts >= 1"
check_every = 1
)";

}  // namespace

TEST_CASE("grow: two grains beyond the skin meet at the closed-form step (growth counts against the skin)",
          "[io][phase][grow]") {
  use_dir("pair", pair_scene);
  const auto r = run_kdem("run scene.toml");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Table t = read_thermo(work / "out/thermo.csv");
  const double f = 1.0 + 500.0 * 1.0e-6;
  long k_touch = 0;
  for (double R = 1.0e-3; !(2 * R > 2.24e-3); R *= f) ++k_touch;  // the kernel's product
  const auto& last = t.rows.back();
  INFO("contact at step " << last[t.col("step")] << ", closed form " << k_touch);
  CHECK(static_cast<long>(last[t.col("step")]) == k_touch);
  CHECK(last[t.col("contacts")] == 1);
  CHECK_THAT(test::slurp(work / "out/summary.json"), ContainsSubstring("\"until\""));
}

TEST_CASE("grow: a contact-free lattice follows R0 (1 + rate dt)^k to the target porosity", "[io][phase][grow]") {
  use_dir("lattice", lattice_scene);
  const auto r = run_kdem("run scene.toml");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Table t = read_thermo(work / "out/thermo.csv");
  const double pi = std::acos(-1.0), R0 = 3.0e-3, a = 1.0e-2, N = 64, f = 1.0 + 500.0 * 1.0e-6;
  const std::size_t c_step = t.col("step"), c_vs = t.col("grain_volume"), c_n = t.col("porosity"),
                    c_ke = t.col("kinetic_energy");
  // The closed form: R_k = R0 f^k; the phase ends at the first k with porosity <= 0.6.
  const double R_target = a * std::cbrt(3.0 * (1.0 - 0.6) / (4.0 * pi));
  const long k_end = static_cast<long>(std::ceil(std::log(R_target / R0) / std::log(f)));
  REQUIRE(t.rows.size() >= 5);
  for (const auto& row : t.rows) {
    const double k = row[c_step];
    const double R = std::cbrt(row[c_vs] / (N * 4.0 / 3.0 * pi));
    INFO("step " << k << ": R = " << R << ", closed form " << R0 * std::pow(f, k));
    CHECK(std::abs(R - R0 * std::pow(f, k)) <= 1e-12 * R);
    CHECK(row[c_ke] == 0.0);  // nothing touches: no force, no motion
  }
  const auto& last = t.rows.back();
  INFO("ended at step " << last[c_step] << ", closed form " << k_end << ", porosity " << last[c_n]);
  CHECK(static_cast<long>(last[c_step]) == k_end);
  CHECK(last[c_n] <= 0.6);
  const double R_end = std::cbrt(last[c_vs] / (N * 4.0 / 3.0 * pi));
  CHECK(R_end >= R_target);
  CHECK(R_end - R_target <= R_target * (f - 1.0));  // within one increment of R*
  const std::string summary = test::slurp(work / "out/summary.json");
  CHECK_THAT(summary, ContainsSubstring("\"until\""));
}

TEST_CASE("grow: a loose sample in a closed box of fixed walls reaches a mean stress target",
          "[io][phase][grow][walls]") {
  use_dir("box", box_scene(""));
  const auto r = run_kdem("run scene.toml");
  INFO(r.err);
  REQUIRE(r.status == 0);
  const Table t = read_thermo(work / "out/thermo.csv");
  const std::size_t c_p = t.col("mean_stress"), c_n = t.col("porosity"), c_phase = t.col("phase"),
                    c_z = t.col("coordination_number");
  const double n0 = t.rows.front()[c_n];
  // The row at the end of the growth phase (the last row of phase 0).
  std::size_t end = 0;
  for (std::size_t k = 0; k < t.rows.size(); ++k)
    if (t.rows[k][c_phase] == 0) end = k;
  const auto& row = t.rows[end];
  INFO("porosity " << n0 << " -> " << row[c_n] << ", mean stress " << row[c_p] << " Pa, Z " << row[c_z]);
  CHECK(row[c_p] >= 2.0e4);
  CHECK(row[c_p] < 3.0e4);  // checked every step: the target is not overshot far
  CHECK(n0 > 0.7);
  CHECK(row[c_n] < 0.6);  // the grains filled the box
  CHECK(row[c_z] > 2.0);  // a contact network carries the stress
  // Every earlier row of the growth phase is below the target (the phase ended at the first).
  for (std::size_t k = 0; k < end; ++k) CHECK(t.rows[k][c_p] < 2.0e4);
}

TEST_CASE("grow: a restart from a checkpoint written mid-growth gives the same rows", "[io][phase][grow][restart]") {
  if (!kdem::checkpoints_available()) SKIP("built without HDF5");
  use_dir("restart", box_scene("checkpoint_every = 400\ncheckpoint_keep = 1000\n"));
  REQUIRE(run_kdem("run scene.toml --out straight").status == 0);
  const Table a = read_thermo(work / "straight/thermo.csv");
  const std::size_t c_step = a.col("step"), c_phase = a.col("phase");
  long grow_end = 0;
  for (const auto& row : a.rows)
    if (row[c_phase] == 0) grow_end = static_cast<long>(row[c_step]);
  INFO("growth ended at step " << grow_end);
  REQUIRE(grow_end > 15600);
  for (long at : {4000L, 15600L}) {  // both mid-growth: a sparse gas, then a contact network forming
    const std::string out = "re" + std::to_string(at);
    const auto r =
        run_kdem("run scene.toml --out " + out + " --restart straight/checkpoint-" + std::to_string(at) + ".h5");
    INFO(r.err);
    REQUIRE(r.status == 0);
    const Table b = read_thermo(work / out / "thermo.csv");
    std::vector<std::string> la, lb;
    for (std::size_t k = 0; k < a.rows.size(); ++k)
      if (a.rows[k][c_step] > at) la.push_back(a.lines[k]);
    for (std::size_t k = 0; k < b.rows.size(); ++k)
      if (b.rows[k][c_step] > at) lb.push_back(b.lines[k]);
    CHECK(la.size() >= 10);
    CHECK(la == lb);
  }
}
