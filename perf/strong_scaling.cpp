// kdem_strong_scaling: one point of the strong-scaling study (docs/performance.md "MPI").
// Run it under mpiexec; perf/strong_scaling.py runs the ranks x threads grid and computes the
// parallel efficiency.
//
//   mpiexec -n R kdem_strong_scaling [--n N | --data FILE | --lattice n] [--steps S] [--warm W]
//                                    [--kokkos-threads=T]
//   mpiexec -n 2 kdem_strong_scaling --pingpong    (latency and bandwidth between two ranks)
//
// Scene: the dense peer packing of perf/bench_dense (DIR/dense_N.data, 1 mm spheres, periodic,
// dt = 1e-5 s, skin = 1e-4 m) with bench_dense's Hooke law (k_n = (4/3) E* sqrt(R* delta_ref),
// e = 0.5), or the built-in jittered lattice. Prints one JSON object on stdout (rank 0):
// throughput (particle-steps/s over all ranks), the time shares of the loop
// (Simulation::step_times(): comm, neighbour, each stage; the slowest rank's figures), and the
// communication volume per rank (ghosts, bytes and messages per step, migration per rebuild)
// that the weak-scaling model of docs/performance.md extrapolates.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "contact/contact_factory.hpp"
#include "contact/contact_settings.hpp"
#include "contact/material.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "core/simulation.hpp"
#include "perf/dense_scene.hpp"

#if KDEM_HAVE_MPI
#include <mpi.h>
#endif

namespace {

using kdem::real;

// bench_dense's constants (perf/bench_dense.cpp, ../shared/peers/in.dense.lmp).
constexpr real kYoungs = 5e6, kPoisson = 0.3, kFriction = 0.5, kRestitution = 0.5;
constexpr real kDt = 1e-5, kSkin = 1e-4, kHookeDeltaRef = 2.2e-5;

struct Options {
  long n = 0;
  std::string data, data_dir;
  int lattice = 32;
  long steps = 100, warm = 20;
  bool pingpong = false;
};

[[noreturn]] void usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: mpiexec -n R kdem_strong_scaling [--n N | --data FILE | --lattice n] [--steps S] [--warm W]\n"
               "                                        [--data-dir DIR] [--kokkos-threads=T]\n"
               "       mpiexec -n 2 kdem_strong_scaling --pingpong\n"
               "  --n N       DIR/dense_N.data (peer data, ../shared/peers/make_data.sh; DIR: --data-dir,\n"
               "              $KDEM_PEER_DATA, else ~/.cache/kdem/peers)\n"
               "  --lattice n built-in jittered simple-cubic lattice of n^3 grains (default 32)\n"
               "  defaults: --warm 20 --steps 100\n");
  std::exit(code);
}

Options parse(int argc, char** argv) {
  Options o;
  if (const char* e = std::getenv("KDEM_PEER_DATA"))
    o.data_dir = e;
  else if (const char* h = std::getenv("HOME"))
    o.data_dir = std::string(h) + "/.cache/kdem/peers";
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    auto val = [&]() -> std::string {
      if (a + 1 >= argc) usage(2);
      return argv[++a];
    };
    if (k == "--help" || k == "-h")
      usage(0);
    else if (k == "--n")
      o.n = std::atol(val().c_str());
    else if (k == "--data")
      o.data = val();
    else if (k == "--data-dir")
      o.data_dir = val();
    else if (k == "--lattice")
      o.lattice = std::atoi(val().c_str());
    else if (k == "--steps")
      o.steps = std::atol(val().c_str());
    else if (k == "--warm")
      o.warm = std::atol(val().c_str());
    else if (k == "--pingpong")
      o.pingpong = true;
    else if (k.rfind("--kokkos-", 0) == 0)
      continue;
    else {
      std::fprintf(stderr, "kdem_strong_scaling: unknown option '%s'\n", k.c_str());
      usage(2);
    }
  }
  if (o.steps <= 0 || o.warm < 0 || o.lattice < 4) usage(2);
  return o;
}

using Scene = kdem::perf::DenseScene;

Scene peer(const std::string& path) {
  std::ifstream probe(path);
  if (!probe) throw kdem::InputError(path + ": no such peer data file (../shared/peers/make_data.sh makes it)");
  return kdem::perf::dense_from_lammps(path, "dense");
}

