// The deforming periodic cell (boundary/periodic_cell.hpp) against closed forms and symmetry:
//  - a contact-free gas under prescribed strain rates keeps every grain's peculiar velocity
//    (v - eps_dot (x - c)) to round-off through wraps across the moving faces, and the box
//    length follows L_n = L_0 (1 + eps_dot dt)^n;
//  - a loaded frictional chain closed through the moving periodic faces stays affine: every
//    grain keeps a zero peculiar velocity and all spin alike (the contact straddling the faces
//    sees the relative velocity and history of the others);
//  - a random packing squeezed through jamming keeps zero total peculiar momentum (images of
//    grains lying beyond a face move as their shift says);
//  - the stress servo (gain "auto") consolidates an FCC array isotropically to its target, the
//    lattice compressed by the contacts' closed-form overlap;
//  - Thornton (1979): that array, compressed along a lattice axis with the two others servo-held
//    at the confining stress (mixed control, switched on by a [[phase]]), reaches s1/s3 = 2 (1 + mu) / (1 - mu) (3.333 for
//    mu = 0.25) and stays there while it flows, its grains not spinning;
//  - restart: N steps + checkpoint + N steps equal 2N steps bit for bit (mixed control).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/periodic_cell.hpp"
#include "boundary/phase.hpp"
#include "boundary/sample_stress.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scene_texts.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Approx;

namespace {

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

struct Grain {
  std::array<double, 3> x;
  double r;
  std::array<double, 3> v{0, 0, 0};
};

// Grains in the periodic box [0, L]^3, Hooke contacts (friction mu), the [periodic_cell] text.
std::string scene(const std::vector<Grain>& grains, double L, const std::string& cell, double dt, double mu,
                  const std::string& contact = "kn = 1.0e4\nkt = 1.0e4\ngamma_n = 0.0\ngamma_t = 0.0\n",
                  double skin = 1e-4, const std::string& run_extra = "") {
  std::ostringstream t;
  t << "[run]\ndt = " << num(dt) << "\nsteps = 10\nthermo_every = 10\nskin = " << num(skin) << "\n"
    << run_extra << "[domain]\nbox = [[0.0, " << num(L) << "], [0.0, " << num(L) << "], [0.0, " << num(L) << "]]\n"
    << "periodic = true\ngravity = [0.0, 0.0, 0.0]\n"
    << "[[material]]\nname = \"glass\"\ndensity = 2500.0\nyoungs_modulus = 7e10\npoisson_ratio = 0.25\nfriction = "
    << num(mu) << "\n"
    << "[contact]\nlaw = \"hooke\"\n"
    << contact << "[grains]\nmaterial = \"glass\"\npositions = [";
  for (std::size_t g = 0; g < grains.size(); ++g)
    t << (g ? ", " : "") << "[" << num(grains[g].x[0]) << ", " << num(grains[g].x[1]) << ", " << num(grains[g].x[2])
      << "]";
  t << "]\nradii = [";
  for (std::size_t g = 0; g < grains.size(); ++g) t << (g ? ", " : "") << num(grains[g].r);
  t << "]\nvelocities = [";
  for (std::size_t g = 0; g < grains.size(); ++g)
    t << (g ? ", " : "") << "[" << num(grains[g].v[0]) << ", " << num(grains[g].v[1]) << ", " << num(grains[g].v[2])
      << "]";
  t << "]\n[periodic_cell]\n" << cell;
  return t.str();
}

double column(const ThermoValues& row, const std::string& name) {
  for (const auto& [n, v] : row)
    if (n == name) return v;
  FAIL("no column " << name);
  return 0;
}

}  // namespace

