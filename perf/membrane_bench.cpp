// Membrane benchmark (docs/performance.md "Membrane"):
//
//  kdem_bench_membrane cost [--n N] [--calls C] [--full 0|1] [--move M] [--reuse 0|1]
//     An FCC block of about N grains (Hooke contacts, membrane on all six sides, reach = 2.5 grain
//     layers). After setup, times C calls of the pair stage and C forced membrane updates on the
//     same state: seconds per call of each, microseconds per tessellated cell in the first and
//     the second tessellation, the membrane's share of (pair + membrane); then the same updates
//     with the full second tessellation (full_second_*, the path before the fast one; skipped
//     with --full 0, e.g. for instruction counts of the default path under callgrind). JSON.
//     --move M: before each membrane update every grain is displaced by a random vector of
//     length <= M x the lattice radius (update_every = 1 in a run: positions change a little
//     between updates; 0, the default: the same state every update). --reuse 0: the first pass
//     searches every cell at every update (MembraneStage::set_reuse; the same cells either way).
//
//  kdem_bench_membrane sweep [--n N] [--steps S] [--every 1,2,5,10,50]
//     A loose block (gaps between grains) compacting under 100 kPa membranes; for each
//     update_every k: run time per step, and the error of the applied confining stress: at each
//     step the membrane force summed over the six sides (stale faces, as update_every = k
//     applies it) is compared with a fresh tessellation of the same state (a shadow stage that
//     applies nothing); reports the rms and max relative error over the run and the final mean
//     confining stress error relative to k = 1. CSV on stdout (plot: plot_membrane_sweep.py).
//
//  mpiexec -n R kdem_bench_membrane ranks [--lattice M] [--calls C] [--jitter J]
//     The membrane under MPI (docs/performance.md "Membrane", under MPI):
//     an M^3 jittered cubic lattice (spacing 1 mm, jitter +-J mm, radii 0.49 mm +-3 %, Hooke),
//     membrane on all six sides at 100 kPa, reach 2.5 mm; after setup, C forced updates. One JSON
//     line (rank 0): seconds per update (max over ranks) and per rank the update's phases (first
//     pass, second pass, certificates + gathers + recomputed cells, of which the collective
//     exchanges of gather_grains_near and the recomputed cells), owned/ghost grains, cells of each
//     pass, balls sent and grains received; faces, boundary grains, side forces and the counts of
//     cells completed from gathered grains (all ranks). Same figures on 1 rank (no gather).
#include <Kokkos_Core.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "boundary/grain_gather.hpp"
#include "boundary/membrane_stage.hpp"
#include "contact/contact_factory.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"

#if KDEM_HAVE_MPI
#include <mpi.h>
#endif

using namespace kdem;