std::string jnum(double v) {
  if (!std::isfinite(v)) return "null";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

int pingpong(const kdem::Comm& comm) {
#if KDEM_HAVE_MPI
  if (comm.size() != 2) throw kdem::InputError("--pingpong needs exactly 2 ranks");
  const int me = comm.rank(), other = 1 - me;
  std::string out = "{\"benchmark\":\"kdem_strong_scaling\",\"mode\":\"pingpong\",\"points\":[";
  for (std::size_t bytes : {8UL, 64UL, 512UL, 4096UL, 32768UL, 262144UL, 2097152UL}) {
    std::vector<char> buf(bytes);
    const int reps = bytes >= 262144 ? 20 : 200;
    MPI_Barrier(comm.handle());
    const double t0 = MPI_Wtime();
    for (int r = 0; r < reps; ++r) {
      if (me == 0) {
        MPI_Send(buf.data(), static_cast<int>(bytes), MPI_BYTE, other, 7, comm.handle());
        MPI_Recv(buf.data(), static_cast<int>(bytes), MPI_BYTE, other, 7, comm.handle(), MPI_STATUS_IGNORE);
      } else {
        MPI_Recv(buf.data(), static_cast<int>(bytes), MPI_BYTE, other, 7, comm.handle(), MPI_STATUS_IGNORE);
        MPI_Send(buf.data(), static_cast<int>(bytes), MPI_BYTE, other, 7, comm.handle());
      }
    }
    const double one_way = (MPI_Wtime() - t0) / (2.0 * reps);
    char b[160];
    std::snprintf(b, sizeof b, "%s{\"bytes\":%zu,\"one_way_seconds\":%s,\"MB_per_s\":%s}", bytes == 8 ? "" : ",", bytes,
                  jnum(one_way).c_str(), jnum(bytes / one_way / 1e6).c_str());
    out += b;
  }
  // Allreduce of one double (the per-step collectives).
  const int reps = 500;
  double v = 1, r = 0;
  MPI_Barrier(comm.handle());
  const double t0 = MPI_Wtime();
  for (int k = 0; k < reps; ++k) MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, comm.handle());
  const double allreduce = (MPI_Wtime() - t0) / reps;
  out += "],\"allreduce_seconds\":" + jnum(allreduce) + "}";
  if (comm.is_root()) std::printf("%s\n", out.c_str());
  return 0;
#else
  (void)comm;
  throw kdem::InputError("--pingpong needs kdem built with MPI");
#endif
}

