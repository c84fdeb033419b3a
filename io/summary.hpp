#pragma once
// DIR/summary.json: what ran, on what, how fast, and the final thermo figures.
// Written to summary.json.tmp and renamed (see io/output_file.hpp).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/stage.hpp"

namespace kdem {

// One [[phase]] of a multi-phase run, as it happened.
struct PhaseSummary {
  std::string name;
  long start_step = 0, end_step = 0;
  double start_time = 0, end_time = 0;
  std::string ended_by;  // "steps", "until", or "run.steps" (the run's cap came first)
  int grains_removed = 0;
};

// One file the run wrote (path relative to the output directory) and its size in bytes.
struct OutputFileEntry {
  std::string path;
  std::int64_t bytes = 0;
  std::string note;  // e.g. "54 files" for the vtk/ folder
};

struct RunSummary {
  std::string status = "completed";  // "completed" | "numerical_error"
  std::string error;                 // the NumericalError message when status says so
  std::string scene;                 // scene file path
  std::string kdem_version;
  std::string git_hash;
  std::string backend;  // Kokkos::DefaultExecutionSpace::name()
  int threads = 1;      // ExecSpace().concurrency()
  int ranks = 1;
  std::array<int, 3> grid{1, 1, 1};    // rank grid of the domain decomposition
  std::int64_t grains = 0;             // at the run's first step (a restart: the checkpoint's)
  std::int64_t grains_final = -1;      // at the end (-1: unknown, e.g. a failure under MPI)
  std::string end_reason;              // io/run_report.hpp end_reason()
  std::vector<OutputFileEntry> files;  // every file written except summary.json itself
  long steps = 0;                      // steps actually taken
  long steps_requested = 0;
  double dt = 0;
  double critical_dt = 0;
  std::string critical_dt_basis;
  double setup_seconds = 0;  // build + Simulation::setup()
  double wall_seconds = 0;   // the stepping loop (thermo output included)
  double particle_steps_per_second = 0;
  std::int64_t peak_memory_bytes = 0;        // getrusage ru_maxrss (whole process, host)
  std::int64_t simulation_memory_bytes = 0;  // Simulation::memory_bytes() at the end
  long rebuilds = 0;
  std::vector<std::string> stages;
  std::vector<PhaseSummary> phases;  // empty when the scene has no [[phase]]
  ThermoValues final_thermo;         // the last thermo row
};

// Peak resident set size of this process in bytes (getrusage), 0 if unknown.
std::int64_t peak_rss_bytes();

std::string summary_json(const RunSummary& s);
void write_summary(const std::string& path, const RunSummary& s);

}  // namespace kdem
