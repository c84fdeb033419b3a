#pragma once
// The run loop's data outputs in one place ([output] checkpoint_every / checkpoint_keep,
// series_every / series_fields, vtk_every), so the driver needs three calls:
//
//   sim.setup()  or  restart_simulation(FILE, scene, sim)       (kdem run --restart FILE)
//   RunOutputs out(scene, sim, restart_step);  out.start(sim);
//   loop: sim.step(); out.after_step(sim); thermo row when due;
//   out.finish(sim);
//
// after_step() runs BEFORE the step's thermo row: a checkpoint step first rebuilds
// (Simulation::rebuild_now), and the row must see the same state that a restarted run sees
// right after restoring. Series and VTK frames are written at step 0 of a fresh run and every
// N steps; a restarted run continues DIR/series.h5 and the .pvd collections from its step
// (and writes the frames of that step again when due).
// The run's last step always gets a checkpoint (checkpoint_every > 0), a series frame and a VTK
// frame (when on), also off their intervals (after_step's `last`). A run continued from that
// checkpoint drops a series or VTK frame of its restart step that is not on its interval (the
// frames before it are kept), so its folder ends as that of one uninterrupted longer run.
// When series_fields names "cell_volume", the VTK grains carry it too (one tessellation per
// step shared by both; io/cell_volume.hpp), so it costs nothing when it is not asked for.
#include <memory>
#include <string>
#include <vector>

#include "io/checkpoint.hpp"
#include "io/scene.hpp"

namespace kdem {

class SeriesWriter;
class VtkWriter;
class CellVolumes;
class ContactFrame;

// `file`: a checkpoint, or a directory (its newest complete checkpoint-<step>.h5).
// Reads it into `sim` (built from `scene`, not set up); InputError when unusable.
CheckpointInfo restart_simulation(const std::string& file, const Scene& scene, Simulation& sim,
                                  const StateHolders& extras = {});

// How a run starts: from a checkpoint (step >= 0, info: the checkpoint read) or set up anew.
struct RunStart {
  long step = -1;
  CheckpointInfo info;
};
// `restart` empty: sim.setup(); else restart_simulation(restart, ...). Validates everything
// before the run touches an output. Collective.
RunStart start_simulation(const std::string& restart, const Scene& scene, Simulation& sim,
                          const StateHolders& extras = {});

// The thermo rows a restart keeps: a restart from a checkpoint of the output folder itself
// continues that folder's thermo.csv (or the thermo.csv.tmp of a killed run), keeping its rows
// before the restart step (ThermoLog::earlier_rows); has_step: it holds the restart step's row.
struct ContinuedThermo {
  bool continued = false;
  bool has_step = false;
  std::vector<std::string> rows;
};
// A new run's identity, stored in its checkpoints and series (attribute run_id) and kept by
// its restarts: "<scene>-<start>-<pid>", scene = 16 hex digits of a hash of the scene text and
// the --set overrides, start = the UTC start time (YYYYMMDDThhmmssZ, seconds since the epoch
// `start`), pid = the process id of rank 0.
std::string new_run_id(const std::string& scene_text, const std::vector<std::string>& overrides, std::int64_t start,
                       std::int64_t pid);
// The run identity of a run that starts as `start` says: the checkpoint's (a restart; a new one
// when the checkpoint holds none) or a new one, the same on every rank. Collective.
std::string run_identity(const RunStart& start, const Scene& scene, const std::vector<std::string>& overrides,
                         const Comm& comm);

// `file`: thermo.csv, or another file written as it is (signals.csv).
ContinuedThermo continued_thermo(const RunStart& start, const std::string& dir, const std::vector<std::string>& columns,
                                 const std::string& file = "thermo.csv");

class RunOutputs {
 public:
  // run_id: stored in the checkpoints and the series (run_identity); "" = none.
  RunOutputs(const Scene& scene, Simulation& sim, long restart_step = -1, const std::string& run_id = "");
  ~RunOutputs();
  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;

  // State outside the stages that checkpoints must hold (the phase runner): /extras/<name>.
  void add_state(const std::string& name, Checkpointable* holder) { extras_.emplace_back(name, holder); }
  // Frames of the first step (a restart: when due, or when it is the run's last step).
  void start(Simulation& sim, bool last = false);
  // Checkpoint, series and VTK frames when due; last = the run's last step (run.steps reached,
  // or the last phase ended): then each output that is on is written at this step too.
  void after_step(Simulation& sim, bool last = false);
  void finish(Simulation& sim);  // assemble the series (series.h5). Collective
  // After a numerical failure (perhaps one rank's): the series of the frames written so far,
  // assembled by rank 0 with no collective (io/series.hpp finish_after_failure).
  void finish_after_failure();

  const std::vector<std::string>& checkpoints() const { return checkpoints_; }
  // Warnings for the user (a damaged series of the run being continued, set aside).
  std::vector<std::string> notes() const;
  // The VTK writer ([output] vtk_every > 0; else nullptr): more layers with add_layer().
  VtkWriter* vtk() { return vtk_.get(); }

 private:
  // The series and VTK frames of this step that are due (the contact data's ghosts first).
  void write_frames(Simulation& sim, bool series, bool vtk);
  const Scene& scene_;
  OutputSettings out_;
  long restart_step_;
  CheckpointSchedule schedule_;
  StateHolders extras_;
  std::unique_ptr<SeriesWriter> series_;
  std::unique_ptr<VtkWriter> vtk_;
  std::shared_ptr<CellVolumes> cells_;  // series field "cell_volume": also VTK grain point data
  // Series fields "contacts" (also the VTK layer "contacts") and "stress" (also VTK grain point
  // data); null when the scene asks for neither.
  std::shared_ptr<ContactFrame> contacts_;
  std::vector<std::string> checkpoints_;
};

}  // namespace kdem