namespace {

GrainSet fcc_block(int n_target, real a, real r_lo, real r_hi, std::uint64_t seed, real* extent) {
  const int m = std::max(2, static_cast<int>(std::lround(std::cbrt(n_target / 4.0))));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(0, 1);
  const real base[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const real r0 = a / (2 * std::sqrt(2.0));
  GrainSet g;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        for (auto& b : base) {
          g.x.push_back((i + b[0] + 0.25) * a);
          g.y.push_back((j + b[1] + 0.25) * a);
          g.z.push_back((k + b[2] + 0.25) * a);
          g.radius.push_back(r0 * (r_lo + (r_hi - r_lo) * u(rng)));
        }
  const std::size_t n = g.x.size();
  for (auto* v : {&g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz}) v->assign(n, 0);
  g.material.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) g.tag.push_back(static_cast<tag_t>(i));
  *extent = m * a;
  return g;
}

// The benchmarks' one material (sandstone-like grains).
MaterialList rock_material() {
  MaterialList mats(1);
  mats[0].name = "rock";
  mats[0].density = 2500;
  mats[0].youngs_modulus = 5e9;
  mats[0].poisson_ratio = 0.25;
  mats[0].friction = 0.5;
  return mats;
}

struct Built {
  std::unique_ptr<Simulation> sim;
  Stage* pair = nullptr;
  MembraneStage* membrane = nullptr;
  MembraneStage* shadow = nullptr;
  std::unique_ptr<MembraneStage> shadow_owner;
};

Built build(const GrainSet& g, real L, real a, int update_every, bool damping, bool shadow) {
  DomainSettings dom;
  dom.lo = {-0.5 * L, -0.5 * L, -0.5 * L};
  dom.hi = {1.5 * L, 1.5 * L, 1.5 * L};
  const MaterialList mats = rock_material();
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 4e7 * a / 0.2;
  c.kt = c.kn * 2 / 7;
  c.gamma_n = 300;
  const real r_min = 0.85 * a / (2 * std::sqrt(2.0));
  const real m_min = 2500 * 4.0 / 3.0 * M_PI * r_min * r_min * r_min;
  RunSettings run;
  run.dt = 0.2 * 2 * std::sqrt(m_min / c.kn);
  Built b;
  b.sim = std::make_unique<Simulation>(dom, run);
  load_grains(b.sim->particles(), g, {2500.0});
  auto pair = make_pair_stage(c, mats);
  b.pair = pair.get();
  b.sim->add_stage(std::move(pair));
  MembraneSettings s;
  s.container_auto = true;
  for (auto& p : s.pressure) {
    p.kind = MembranePressure::Kind::value;
    p.value = 100e3;
  }
  s.reach = {1.25 * a, 1.25 * a, 1.25 * a};
  s.update_every = update_every;
  auto mem = make_membrane_stage(s);
  b.membrane = mem.get();
  b.sim->add_stage(std::move(mem));
  if (damping) {
    DampingSettings d;
    d.local = 0.2;
    b.sim->add_stage(make_damping_stage(d));
  }
  if (shadow) {
    s.update_every = 1;
    b.shadow_owner = make_membrane_stage(s);
    b.shadow = b.shadow_owner.get();
  }
  return b;
}

int arg_int(int argc, char** argv, const char* name, int def) {
  for (int k = 2; k + 1 < argc; ++k)
    if (!std::strcmp(argv[k], name)) return std::atoi(argv[k + 1]);
  return def;
}
std::string arg_str(int argc, char** argv, const char* name, const char* def) {
  for (int k = 2; k + 1 < argc; ++k)
    if (!std::strcmp(argv[k], name)) return argv[k + 1];
  return def;
}

double total_side_force(const MembraneStage& m) {
  double f = 0;
  for (int s = 0; s < 6; ++s) f += m.side_force(s);
  return f;
}

// Displaces every owned grain by a random vector of length <= amount (the benchmark's --move).
void jiggle(Simulation& sim, real amount, std::mt19937_64& rng) {
  if (!(amount > 0)) return;
  auto& p = sim.particles();
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.x);
  std::uniform_real_distribution<real> u(-1, 1);
  for (int i = 0; i < p.n_local; ++i)
    for (int d = 0; d < 3; ++d) h(i, d) += amount * u(rng) / std::sqrt(real(3));
  Kokkos::deep_copy(p.x, h);
}

