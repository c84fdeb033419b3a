// The kdem command: kdem run | check | --help | --version (docs/scenes.md).
// Exit status: 0 success, 2 bad input or usage (InputError), 3 numerical failure
// (NumericalError), 1 anything else (an internal error: please report it).
//
// MPI (built with it): `mpiexec -n N kdem run scene.toml` runs the scene decomposed over N
// ranks; without mpiexec kdem is one rank (MPI singleton). Every rank reads the scene and runs
// the same driver; rank 0 alone writes thermo.csv and summary.json (reduced figures), prints
// the progress line and the messages. Every rank ends with the same exit status: the ranks
// agree on it at the end (MpiSession::agree); a rank that fails alone while the others wait in
// a collective aborts the job with its exit status after a grace period.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "boundary/phase.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/material_table.hpp"  // law_name
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "drivers/thread_choice.hpp"
#include "drivers/voronoi_tool.hpp"
#include "io/build_simulation.hpp"
#include "io/number_format.hpp"
#include "io/output_file.hpp"
#include "io/progress.hpp"
#include "io/progress_columns.hpp"
#include "io/run_outputs.hpp"
#include "io/run_report.hpp"
#include "io/scene_reader.hpp"
#include "io/signal_log.hpp"
#include "io/summary.hpp"
#include "io/thermo_log.hpp"

#if KDEM_HAVE_MPI
#include <mpi.h>
#endif

namespace {

using namespace kdem;

// The MPI lifetime of the process: initialised first (a no-op without MPI), finalised last.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv) {
#if KDEM_HAVE_MPI
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised && !launched_by_mpi()) return;  // one rank, no MPI at all
    if (!initialised) {
      int provided = 0;
      // Kokkos' host threads never call MPI: only the main thread does (FUNNELED).
      MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
      owner_ = true;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    // Ranks on this node (the default thread count shares the node's cores between them).
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &node_size_);
    MPI_Comm_free(&node);
    // A communicator of its own for the exit agreement, so that it can never be matched with a
    // collective of the simulation that another rank is still waiting in.
    MPI_Comm_dup(MPI_COMM_WORLD, &agree_comm_);
#else
    (void)argc;
    (void)argv;
#endif
  }
  ~MpiSession() {
#if KDEM_HAVE_MPI
    if (agree_comm_ != MPI_COMM_NULL) MPI_Comm_free(&agree_comm_);
    if (owner_) MPI_Finalize();
#endif
  }
#if KDEM_HAVE_MPI
  // mpiexec / srun set these (Open MPI, PMIx, MPICH/Hydra and Intel MPI's PMI). Without them
  // kdem is one rank and does not initialise MPI (an MPI singleton start costs ~0.7 s, which
  // every short kdem check / kdem run would pay). KDEM_MPI=1 forces MPI on, KDEM_MPI=0 off.
  static bool launched_by_mpi() {
    if (const char* e = std::getenv("KDEM_MPI")) return std::strcmp(e, "0") != 0;
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
      if (std::getenv(v)) return true;
    return false;
  }
#endif
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  int node_size() const { return node_size_; }
  bool root() const { return rank_ == 0; }

  // Every rank calls this once at the end with its exit status and error message (empty when
  // none); it returns the status the process exits with, the same on every rank (the largest:
  // 3 numerical over 2 input over 1 internal over 0), and prints the error: rank 0 prints its
  // own, another rank prints its own only when rank 0 had none (an error of that rank alone).
  // If some rank does not arrive within the grace period it is stuck in a collective that the
  // failing rank left: the job is aborted (MPI_Abort) with this rank's status.
  int agree(int rc, const std::string& message) {
    int out[2] = {rc, root() ? rc : 0};
#if KDEM_HAVE_MPI
    if (size_ > 1) {
      int in[2] = {rc, root() ? rc : 0};
      MPI_Request req;
      MPI_Iallreduce(in, out, 2, MPI_INT, MPI_MAX, agree_comm_, &req);
      const auto t0 = std::chrono::steady_clock::now();
      int done = 0;
      while (true) {
        MPI_Test(&req, &done, MPI_STATUS_IGNORE);
        if (done) break;
        // Ranks that all succeed (or all fail the same collective check) arrive together;
        // only a rank failing alone waits here for the full grace period.
        if (rc != 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > grace_seconds()) {
          print(message, true);
          std::fprintf(
              stderr,
              "kdem: rank %d: the other ranks did not stop (the error is this rank's alone); aborting the job\n",
              rank_);
          std::fflush(stderr);
          MPI_Abort(MPI_COMM_WORLD, rc);
        }
        std::this_thread::sleep_for(std::chrono::microseconds(rc != 0 ? 1000 : 50));
      }
    }
#endif
    if (rc != 0 && (root() || out[1] == 0)) print(message, !root());
    return out[0];
  }

 private:
  static double grace_seconds() {
    // KDEM_MPI_ERROR_GRACE (seconds) overrides the default (tests of the abort path).
    if (const char* e = std::getenv("KDEM_MPI_ERROR_GRACE")) {
      const double v = std::atof(e);
      if (v > 0) return v;
    }
    return 10.0;
  }
  void print(const std::string& message, bool with_rank) const {
    std::fflush(stdout);
    if (message.empty()) return;
    if (with_rank && size_ > 1)
      std::fprintf(stderr, "kdem: error: rank %d: %s\n", rank_, message.c_str());
    else
      std::fprintf(stderr, "kdem: error: %s\n", message.c_str());
    std::fflush(stderr);
  }
  int rank_ = 0, size_ = 1, node_size_ = 1;
