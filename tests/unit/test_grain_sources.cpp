// Grain sources: the seeded generator (determinism, no overlaps incl. periodic images, lattice
// counts), the CSV reader (good file, missing column, bad number at line N, empty file) and
// the grain-set checks.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "core/error.hpp"
#include "io/grain_sources.hpp"
#include "tests/support/grain_sets.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
using Catch::Matchers::StartsWith;

namespace {

using test::cube_box;

// Brute force O(N^2) smallest gap (distance - R_i - R_j), minimum image on periodic axes.
real smallest_gap(const GrainSet& g, const DomainSettings& d) {
  real best = 1e300;
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j) {
      real dx[3] = {g.x[i] - g.x[j], g.y[i] - g.y[j], g.z[i] - g.z[j]};
      for (int k = 0; k < 3; ++k) {
        const real L = d.hi[k] - d.lo[k];
        if (d.periodic[k]) dx[k] -= L * std::round(dx[k] / L);
      }
      best = std::min(best, std::sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]) - g.radius[i] - g.radius[j]);
    }
  return best;
}

GenerateSpec spec(long n, real rmin, real rmax, const DomainSettings& d) {
  GenerateSpec s;
  s.count = n;
  s.radius.kind = rmin == rmax ? RadiusSpec::Kind::constant : RadiusSpec::Kind::uniform;
  s.radius.min = rmin;
  s.radius.max = rmax;
  s.lo = d.lo;
  s.hi = d.hi;
  s.seed = 1234;
  return s;
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto p = test::scratch_path(name);
  std::ofstream(p) << text;
  return p.string();
}

std::string csv_error(const std::string& text) {
  const std::string path = write_file("kdem_test_grains.csv", text);
  MaterialList mats(2);
  mats[0].name = "glass";
  mats[1].name = "steel";
  try {
    read_grain_csv(path, mats, 0);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("generator: random-loose is deterministic for a seed and never overlaps", "[io][generate]") {
  for (bool periodic : {false, true}) {
    INFO("periodic " << periodic);
    const DomainSettings d = cube_box(0.01, periodic);
    const GenerateSpec s = spec(600, 2e-4, 4e-4, d);  // solid fraction ~0.19
    const GrainSet a = generate_grains(s, d);
    const GrainSet b = generate_grains(s, d);
    REQUIRE(a.size() == 600);
    CHECK(a.x == b.x);
    CHECK(a.y == b.y);
    CHECK(a.z == b.z);
    CHECK(a.radius == b.radius);
    CHECK(smallest_gap(a, d) >= 0.0);
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a.tag[i] == static_cast<tag_t>(i));
      CHECK(a.radius[i] >= 2e-4);
      CHECK(a.radius[i] <= 4e-4);
      for (real v : {a.x[i], a.y[i], a.z[i]}) {
        if (periodic) {
          CHECK(v >= 0.0);
          CHECK(v < 0.01);
        } else {  // whole grain inside
          CHECK(v >= a.radius[i]);
          CHECK(v <= 0.01 - a.radius[i]);
        }
      }
    }
    // Another seed gives other grains.
    GenerateSpec s2 = s;
    s2.seed = 99;
    CHECK(generate_grains(s2, d).x != a.x);
  }
}

TEST_CASE("generator: the first values for seed 42 are fixed (portable RNG transforms)", "[io][generate]") {
  // std::mt19937_64's output is fixed by the standard and the transforms are kdem's own, so
  // these numbers must be the same on every platform and compiler. Changing them changes
  // every generated scene: do so only on purpose.
  const DomainSettings d = cube_box(1.0, false);
  GenerateSpec s = spec(3, 0.01, 0.02, d);
  s.seed = 42;
  const GrainSet g = generate_grains(s, d);
  // r_i = 0.01 + 0.01 u_i with u_i the first three uniform draws.
  std::mt19937_64 eng(42);
  for (int i = 0; i < 3; ++i) {
    const double u = static_cast<double>(eng() >> 11) * 0x1.0p-53;
    CHECK(g.radius[static_cast<std::size_t>(i)] == 0.01 + (0.02 - 0.01) * u);
  }
}