void cost(int n, int calls, bool with_full, real move, bool reuse) {
  std::mt19937_64 move_rng(7);
  real L = 0;
  const real a = 0.2;
  const GrainSet g = fcc_block(n, a, 1.0, 1.03, 1, &L);  // touching, ~12 contacts each
  Built b = build(g, L, a, 1, false, false);
  b.membrane->set_reuse(reuse);
  b.sim->setup();
  Simulation& sim = *b.sim;
  // Wall time (Kokkos::Timer) and process CPU time (std::clock, all threads): on a shared,
  // oversubscribed machine the CPU time per thread is the better figure.
  Kokkos::Timer t;
  std::clock_t cpu = std::clock();
  for (int c = 0; c < calls; ++c) b.pair->apply(sim);
  Kokkos::fence();
  const double pair_s = t.seconds() / calls;
  const double pair_cpu = double(std::clock() - cpu) / CLOCKS_PER_SEC / calls;
  const double f0 = b.membrane->seconds_first(), s0 = b.membrane->seconds_second();
  const long c0 = b.membrane->cells_first(), d0 = b.membrane->cells_second();
  double mem_s = 0, mem_cpu = 0;  // (the displacements are not timed)
  for (int c = 0; c < calls; ++c) {
    jiggle(sim, move * a, move_rng);
    Kokkos::fence();
    t.reset();
    cpu = std::clock();
    b.membrane->request_update();
    b.membrane->apply(sim);
    Kokkos::fence();
    mem_s += t.seconds() / calls;
    mem_cpu += double(std::clock() - cpu) / CLOCKS_PER_SEC / calls;
  }
  const double first = b.membrane->seconds_first() - f0, second = b.membrane->seconds_second() - s0;
  const long cf = b.membrane->cells_first() - c0, cs = b.membrane->cells_second() - d0;
  // The same updates with the full second tessellation (the path before the fast one), in the
  // same run, so that the ratio is meaningful on a loaded machine.
  if (with_full) b.membrane->set_fast_second(false);
  const double s1 = b.membrane->seconds_second();
  t.reset();
  cpu = std::clock();
  for (int c = 0; c < (with_full ? calls : 0); ++c) {
    b.membrane->request_update();
    b.membrane->apply(sim);
  }
  Kokkos::fence();
  const double full_s = t.seconds() / calls;
  const double full_cpu = double(std::clock() - cpu) / CLOCKS_PER_SEC / calls;
  const double second_full = b.membrane->seconds_second() - s1;
  b.membrane->set_fast_second(true);
  std::printf(
      "{\"bench\":\"membrane_cost\",\"grains\":%zu,\"threads\":%d,\"pair_seconds_per_call\":%.6g,"
      "\"membrane_seconds_per_update\":%.6g,\"membrane_share\":%.4f,\"first_cells\":%ld,"
      "\"first_us_per_cell\":%.4g,\"second_cells\":%ld,\"second_us_per_cell\":%.4g,\"faces\":%ld,"
      "\"boundary_grains\":%ld,\"membrane_memory_bytes\":%zu,\"pair_cpu_seconds_per_call\":%.6g,"
      "\"membrane_cpu_seconds_per_update\":%.6g,\"contacts_per_grain\":%.3f,"
      "\"full_second_membrane_seconds_per_update\":%.6g,\"full_second_membrane_cpu_seconds_per_update\":%.6g,"
      "\"full_second_us_per_cell\":%.4g,\"fast_fallbacks\":%ld,\"first_cells_reused\":%ld,"
      "\"reuse_fallbacks\":%ld,\"reuse_resets\":%ld,\"side_force_xhi\":%.17g}\n",
      g.size(), Kokkos::DefaultExecutionSpace().concurrency(), pair_s, mem_s, mem_s / (pair_s + mem_s), cf / calls,
      1e6 * first / std::max(cf, 1L), cs / calls, 1e6 * second / std::max(cs, 1L), b.membrane->faces(),
      b.membrane->boundary_grains(), b.membrane->memory_bytes(), pair_cpu, mem_cpu,
      2.0 * sim.neighbors().n_pairs / static_cast<double>(g.size()), full_s, full_cpu,
      1e6 * second_full / std::max(cs, 1L), b.membrane->fast_fallbacks(), b.membrane->cells_reused(),
      b.membrane->reuse_fallbacks(), b.membrane->reuse_resets(), b.membrane->side_force(1));
}

void sweep(int n, int steps, const std::string& list) {
  std::vector<int> ks;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) ks.push_back(std::atoi(item.c_str()));
  std::printf(
      "update_every,grains,steps,seconds_per_step,rms_rel_force_error,max_rel_force_error,"
      "final_force,final_force_rel_to_k1,cpu_seconds_per_step\n");
  double final_k1 = 0;
  for (int k : ks) {
    real L = 0;
    const real a = 0.2;
    const GrainSet g = fcc_block(n, a, 0.8, 0.95, 2, &L);  // gaps: the block compacts
    // Timing run (no shadow).
    double sec = 0, cpu_sec = 0;
    {
      Built b = build(g, L, a, k, true, false);
      b.sim->setup();
      Kokkos::fence();
      Kokkos::Timer t;
      const std::clock_t c0 = std::clock();
      b.sim->run(steps);
      Kokkos::fence();
      sec = t.seconds() / steps;
      cpu_sec = double(std::clock() - c0) / CLOCKS_PER_SEC / steps;
    }
    // Error run: a shadow stage retessellates every step without applying anything.
    Built b = build(g, L, a, k, true, true);
    b.sim->setup();
    double se = 0, mx = 0, last = 0;
    for (int s = 0; s < steps; ++s) {
      b.sim->step();
      // The forces the step applied (stale faces x the pressure) against a fresh tessellation.
      b.shadow->refresh(*b.sim);  // tessellates, adds no force
      const double stale = total_side_force(*b.membrane), fresh = total_side_force(*b.shadow);
      const double e = (stale - fresh) / fresh;
      se += e * e;
      mx = std::max(mx, std::abs(e));
      last = stale;
    }
    if (k == ks.front()) final_k1 = last;
    std::printf("%d,%zu,%d,%.6g,%.4e,%.4e,%.8g,%.4e,%.6g\n", k, g.size(), steps, sec, std::sqrt(se / steps), mx, last,
                last / final_k1 - 1, cpu_sec);
    std::fflush(stdout);
  }
}