#if KDEM_HAVE_MPI
  bool owner_ = false;
  MPI_Comm agree_comm_ = MPI_COMM_NULL;
#endif
};

// Runs fn on rank 0 only (a file that rank 0 alone writes); a failure there is thrown on every
// rank (rank 0 with its message), so that no rank goes on alone into the next collective.
template <class F>
void on_root(const Comm& comm, F&& fn) {
  int failed = 0;
  std::string what;
  if (comm.is_root()) {
    try {
      fn();
    } catch (const InputError& e) {
      failed = InputError::exit_code;
      what = e.what();
    } catch (const std::exception& e) {
      failed = 1;
      what = e.what();
    }
  }
  // Collective: every rank learns whether rank 0's output step failed.
  failed = static_cast<int>(comm.max(static_cast<std::int64_t>(failed)));
  if (failed == InputError::exit_code) throw InputError(comm.is_root() ? what : "rank 0 could not write its output");
  if (failed) throw std::runtime_error(comm.is_root() ? what : "rank 0 could not write its output");
}

const char* usage_text =
    "usage:\n"
    "  kdem run SCENE.toml [--out DIR] [--set KEY=VALUE]... [--quiet] [--threads N] [--restart FILE]\n"
    "  kdem check SCENE.toml [--set KEY=VALUE]... [--out DIR]\n"
    "  kdem voronoi GRAINS.csv [--container x0,x1,y0,y1,z0,z1] [--out cells.csv] [--threads N]\n"
    "  kdem --help | --version\n";

const char* help_text =
    "kdem: discrete element simulations of granular materials (Kokkos).\n"
    "\n"
    "commands:\n"
    "  run SCENE.toml     run the scene; writes DIR/thermo.csv and DIR/summary.json\n"
    "  check SCENE.toml   validate the scene and print grains, critical time step, dt,\n"
    "                     estimated memory and the stages that will run; runs no step\n"
    "  voronoi GRAINS.csv radical Voronoi cells of a grain file (kdem voronoi --help)\n"
    "\n"
    "options:\n"
    "  --out DIR          output directory (relative to the current directory); default:\n"
    "                     [output] dir, relative to the scene file (\"out\" next to it)\n"
    "  --set KEY=VALUE    override a scene key by its dotted path, e.g. --set run.steps=100,\n"
    "                     --set contact.kn=1e6, --set material[0].density=2600;\n"
    "                     VALUE is a TOML value (a bare word is a string); repeatable\n"
    "  --quiet, -q        no progress or phase lines on stderr\n"
    "  --threads N        host threads (default: OMP_NUM_THREADS, else all cores but at\n"
    "                     most one per 1000 grains)\n"
    "  --restart FILE     continue from a checkpoint (FILE, or a directory: its newest\n"
    "                     checkpoint-<step>.h5) to the end the scene sets\n"
    "  --kokkos-...       passed to Kokkos (e.g. --kokkos-device-id=1)\n"
    "  --help, -h         this text\n"
    "  --version          version and build information\n"
    "\n"
    "exit status: 0 success, 2 bad input or usage, 3 numerical failure (NaN/Inf, overlap\n"
    "limit, grain lost), 1 internal error. Errors are printed on stderr as \"kdem: error: ...\".\n"
    "Scene format: docs/scenes.md.\n";

struct Options {
  std::string command;
  std::string scene;
  std::string out;
  std::string restart;
  std::vector<std::string> sets;
  bool quiet = false;
  int threads = 0;
  std::vector<std::string> kokkos_args;
};

