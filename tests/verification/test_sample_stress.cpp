// The sample's average stress tensor and its invariants (boundary/sample_stress.hpp,
// boundary/stress_invariants.hpp): an n^3 simple cubic lattice whose overlap differs per axis,
// inside six fixed walls that touch no grain, gives sigma_aa = n^2 (n - 1) k_n delta_a s_a / V in
// closed form (V the walls' box), no shear, and from it p, q, eta, b and the direction of s1; the
// thermo columns carry the same. A scene with no walls and no membrane has no stress columns.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "boundary/sample_stress.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

// n^3 grains of radius R at spacing s[a] along axis a, the first at 1 mm from the origin; with
// `walls`, six fixed walls at 5 mm outside the lattice on every side (no grain touches them).
std::string lattice_scene(int n, double R, const std::array<double, 3>& s, bool walls,
                          std::array<double, 3>* lo = nullptr, std::array<double, 3>* hi = nullptr) {
  std::ostringstream t;
  std::array<double, 3> a{}, b{};
  for (int d = 0; d < 3; ++d) {
    a[d] = 1e-3 - R - 5e-3;
    b[d] = 1e-3 + (n - 1) * s[d] + R + 5e-3;
  }
  if (lo) *lo = a;
  if (hi) *hi = b;
  t << "[run]\ndt = 1e-6\nsteps = 10\nthermo_every = 10\n"
    << "[domain]\nbox = [[" << num(a[0] - 1e-3) << ", " << num(b[0] + 1e-3) << "], [" << num(a[1] - 1e-3) << ", "
    << num(b[1] + 1e-3) << "], [" << num(a[2] - 1e-3) << ", " << num(b[2] + 1e-3)
    << "]]\nperiodic = [false, false, false]\ngravity = [0.0, 0.0, 0.0]\n"
    << "[[material]]\nname = \"glass\"\ndensity = 2500.0\nyoungs_modulus = 7e10\npoisson_ratio = 0.25\nfriction = 0.3\n"
    << "[contact]\nlaw = \"hooke\"\nkn = 1.0e4\nkt = 2.0e3\ngamma_n = 0.0\ngamma_t = 0.0\n"
    << "[grains]\nmaterial = \"glass\"\npositions = [";
  bool first = true;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        t << (first ? "" : ", ") << "[" << num(1e-3 + i * s[0]) << ", " << num(1e-3 + j * s[1]) << ", "
          << num(1e-3 + k * s[2]) << "]";
        first = false;
      }
  t << "]\nradii = [";
  for (int g = 0; g < n * n * n; ++g) t << (g ? ", " : "") << num(R);
  t << "]\n";
  if (walls)
    for (int d = 0; d < 3; ++d)
      for (int side = 0; side < 2; ++side) {
        const char* ax = d == 0 ? "x" : d == 1 ? "y" : "z";
        t << "[[wall]]\nname = \"" << ax << (side ? "hi" : "lo") << "\"\naxis = \"" << ax << "\"\nside = \""
          << (side ? "hi" : "lo") << "\"\nposition = " << num(side ? b[d] : a[d]) << "\n";
      }
  return t.str();
}

double column(const ThermoValues& row, const std::string& name) {
  for (const auto& kv : row)
    if (kv.first == name) return kv.second;
  FAIL("no thermo column " << name);
  return 0;
}

bool has_column(const ThermoValues& row, const std::string& name) {
  for (const auto& kv : row)
    if (kv.first == name) return true;
  return false;
}

}  // namespace

TEST_CASE("simple cubic lattice, overlaps 1e-5 / 1e-5 / 3e-5, far walls: sigma, p, q, eta, b, s1 along z",
          "[verification][stress]") {
  const int n = 4;
  const double R = 1e-3, k = 1.0e4;
  const std::array<double, 3> delta = {1e-5, 1e-5, 3e-5};
  const std::array<double, 3> s = {2 * R - delta[0], 2 * R - delta[1], 2 * R - delta[2]};
  std::array<double, 3> lo{}, hi{};
  auto sim = build_simulation(read_scene_text(lattice_scene(n, R, s, true, &lo, &hi), "lattice.toml"));
  sim->setup();
  const auto* stage = sim->find_stage<SampleStressStage>();
  REQUIRE(stage != nullptr);
  double V = 0;
  const auto sig = stage->stress(*sim, &V);
  CHECK(V == Approx((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])).epsilon(1e-12));
  std::array<double, 3> expect{};
  for (int a = 0; a < 3; ++a) expect[a] = n * n * (n - 1) * k * delta[a] * s[a] / V;
  for (int a = 0; a < 3; ++a) {
    CHECK(sig[4 * a] == Approx(expect[a]).epsilon(1e-9));
    for (int b = 0; b < 3; ++b)
      if (a != b) CHECK(std::fabs(sig[3 * a + b]) < 1e-9 * expect[2]);
  }
  const ThermoValues row = sim->thermo_values();
  const double p = (expect[0] + expect[1] + expect[2]) / 3;
  const double q = expect[2] - expect[0];  // axisymmetric: s2 = s3
  CHECK(column(row, "stress_zz") == Approx(expect[2]).epsilon(1e-9));
  CHECK(std::fabs(column(row, "stress_xy")) < 1e-9 * expect[2]);
  CHECK(column(row, "mean_stress") == Approx(p).epsilon(1e-9));
  CHECK(column(row, "deviator_stress") == Approx(q).epsilon(1e-8));
  CHECK(column(row, "stress_ratio") == Approx(q / p).epsilon(1e-8));
  CHECK(column(row, "b_value") == Approx(0.0).margin(1e-6));
  CHECK(column(row, "principal_stress_1") == Approx(expect[2]).epsilon(1e-9));
  CHECK(column(row, "principal_stress_3") == Approx(expect[1]).epsilon(1e-6));
  CHECK(column(row, "principal_direction_1_z") == Approx(1.0).epsilon(1e-12));
  CHECK(std::fabs(column(row, "principal_direction_1_x")) < 1e-9);
  CHECK(column(row, "sample_volume") == Approx(V).epsilon(1e-12));
}

TEST_CASE("a lattice with equal overlaps is isotropic: q = 0, eta = 0", "[verification][stress]") {
  const double R = 1e-3, d = 2e-5;
  auto sim =
      build_simulation(read_scene_text(lattice_scene(4, R, {2 * R - d, 2 * R - d, 2 * R - d}, true), "iso.toml"));
  sim->setup();
  const ThermoValues row = sim->thermo_values();
  CHECK(column(row, "mean_stress") > 0);
  CHECK(column(row, "deviator_stress") < 1e-9 * column(row, "mean_stress"));
  CHECK(column(row, "stress_ratio") < 1e-9);
}

TEST_CASE("no walls, no membrane: no stress stage, no stress columns", "[verification][stress]") {
  const double R = 1e-3;
  auto sim = build_simulation(read_scene_text(lattice_scene(2, R, {3 * R, 3 * R, 3 * R}, false), "cloud.toml"));
  sim->setup();
  CHECK(sim->find_stage<SampleStressStage>() == nullptr);
  CHECK_FALSE(has_column(sim->thermo_values(), "mean_stress"));
}