TEST_CASE("a contact-free gas keeps its peculiar velocities under prescribed strain rates", "[verification][cell]") {
  const double L = 0.01, dt = 1e-5, ex = 5.0, ey = -3.0;
  const std::vector<Grain> g = {{{0.001, 0.002, 0.003}, 1e-4, {0.7, 0.1, -0.2}},
                                {{0.008, 0.004, 0.006}, 1e-4, {-0.5, 0.6, 0.3}},
                                {{0.005, 0.009, 0.001}, 1e-4, {0.2, -0.8, 0.5}},
                                {{0.003, 0.006, 0.008}, 1e-4, {-0.3, -0.4, -0.6}},
                                {{0.0095, 0.0005, 0.005}, 1e-4, {0.0, 0.0, 0.0}}};
  const std::string cell = "x = { strain_rate = " + num(ex) + " }\ny = { strain_rate = \"" + num(ey) + "\" }\n";
  // dt is above the tiny grains' contact time step: no contact happens (force_dt).
  auto sim = build_simulation(read_scene_text(
      scene(g, L, cell, dt, 0.3, "kn = 1.0e4\nkt = 1.0e4\ngamma_n = 0.0\ngamma_t = 0.0\n", 1e-4, "force_dt = true\n"),
      "gas_cell.toml"));
  auto* cs = sim->find_stage<PeriodicCellStage>();
  REQUIRE(cs != nullptr);
  sim->setup();
  const long n = 4000;  // 0.04 s: every moving grain crosses faces; L_x grows by 22 %, L_y shrinks 11 %
  sim->run(n);
  const ThermoValues row = sim->thermo_values();
  // The box moves from the second step on (the first step's end sets the streaming field).
  CHECK(column(row, "cell_length_x") == Approx(L * std::pow(1 + ex * dt, n - 1)).epsilon(1e-12));
  CHECK(column(row, "cell_length_y") == Approx(L * std::pow(1 + ey * dt, n - 1)).epsilon(1e-12));
  CHECK(column(row, "cell_length_z") == L);
  CHECK(column(row, "cell_strain_rate_x") == Approx(ex).epsilon(1e-12));
  CHECK(column(row, "cell_strain_x") == Approx(1 - std::pow(1 + ex * dt, n - 1)).epsilon(1e-10));
  CHECK(sim->rebuild_count() > 20);  // the box change alone forces rebuilds (wraps happen there)
  const auto& p = sim->particles();
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  const auto& ds = sim->domain().settings();
  int wrapped = 0;
  for (int i = 0; i < p.n_local; ++i) {
    const Grain& g0 = g[static_cast<std::size_t>(ht(i))];
    for (int a = 0; a < 3; ++a) {
      const double c = 0.5 * (ds.lo[a] + ds.hi[a]);
      const double u = hv(i, a) - cs->strain_rate(a) * (hx(i, a) - c);
      INFO("tag " << ht(i) << " axis " << a);
      CHECK(u == Approx(g0.v[a]).margin(1e-12));
    }
    // A grain whose unwrapped path left the box was wrapped: its reduced x moved by > 1 box.
    if (std::abs(g0.v[0]) * n * dt > L) ++wrapped;
  }
  CHECK(wrapped >= 3);
}

TEST_CASE("a loaded frictional chain across the moving periodic faces stays affine", "[verification][cell]") {
  // N touching grains on the diagonal (1, 1, 0) of a square box: a chain closed through the
  // periodic faces, one of its contacts straddling the x and y faces. Compressing x (-2 1/s)
  // and stretching y (+1 1/s) loads every contact in compression and shear (tangential springs,
  // damping), the same way by translational symmetry: each grain's net force is zero only if the
  // straddling contact sees the relative velocity (image velocity s dL/dt) and history of the
  // others. A wrong image velocity (dL/dt ~ 1e-2 m/s against r l ~ 4e-3 m/s) would load that
  // contact differently and push its two grains off the affine field.
  const int N = 5;
  const double R = 1e-3, dt = 1e-6, ex = -2.0, ey = 1.0;
  const double L = N * 2 * R * (1 - 1e-6) / std::sqrt(2.0);
  std::vector<Grain> g;
  for (int k = 0; k < N; ++k) g.push_back({{(k + 0.7) * L / N, (k + 0.7) * L / N, 0.5 * L}, R});
  const std::string cell = "x = { strain_rate = " + num(ex) + " }\ny = { strain_rate = " + num(ey) + " }\n";
  auto sim = build_simulation(read_scene_text(
      scene(g, L, cell, dt, 0.3, "kn = 1.0e4\nkt = 1.0e4\ngamma_n = 2.0e4\ngamma_t = 2.0e4\n", 2e-5), "chain.toml"));
  auto* cs = sim->find_stage<PeriodicCellStage>();
  sim->setup();
  const auto* ss = sim->find_measure<SampleStressStage>();
  REQUIRE(ss != nullptr);
  double worst_u = 0, worst_w = 0, wmax = 0, biggest = 0;
  for (int k = 0; k < 30; ++k) {
    sim->run(100);
    sim->thermo_values();  // refreshes the ghosts' velocities as the stress measure wants
    const auto t = ss->stress(*sim);
    biggest = std::max(biggest, std::abs(t[0]));
    const auto& p = sim->particles();
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
    auto hw = Kokkos::create_mirror_view_and_copy(HostSpace(), p.w);
    const auto& ds = sim->domain().settings();
    for (int i = 0; i < p.n_local; ++i)
      for (int a = 0; a < 3; ++a) {
        const double c = 0.5 * (ds.lo[a] + ds.hi[a]);
        worst_u = std::max(worst_u, std::abs(hv(i, a) - cs->strain_rate(a) * (hx(i, a) - c)));
        worst_w = std::max(worst_w, std::abs(hw(i, a) - hw(0, a)));
        wmax = std::max(wmax, std::abs(hw(i, a)));
      }
  }
  const double scale = std::abs(ex) * L;  // the affine velocity scale, m/s
  INFO("stress_xx up to " << biggest << " Pa; largest peculiar velocity " << worst_u << " m/s (scale " << scale
                          << "); spins " << wmax << " rad/s, largest difference " << worst_w);
  CHECK(biggest > 100.0);
  CHECK(worst_u < 1e-9 * scale);
  // The tangential forces roll the grains, all alike, at (ey - ex) / 2 = 1.5 rad/s once the
  // tangential springs have relaxed.
  CHECK(wmax == Approx(0.5 * (ey - ex)).epsilon(0.01));
  CHECK(worst_w < 1e-8 * wmax);
  CHECK(sim->rebuild_count() > 1);
}