struct UsageError : InputError {
  using InputError::InputError;
};

Options parse_args(int argc, char** argv) {
  Options o;
  std::vector<std::string> args(argv + 1, argv + argc);
  auto value_of = [&](std::size_t& i, const std::string& flag) -> std::string {
    const std::string& a = args[i];
    if (a.size() > flag.size() && a.compare(0, flag.size() + 1, flag + "=") == 0) return a.substr(flag.size() + 1);
    if (i + 1 >= args.size()) throw UsageError(flag + " needs a value");
    return args[++i];
  };
  auto is_flag = [](const std::string& a, const std::string& flag) {
    return a == flag || a.compare(0, flag.size() + 1, flag + "=") == 0;
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h" || a == "help") {
      o.command = "help";
      return o;
    }
    if (a == "--version") {
      o.command = "version";
      return o;
    }
    if (a.rfind("--kokkos-", 0) == 0) {
      o.kokkos_args.push_back(a);
    } else if (is_flag(a, "--out")) {
      o.out = value_of(i, "--out");
      if (o.out.empty()) throw UsageError("--out needs a directory");
    } else if (is_flag(a, "--set")) {
      o.sets.push_back(value_of(i, "--set"));
    } else if (is_flag(a, "--restart")) {
      o.restart = value_of(i, "--restart");
    } else if (is_flag(a, "--threads")) {
      const std::string v = value_of(i, "--threads");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || n <= 0 || n > 4096)
        throw UsageError("--threads expects a positive integer, got '" + v + "'");
      o.threads = static_cast<int>(n);
    } else if (a == "--quiet" || a == "-q") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      throw UsageError("unknown option '" + a + "'");
    } else if (o.command.empty()) {
      if (a != "run" && a != "check") throw UsageError("unknown command '" + a + "' (commands: run, check, voronoi)");
      o.command = a;
    } else if (o.scene.empty()) {
      o.scene = a;
    } else {
      throw UsageError("unexpected argument '" + a + "' (one scene file per command)");
    }
  }
  if (o.command.empty()) throw UsageError("no command given");
  if (o.scene.empty()) throw UsageError("kdem " + o.command + " needs a scene file");
  if (o.command == "check" && !o.restart.empty()) throw UsageError("--restart is an option of kdem run");
  return o;
}

std::string version_text() {
  std::ostringstream os;
  os << "kdem " << KDEM_VERSION << " (git " << KDEM_GIT_HASH << ")\n"
     << "Kokkos " << KOKKOS_VERSION / 10000 << "." << (KOKKOS_VERSION / 100) % 100 << "." << KOKKOS_VERSION % 100
     << ", default execution space " << Kokkos::DefaultExecutionSpace::name() << "\n"
     << "optional: MPI " << (KDEM_HAVE_MPI ? "on" : "off") << ", HDF5 " << (KDEM_HAVE_HDF5 ? "on" : "off") << ", VTK "
     << (KDEM_HAVE_VTK ? "on" : "off") << "\n";
  return os.str();
}

std::string axis_list(const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  std::string s = "[";
  for (int d = 0; d < 3; ++d)
    s += std::string(d ? ", " : "") + "[" + format_double(lo[d]) + ", " + format_double(hi[d]) + "]";
  return s + "]";
}

std::string stage_list(const Simulation& sim) {
  std::string s;
  for (const auto& st : sim.stages()) s += (s.empty() ? "" : ", ") + st->name();
  return s;
}

