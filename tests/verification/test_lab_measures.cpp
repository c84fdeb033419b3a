// The lab-test measures against closed forms (boundary/sample_strain.hpp,
// boundary/packing_measures.hpp, the periodic cell's stress of boundary/sample_stress.hpp):
// void ratio, porosity and coordination of periodic FCC and simple cubic lattices, their fabric
// diag(1/3), rattlers counted out of the mechanical coordination number, the unbalanced-force
// ratio falling to ~0 at rest, the strains of an isotropic compression between translating
// walls (from the run and from the phase start), an `until` on axial_strain, a wall target
// reading a strain, the `phase` column, and a parallel bond's share of the periodic cell's stress.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/membrane_stage.hpp"
#include "boundary/phase.hpp"
#include "boundary/wall_stage.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

const double pi = 3.14159265358979323846;

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

struct Grain {
  std::array<double, 3> x;
  double r;
};

// A scene of `grains` in the box [0, L]^3 (periodic or not), hooke contacts with friction 0.3.
std::string scene(const std::vector<Grain>& grains, const std::array<double, 3>& L, bool periodic,
                  const std::string& extra = "", long steps = 10, double dt = 1e-6) {
  std::ostringstream t;
  t << "[run]\ndt = " << num(dt) << "\nsteps = " << steps << "\nthermo_every = 10\n"
    << "[domain]\nbox = [[0.0, " << num(L[0]) << "], [0.0, " << num(L[1]) << "], [0.0, " << num(L[2]) << "]]\n"
    << "periodic = " << (periodic ? "true" : "false") << "\ngravity = [0.0, 0.0, 0.0]\n"
    << "[[material]]\nname = \"glass\"\ndensity = 2500.0\nyoungs_modulus = 7e10\npoisson_ratio = 0.25\nfriction = 0.3\n"
    << "[contact]\nlaw = \"hooke\"\nkn = 1.0e4\nkt = 2.0e3\ngamma_n = 0.0\ngamma_t = 0.0\n"
    << "[grains]\nmaterial = \"glass\"\npositions = [";
  for (std::size_t g = 0; g < grains.size(); ++g)
    t << (g ? ", " : "") << "[" << num(grains[g].x[0]) << ", " << num(grains[g].x[1]) << ", " << num(grains[g].x[2])
      << "]";
  t << "]\nradii = [";
  for (std::size_t g = 0; g < grains.size(); ++g) t << (g ? ", " : "") << num(grains[g].r);
  t << "]\n" << extra;
  return t.str();
}

// n^3 simple cubic cells of spacing s (grains at (i + 1/2) s).
std::vector<Grain> simple_cubic(int n, double s, double r) {
  std::vector<Grain> g;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) g.push_back({{(i + 0.5) * s, (j + 0.5) * s, (k + 0.5) * s}, r});
  return g;
}