TEST_CASE("a random packing squeezed through jamming keeps zero peculiar momentum", "[verification][cell]") {
  // 300 grains placed loose, squeezed by the servo (100 kPa, up to 60 1/s) until they jam:
  // grains in contact cross the moving faces, and between rebuilds lie beyond them with their
  // images inside the box. The contact forces cancel pairwise, so the total peculiar momentum
  // sum m (v - eps_dot (x - c)) stays zero only if every image moves as its shift says.
  const std::string text = R"([run]
dt = 5.0e-7
steps = 10
thermo_every = 10
seed = 21
[domain]
box = [[0.0, 0.009], [0.0, 0.009], [0.0, 0.009]]
periodic = true
gravity = [0.0, 0.0, 0.0]
[[material]]
name = "glass"
density = 2500.0
friction = 0.5
[contact]
law = "hooke"
kn = 2.0e5
kt = 5.7e4
gamma_n = 2.0e5
gamma_t = 1.0e5
[grains]
material = "glass"
[grains.generate]
count = 300
radius = { distribution = "uniform", min = 0.4e-3, max = 0.6e-3 }
method = "random-loose"
[periodic_cell]
x = { stress = 1.0e5, max_strain_rate = 60.0 }
y = { stress = 1.0e5, max_strain_rate = 60.0 }
z = { stress = 1.0e5, max_strain_rate = 60.0 }
)";
  auto sim = build_simulation(read_scene_text(text, "jam.toml"));
  auto* cs = sim->find_stage<PeriodicCellStage>();
  sim->setup();
  double worst = 0, speed = 0, contacts = 0;
  for (int k = 0; k < 15; ++k) {
    sim->run(1000);
    const auto& p = sim->particles();
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
    auto hm = Kokkos::create_mirror_view_and_copy(HostSpace(), p.mass);
    const auto& ds = sim->domain().settings();
    double P[3] = {0, 0, 0}, M = 0;
    for (int i = 0; i < p.n_local; ++i) {
      M += hm(i);
      for (int a = 0; a < 3; ++a) {
        const double u = hv(i, a) - cs->strain_rate(a) * (hx(i, a) - 0.5 * (ds.lo[a] + ds.hi[a]));
        P[a] += hm(i) * u;
        speed = std::max(speed, std::abs(u));
      }
    }
    for (double c : P) worst = std::max(worst, std::abs(c) / M);
    contacts = column(sim->thermo_values(), "contacts");
  }
  INFO("largest |peculiar momentum| / M " << worst << " m/s; largest peculiar speed " << speed << " m/s; " << contacts
                                          << " contacts; mean stress " << cs->measured_stress(0));
  CHECK(contacts > 450);  // jammed: 2 C / N above 3
  CHECK(cs->measured_stress(0) > 1e4);
  CHECK(worst < 1e-9);
}