void print_scene_figures(std::ostream& os, const Scene& scene, const BuildReport& rep) {
  const long steps = scene.run.steps;
  os << "scene:               " << scene.source_path << "\n";
  os << "grains:              " << rep.grains << " (" << scene.grains_source << ")\n";
  os << "radius:              " << format_double(rep.radius_min) << " .. " << format_double(rep.radius_max) << " m\n";
  os << "mass:                " << format_double(rep.mass_min) << " .. " << format_double(rep.mass_max) << " kg\n";
  os << "materials:           ";
  for (std::size_t i = 0; i < scene.materials.size(); ++i) os << (i ? ", " : "") << scene.materials[i].name;
  os << "\n";
  os << "box:                 " << axis_list(scene.domain.lo, scene.domain.hi) << " periodic ["
     << (scene.domain.periodic[0] ? "x" : "-") << (scene.domain.periodic[1] ? "y" : "-")
     << (scene.domain.periodic[2] ? "z" : "-") << "]\n";
  double solid = 0;
  for (real r : scene.grains.radius) solid += 4.0 / 3.0 * M_PI * r * r * r;
  double vol = 1;
  for (int d = 0; d < 3; ++d) vol *= scene.domain.hi[d] - scene.domain.lo[d];
  os << "solid fraction:      " << format_double(std::round(solid / vol * 1e4) / 1e4) << " (of the box)\n";
  os << "contact law:         " << law_name(scene.contact.law) << "\n";
  os << "critical time step:  " << format_double(rep.critical.critical_dt) << " s (" << rep.critical.basis << ")\n";
  os << "dt:                  " << format_double(rep.dt) << " s";
  if (rep.dt_auto)
    os << " (auto: " << format_double(scene.dt_safety) << " x critical)";
  else
    os << " (" << format_double(std::round(rep.dt / rep.critical.critical_dt * 1e4) / 1e4) << " x critical)";
  os << "\n";
  os << "steps:               " << steps << " (simulated time " << format_double(steps * rep.dt) << " s), thermo every "
     << scene.run.thermo_every << " steps\n";
  if (!scene.groups.empty()) {
    os << "groups:              ";
    for (std::size_t i = 0; i < scene.groups.size(); ++i)
      os << (i ? ", " : "") << scene.groups[i].name << " (" << scene.groups[i].ids.size() << " grains)";
    os << "\n";
  }
  for (const auto& n : rep.notes) os << "warning:             " << n << "\n";
}

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

int cmd_check(const Options& o, Scene& scene) {
  if (!o.out.empty()) scene.output.dir = o.out;
  BuildReport rep;
  auto sim = build_simulation(scene, &rep);
  sim->setup();  // ghosts, neighbour list, first forces: what the run allocates
  // [[phase]] until expressions are checked against the thermo columns here, as by kdem run.
  const PhaseRunner phases(*sim, sim->find_stage<WallStageBase>(), scene.phases);
  const ProgressColumns progress_columns(scene.output, sim->thermo_columns(), sim->find_stage<WallStageBase>());
  // Under MPI every rank builds and sets up its part; rank 0 prints (memory: summed over ranks).
  const Comm& comm = sim->comm();
  const double memory = comm.sum(static_cast<double>(sim->memory_bytes()));
  if (!comm.is_root()) return 0;
  print_scene_figures(std::cout, scene, rep);
  if (!phases.empty()) {
    std::cout << "phases:              ";
    for (std::size_t k = 0; k < scene.phases.size(); ++k)
      std::cout << (k ? ", " : "") << scene.phases[k].name << " (<= " << scene.phases[k].steps << " steps"
                << (scene.phases[k].until.empty() ? "" : ", until " + scene.phases[k].until) << ")";
    std::cout << "\n";
  }
  if (!scene.variables.empty()) {
    std::cout << "variables:           ";
    for (std::size_t k = 0; k < scene.variables.size(); ++k)
      std::cout << (k ? ", " : "") << scene.variables[k].name << " = " << format_double(scene.variables[k].value);
    std::cout << "\n";
  }
  std::cout << "stages:              " << stage_list(*sim) << "\n";
  std::cout << "neighbour skin:      " << format_double(sim->skin()) << " m, interaction width "
            << format_double(sim->interaction_width()) << " m\n";
  std::cout << "estimated memory:    " << format_bytes(memory) << " of simulation state after setup ("
            << format_double(std::round(memory / static_cast<double>(rep.grains))) << " bytes per grain)\n";
  std::cout << "thermo columns:      ";
  const auto cols = sim->thermo_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) std::cout << (i ? "," : "") << cols[i];
  std::cout << "\n";
  // Every file the run will write (docs/scenes.md "Output files", docs/output.md).
  std::string files = "thermo.csv, summary.json";
  if (scene.bond) files += ", bond_events.csv";
  const OutputSettings& out = scene.output;
  if (out.checkpoint_every > 0)
    files += ", checkpoint-<step>.h5 every " + std::to_string(out.checkpoint_every) + " steps (newest " +
             std::to_string(out.checkpoint_keep) + " kept)";
  if (out.series_every > 0) files += ", series.h5 every " + std::to_string(out.series_every) + " steps";
  if (out.vtk_every > 0) files += ", vtk/*.vtp + .pvd every " + std::to_string(out.vtk_every) + " steps";
  if (!out.receivers.empty())
    files += ", signals.csv every " + std::to_string(out.receivers_every) + " steps (" +
             std::to_string(out.receivers.size()) + " receivers)";
  std::cout << "output:              " << scene.output.dir << "/ (" << files << ")\n";
  std::cout << "backend:             " << ExecSpace::name() << ", " << ExecSpace().concurrency() << " threads\n";
  if (comm.parallel()) {
    const auto& dims = sim->domain().decomposition().dims;
    std::cout << "ranks:               " << comm.size() << " (grid " << dims[0] << " x " << dims[1] << " x " << dims[2]
              << ")\n";
  }
  std::cout << "scene OK\n";
  return 0;
}

