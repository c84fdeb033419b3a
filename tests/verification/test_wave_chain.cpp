// End to end: `kdem run` on scenes/verification/wave_chain.toml (a pre-compressed chain of equal
// grains with Hooke contacts, grain 0 driven with a sin^2 displacement pulse, receivers at
// grains 0, 50 and 200). Closed form: the pulse travels at c = d sqrt(k/m) in the
// long-wavelength limit (docs/verification.md "Wave propagation in a chain"); the speed between
// the two receivers, from the peaks of their displacements and from their half-amplitude
// crossings, is within 2 % of it. The driven grain follows its expression, a restart continues
// signals.csv exactly, and the same pulse given by a [[phase.group]] in phase_time arrives the
// phase's start later.
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/kdem_config.hpp"
#include "tests/support/scratch.hpp"

#ifndef KDEM_EXE
#error "KDEM_EXE must name the kdem executable"
#endif
#ifndef KDEM_SOURCE_DIR
#error "KDEM_SOURCE_DIR must name the source tree"
#endif

namespace fs = std::filesystem;

namespace {

const double pi = 3.14159265358979323846;
// The scene's figures (scenes/verification/wave_chain.toml).
const double radius = 0.005, spacing = 0.00999, density = 2000.0, kn = 1.0e5;
const double amplitude = 1.0e-7, duration = 5.0e-3;
const int near_grain = 50, far_grain = 200;

struct Signals {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const {
    std::size_t k = 0;
    while (k < header.size() && header[k] != name) ++k;
    REQUIRE(k < header.size());
    std::vector<double> c;
    for (const auto& r : rows) c.push_back(r.at(k));
    return c;
  }
};

Signals read_signals(const fs::path& p) {
  std::ifstream in(p);
  REQUIRE(in);
  Signals s;
  std::string line;
  REQUIRE(std::getline(in, line));
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) s.header.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) r.push_back(std::stod(c));
    REQUIRE(r.size() == s.header.size());
    s.rows.push_back(r);
  }
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// kdem run on the scene with `args`; the output in `out`.
void run_kdem(const fs::path& out, const std::string& scene, const std::string& args = "") {
  const std::string cmd = "OMP_NUM_THREADS=1 '" + std::string(KDEM_EXE) + "' run '" + scene + "' -q --out '" +
                          out.string() + "' " + args + " > '" + out.string() + ".log' 2>&1";
  INFO(cmd);
  REQUIRE(std::system(cmd.c_str()) == 0);
}

std::string chain_scene() { return std::string(KDEM_SOURCE_DIR) + "/scenes/verification/wave_chain.toml"; }

// The time of the largest value of u (a parabola through the largest sample and its neighbours).
double peak_time(const std::vector<double>& t, const std::vector<double>& u) {
  std::size_t i = 1;
  for (std::size_t k = 1; k + 1 < u.size(); ++k)
    if (u[k] > u[i]) i = k;
  const double a = u[i - 1], b = u[i], c = u[i + 1];
  return t[i] + 0.5 * (a - c) / (a - 2 * b + c) * (t[i + 1] - t[i]);
}

// The first time u reaches half its largest value (linear between samples).
double half_rise_time(const std::vector<double>& t, const std::vector<double>& u) {
  double top = 0;
  for (double v : u) top = std::max(top, v);
  for (std::size_t k = 1; k < u.size(); ++k)
    if (u[k] >= 0.5 * top) return t[k - 1] + (0.5 * top - u[k - 1]) / (u[k] - u[k - 1]) * (t[k] - t[k - 1]);
  FAIL("the signal never reaches half its peak");
  return 0;
}

}  // namespace

TEST_CASE("wave chain: the pulse travels at d sqrt(k/m)", "[verification][waves][cli]") {
  const fs::path out = kdem::test::scratch_path("kdem_test_wave_chain");
  run_kdem(out, chain_scene());
  const Signals s = read_signals(out / "signals.csv");
  REQUIRE(s.rows.size() == 1601);  // steps 0 to 1600
  const std::vector<double> t = s.column("time");
  const double mass = density * 4.0 / 3.0 * pi * radius * radius * radius;
  const double c = spacing * std::sqrt(kn / mass);
  const double distance = (far_grain - near_grain) * spacing;
  const double v_peak = distance / (peak_time(t, s.column("far_ux")) - peak_time(t, s.column("near_ux")));
  const double v_rise = distance / (half_rise_time(t, s.column("far_ux")) - half_rise_time(t, s.column("near_ux")));
  std::printf(
      "wave chain: c = d sqrt(k/m) = %.6g m/s; measured %.6g m/s by the peaks (%+.3f %%), %.6g m/s by "
      "the half-amplitude rise (%+.3f %%)\n",
      c, v_peak, 100 * (v_peak / c - 1), v_rise, 100 * (v_rise / c - 1));
  CHECK(std::abs(v_peak / c - 1) < 0.02);
  CHECK(std::abs(v_rise / c - 1) < 0.02);
  // The pulse reaches the receivers whole: their peaks are the source's amplitude to 0.5 %.
  for (const char* r : {"near_ux", "far_ux"}) {
    double top = 0;
    for (double v : s.column(r)) top = std::max(top, v);
    CHECK(std::abs(top / amplitude - 1) < 5e-3);
  }
}