// n^3 FCC unit cells of edge a (4 grains each).
std::vector<Grain> fcc(int n, double a, double r) {
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::vector<Grain> g;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis)
          g.push_back({{(i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a, (k + b[2] + 0.25) * a}, r});
  return g;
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

TEST_CASE("periodic FCC lattice: void ratio, porosity, coordination 12, fabric diag(1/3), stress",
          "[verification][lab]") {
  const int n = 3;
  const double a = 2e-3 * std::sqrt(2.0), r0 = a / (2 * std::sqrt(2.0)), delta = 2e-8;
  const double r = r0 + delta / 2;  // each neighbour pair overlaps by delta
  const double L = n * a;
  auto sim = build_simulation(read_scene_text(scene(fcc(n, a, r), {L, L, L}, true), "fcc.toml"));
  sim->setup();
  const ThermoValues row = sim->thermo_values();
  const double N = 4.0 * n * n * n, vs = N * 4.0 / 3.0 * pi * r * r * r, V = L * L * L;
  CHECK(column(row, "grain_volume") == Approx(vs).epsilon(1e-13));
  CHECK(column(row, "porosity") == Approx(1 - vs / V).epsilon(1e-12));
  CHECK(column(row, "void_ratio") == Approx(V / vs - 1).epsilon(1e-12));
  // Close-packed: solid fraction pi / (3 sqrt 2) at contact.
  CHECK(1 - column(row, "porosity") == Approx(pi / (3 * std::sqrt(2.0))).epsilon(1e-4));
  CHECK(column(row, "coordination_number") == Approx(12.0).epsilon(1e-14));
  CHECK(column(row, "mechanical_coordination_number") == Approx(12.0).epsilon(1e-14));
  CHECK(column(row, "rattlers") == 0);
  for (const char* c : {"fabric_xx", "fabric_yy", "fabric_zz"})
    CHECK(column(row, c) == Approx(1.0 / 3.0).epsilon(1e-12));
  for (const char* c : {"fabric_xy", "fabric_xz", "fabric_yz"}) CHECK(std::fabs(column(row, c)) < 1e-14);
  CHECK(column(row, "fabric_deviator") < 1e-12);
  CHECK(column(row, "unbalanced_force_ratio") < 1e-9);
  CHECK(column(row, "sliding_fraction") == 0);
  // The periodic cell's stress: p = (1/3V) sum F . l = 6 N k delta (2 r - delta) / (3 V).
  const double p = 6 * N * 1.0e4 * delta * (2 * r - delta) / (3 * V);
  CHECK(column(row, "mean_stress") == Approx(p).epsilon(1e-9));
  CHECK(column(row, "stress_zz") == Approx(p).epsilon(1e-9));
  CHECK(column(row, "deviator_stress") < 1e-9 * p);
  CHECK(column(row, "sample_volume") == Approx(V).epsilon(1e-14));
  // A fixed periodic box: no strain.
  CHECK(column(row, "strain_x") == 0);
  CHECK(column(row, "sample_length_z") == Approx(L).epsilon(1e-15));
  // Measures are not stages: the checkpoint's stage list is the pair stage's alone.
  REQUIRE(sim->stages().size() == 1);
}

TEST_CASE("periodic simple cubic lattice: e = s^3 / (4/3 pi r^3) - 1, Z = 6, fabric diag(1/3)", "[verification][lab]") {
  const int n = 4;
  const double r = 1e-3, s = 2 * r * (1 - 1e-5), L = n * s;
  auto sim = build_simulation(read_scene_text(scene(simple_cubic(n, s, r), {L, L, L}, true), "sc.toml"));
  sim->setup();
  const ThermoValues row = sim->thermo_values();
  CHECK(column(row, "void_ratio") == Approx(s * s * s / (4.0 / 3.0 * pi * r * r * r) - 1).epsilon(1e-12));
  CHECK(column(row, "void_ratio") == Approx(6 / pi - 1).epsilon(1e-4));
  CHECK(column(row, "mechanical_coordination_number") == Approx(6.0).epsilon(1e-14));
  for (const char* c : {"fabric_xx", "fabric_yy", "fabric_zz"})
    CHECK(column(row, c) == Approx(1.0 / 3.0).epsilon(1e-14));
  CHECK(column(row, "fabric_deviator") < 1e-14);
  CHECK(column(row, "unbalanced_force_ratio") < 1e-9);
}

TEST_CASE("rattlers: a grain with no contact and one with one contact are left out of Z_m", "[verification][lab]") {
  const int n = 4;
  const double r = 1e-3, s = 2 * r * (1 - 1e-5), L = n * s;
  std::vector<Grain> g = simple_cubic(n, s, r);
  // In one cube's centre (1.73 r from its corners): radius 0.5 r touches nothing.
  g.push_back({{s, s, s}, 0.5 * r});
  // Near a corner of another cube, along its diagonal: touches that corner grain only.
  const double d = (1.5 * r - 1e-7) / std::sqrt(3.0);
  g.push_back({{2.5 * s + d, 2.5 * s + d, 2.5 * s + d}, 0.5 * r});
  auto sim = build_simulation(read_scene_text(scene(g, {L, L, L}, true), "rattlers.toml"));
  sim->setup();
  const ThermoValues row = sim->thermo_values();
  const double C = 3.0 * n * n * n + 1, N = n * n * n + 2.0;
  CHECK(column(row, "contacts") == C);
  CHECK(column(row, "coordination_number") == Approx(2 * C / N).epsilon(1e-14));
  CHECK(column(row, "rattlers") == 2);
  // Thornton (2000): (2C - N1) / (N - N0 - N1).
  CHECK(column(row, "mechanical_coordination_number") == Approx((2 * C - 1) / (N - 2)).epsilon(1e-14));
}

TEST_CASE("the unbalanced-force ratio falls to ~0 as a disturbed lattice comes to rest", "[verification][lab]") {
  const int n = 4;
  const double r = 1e-3, s = 2 * r * (1 - 1e-4), L = n * s;
  std::vector<Grain> g = simple_cubic(n, s, r);
  g[21].x[0] += 0.05 * (2 * r - s);
  g[42].x[1] -= 0.08 * (2 * r - s);
  auto sim =
      build_simulation(read_scene_text(scene(g, {L, L, L}, true, "[damping]\nlocal = 0.7\n", 20000), "rest.toml"));
  sim->setup();
  const double first = column(sim->thermo_values(), "unbalanced_force_ratio");
  CHECK(first > 1e-3);
  sim->run(20000);
  const double last = column(sim->thermo_values(), "unbalanced_force_ratio");
  CHECK(last < 1e-6);
  CHECK(last < 1e-4 * first);
}

namespace {

// A simple cubic lattice of n^3 grains between six walls at distance `gap` outside it; the walls
// translate inward at speed u (each), so L(t) = L0 - 2 u t on every axis.
std::string compression_scene(int n, double r, double gap, double u, const std::string& extra, long steps,
                              std::array<double, 3>& lo, std::array<double, 3>& hi) {
  const double s = 2.2 * r;
  std::vector<Grain> g;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) g.push_back({{1e-2 + i * s, 1e-2 + j * s, 1e-2 + k * s}, r});
  std::ostringstream w;
  for (int d = 0; d < 3; ++d) {
    lo[d] = 1e-2 - r - gap;
    hi[d] = 1e-2 + (n - 1) * s + r + gap;
  }
  for (int d = 0; d < 3; ++d)
    for (int side = 0; side < 2; ++side) {
      const char* ax = d == 0 ? "x" : d == 1 ? "y" : "z";
      w << "[[wall]]\nname = \"" << ax << (side ? "hi" : "lo") << "\"\naxis = \"" << ax << "\"\nside = \""
        << (side ? "hi" : "lo") << "\"\nposition = " << num(side ? hi[d] : lo[d]) << "\ntranslate = ["
        << (d == 0 ? num(side ? -u : u) : "0.0") << ", " << (d == 1 ? num(side ? -u : u) : "0.0") << ", "
        << (d == 2 ? num(side ? -u : u) : "0.0") << "]\n";
    }
  return scene(g, {0.05, 0.05, 0.05}, false, w.str() + extra, steps);
}

}  // namespace

