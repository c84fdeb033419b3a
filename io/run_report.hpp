#pragma once
// What a finished run says on stdout (rank 0): why it ended, the grains at the end, steps,
// wall time and throughput, and every file it wrote with its size (docs/scenes.md "The kdem
// command"), e.g.
//
//   kdem: ended: phase 3/3 "stress" ended by until (mean_wall_stress >= 1.0e6)
//   kdem: 892 grains at the end (1200 at the start, 308 removed); 53750 steps in 12.3 s, 3.91e+06 grain-steps/s
//   kdem: wrote scenes/out/default/
//     thermo.csv              269 rows, 57.1 KiB
//     summary.json            2.3 KiB
//     vtk/                    54 files, 3.1 MiB
#include <cstdint>
#include <string>
#include <vector>

#include "io/scene.hpp"
#include "io/summary.hpp"

namespace kdem {

// The files of a run in `dir` that exist now: thermo.csv, summary.json, bond_events.csv (or the
// .tmp it is renamed from when the run's bond state is released), series.h5, the checkpoints
// named in `checkpoints` that are still kept, and the vtk/ folder as one entry (its file count
// in `note`). Paths are relative to dir.
std::vector<OutputFileEntry> run_output_files(const std::string& dir, const std::vector<std::string>& checkpoints);

// Why the run ended: "run.steps reached (N steps)", "phase K/N \"name\" ended by until (text)"
// (the last phase that ran), or "run.steps (N) reached in phase K/N \"name\"".
std::string end_reason(const std::vector<PhaseSpec>& specs, const std::vector<PhaseSummary>& phases, long steps_cap);

// Grain-steps taken from first_step to last_step with grains_first grains at first_step, less
// the grains each phase removed from its start on (phases that started before first_step,
// i.e. before a restart, are already in grains_first).
double grain_steps(long first_step, long last_step, std::int64_t grains_first, const std::vector<PhaseSummary>& phases);

// The text printed at the end (the lines above), from the summary and the files.
std::string run_report(const RunSummary& s, const std::string& dir, long thermo_rows,
                       const std::vector<OutputFileEntry>& files);

}  // namespace kdem
