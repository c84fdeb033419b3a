#pragma once
// The frames folder of a time series (io/series.hpp): DIR/series.h5.frames/<step>.h5, one file
// per frame, each a complete kdem series of one frame (root attributes format = "kdem-series",
// format_version, kdem_version, run_id, fields; group /frames/<step>). A frame file is written
// as <step>.h5.tmp and renamed, and never modified after: a kill leaves every named frame file
// whole. These functions work on one rank (rank 0) with HDF5's serial driver.
#include <string>
#include <utility>
#include <vector>

#include "core/kdem_config.hpp"
#if KDEM_HAVE_HDF5
#include "io/hdf5_io.hpp"
#endif

namespace kdem {

// The name of a frame's group (and file, without ".h5"): the step zero-padded to 12 digits.
std::string series_frame_name(long step);
// The frame files of a frames folder as (step, path), in step order; names that are not
// "<12 digits>.h5" (a .tmp of a frame being written at a kill, ...) are not listed.
std::vector<std::pair<long, std::string>> series_frame_files(const std::string& frames_dir);

// Root attributes every kdem series file has (the series and each frame file). Which fields
// and run_id it holds.
struct SeriesHeader {
  std::string fields;  // comma-separated
  std::string run_id;  // "" = none
};

#if KDEM_HAVE_HDF5
// Writes the root attributes of a series file (format, format_version, kdem_version, run_id
// when not empty, fields). Collective when f is parallel.
void write_series_header(const h5::File& f, const SeriesHeader& header);

// Outcome of continuing a series at a restart.
enum class SeriesResume { kept, unusable, other_run };

// Keeps the frames before `step` of the frames folder `frames_dir` (deletes later frames and
// leftover .tmp files): kept; other_run when a frame holds a run_id other than `run_id` (not
// empty); unusable when a frame file cannot be read. Runs in the calling process: frame files
// are whole (written by rename), so HDF5 reads them safely.
SeriesResume trim_series_frames(const std::string& frames_dir, long step, const std::string& run_id);

// Splits the finished series `series` into a new frames folder `frames_dir` holding its frames
// before `step` (through frames_dir + ".tmp", renamed when complete). In a child process, so
// that a damaged file cannot crash the run: kept, unusable (not a kdem series, HDF5 failed or
// crashed), other_run (its run_id is not `run_id`, when that is not empty).
SeriesResume split_series(const std::string& series, const std::string& frames_dir, long step,
                          const std::string& run_id);

// Writes `series` (via series + ".tmp", renamed) holding every frame file of `frames_dir` in
// step order, with the root attributes of `header`, in a child process (HDF5 can crash after a
// failed write). InputError with the child's message when it cannot (disk full).
void assemble_series(const std::string& frames_dir, const std::string& series, const SeriesHeader& header);

// Removes a frames folder whose frames series.h5 holds: first renamed to FRAMES.done (one atomic
// step), then deleted, so that a kill during the deletion never leaves a partial folder under
// the name a restart continues from (a restart removes a leftover FRAMES.done).
void retire_frames(const std::string& frames_dir);
#endif

}  // namespace kdem