TEST_CASE("isotropic compression between translating walls: engineering, log and volumetric strain",
          "[verification][lab]") {
  const double r = 1e-3, gap = 2e-3, u = 0.1, dt = 1e-6;
  std::array<double, 3> lo{}, hi{};
  const std::string text = compression_scene(2, r, gap, u, "[sample]\naxial_axis = \"y\"\n", 1000, lo, hi);
  auto sim = build_simulation(read_scene_text(text, "iso.toml"));
  sim->setup();
  const double L0 = hi[0] - lo[0];
  const ThermoValues row0 = sim->thermo_values();
  CHECK(column(row0, "strain_x") == 0);
  CHECK(column(row0, "sample_length_y") == Approx(L0).epsilon(1e-15));
  sim->run(1000);
  const ThermoValues row = sim->thermo_values();
  const double L = L0 - 2 * u * 1000 * dt;
  for (const char* a : {"x", "y", "z"}) {
    CHECK(column(row, std::string("sample_length_") + a) == Approx(L).epsilon(1e-12));
    CHECK(column(row, std::string("strain_") + a) == Approx((L0 - L) / L0).epsilon(1e-9));
    CHECK(column(row, std::string("log_strain_") + a) == Approx(std::log(L0 / L)).epsilon(1e-9));
    CHECK(column(row, std::string("phase_strain_") + a) == Approx((L0 - L) / L0).epsilon(1e-9));
  }
  CHECK(column(row, "strain_volumetric") == Approx(1 - std::pow(L / L0, 3)).epsilon(1e-9));
  CHECK(column(row, "log_strain_volumetric") == Approx(3 * std::log(L0 / L)).epsilon(1e-9));
  CHECK(column(row, "axial_strain") == Approx((L0 - L) / L0).epsilon(1e-9));
  const double V = L * L * L, vs = 8 * 4.0 / 3.0 * pi * r * r * r;
  CHECK(column(row, "void_ratio") == Approx(V / vs - 1).epsilon(1e-9));
  CHECK(column(row, "porosity") == Approx(1 - vs / V).epsilon(1e-9));
}