double arg_real(int argc, char** argv, const char* name, double def) {
  for (int k = 2; k + 1 < argc; ++k)
    if (!std::strcmp(argv[k], name)) return std::atof(argv[k + 1]);
  return def;
}

void ranks(int m, int calls, real jitter) {
  const Comm comm = Comm::world();
  const real a = 1e-3, r0 = 0.49e-3, spread = 0.03;
  GrainSet g;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<real> u(-1, 1);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        g.x.push_back((i + 0.5) * a + jitter * u(rng));
        g.y.push_back((j + 0.5) * a + jitter * u(rng));
        g.z.push_back((k + 0.5) * a + jitter * u(rng));
        g.radius.push_back(r0 * (1 + spread * u(rng)));
      }
  const std::size_t n = g.x.size();
  for (auto* v : {&g.vx, &g.vy, &g.vz, &g.wx, &g.wy, &g.wz}) v->assign(n, 0);
  g.material.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) g.tag.push_back(static_cast<tag_t>(i));
  DomainSettings dom;
  dom.lo = {-3e-3, -3e-3, -3e-3};
  dom.hi = {m * a + 3e-3, m * a + 3e-3, m * a + 3e-3};
  dom.gravity = {0, 0, 0};
  const MaterialList mats = rock_material();
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = 5e4;
  c.kt = 2e4;
  RunSettings run;
  run.dt = 2e-7;
  Simulation sim(dom, run, comm);
  load_grains(sim.particles(), g, {2500.0});
  sim.add_stage(make_pair_stage(c, mats));
  MembraneSettings s;
  s.container_auto = true;
  for (auto& p : s.pressure) {
    p.kind = MembranePressure::Kind::value;
    p.value = 100e3;
  }
  s.reach = {2.5e-3, 2.5e-3, 2.5e-3};
  s.update_every = 1000000;
  auto owner = make_membrane_stage(s);
  MembraneStage* mem = owner.get();
  sim.add_stage(std::move(owner));
  sim.setup();  // (one update)
  const GatherStats g0 = gather_stats();
  const double f0 = mem->seconds_first(), s0 = mem->seconds_second(), q0 = mem->seconds_gather();
  const double r0s = mem->seconds_recompute();
  const double cf0 = mem->cpu_seconds_first(), cs0 = mem->cpu_seconds_second();
  const long c0 = mem->cells_first(), d0 = mem->cells_second();
  comm.barrier();
  Kokkos::Timer t;
  const std::clock_t cpu0 = std::clock();
  long uncert = 0, recomp = 0, gathered = 0;
  const long fb0 = mem->fast_fallbacks();
  for (int k = 0; k < calls; ++k) {
    mem->request_update();
    mem->apply(sim);
    uncert += mem->uncertified_cells();
    recomp += mem->recomputed_cells();
    gathered += mem->gathered_grains();
  }
  Kokkos::fence();
  const double mine = t.seconds() / calls;
  const double cpu_update = double(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const GatherStats& g1 = gather_stats();
  // Per rank: [update, first, second, gather (all), exchange, recompute, owned, ghosts, cells
  // first, cells second, balls, grains received, CPU seconds of first, second, update (MPI's
  // busy waits count as CPU time in the last), the gathers' selection of grains to send].
  constexpr int per = 16;
  const int nr = comm.size(), me = comm.rank();
  std::vector<double> v(static_cast<std::size_t>(per * nr), 0.0);
  double* o = &v[static_cast<std::size_t>(per * me)];
  o[0] = mine;
  o[1] = (mem->seconds_first() - f0) / calls;
  o[2] = (mem->seconds_second() - s0) / calls;
  o[3] = (mem->seconds_gather() - q0) / calls;
  o[4] = (g1.seconds - g0.seconds) / calls;
  o[5] = (mem->seconds_recompute() - r0s) / calls;
  o[6] = sim.particles().n_local;
  o[7] = sim.particles().n_total() - sim.particles().n_local;
  o[8] = static_cast<double>(mem->cells_first() - c0) / calls;
  o[9] = static_cast<double>(mem->cells_second() - d0) / calls;
  o[10] = static_cast<double>(g1.balls - g0.balls) / calls;
  o[11] = static_cast<double>(g1.grains - g0.grains) / calls;
  o[12] = (mem->cpu_seconds_first() - cf0) / calls;
  o[13] = (mem->cpu_seconds_second() - cs0) / calls;
  o[14] = cpu_update / calls;
  o[15] = (g1.select_seconds - g0.select_seconds) / calls;
  comm.sum_in_place(v);
  if (!comm.is_root()) return;
  const char* names[per] = {"update_s",    "first_s",      "second_s",     "gather_all_s",
                            "exchange_s",  "recompute_s",  "owned",        "ghosts",
                            "first_cells", "second_cells", "balls",        "grains_received",
                            "first_cpu_s", "second_cpu_s", "update_cpu_s", "select_s"};
  double worst = 0;
  for (int r = 0; r < nr; ++r) worst = std::max(worst, v[static_cast<std::size_t>(per * r)]);
  std::printf(
      "{\"bench\":\"membrane_ranks\",\"grains\":%zu,\"ranks\":%d,\"threads\":%d,\"calls\":%d,"
      "\"seconds_per_update\":%.6g,\"faces\":%ld,\"boundary_grains\":%ld,\"uncertified_first_cells\":%ld,"
      "\"recomputed_second_cells\":%ld,\"grains_gathered\":%ld,\"fast_fallbacks_rank0\":%ld,\"side_force\":[",
      n, nr, Kokkos::DefaultExecutionSpace().concurrency(), calls, worst, mem->faces(), mem->boundary_grains(),
      uncert / calls, recomp / calls, gathered / calls, mem->fast_fallbacks() - fb0);
  for (int q = 0; q < 6; ++q) std::printf("%s%.12g", q ? "," : "", mem->side_force(q));
  std::printf("],\"per_rank\":{");
  for (int f = 0; f < per; ++f) {
    std::printf("%s\"%s\":[", f ? "," : "", names[f]);
    for (int r = 0; r < nr; ++r) std::printf("%s%.6g", r ? "," : "", v[static_cast<std::size_t>(per * r + f)]);
    std::printf("]");
  }
  std::printf("}}\n");
}

}  // namespace

