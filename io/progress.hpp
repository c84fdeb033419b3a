#pragma once
// What a user watches while kdem runs (stderr, rank 0 only; docs/scenes.md "The kdem command"):
//
// - phase lines, printed when a [[phase]] starts and ends, each on a line of its own:
//     kdem: phase 2/3 flatten: starts at step 26000 (t = 1.52 s), at most 2000 steps, 230 grains removed
//     kdem: phase flatten: steps 26000 to 28000 (ended by steps, 230 grains removed) in 0:02
// - a progress line, silent for the first `delay` seconds (short runs print nothing), then
//   rewritten in place at most once a second on a terminal, one line every `log_interval`
//   seconds otherwise (log files, CI). Per phase: its own steps and an ETA where its end is a
//   step count, else its `until` condition's current values; then the run's step, elapsed time
//   and throughput, then the physics columns of the latest thermo row (io/progress_columns.hpp):
//     kdem: phase 3/3 stress: 1200/5000 steps (24.0%), ETA 0:42 | step 31200, elapsed 1:03, 2.1e+05 grain-steps/s | ...
//     kdem: phase 1/3 rain: 12000 steps (<= 30000), until time 1.2 / 1.5, kinetic_energy 5.3 / 2 | step 12000, ...
//     kdem: step 1200/5000 (24.0%), ETA 0:42 | elapsed 1:03, 2.1e+05 grain-steps/s | ...   (no phases)
//
// On a terminal a phase line first erases the progress line, so the two never share a line;
// every line is built as one string and written with one call. The progress line is cut to
// the terminal's width (a wrapped line could not be rewritten in place).
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "boundary/phase.hpp"
#include "core/stage.hpp"
#include "io/progress_columns.hpp"
#include "io/until_display.hpp"

namespace kdem {

class Progress {
 public:
  // first_step: the run's first step (a restart's checkpoint step); last_step: run.steps (the
  // cap); grains: grains at first_step (all ranks). enabled = false: prints nothing at all.
  Progress(long first_step, long last_step, long grains, bool enabled, double delay_seconds = 2.0,
           std::FILE* stream = stderr, double log_interval = 10.0);
  ~Progress() { abandon(); }  // a run that fails: its error message starts a line of its own
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Multi-phase runs: the scene's phases, the thermo columns (variables of `until`), and the
  // records that already exist (a restart's earlier phases: not announced again); the scene's
  // [variables] are constants of `until`.
  void set_phases(const std::vector<PhaseSpec>& phases, const std::vector<std::string>& thermo_columns,
                  const std::vector<PhaseRecord>& records_so_far, const SceneVariables& scene_vars = {});
  void set_columns(ProgressColumns columns) { columns_ = std::move(columns); }
  // The latest thermo row (every rank computes it at the same steps): physics and until values.
  void row(const ThermoValues& row);

  // After each step: phase lines for the records that started or ended since the last call,
  // then the progress line when due. Cheap: reads the clock, compares two counts.
  void update(long step, const std::vector<PhaseRecord>& records = {});
  // After the loop: the phase lines still due (a record without a reason ended by run.steps at
  // its end_step), and the progress line is erased on a terminal (the summary follows).
  void finish(long step, const std::vector<PhaseRecord>& records = {});
  // Erase the progress line on a terminal (finish() and the destructor do).
  void abandon();

  bool terminal() const { return tty_; }

  // The progress line's text (tests). `phase` < 0: no phases.
  struct LineInput {
    long step = 0, first = 0, last = 0;  // the run's step, first step and cap
    long grains = 0;
    double elapsed = 0;  // seconds since the run's first step
    int phase = -1, phase_count = 0;
    std::string phase_name;
    long phase_done = 0;       // steps taken in the phase (since it was watched)
    long phase_steps = 0;      // its step budget from its start (capped by run.steps)
    long phase_taken = 0;      // steps since its start
    double phase_elapsed = 0;  // seconds over phase_done
    bool phase_until = false;
    std::string until_text;  // its until values (or text)
    std::string physics;
  };
  static std::string line(const LineInput& in);
  static std::string format_duration(double seconds);  // "1:02:03", "4:05", "0:07"

 private:
  using clock = std::chrono::steady_clock;
  double seconds_since(clock::time_point t) const;
  void out(const std::string& text, bool progress_line);
  void print_progress(long step);
  // Phase lines for the records not announced yet; final_records: a record without a reason
  // ended by run.steps (after the loop).
  void announce(long step, const std::vector<PhaseRecord>& records, bool final_records);
  void phase_started(std::size_t k, const PhaseRecord& r, long step);
  void phase_ended(std::size_t k, const PhaseRecord& r);
  std::string until_values(std::size_t k) const;

  long first_, last_, grains_;
  bool enabled_;
  bool tty_ = false;
  int width_ = 0;  // terminal columns (0: unknown)
  bool printed_ = false;
  double delay_, log_interval_;
  std::FILE* stream_;
  clock::time_point start_, last_print_;
  std::size_t shown_len_ = 0;  // length of the progress line on screen (terminal), 0: none
  ProgressColumns columns_;
  std::vector<PhaseSpec> phases_;
  std::vector<UntilDisplay> until_;
  ThermoValues last_row_;
  std::size_t started_ = 0, ended_ = 0;  // records announced
  long phase_start_step_ = 0;            // the current phase's start (its record)
  double phase_start_time_ = 0;
  long watch_step_ = 0;  // ... and the step and wall clock it was first seen at
  clock::time_point watch_time_;
  clock::time_point phase_clock_;  // wall clock at its start line
  bool phase_seen_start_ = false;  // its start line was printed (else: running at a restart)
};

}  // namespace kdem