// A face-centred cubic array of equal spheres (2 x 2 x 2 cubic cells, 32 grains, nearest
// neighbours touching) in the periodic cell with the stress servo on every axis at s0.
// kn = kt = 1e5 N/m, gamma_n = gamma_t = gamma (1/s): at s0 = 1e5 Pa contact forces 0.14 N,
// overlaps 1.4e-3 R (at 1e4 Pa a tenth). dt = 5e-7 s: the
// array's rotational (gear) mode, 12 tangential springs on I = 0.4 m R^2, has omega ~ 1e6 1/s,
// beyond the explicit scheme's limit omega dt < 2 at the translational dt = 2e-6 s.
// `phases`: [[phase]] tables appended to the scene.
Scene fcc_scene(double mu, double s0, double gamma = 4e4, const std::string& phases = "") {
  const double R = 1e-3, a = 2 * std::sqrt(2.0) * R, dt = 5e-7;
  const int n = 2;
  std::vector<Grain> g;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis)
          g.push_back({{(i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a, (k + b[2] + 0.25) * a}, R});
  const std::string servo = "{ stress = " + num(s0) + ", max_strain_rate = 2.0 }";
  const std::string cell = "x = " + servo + "\ny = " + servo + "\nz = " + servo + "\n";
  return read_scene_text(
      scene(g, n * a, cell + phases, dt, mu,
            "kn = 1.0e5\nkt = 1.0e5\ngamma_n = " + num(gamma) + "\ngamma_t = " + num(gamma) + "\n", 2e-4),
      "fcc.toml");
}

std::unique_ptr<Simulation> fcc_array(double mu, double s0) { return build_simulation(fcc_scene(mu, s0)); }

TEST_CASE("the stress servo consolidates an FCC array isotropically to its target", "[verification][cell]") {
  const double s0 = 1e5;
  auto sim = fcc_array(0.25, s0);
  auto* cs = sim->find_stage<PeriodicCellStage>();
  sim->setup();
  // From touching: at the rate limit 2 1/s until the contacts carry load, then gain "auto".
  sim->run(5000);
  const ThermoValues row = sim->thermo_values();
  for (int d = 0; d < 3; ++d) {
    INFO("axis " << d << ": stress " << cs->measured_stress(d) << " Pa, C " << cs->stiffness(d) << " Pa, eta "
                 << cs->viscosity(d) << " Pa s");
    CHECK(cs->measured_stress(d) == Approx(s0).epsilon(1e-4));
    CHECK(cs->stiffness(d) > 0);
    CHECK(cs->viscosity(d) > 0);
    CHECK(std::abs(cs->strain_rate(d)) < 1e-3 * 2.0);  // settled, not at the rate limit
  }
  CHECK(column(row, "stress_xx") == Approx(s0).epsilon(1e-4));
  CHECK(column(row, "cell_target_stress_z") == s0);
  double wmax = 0;  // by the lattice's symmetry no grain spins
  auto hw = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().w);
  for (int i = 0; i < sim->particles().n_local; ++i)
    for (int d = 0; d < 3; ++d) wmax = std::max(wmax, std::abs(hw(i, d)));
  CHECK(wmax < 1e-9);
  // The lattice's compression: the overlap s0 a^3 / (16 R kn) = 1.41e-6 m of every contact.
  const double R = 1e-3, a = 2 * std::sqrt(2.0) * R;
  const double strain = 1.0 - (2 * R - s0 * a * a * a / (16 * R * 1e5)) / (2 * R);
  for (const char* c : {"cell_strain_x", "cell_strain_y", "cell_strain_z"})
    CHECK(column(row, c) == Approx(strain).epsilon(0.01));
}