TEST_CASE("generator: random-loose reports a packing that does not fit", "[io][generate]") {
  const DomainSettings d = cube_box(0.01, true);
  const GenerateSpec s = spec(4000, 3e-4, 3e-4, d);  // solid fraction 0.45: beyond random loose
  try {
    generate_grains(s, d);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK_THAT(std::string(e.what()), StartsWith("random-loose placement fitted only"));
    CHECK_THAT(std::string(e.what()), ContainsSubstring("of 4000 grains"));
  }
}

TEST_CASE("generator: lattices fill the region, honour periodic images, and report overflow", "[io][generate]") {
  SECTION("simple cubic, bounded box: (L - 2r) / (2r) + 1 per axis") {
    const DomainSettings d = cube_box(0.01, false);
    GenerateSpec s = spec(1000, 5e-4, 5e-4, d);
    s.method = GenerateSpec::Method::lattice;
    const GrainSet g = generate_grains(s, d);  // exactly 10 x 10 x 10
    CHECK(g.size() == 1000);
    CHECK(smallest_gap(g, d) >= -1e-12);
    s.count = 1001;
    CHECK_THROWS_WITH(generate_grains(s, d), ContainsSubstring("holds only 1000 of the 1001 grains"));
  }
  SECTION("hcp is denser than simple cubic and has no overlaps, periodic or not") {
    for (bool periodic : {false, true}) {
      const DomainSettings d = cube_box(0.01, periodic);
      GenerateSpec s = spec(1100, 4.5e-4, 5e-4, d);
      s.method = GenerateSpec::Method::lattice;
      s.lattice = GenerateSpec::Lattice::hcp;
      const GrainSet g = generate_grains(s, d);
      CHECK(g.size() == 1100);  // more than the 1000 sites of simple cubic
      CHECK(smallest_gap(g, d) >= -1e-12);
    }
  }
  SECTION("spacing below a diameter is refused") {
    const DomainSettings d = cube_box(0.01, false);
    GenerateSpec s = spec(10, 5e-4, 5e-4, d);
    s.method = GenerateSpec::Method::lattice;
    s.spacing = 9e-4;
    CHECK_THROWS_WITH(generate_grains(s, d), ContainsSubstring("below the largest diameter"));
  }
}

TEST_CASE("generator: random velocities have zero momentum and the requested rms speed", "[io][generate]") {
  const DomainSettings d = cube_box(0.01, true);
  GenerateSpec s = spec(500, 2e-4, 3e-4, d);
  s.velocity_rms = 0.7;
  const GrainSet g = generate_grains(s, d);
  double p[3] = {0, 0, 0}, v2 = 0, pscale = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double m = std::pow(g.radius[i], 3);  // one material: mass ~ r^3
    p[0] += m * g.vx[i];
    p[1] += m * g.vy[i];
    p[2] += m * g.vz[i];
    pscale += m * 0.7;
    v2 += g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] + g.vz[i] * g.vz[i];
  }
  for (double c : p) CHECK(std::fabs(c) < 1e-13 * pscale);
  CHECK(std::sqrt(v2 / 500) == Catch::Approx(0.7).epsilon(1e-12));
}

TEST_CASE("generator: region inside the box", "[io][generate]") {
  const DomainSettings d = cube_box(0.01, true);
  GenerateSpec s = spec(50, 2e-4, 2e-4, d);
  s.lo = {0.0, 0.0, 0.005};
  s.hi = {0.01, 0.01, 0.01};
  const GrainSet g = generate_grains(s, d);
  for (std::size_t i = 0; i < g.size(); ++i) CHECK(g.z[i] >= 0.005 + 2e-4);
  s.hi[2] = 0.02;
  CHECK_THROWS_WITH(generate_grains(s, d), ContainsSubstring("is not inside the box"));
}

