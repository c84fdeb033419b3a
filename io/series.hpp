#pragma once
// HDF5 time series of per-grain fields: DIR/series.h5 ([output] series_every, series_fields).
// Layout (docs/output.md, "Time series"):
//   /                      attributes format = "kdem-series", format_version, kdem_version, fields
//   /frames/<step>         one group per frame, named by the step zero-padded to 12 digits
//                          (so name order is step order); attributes step, time, grains
//   /frames/<step>/<field> one dataset per field: (grains, 3) vectors or (grains,) scalars,
//                          chunked, shuffled, deflate-compressed, Fletcher32-checksummed;
//                          aux fields as /frames/<step>/aux/<name> (grains, columns);
//                          cell_volume (io/cell_volume.hpp) also writes cell_volume_container
//                          (2, 3: lo, hi) and the frame attribute cell_volume_recomputed
// One group per frame (rather than extendible datasets) because the grain count may change
// between frames (grain removal, later insertion), and a frame is self-describing.
// Under MPI the rows are the ranks' owned grains, rank after rank: match grains by "tag".
// While the run goes on the file is DIR/series.h5.tmp (flushed after every frame);
// finish() renames it to DIR/series.h5.
#include <memory>
#include <string>
#include <vector>

#include "core/comm.hpp"

namespace kdem {

class Simulation;
class CellVolumes;

// Names accepted in [output] series_fields.
const std::vector<std::string>& series_field_names();
// The fields written when the scene names none.
const std::vector<std::string>& default_series_fields();

class SeriesWriter {
 public:
  // Creates DIR/series.h5.tmp. With resume_step >= 0 (a restart) an existing DIR/series.h5 (or
  // the DIR/series.h5.tmp of a killed run) is continued: its frames from resume_step on are
  // dropped (keep_frames_up_to; the restart writes the frame of its step again). Collective.
  // `cells`: the cell-volume computation to use for "cell_volume" (shared with the VTK grains,
  // io/run_outputs.cpp); null: the writer makes its own when the field is asked for.
  // run_id: the identity of the run (new_run_id): the root attribute run_id of a new series; a
  // series to be continued that holds another is set aside (PATH.tmp.other-run, a note).
  SeriesWriter(const std::string& dir, std::vector<std::string> fields, const Comm& comm, long resume_step = -1,
               std::shared_ptr<CellVolumes> cells = nullptr, const std::string& run_id = "");
  ~SeriesWriter();
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;

  // Write the frame of the simulation's current step (replaces a frame of the same step).
  void write(const Simulation& sim);
  // Close and rename to DIR/series.h5. Collective.
  void finish();
  long frames() const { return frames_; }
  // Warnings for the user (a damaged series set aside at a restart).
  const std::vector<std::string>& notes() const { return notes_; }

  // Drops the frames from `step` on from a series file (a restart), in a child process: false
  // (the file renamed to PATH.damaged, a note added) when it is not a usable series, or HDF5
  // fails or crashes on it.
  // run_id not empty: a file holding another run_id is set aside too (PATH.other-run).
  static bool keep_frames_up_to(const std::string& path, long step, std::vector<std::string>* notes,
                                const std::string& run_id = "");
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  std::vector<std::string> fields_;
  std::shared_ptr<CellVolumes> cells_;
  long frames_ = 0;
  std::vector<std::string> notes_;
};

}  // namespace kdem