int run(const Options& o) {
  using namespace kdem;
  const Comm comm = Comm::world();
  if (o.pingpong) return pingpong(comm);
  const Scene sc = !o.data.empty() ? peer(o.data)
                   : o.n > 0       ? peer(o.data_dir + "/dense_" + std::to_string(o.n) + ".data")
                                   : kdem::perf::dense_lattice(o.lattice);
  RunSettings rs;
  rs.dt = kDt;
  rs.skin = kSkin;
  rs.thermo_every = 0;
  // bench_dense's Hooke law (its make_law): the secant Hertz stiffness at delta_ref, e = 0.5.
  const real radius = sc.grains.size() ? sc.grains.radius[0] : 5e-4;
  const real E_star = kYoungs / (2 * (1 - kPoisson * kPoisson));
  const real mass = sc.density * 4.0 / 3.0 * M_PI * radius * radius * radius;
  ContactSettings cs;
  cs.law = ContactLawKind::hooke;
  cs.kn = 4.0 / 3.0 * E_star * std::sqrt(radius / 2 * kHookeDeltaRef);
  cs.kt = cs.kn * 2 * (1 - kPoisson) / (2 - kPoisson);
  const real w0 = std::sqrt(cs.kn / (mass / 2)), le = std::log(kRestitution);
  cs.gamma_n = 2 * (-le) * w0 / std::sqrt(M_PI * M_PI + le * le);
  cs.gamma_t = 0.9075 * cs.gamma_n;
  Material m;
  m.name = "grain";
  m.density = sc.density;
  m.youngs_modulus = kYoungs;
  m.poisson_ratio = kPoisson;
  m.friction = kFriction;
  m.restitution = kRestitution;

  Simulation sim(sc.domain, rs, comm);
  load_grains(sim.particles(), sc.grains, {sc.density});
  sim.add_stage(make_pair_stage(cs, {m}));
  const auto t_setup = std::chrono::steady_clock::now();
  sim.setup();
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_setup).count();
  sim.run(o.warm);
  Kokkos::fence();
  comm.barrier();
  sim.reset_step_times();
  const long rebuilds0 = sim.rebuild_count(), calls0 = Comm::collective_calls();
  const auto t0 = std::chrono::steady_clock::now();
  sim.run(o.steps);
  Kokkos::fence();
  const double wall_local = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long collectives = Comm::collective_calls() - calls0;  // before the reductions below
  const double wall = comm.max(wall_local);
  const long rebuilds = sim.rebuild_count() - rebuilds0;
  const Simulation::StepTimes times = sim.step_times();
  const Domain::CommStats cst = sim.domain().comm_stats();
  const std::int64_t n_total = sim.grain_count();
  const double psps = static_cast<double>(n_total) * o.steps / wall;

  // Time shares: the slowest rank's loop; each part as that rank's own share, and the range.
  auto share_json = [&](const char* name, double seconds) {
    const double mx = comm.max(seconds), mn = comm.min(seconds), mean = comm.sum(seconds) / comm.size();
    return std::string("\"") + name + "\":{\"seconds_max\":" + jnum(mx) + ",\"seconds_min\":" + jnum(mn) +
           ",\"share_mean\":" + jnum(mean / wall) + "}";
  };
  double stages = 0, pair = 0;
  for (const auto& [name, s] : times.stages) {
    stages += s;
    if (name.rfind("pair", 0) == 0) pair += s;
  }
  const double integrate = wall_local - times.comm - times.neighbor - stages;
  const double ghosts = static_cast<double>(sim.particles().n_ghost);
  const double n_local = static_cast<double>(sim.particles().n_local);
  std::ostringstream js;
  js << "{\"benchmark\":\"kdem_strong_scaling\",\"source\":\"" << sc.source << "\",\"N\":" << n_total
     << ",\"ranks\":" << comm.size() << ",\"threads\":" << ExecSpace().concurrency() << ",\"grid\":["
     << sim.domain().decomposition().dims[0] << "," << sim.domain().decomposition().dims[1] << ","
     << sim.domain().decomposition().dims[2] << "]"
     << ",\"backend\":\"" << ExecSpace::name() << "\",\"git_hash\":\"" << KDEM_GIT_HASH << "\""
     << ",\"warm_steps\":" << o.warm << ",\"steps\":" << o.steps << ",\"setup_seconds\":" << jnum(comm.max(setup_s))
     << ",\"wall_seconds\":" << jnum(wall) << ",\"particle_steps_per_second\":" << jnum(psps)
     << ",\"rebuilds\":" << rebuilds << ",\"time\":{" << share_json("comm", times.comm) << ","
     << share_json("pair", pair) << "," << share_json("neighbor", times.neighbor) << ","
     << share_json("other_stages", stages - pair) << "," << share_json("integrate_and_rest", integrate) << "}"
     << ",\"per_rank\":{\"grains_mean\":" << jnum(comm.sum(n_local) / comm.size())
     << ",\"grains_max\":" << jnum(comm.max(n_local)) << ",\"ghosts_mean\":" << jnum(comm.sum(ghosts) / comm.size())
     << ",\"ghosts_from_other_ranks_mean\":" << jnum(comm.sum(static_cast<double>(cst.ghosts_received)) / comm.size())
     << ",\"update_bytes_per_step_mean\":"
     << jnum(comm.sum(cst.update_bytes) / comm.size() / std::max(1L, cst.ghost_updates))
     << ",\"update_messages_per_step\":"
     << jnum(comm.max(static_cast<double>(cst.update_messages)) / std::max(1L, cst.ghost_updates))
     << ",\"ghost_build_bytes_per_rebuild_mean\":"
     << jnum(comm.sum(cst.build_bytes) / comm.size() / std::max(1L, cst.ghost_builds))
     << ",\"migrated_grains_per_rebuild_mean\":"
     << jnum(comm.sum(static_cast<double>(cst.migrated_grains)) / comm.size() / std::max(1L, cst.migrations))
     << ",\"migrate_bytes_per_rebuild_mean\":"
     << jnum(comm.sum(cst.migrate_bytes) / comm.size() / std::max(1L, cst.migrations))
     << ",\"collectives_per_step\":" << jnum(static_cast<double>(collectives) / o.steps) << "}}";
  if (comm.is_root()) std::printf("%s\n", js.str().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
#if KDEM_HAVE_MPI
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
#endif
  if (!std::getenv("OMP_PROC_BIND")) setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::initialize(argc, argv);
  int rc = 0;
  try {
    rc = run(parse(argc, argv));
  } catch (const kdem::InputError& e) {
    std::fprintf(stderr, "kdem_strong_scaling: error: %s\n", e.what());
    rc = kdem::InputError::exit_code;
  } catch (const kdem::NumericalError& e) {
    std::fprintf(stderr, "kdem_strong_scaling: numerical error: %s\n", e.what());
    rc = kdem::NumericalError::exit_code;
  }
  Kokkos::finalize();
#if KDEM_HAVE_MPI
  // An error is the same on every rank here (input read by all, collective checks).
  MPI_Finalize();
#endif
  return rc;
}