TEST_CASE("phases: phase strains from the phase start, until on axial_strain, the phase column, a wall target",
          "[verification][lab]") {
  const double r = 1e-3, gap = 2e-3, u = 0.1, dt = 1e-6;
  std::array<double, 3> lo{}, hi{};
  // Phase 0: 300 steps of isotropic compression; phase 1: only z moves, until the axial strain
  // from the phase start (z by [sample]; by default the first translating wall's axis, x) reaches
  // 0.02 (a --set replaces the scene's until).
  std::string phases =
      "[sample]\naxial_axis = \"z\"\n"
      "[[phase]]\nname = \"iso\"\nsteps = 300\n"
      "[[phase]]\nname = \"shear\"\nsteps = 100000\nuntil = \"axial_strain >= 0.1\"\ncheck_every = 1\n"
      "[[phase.wall]]\nname = [\"xlo\", \"xhi\", \"ylo\", \"yhi\"]\nfixed = true\n";
  const std::string text = compression_scene(2, r, gap, u, phases, 100000, lo, hi);
  Scene sc = read_scene_text(text, "phases.toml", {"phase[1].until=phase_axial_strain >= 0.02"});
  auto sim = build_simulation(sc);
  PhaseRunner runner(*sim, sim->find_stage<WallStageBase>(), sc.phases);
  sim->setup();
  const double L0 = hi[0] - lo[0];
  ThermoValues row = sim->thermo_values();
  CHECK(column(row, "phase") == 0);
  while (runner.before_step()) {
    sim->step();
    if (runner.after_step()) {
      row = sim->thermo_values();
      if (runner.records().size() == 1) {
        CHECK(column(row, "phase") == 0);  // the row at the boundary: the phase that ended
        CHECK(sim->current_step() == 300);
      }
    }
  }
  REQUIRE(runner.records().size() == 2);
  CHECK(runner.records()[1].reason == "until");
  CHECK(column(row, "phase") == 1);
  const double Lp = L0 - 2 * u * 300 * dt;
  const long shear_steps = runner.records()[1].end_step - runner.records()[1].start_step;
  const double Lz = Lp - 2 * u * shear_steps * dt;
  // The first step with (Lp - Lz) / Lp >= 0.02.
  CHECK((Lp - Lz) / Lp >= 0.02);
  CHECK((Lp - (Lz + 2 * u * dt)) / Lp < 0.02);
  CHECK(column(row, "phase_axial_strain") == Approx((Lp - Lz) / Lp).epsilon(1e-9));
  CHECK(column(row, "axial_strain") == Approx((L0 - Lz) / L0).epsilon(1e-9));
  CHECK(column(row, "phase_strain_x") == Approx(0.0).margin(1e-12));
  CHECK(column(row, "strain_x") == Approx((L0 - Lp) / L0).epsilon(1e-9));
}

TEST_CASE("a servo target may read the sample's strain and void ratio; scenes without a sample have none",
          "[verification][lab]") {
  const double r = 1e-3;
  std::array<double, 3> lo{}, hi{};
  std::string text = compression_scene(2, r, 2e-3, 0.1, "", 10, lo, hi);
  // zhi: a servo whose target force reads the strains (not touching any grain: it moves at max_speed
  // towards a positive target, a negative one away).
  const auto at = text.find("name = \"zhi\"");
  REQUIRE(at != std::string::npos);
  const auto tr = text.find("translate = ", at);
  text.replace(tr, text.find('\n', tr) - tr,
               "servo = { force = \"void_ratio > 0 && strain_x > 0.001 ? -1 : 1\", gain = 1e-3, max_speed = 0.2 }");
  auto sim = build_simulation(read_scene_text(text, "servo.toml"));
  sim->setup();
  sim->run(10);
  // strain_x after 10 steps is 2e-6 / L0 < 0.001: the target is +1 (towards the grains).
  const auto* walls = sim->find_stage<WallStageBase>();
  CHECK(walls->variables().get("strain_x") > 0);
  CHECK(walls->variables().get("void_ratio") > 0);
  CHECK(walls->target(walls->find("zhi")) == 1);

  std::vector<Grain> cloud = {{{0.01, 0.01, 0.01}, r}, {{0.02, 0.02, 0.02}, r}};
  auto free_sim = build_simulation(read_scene_text(scene(cloud, {0.05, 0.05, 0.05}, false), "cloud.toml"));
  free_sim->setup();
  const ThermoValues row = free_sim->thermo_values();
  CHECK_FALSE(has_column(row, "void_ratio"));
  CHECK_FALSE(has_column(row, "strain_x"));
  CHECK_FALSE(has_column(row, "mean_stress"));
  CHECK_FALSE(has_column(row, "phase"));
}