TEST_CASE("CSV reader: a good file with optional columns in any order", "[io][csv]") {
  const std::string path = write_file("kdem_test_good.csv",
                                      "# comment line\n"
                                      "radius, x, y, z, vx, material, tag\n"
                                      "0.001, 0.1, 0.2, 0.3, 1.5, steel, 7\n"
                                      "\n"
                                      "0.002,0.4,0.5,0.6,-2e-3,0,8\r\n");
  MaterialList mats(2);
  mats[0].name = "glass";
  mats[1].name = "steel";
  std::vector<int> lines;
  const GrainSet g = read_grain_csv(path, mats, 0, &lines);
  REQUIRE(g.size() == 2);
  CHECK(g.radius[0] == 0.001);
  CHECK(g.x[0] == 0.1);
  CHECK(g.z[1] == 0.6);
  CHECK(g.vx[1] == -2e-3);
  CHECK(g.vy[0] == 0.0);
  CHECK(g.wz[1] == 0.0);
  CHECK(g.material[0] == 1);
  CHECK(g.material[1] == 0);
  CHECK(g.tag[0] == 7);
  CHECK(g.tag[1] == 8);
  CHECK(lines == std::vector<int>{3, 5});
  // Without a tag column the tag is the row index; without material, the default.
  const std::string p2 = write_file("kdem_test_good2.csv", "x,y,z,radius\n0,0,0,1\n1,1,1,1\n");
  const GrainSet h = read_grain_csv(p2, mats, 1);
  CHECK(h.tag == std::vector<tag_t>{0, 1});
  CHECK(h.material == std::vector<int>{1, 1});
}

TEST_CASE("CSV reader: errors name the file, the line and the column", "[io][csv]") {
  const std::string p = test::scratch_path("kdem_test_grains.csv").string();
  CHECK(csv_error("") == p + ": empty grain file: expected a header row (x,y,z,radius,...)");
  CHECK(csv_error("# only a comment\n\n") == p + ": empty grain file: expected a header row (x,y,z,radius,...)");
  CHECK_THAT(csv_error("x,y,radius\n1,2,3\n"), StartsWith(p + ":1: missing required column 'z'"));
  CHECK_THAT(csv_error("x,y,z,r\n"), StartsWith(p + ":1: unknown column 'r'; allowed: x, y, z, radius"));
  CHECK_THAT(csv_error("x,y,z,radius,x\n"), StartsWith(p + ":1: column 'x' appears twice"));
  CHECK_THAT(csv_error("x,y,z,radius\n"), StartsWith(p + ":1: no grains after the header row"));
  CHECK_THAT(csv_error("x,y,z,radius\n1,2,3,4\n1,2,abc,4\n"),
             StartsWith(p + ":3: column 'z': expected a finite number, got 'abc'"));
  CHECK_THAT(csv_error("x,y,z,radius\n1,2,3,4\n\n1,2,3,nan\n"),
             StartsWith(p + ":4: column 'radius': expected a finite number"));
  CHECK_THAT(csv_error("x,y,z,radius\n1,2,3\n"), StartsWith(p + ":2: expected 4 fields (as the header), got 3"));
  CHECK_THAT(csv_error("x,y,z,radius,material\n1,2,3,4,wood\n"),
             StartsWith(p + ":2: column 'material': no material named 'wood' (materials: glass, steel)"));
  CHECK_THAT(csv_error("x,y,z,radius,material\n1,2,3,4,2\n"),
             StartsWith(p + ":2: column 'material': index 2 is out of range"));
  CHECK_THAT(csv_error("x,y,z,radius,tag\n1,2,3,4,-1\n"),
             StartsWith(p + ":2: column 'tag': expected a non-negative integer"));
  CHECK_THROWS_WITH(read_grain_csv("/nonexistent/kdem.csv", MaterialList(1), 0),
                    StartsWith("/nonexistent/kdem.csv: cannot open grain file"));
}

TEST_CASE("CSV reader: a UTF-8 byte-order mark is accepted, a directory is named as one", "[io][csv]") {
  const auto p = test::scratch_path("kdem_test_grains_bom.csv");
  std::ofstream(p, std::ios::binary) << "\xEF\xBB\xBFx,y,z,radius\r\n0,0,0,0.5\r\n2,0,0,0.5\r\n";
  const GrainSet g = read_grain_csv(p.string(), MaterialList(1), 0);
  REQUIRE(g.size() == 2);
  CHECK(g.x[1] == 2.0);
  const auto dir = test::scratch_path("kdem_test_grains_dir");
  std::filesystem::create_directories(dir);
  CHECK_THROWS_WITH(read_grain_csv(dir.string(), MaterialList(1), 0),
                    dir.string() + ": grain file is a directory, not a file");
}