TEST_CASE("Thornton's FCC triaxial test in the periodic cell: s1/s3 = 2 (1 + mu) / (1 - mu)", "[verification][cell]") {
  // s0 = 1e4 Pa: the lattice's strains (~ the overlaps over R, 1.4e-4) leave the contact
  // directions those of the rigid analysis to ~1e-4; gamma = 4e3 1/s: the dashpots' stress at
  // the axial rate 0.5 1/s is ~1e-3 of s0.
  // Two phases: isotropic consolidation, then axial compression along z (a lattice axis) at a
  // constant strain rate, x and y held at s0 (mixed control).
  // Elastic until the 8 inclined contacts of each grain slide (s1/s3 ~ 1.6), then the 4 lateral
  // ones unload until they carry nothing: the peak, s1/s3 = 8 (N + T) / (4 (N - T)) with T = mu N.
  const double mu = 0.25, s0 = 1e4;
  const Scene sc = fcc_scene(mu, s0, 4e3,
                             "[[phase]]\nname = \"consolidate\"\nsteps = 3000\n"
                             "[[phase]]\nname = \"triaxial\"\nsteps = 4000\n"
                             "periodic_cell = { z = { strain_rate = -0.5 } }\n");
  auto sim = build_simulation(sc);
  auto* cs = sim->find_stage<PeriodicCellStage>();
  sim->setup();
  PhaseRunner runner(*sim, nullptr, sc.phases);
  double peak = 0, lateral_at_peak = 0, strain_at_peak = 0, final_ratio = 0;
  bool consolidated = false;
  while (runner.before_step()) {
    if (runner.current_name() == "triaxial" && !consolidated) {
      for (int d = 0; d < 3; ++d) REQUIRE(cs->measured_stress(d) == Approx(s0).epsilon(1e-4));
      consolidated = true;
    }
    sim->step();
    runner.after_step();
    if (!consolidated || sim->current_step() % 100 != 0) continue;
    const double r = cs->measured_stress(2) / cs->measured_stress(0);
    final_ratio = r;
    if (r > peak) {
      peak = r;
      lateral_at_peak = cs->measured_stress(0);
      strain_at_peak = column(sim->thermo_values(), "cell_strain_z");
    }
  }
  REQUIRE(consolidated);
  CHECK(cs->strain_rate(2) == Approx(-0.5).epsilon(1e-12));
  const double theory = 2 * (1 + mu) / (1 - mu);
  INFO("peak s1/s3 " << peak << " at cell_strain_z " << strain_at_peak << ", at the end " << final_ratio << ", theory "
                     << theory << "; lateral stress at the peak " << lateral_at_peak << " Pa");
  CHECK(peak == Approx(theory).epsilon(0.003));
  CHECK(final_ratio == Approx(theory).epsilon(0.005));  // the plastic plateau
  CHECK(lateral_at_peak == Approx(s0).epsilon(0.005));
  CHECK(strain_at_peak > 2e-4);  // past the elastic range (sliding starts near s1/s3 = 1.6)
  // By the lattice's mirror symmetries no grain spins.
  auto hw = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().w);
  double wmax = 0;
  for (int i = 0; i < sim->particles().n_local; ++i)
    for (int d = 0; d < 3; ++d) wmax = std::max(wmax, std::abs(hw(i, d)));
  CHECK(wmax < 1e-9);
}

TEST_CASE("restart with a deforming cell is bit for bit (servo and strain rate)", "[verification][cell][checkpoint]") {
  if (!checkpoints_available()) SKIP("built without HDF5");
  namespace fs = std::filesystem;
  const fs::path d = test::fresh_dir("kdem_test_periodic_cell_restart");
  test::GasScene gs;
  gs.gravity_z = "0.0";
  const std::string text = test::periodic_gas(gs) +
                           "\n[periodic_cell]\nx = { stress = 50.0, max_strain_rate = 0.5 }\n"
                           "y = { stress = \"50.0 + 1000 * time\", max_strain_rate = 0.5, gain = 1.0e-3 }\n"
                           "z = { strain_rate = -0.5 }\n";
  const Scene scene = read_scene_text(text, "gas_cell.toml");
  const auto line = [](Simulation& sim) {
    std::ostringstream os;
    os.precision(17);
    for (const auto& [name, v] : sim.thermo_values()) os << name << "=" << v << " ";
    return os.str();
  };
  const long N = 150;
  std::vector<std::string> straight, restarted;
  {
    auto sim = build_simulation(scene);
    sim->setup();
    sim->run(N);
    sim->rebuild_now();
    write_checkpoint((d / "a.h5").string(), *sim, scene);
    for (long k = 0; k < N; ++k) {
      sim->step();
      straight.push_back(line(*sim));
    }
    CHECK(column(sim->thermo_values(), "cell_strain_z") > 0);
  }
  {
    auto sim = build_simulation(scene);
    read_checkpoint((d / "a.h5").string(), *sim, scene);
    for (long k = 0; k < N; ++k) {
      sim->step();
      restarted.push_back(line(*sim));
    }
  }
  REQUIRE(straight.size() == restarted.size());
  for (std::size_t k = 0; k < straight.size(); ++k) {
    INFO("step " << N + 1 + static_cast<long>(k));
    REQUIRE(straight[k] == restarted[k]);
  }
}
