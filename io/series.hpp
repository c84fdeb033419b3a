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
//                          (2, 3: lo, hi) and the frame attribute cell_volume_recomputed;
//                          stress (grains, 9): the per-grain Love-Weber stress
//                          (contact/contact_output.hpp)
//   /frames/<step>/contacts  with the field "contacts": one row per grain-grain contact (each
//                          once over all ranks, written by the rank of its row with the smaller
//                          tag; io/contact_frame.hpp): tag_i < tag_j, point, normal, force,
//                          normal_force, tangential_force, branch, overlap, sliding, bonded;
//                          attribute count
// One group per frame (rather than extendible datasets) because the grain count may change
// between frames (grain removal, later insertion), and a frame is self-describing.
// Under MPI the rows are the ranks' owned grains, rank after rank: match grains by "tag".
//
// Kill safety: while the run goes on, every frame is a file of its own,
// DIR/series.h5.frames/<step>.h5 (a series of that one frame, the same layout), written as
// <step>.h5.tmp and renamed when complete; no file is ever modified once it has its name, so a
// kill (SIGKILL at any instant) damages nothing but the frame being written, which is a .tmp.
// finish() assembles DIR/series.h5 from the frame files (via series.h5.tmp, renamed), then
// removes the frames folder. A restart continues the frames folder of a killed run, or splits
// the DIR/series.h5 of a finished one into a new frames folder.
#include <memory>
#include <string>
#include <vector>

#include "core/comm.hpp"

namespace kdem {

class Simulation;
class CellVolumes;
class ContactFrame;

// Names accepted in [output] series_fields.
const std::vector<std::string>& series_field_names();
// The fields written when the scene names none.
const std::vector<std::string>& default_series_fields();

class SeriesWriter {
 public:
  // Starts the frames folder DIR/series.h5.frames (a fresh run: anew, removing what a killed
  // earlier run left there). With resume_step >= 0 (a restart) the series of the run being
  // continued is kept up to resume_step: its frames folder (a killed run), else the frames of
  // DIR/series.h5 (a finished run, split into a frames folder in a child process); frames from
  // resume_step on are dropped (the restart writes the frame of its step again). Collective.
  // `cells`: the cell-volume computation to use for "cell_volume" (shared with the VTK grains,
  // io/run_outputs.cpp); null: the writer makes its own when the field is asked for.
  // run_id: the identity of the run (new_run_id): the root attribute run_id of a new series; a
  // series to be continued that holds another is set aside (PATH.other-run, a note).
  // `contacts`: the contact data for "contacts" and "stress" (shared with the VTK output); null:
  // the writer makes its own when a field asks.
  SeriesWriter(const std::string& dir, std::vector<std::string> fields, const Comm& comm, long resume_step = -1,
               std::shared_ptr<CellVolumes> cells = nullptr, const std::string& run_id = "",
               std::shared_ptr<ContactFrame> contacts = nullptr);
  ~SeriesWriter();
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;

  // Write the frame of the simulation's current step (replaces a frame of the same step).
  // Collective.
  void write(const Simulation& sim);
  // Assemble DIR/series.h5 from the frames (rank 0; the others wait) and remove the frames
  // folder. Collective; InputError (on every rank) when rank 0 could not.
  void finish();
  // After a failure that may be one rank's alone (a numerical error): rank 0 assembles
  // DIR/series.h5 from the frames written so far, with no collective; false (the frames folder
  // stays) when it could not.
  bool finish_after_failure();
  long frames() const { return frames_; }
  // Warnings for the user (a damaged series set aside at a restart).
  const std::vector<std::string>& notes() const { return notes_; }

  const std::string& path() const { return path_; }

 private:
  bool finished_ = false;
  std::string path_;        // DIR/series.h5
  std::string frames_dir_;  // DIR/series.h5.frames
  std::string run_id_;
  Comm comm_;
  std::vector<std::string> fields_;
  std::shared_ptr<CellVolumes> cells_;
  std::shared_ptr<ContactFrame> contacts_;
  long frames_ = 0;
  std::vector<std::string> notes_;
};

}  // namespace kdem