TEST_CASE("grain checks: box, tags, overlaps (with periodic images)", "[io][validate]") {
  auto where = [](std::size_t i) { return "src[" + std::to_string(i) + "]"; };
  auto two = [](real x0, real x1) {
    GrainSet g;
    g.resize(2);
    g.x = {x0, x1};
    g.y = {0.5, 0.5};
    g.z = {0.5, 0.5};
    g.radius = {0.1, 0.1};
    g.tag = {0, 1};
    return g;
  };
  DomainSettings d = cube_box(1.0, false);
  GrainSet g = two(0.3, 0.6);
  CHECK_NOTHROW(validate_grains(g, d, 1, 0.5, where));
  g = two(0.3, 1.2);
  CHECK_THROWS_WITH(
      validate_grains(g, d, 1, 0.5, where),
      StartsWith("src[1]: grain 1 (tag 1): centre x = 1.2 is outside the box [0, 1] (axis not periodic)"));
  // Periodic: wrapped into the box, and the overlap across the face is found.
  d = cube_box(1.0, true);
  g = two(0.05, 1.02);
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where),
                    ContainsSubstring("grains 0 (tag 0) and 1 (tag 1) overlap by"));
  g = two(0.05, 1.9);
  CHECK_NOTHROW(validate_grains(g, d, 1, 0.5, where));
  CHECK(g.x[1] == Catch::Approx(0.9));
  // A small overlap is accepted; a large one is not.
  d = cube_box(1.0, false);
  g = two(0.3, 0.49);  // overlap 0.01 = 0.1 R
  CHECK_NOTHROW(validate_grains(g, d, 1, 0.5, where));
  g = two(0.3, 0.39);  // overlap 0.11 = 1.1 R
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where), ContainsSubstring("1.1 x the smaller radius (limit 0.5)"));
  g = two(0.3, 0.6);
  g.tag = {4, 4};
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where), ContainsSubstring("tag 4 is already used by grain 0"));
  // Tags key pairs by 32 bits each: 2^32 - 1 is the largest (2^32 would share keys with tag 0).
  g = two(0.3, 0.6);
  g.tag = {0, 4294967295};
  CHECK_NOTHROW(validate_grains(g, d, 1, 0.5, where));
  g.tag = {0, 4294967296};
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where),
                    StartsWith("src[1]: grain 1 (tag 4294967296): tag 4294967296 is above the largest tag 4294967295"));
  g = two(0.3, 0.6);
  g.material = {0, 3};
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where), ContainsSubstring("material index 3 out of range"));
  g = two(0.3, 0.6);
  g.radius[0] = 0;
  CHECK_THROWS_WITH(validate_grains(g, d, 1, 0.5, where),
                    StartsWith("src[0]: grain 0 (tag 0): radius must be positive, got 0"));
}

TEST_CASE("grain checks: the cell-grid overlap search equals brute force", "[io][validate]") {
  // Random polydisperse grains with overlaps allowed; compare the largest overlap ratio.
  for (bool periodic : {false, true}) {
    const DomainSettings d = cube_box(0.01, periodic);
    GrainSet g;
    const std::size_t n = 400;
    g.resize(n);
    std::mt19937_64 eng(5);
    auto u = [&] { return static_cast<double>(eng() >> 11) * 0x1.0p-53; };
    for (std::size_t i = 0; i < n; ++i) {
      g.x[i] = 0.01 * u();
      g.y[i] = 0.01 * u();
      g.z[i] = 0.01 * u();
      g.radius[i] = 2e-4 + 3e-4 * u();
      g.tag[i] = static_cast<tag_t>(i);
    }
    const OverlapReport rep = largest_overlap(g, d);
    double best = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        real dx[3] = {g.x[i] - g.x[j], g.y[i] - g.y[j], g.z[i] - g.z[j]};
        for (int k = 0; k < 3; ++k)
          if (periodic) dx[k] -= 0.01 * std::round(dx[k] / 0.01);
        const double ov = g.radius[i] + g.radius[j] - std::sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        if (ov > 0) best = std::max(best, ov / std::min(g.radius[i], g.radius[j]));
      }
    REQUIRE(rep.any);
    CHECK(rep.ratio == Catch::Approx(best).epsilon(1e-12));
  }
}