// The one-line run header on stderr (written with one call: other ranks' output cannot split it).
void print_run_header(const BuildReport& rep, const Simulation& sim, long steps, const std::string& dir) {
  const Comm& comm = sim.comm();
  std::ostringstream head;
  head << "kdem: " << rep.grains << " grains, " << steps << " steps of " << format_double(rep.dt) << " s ("
       << format_double(std::round(rep.dt / rep.critical.critical_dt * 1e4) / 1e4) << " x critical), "
       << ExecSpace::name() << " x" << ExecSpace().concurrency();
  if (comm.parallel()) {
    const auto& dims = sim.domain().decomposition().dims;
    head << " threads, " << comm.size() << " ranks (" << dims[0] << " x " << dims[1] << " x " << dims[2] << ")";
  }
  head << ", output " << dir << "/\n";
  std::fputs(head.str().c_str(), stderr);
}

// summary.json's fields known before the first step.
RunSummary initial_summary(const Scene& scene, const BuildReport& rep, const Simulation& sim) {
  RunSummary sum;
  sum.scene = scene.source_path;
  sum.kdem_version = KDEM_VERSION;
  sum.git_hash = KDEM_GIT_HASH;
  sum.backend = ExecSpace::name();
  sum.threads = ExecSpace().concurrency();  // per rank
  sum.ranks = sim.comm().size();
  for (int a = 0; a < 3; ++a) sum.grid[a] = sim.domain().decomposition().dims[a];
  sum.grains = rep.grains;
  sum.steps_requested = scene.run.steps;
  sum.dt = rep.dt;
  sum.critical_dt = rep.critical.critical_dt;
  sum.critical_dt_basis = rep.critical.basis;
  for (const auto& st : sim.stages()) sum.stages.push_back(st->name());
  return sum;
}

// summary.json's figures of the steps run since first_step (the loop started at t_loop).
// collective = false on the error path: no reduction there (the failure may not be every
// rank's), so memory figures are rank 0's own.
void fill_summary(RunSummary& sum, const Simulation& sim, const ThermoLog& log, clock_type::time_point t_loop,
                  long first_step, bool collective) {
  const Comm& comm = sim.comm();
  sum.wall_seconds = seconds_since(t_loop);
  sum.steps = sim.current_step() - first_step;
  sum.peak_memory_bytes = peak_rss_bytes();
  sum.simulation_memory_bytes = static_cast<std::int64_t>(sim.memory_bytes());
  if (collective) {
    // Reductions: the slowest rank's loop time is the run's; memory is the job's total.
    sum.wall_seconds = comm.max(sum.wall_seconds);
    sum.peak_memory_bytes = comm.sum(sum.peak_memory_bytes);
    sum.simulation_memory_bytes = comm.sum(sum.simulation_memory_bytes);
  }
  // Grains at the end: a collective count (on the error path only without other ranks).
  if (collective || !comm.parallel()) sum.grains_final = sim.grain_count();
  const double gs = grain_steps(first_step, sim.current_step(), sum.grains, sum.phases);
  sum.particle_steps_per_second = sum.wall_seconds > 0 ? gs / sum.wall_seconds : 0.0;
  sum.rebuilds = sim.rebuild_count();  // the same on every rank (a collective decision)
  sum.final_thermo = log.last_row();
}

// The phases' records at the end of the run, into the summary; a phase still running when
// run.steps is reached (no reason yet) ends at the last step.
std::vector<PhaseRecord> final_phase_records(const PhaseRunner& phases, const Simulation& sim, RunSummary& sum) {
  std::vector<PhaseRecord> records = phases.records();
  for (PhaseRecord& r : records)
    if (r.reason.empty()) {
      r.end_step = sim.current_step();
      r.end_time = sim.time();
    }
  for (const PhaseRecord& r : records)
    sum.phases.push_back({r.name, r.start_step, r.end_step, r.start_time, r.end_time,
                          r.reason.empty() ? "run.steps" : r.reason, r.grains_removed});
  return records;
}