TEST_CASE("wave chain: the driven grain follows its expression, held in y and z", "[verification][waves][cli]") {
  const fs::path out = kdem::test::scratch_path("kdem_test_wave_source");
  run_kdem(out, chain_scene(), "--set run.steps=400");
  const Signals s = read_signals(out / "signals.csv");
  const std::vector<double> t = s.column("time"), u = s.column("source_ux"), v = s.column("source_vx");
  const std::vector<double> uy = s.column("source_uy"), vz = s.column("source_vz");
  for (std::size_t k = 0; k < t.size(); ++k) {
    INFO("row " << k << ", t = " << t[k]);
    const double ph = pi * t[k] / duration;
    const double u_exact = t[k] < duration ? amplitude * std::sin(ph) * std::sin(ph) : 0.0;
    // The step-end velocity: the centred difference of u over dt, second order in dt except
    // at the pulse's end, where u'' jumps (there: - A (pi/T)^2 dt / 4, 0.3 % of the peak).
    const double v_exact = t[k] < duration ? amplitude * pi / duration * std::sin(2 * ph) : 0.0;
    CHECK(std::abs(u[k] - u_exact) < 1e-9 * amplitude);
    CHECK(std::abs(v[k] - v_exact) < 5e-3 * amplitude * pi / duration);
    CHECK(uy[k] == 0.0);
    CHECK(vz[k] == 0.0);
  }
}

#if KDEM_HAVE_HDF5
TEST_CASE("wave chain: a restart continues signals.csv exactly", "[verification][waves][cli][checkpoint]") {
  const fs::path out = kdem::test::scratch_path("kdem_test_wave_restart");
  run_kdem(out, chain_scene(), "--set run.steps=900 --set output.checkpoint_every=450 --set output.receivers_every=3");
  const std::string unbroken = slurp(out / "signals.csv");
  REQUIRE(fs::exists(out / "checkpoint-450.h5"));
  run_kdem(
      out, chain_scene(),
      "--set run.steps=900 --set output.receivers_every=3 --restart '" + (out / "checkpoint-450.h5").string() + "'");
  CHECK(slurp(out / "signals.csv") == unbroken);
  CHECK(read_signals(out / "signals.csv").rows.size() == 301);  // steps 0, 3, ..., 900
}
#endif

TEST_CASE("wave chain: a [[phase.group]] drive counts phase_time from its phase", "[verification][waves][cli]") {
  const fs::path dir = kdem::test::scratch_path("kdem_test_wave_phase_scene");
  fs::create_directories(dir);
  // The chain at rest for 100 steps, then the pulse from a phase, in phase_time.
  std::string text = slurp(chain_scene());
  const std::string drive = "displacement = [\"time < T ? A * sin(_pi * time / T)^2 : 0\", 0.0, 0.0]\n";
  const auto at = text.find(drive);
  REQUIRE(at != std::string::npos);
  text.replace(at, drive.size(), "velocity = [0.0, 0.0, 0.0]\n");
  text +=
      "\n[[phase]]\nname = \"rest\"\nsteps = 100\n\n[[phase]]\nname = \"pulse\"\nsteps = 1500\n\n"
      "[[phase.group]]\nname = \"source\"\n"
      "displacement = [\"phase_time < T ? A * sin(_pi * phase_time / T)^2 : 0\", 0.0, 0.0]\n";
  const std::string grains = std::string(KDEM_SOURCE_DIR) + "/scenes/verification/wave_chain.csv";
  const auto file = text.find("file = \"wave_chain.csv\"");
  REQUIRE(file != std::string::npos);
  text.replace(file, std::string("file = \"wave_chain.csv\"").size(), "file = \"" + grains + "\"");
  const fs::path scene = dir / "phase_chain.toml";
  std::ofstream(scene) << text;
  const fs::path out = kdem::test::scratch_path("kdem_test_wave_phase");
  run_kdem(out, scene.string());
  const fs::path direct_out = kdem::test::scratch_path("kdem_test_wave_direct");
  run_kdem(direct_out, chain_scene(), "--set run.steps=1500");
  const Signals phased = read_signals(out / "signals.csv"), direct = read_signals(direct_out / "signals.csv");
  REQUIRE(phased.rows.size() == 1601);
  REQUIRE(direct.rows.size() == 1501);
  // Row k + 100 of the phased run is row k of the direct one (phase_time = time - 100 dt, which
  // rounds differently from time, a displacement x - x_ref carries the round-off of x (1e-16 m
  // here) and the 100 steps at rest leave the round-off of the pre-compression's forces: they
  // agree to 1e-4 of each signal's size (measured: 1e-15 to 6e-6), not bit for bit; one step
  // late would be 1e-2).
  for (const char* col : {"source_ux", "near_ux", "far_ux", "far_vx", "near_fx"}) {
    INFO(col);
    const std::vector<double> a = phased.column(col), b = direct.column(col);
    double scale = 0;
    for (double v : b) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < 100; ++k) CHECK(std::abs(a[k]) <= 1e-4 * scale);  // at rest
    double worst = 0;
    for (std::size_t k = 0; k < b.size(); ++k) worst = std::max(worst, std::abs(a[k + 100] - b[k]) / scale);
    std::printf("wave chain, pulse from a phase: %s agrees with the direct run to %.3g of its size\n", col, worst);
    CHECK(worst <= 1e-4);
  }
}