int main(int argc, char** argv) {
#if KDEM_HAVE_MPI
  const bool mpi = argc > 1 && !std::strcmp(argv[1], "ranks");
  if (mpi) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  }
#endif
  Kokkos::initialize(argc, argv);
  {
    const std::string mode = argc > 1 ? argv[1] : "cost";
    if (mode == "cost") {
      cost(arg_int(argc, argv, "--n", 4000), arg_int(argc, argv, "--calls", 3), arg_int(argc, argv, "--full", 1) != 0,
           arg_real(argc, argv, "--move", 0), arg_int(argc, argv, "--reuse", 1) != 0);
    } else if (mode == "sweep") {
      sweep(arg_int(argc, argv, "--n", 2000), arg_int(argc, argv, "--steps", 200),
            arg_str(argc, argv, "--every", "1,2,5,10,50"));
    } else if (mode == "ranks") {
      ranks(arg_int(argc, argv, "--lattice", 27), arg_int(argc, argv, "--calls", 3),
            arg_real(argc, argv, "--jitter", 0.05) * 1e-3);
    } else {
      std::fprintf(
          stderr,
          "usage: kdem_bench_membrane cost [--n N] [--calls C] [--full 0|1] [--move M] [--reuse 0|1] | sweep [--n N] [--steps S] "
          "[--every 1,2,5,10,50] | ranks [--lattice M] [--calls C] [--jitter J_mm]\n");
    }
  }
  Kokkos::finalize();
#if KDEM_HAVE_MPI
  if (mpi) MPI_Finalize();
#endif
  return 0;
}