// Whether a run's first row goes to thermo.csv. A continued thermo.csv keeps its rows before the
// restart step; the row of that step is written again when an uninterrupted run has it: a thermo
// step, the run's end, or (when the continued run had it) the end of a phase. The row of an
// earlier run's last step off the thermo interval is not one of them (the run goes on past it).
bool writes_first_row(const ContinuedThermo& earlier, const PhaseRunner& phases, long first_step, long every,
                      long steps) {
  bool phase_row = false;
  for (const PhaseRecord& r : phases.records())
    phase_row = phase_row || (!r.reason.empty() && r.end_step == first_step);
  return !earlier.continued || first_step % every == 0 || first_step == steps || (earlier.has_step && phase_row);
}

// Rank 0, before the first step: the build's and the restart's warnings, a warning when the
// folder was last written by another run, this run's identity in the folder lock, and (unless
// quiet) the restart's checkpoint.
void announce_start(const BuildReport& rep, const RunStart& restart, OutputLock& lock, const std::string& run_id,
                    const std::string& dir, bool quiet) {
  for (const auto& n : rep.notes) std::cerr << "kdem: warning: " << n << "\n";
  for (const auto& n : restart.info.notes) std::cerr << "kdem: warning: " << n << "\n";
  if (restart.step >= 0 && !lock.previous_run().empty() && lock.previous_run() != run_id)
    std::cerr << "kdem: warning: " << dir << " was last written by run " << lock.previous_run()
              << "; the checkpoint continues run " << run_id << "\n";
  lock.record(run_id);
  if (!quiet && restart.step >= 0)
    std::cerr << "kdem: restarting from " << restart.info.path << " at step " << restart.step << " (written on "
              << restart.info.ranks << (restart.info.ranks == 1 ? " rank)\n" : " ranks)\n");
}