TEST_CASE("periodic cell: a stretched parallel bond gives sigma_xx = F_n r / V", "[verification][lab]") {
  const double r = 1e-3, gap = 1e-4, L = 0.02, stretch = 1e-6, kn = 1.0e10;
  std::vector<Grain> g = {{{0.005, 0.01, 0.01}, r}, {{0.005 + 2 * r + gap, 0.01, 0.01}, r}};
  const std::string bond =
      "[bond]\nlaw = \"parallel\"\nnormal_stiffness = 1.0e10\nshear_stiffness = 4.0e9\ntensile_strength = 1.0e5\n"
      "shear_strength = 1.0e5\ninstall_gap = -2.0e-4\ninstall = \"start\"\n[output]\ndir = \"" +
      kdem::test::fresh_dir("bond").string() + "\"\n";
  auto sim = build_simulation(read_scene_text(scene(g, {L, L, L}, true, bond), "bond.toml"));
  sim->setup();
  CHECK(column(sim->thermo_values(), "bonds_intact") == 1);
  CHECK(column(sim->thermo_values(), "stress_xx") == 0);
  // Stretch the bond along x (the list stays valid: the move is far below the skin).
  auto& p = sim->particles();
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  auto ht = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.tag);
  for (int i = 0; i < p.n_local; ++i)
    if (ht(i) == 1) hx(i, 0) += stretch;
  Kokkos::deep_copy(p.x, hx);
  const ThermoValues row = sim->thermo_values();
  const double dist = 2 * r + gap + stretch, fn = -kn * pi * r * r * stretch;  // tension
  CHECK(column(row, "stress_xx") == Approx(fn * dist / (L * L * L)).epsilon(1e-6));
  CHECK(std::fabs(column(row, "stress_yy")) < 1e-12 * std::fabs(column(row, "stress_xx")));
  CHECK(column(row, "contacts") == 0);
}

TEST_CASE("a membrane pressure expression reads the sample's strain", "[verification][lab]") {
  const std::string text = R"TOML(
[run]
dt = 1e-5
steps = 20
[domain]
box = [[-1.0, 2.0], [-1.0, 2.0], [-1.0, 2.0]]
[[material]]
name = "m"
density = 2500.0
youngs_modulus = 1e9
poisson_ratio = 0.25
friction = 0.5
[contact]
law = "hooke"
kn = 1e5
kt = 2e4
[grains]
material = "m"
[grains.generate]
count = 27
radius = 0.05
region = [[0.0, 0.6], [0.0, 0.6], [0.0, 0.6]]
method = "lattice"
spacing = 0.2
[membrane]
container = [[0.0, 0.6], [0.0, 0.6], [0.0, 0.6]]
pressure = ["1e3 * (1 + 100 * strain_z)", 1e3, "none"]
update_every = 1
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = -0.1
translate = [0.0, 0.0, 0.1]
[[wall]]
name = "zhi"
axis = "z"
side = "hi"
position = 0.7
translate = [0.0, 0.0, -0.1]
)TOML";
  auto sim = build_simulation(read_scene_text(text, "membrane_strain.toml"));
  sim->setup();
  sim->run(20);
  const ThermoValues row = sim->thermo_values();
  const double strain_z = column(row, "strain_z");
  CHECK(strain_z == Approx(2 * 0.1 * 20 * 1e-5 / 0.8).epsilon(1e-9));
  const auto* membrane = sim->find_stage<MembraneStage>();
  REQUIRE(membrane != nullptr);
  CHECK(membrane->pressure(0) == Approx(1e3 * (1 + 100 * strain_z)).epsilon(1e-12));
}
