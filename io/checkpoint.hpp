#pragma once
// HDF5 checkpoints that restart bit for bit (layout: docs/output.md, "Checkpoints").
//
// Writing (collective over the simulation's ranks): at a checkpoint step the run first calls
// Simulation::rebuild_now() (periodic wrap, migration, ghosts, list, history remap; no force
// recomputation), then write_checkpoint() stores every owned grain field (in local order, rank
// after rank), every stage's pair-state entries (keys + values), every stage's own state
// (Stage::save_state), the extra state holders (phase runner), step, time, dt, gravity, the
// scene text and the kdem version. The file is written as PATH.tmp and renamed to PATH only
// when complete, so a file with the final name is always whole.
//
// Restart: build the Simulation from the scene as usual (build_simulation), then
// read_checkpoint() replaces the grains and states and calls Simulation::setup(false): the
// saved forces and histories are used, nothing is recomputed, and the next step() continues
// exactly as the uninterrupted run did (same rank count and backend: bit for bit; the
// uninterrupted run must also have checkpointed at that step, because the checkpoint's
// rebuild is part of the sequence of operations). Any rank count can restart any checkpoint:
// every rank reads the whole grain set and keeps its sub-domain's grains (Domain::keep_owned)
// and the pair entries that touch them (fine for moderate grain counts; docs/output.md).
//
// Integrity: the root attribute content_digest (io/hdf5_digest.hpp) covers every dataset and
// attribute written; read_checkpoint reads the whole file back and compares before it returns.
// A truncated, corrupted or mismatched checkpoint (not HDF5, checksum failure, wrong format
// or kdem version, missing dataset, inconsistent grain counts, stages or aux columns the
// scene does not build, another box) is a kdem::InputError naming the file and the problem.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/simulation.hpp"
#include "core/state_io.hpp"
#include "io/scene.hpp"

namespace kdem {

constexpr int checkpoint_format_version = 2;

// Named state outside the stages (e.g. the phase runner), stored under `/extras/NAME`.
using StateHolders = std::vector<std::pair<std::string, Checkpointable*>>;

struct CheckpointInfo {
  std::string path;
  std::string kdem_version;
  int format_version = 0;
  long step = 0;
  double time = 0;
  double dt = 0;
  std::int64_t grains = 0;
  int ranks = 0;       // rank count of the run that wrote it
  std::string run_id;  // identity of the run that wrote it ("" when written without one)
  std::string scene_text;
  std::vector<std::string> stages;
  std::vector<std::string> notes;  // warnings for the user (e.g. the scene text changed)
};

// True when this build can write and read checkpoints (HDF5 compiled in).
bool checkpoints_available();

// What a checkpoint step does before writing (collective): Simulation::rebuild_now(), and the
// bond breakages recorded since the last thermo row are published (the checkpoint stores the
// bond counts; an unpublished event would be lost to the restarted run).
void prepare_checkpoint(Simulation& sim);

// Write the simulation's state to `path` (via path.tmp). Collective. Call after
// prepare_checkpoint() (at least rebuild_now()).
// run_id: the identity of the run (new_run_id), stored as the attribute run_id when not empty.
void write_checkpoint(const std::string& path, const Simulation& sim, const Scene& scene,
                      const StateHolders& extras = {}, const std::string& run_id = "");

// Restore a checkpoint into `sim`, freshly built from `scene` and not yet set up. Collective.
// Order: the extras' load_state (phase runner: may re-add phase stages), checks against the
// scene, grains and pair states, setup(false), aux columns, then every stage's load_state.
// On return sim is set up at the checkpoint's step and time.
CheckpointInfo read_checkpoint(const std::string& path, Simulation& sim, const Scene& scene,
                               const StateHolders& extras = {});

// Header of a checkpoint (format, version, step, counts, scene text), validated; no Simulation.
CheckpointInfo inspect_checkpoint(const std::string& path);

// Every dataset of an HDF5 file as (path, raw bytes in the file's element type), sorted by path:
// tests compare checkpoints byte for byte with it (attributes are not included).
std::vector<std::pair<std::string, std::vector<unsigned char>>> hdf5_dataset_bytes(const std::string& path);

// `DIR/checkpoint-STEP.h5`
std::string checkpoint_path(const std::string& dir, long step);
// The complete checkpoint with the highest step in dir ("" when none); *.tmp never counts.
std::string latest_checkpoint(const std::string& dir);
// Keep the `keep` newest checkpoints of dir with step <= up_to_step; delete older ones and any
// leftover checkpoint-*.h5.tmp. Files with a later step (from a run being redone) are left alone.
void prune_checkpoints(const std::string& dir, int keep, long up_to_step);

// The checkpoint schedule of a run ([output] checkpoint_every, checkpoint_keep).
class CheckpointSchedule {
 public:
  CheckpointSchedule(std::string dir, long every, int keep) : dir_(std::move(dir)), every_(every), keep_(keep) {}
  bool due(long step) const { return every_ > 0 && step > 0 && step % every_ == 0; }
  // prepare_checkpoint + write + prune (rank 0 deletes; collective). Returns the file written.
  std::string write(Simulation& sim, const Scene& scene, const StateHolders& extras = {});
  void set_run_id(std::string id) { run_id_ = std::move(id); }

 private:
  std::string dir_;
  long every_;
  int keep_;
  std::string run_id_;
};

}  // namespace kdem