int cmd_run(const Options& o, Scene& scene, clock_type::time_point t_start) {
  if (!o.out.empty()) scene.output.dir = o.out;
  // A file size limit (ulimit -f) makes writes fail with EFBIG, reported like a full disk,
  // instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  BuildReport rep;
  auto sim = build_simulation(scene, &rep);
  // [[phase]]s (boundary/phase.hpp): each starts before its first step and ends after its
  // steps or when its `until` holds (a thermo row is written then); run.steps caps the whole
  // run. Made first: its expressions may refuse the run, and it adds the `phase` column.
  PhaseRunner phases(*sim, sim->find_stage<WallStageBase>(), scene.phases);
  // Checked before any output is touched: a wrong column name is bad input (exit 2).
  ProgressColumns progress_columns(scene.output, sim->thermo_columns(), sim->find_stage<WallStageBase>());
  // [output] receivers: DIR/signals.csv (io/signal_log.hpp); null without receivers.
  // Made before the restart: the receivers' per-grain reference is in checkpoints.
  const std::unique_ptr<SignalLog> signals = SignalLog::make(scene, *sim);
  // Under MPI: every rank runs this function (all collectives in the same order); rank 0 alone
  // writes thermo.csv and summary.json and prints. Thermo figures are already totals over ranks
  // (Simulation::thermo_values reduces them).
  const Comm& comm = sim->comm();
  const bool root = comm.is_root();
  const std::string dir = scene.output.dir;
  // The folder is this run's from here on: a second run into it stops before touching it.
  OutputLock lock;
  on_root(comm, [&] {
    make_output_dir(dir);
    lock = OutputLock(dir);
  });
  // Everything that may refuse the run (restart checkpoint, set-up, [[phase]] expressions)
  // comes before any output is touched. Restart (io/run_outputs.hpp): the checkpoint replaces
  // grains and states, no forces are recomputed; else the usual setup. The phase runner's
  // state is in checkpoints (/extras/phases).
  const StateHolders extras = {{"phases", &phases}};
  const RunStart restart = start_simulation(o.restart, scene, *sim, extras);
  // The run's identity (checkpoints, series, the folder lock's note): a restart keeps its own.
  const std::string run_id = run_identity(restart, scene, o.sets, comm);
  // A previous run's outputs must not pass for this run's if this one fails; a restart into
  // its own folder keeps the rows before the checkpoint's step.
  ContinuedThermo earlier;
  on_root(comm, [&] {
    earlier = continued_thermo(restart, dir, sim->thermo_columns());
    std::remove((dir + "/thermo.csv").c_str());
    std::remove((dir + "/summary.json").c_str());
    if (signals) signals->prepare(restart, dir);
  });
  if (root) announce_start(rep, restart, lock, run_id, dir, o.quiet);

  const long steps = scene.run.steps;
  const long every = scene.run.thermo_every;
  if (!o.quiet && root) print_run_header(rep, *sim, steps, dir);
  RunSummary sum = initial_summary(scene, rep, *sim);

  // Rank 0 writes the file; the other ranks keep the rows (last_row, rows) without a file.
  std::unique_ptr<ThermoLog> log_ptr;
  on_root(comm, [&] {
    log_ptr = std::make_unique<ThermoLog>(dir, sim->thermo_columns());
    log_ptr->keep_rows(earlier.rows);
  });
  if (!log_ptr) log_ptr = std::make_unique<ThermoLog>(dir, sim->thermo_columns(), false);
  ThermoLog& log = *log_ptr;
  clock_type::time_point t_loop = clock_type::now();
  long first_step = 0;
  bool started = false;  // the first thermo row is written
  std::unique_ptr<Progress> progress;
  std::vector<std::string> checkpoints;  // written by this run (the oldest may have been pruned)
  std::unique_ptr<RunOutputs> outputs_ptr;
  try {
    // Checkpoints, series and VTK frames: RunOutputs.
    outputs_ptr = std::make_unique<RunOutputs>(scene, *sim, restart.step, run_id);
    RunOutputs& outputs = *outputs_ptr;
    for (const auto& [name, holder] : extras) outputs.add_state(name, holder);
    if (root)
      for (const auto& n : outputs.notes()) std::cerr << "kdem: warning: " << n << "\n";
    // A restart at the run's last step (killed after its checkpoint) writes that step's frames.
    outputs.start(*sim, restart.step >= 0 && (restart.step >= steps || (!phases.empty() && phases.finished())));
    first_step = sim->current_step();
    sum.grains = sim->grain_count();  // a restart: the checkpoint's grains
    // The progress line shows the latest thermo row (rows are collective, the line is rank 0's).
    progress = std::make_unique<Progress>(first_step, steps, sum.grains, !o.quiet && root, 2.0, stderr,
                                          scene.output.progress_interval);
    progress->set_phases(scene.phases, sim->thermo_columns(), phases.records(), scene.variables);
    progress->set_columns(std::move(progress_columns));
    auto thermo_row = [&] {
      const ThermoValues row = sim->thermo_values();
      log.write(row);
      progress->row(row);
    };
    const ThermoValues first_row = sim->thermo_values();
    if (writes_first_row(earlier, phases, first_step, every, steps)) log.write(first_row);
    if (signals) signals->start(*sim, dir, restart.step >= 0);
    progress->row(first_row);
    started = true;
    sum.setup_seconds = comm.max(seconds_since(t_start));  // the slowest rank's set-up
    t_loop = clock_type::now();
    while (sim->current_step() < steps && (phases.empty() || phases.before_step())) {
      sim->step();
      const bool phase_ended = !phases.empty() && phases.after_step();
      const long s = sim->current_step();
      const bool last = s >= steps || (!phases.empty() && phases.finished());
      outputs.after_step(*sim, last);  // before the thermo row: a checkpoint step rebuilds first
      if (s % every == 0 || s == steps || phase_ended) thermo_row();
      if (signals) signals->after_step(*sim);
      progress->update(s, phases.records());
    }
    const std::vector<PhaseRecord> records = final_phase_records(phases, *sim, sum);
    progress->finish(sim->current_step(), records);
    outputs.finish(*sim);
    checkpoints = outputs.checkpoints();
    Kokkos::fence();
  } catch (const NumericalError& e) {
    // Keep the rows up to the failure and say what happened in the summary (docs/scenes.md).
    fill_summary(sum, *sim, log, t_loop, first_step, false);
    sum.status = "numerical_error";
    sum.error = e.what();
    log.finish();
    if (signals) signals->finish();
    if (outputs_ptr) outputs_ptr->finish_after_failure();  // series.h5 of the frames written
    if (root) write_summary(dir + "/summary.json", sum);
    throw;  // ~Progress erases a progress line on a terminal: the error starts a line
  } catch (const InputError& e) {
    if (!started && !earlier.continued) {
      log.abandon();  // the run never started (e.g. checkpoints asked of a build without HDF5)
      if (signals) signals->abandon();
      throw;
    }
    // An output could not be written (disk full, ...): keep every row written so far under the
    // final name, and say so in the summary when there is room for it.
    fill_summary(sum, *sim, log, t_loop, first_step, false);
    sum.status = "output_error";
    sum.error = e.what();
    if (root) {
      try {
        log.finish();
        if (signals) signals->finish();
        write_summary(dir + "/summary.json", sum);
      } catch (const std::exception&) {
      }
    }
    throw;
  }
  fill_summary(sum, *sim, log, t_loop, first_step, true);
  sum.end_reason = end_reason(scene.phases, sum.phases, steps);
  log.finish();
  if (signals) signals->finish();
  on_root(comm, [&] {
    sum.files = run_output_files(dir, checkpoints);  // summary.json is not there yet
    write_summary(dir + "/summary.json", sum);
    const std::string report = run_report(sum, dir, log.rows(), run_output_files(dir, checkpoints));
    std::fputs(report.c_str(), stdout);
    std::fflush(stdout);
  });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // `kdem voronoi ...` has its own options and Kokkos lifetime (drivers/voronoi_tool.cpp).
  if (argc >= 2 && std::string(argv[1]) == "voronoi") return kdem::voronoi_main(argc - 1, argv + 1);
  // MPI first (it may remove its own arguments); finalised when `mpi` goes out of scope, after
  // Kokkos. Every path below ends through mpi.agree(), so every rank exits with one status.
  MpiSession mpi(argc, argv);
  Options opts;
  try {
    opts = parse_args(argc, argv);
  } catch (const InputError& e) {
    // The same arguments on every rank: every rank fails the same way; rank 0 prints.
    const int rc = mpi.agree(InputError::exit_code, e.what());
    if (mpi.root()) std::fputs(usage_text, stderr);
    return rc;
  }
  if (opts.command == "help") {
    if (mpi.root()) {
      std::fputs(usage_text, stdout);
      std::fputs("\n", stdout);
      std::fputs(help_text, stdout);
    }
    return 0;
  }
  if (opts.command == "version") {
    if (mpi.root()) std::fputs(version_text().c_str(), stdout);
    return 0;
  }

  // The scene is read before Kokkos starts (reading needs no device), so that bad input fails
  // fast and the thread count can follow the scene's size.
  const auto t_start = clock_type::now();
  Scene scene;
  {
    int rc = 0;
    std::string msg;
    try {
      scene = read_scene(opts.scene, opts.sets);
    } catch (const InputError& e) {
      rc = InputError::exit_code;
      msg = e.what();
    }
    rc = mpi.agree(rc, msg);  // every rank reads the scene; all stop if any could not
    if (rc != 0) return rc;
  }

  // Kokkos gets only its own arguments (it would also answer --help) and the thread count of
  // choose_threads (drivers/thread_choice.hpp): --threads, else --kokkos-(num-)threads, else
  // OMP_NUM_THREADS (read by the OpenMP runtime), else the node's cores shared by its ranks, at
  // most one per 1000 grains of the rank. OMP_PROC_BIND unset means no binding for libgomp (it
  // reads the environment at load time); say so to Kokkos too, which otherwise warns every run.
  if (!std::getenv("OMP_PROC_BIND")) setenv("OMP_PROC_BIND", "false", 0);
  ThreadRequest treq;
  treq.cli_threads = opts.threads;
  treq.kokkos_args = opts.kokkos_args;
  treq.omp_num_threads = std::getenv("OMP_NUM_THREADS");
  treq.grains = static_cast<long>(scene.grains.size());
  treq.ranks = mpi.size();
  treq.node_ranks = mpi.node_size();
  treq.cores = static_cast<long>(std::thread::hardware_concurrency());
  treq.root = mpi.root();
  const ThreadChoice tchoice = choose_threads(treq);
  if (mpi.root() && !opts.quiet && !tchoice.line.empty()) std::fputs((tchoice.line + "\n").c_str(), stderr);
  std::vector<std::string> kargs_s = {argv[0]};
  kargs_s.insert(kargs_s.end(), tchoice.kokkos_args.begin(), tchoice.kokkos_args.end());
  std::vector<char*> kargv;
  for (auto& s : kargs_s) kargv.push_back(s.data());
  kargv.push_back(nullptr);
  int kargc = static_cast<int>(kargs_s.size());

  int rc = 0;
  std::string msg;
  // One Kokkos lifetime for the whole process; every View is gone before finalize.
  Kokkos::initialize(kargc, kargv.data());
  try {
    rc = opts.command == "run" ? cmd_run(opts, scene, t_start) : cmd_check(opts, scene);
  } catch (const InputError& e) {
    rc = InputError::exit_code;
    msg = e.what();
  } catch (const NumericalError& e) {
    rc = NumericalError::exit_code;
    msg = e.what();
  } catch (const std::exception& e) {
    rc = 1;
    msg = std::string("internal error: ") + e.what() + " (please report it)";
  }
  rc = mpi.agree(rc, msg);
  Kokkos::finalize();
  return rc;
}
