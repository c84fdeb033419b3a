#pragma once
// Output files are written under a temporary name and renamed when complete (SCENES.md), so
// a file with the final name is always whole. A crash leaves at most a "NAME.tmp".
#include <string>

namespace kdem {

// The temporary name used while `path` is being written.
std::string temporary_name(const std::string& path);

// Write `content` to temporary_name(path), flush, then rename onto `path`.
// Throws InputError (the output location is user input) when the file cannot be written.
void write_file_atomic(const std::string& path, const std::string& content);

// Rename temporary_name(path) onto path. Throws InputError on failure.
void commit_temporary(const std::string& path);

// Why a write failed, for messages: "no space left on the device (strerror)" for ENOSPC,
// EDQUOT and EFBIG (file size limit), else strerror(err).
std::string write_error_text(int err);

// Create the output directory (and parents). Throws InputError naming it on failure.
void make_output_dir(const std::string& dir);

// An exclusive lock on an output folder, held for the lifetime of the object: flock() on
// DIR/.kdem.lock, which then holds "pid <pid> on <host>" and, once record() is called, a
// second line "run <run id>". The kernel releases it when the process ends, however it ends
// (a killed run leaves no stale lock). The file itself stays, so the next run can tell which
// run wrote into the folder last (previous_run).
// Throws InputError naming the folder and the holder when another process holds the lock.
class OutputLock {
 public:
  OutputLock() = default;
  explicit OutputLock(const std::string& dir);
  ~OutputLock();
  OutputLock(OutputLock&& o) noexcept
      : fd_(o.fd_), note_(std::move(o.note_)), previous_run_(std::move(o.previous_run_)) {
    o.fd_ = -1;
  }
  OutputLock& operator=(OutputLock&& o) noexcept;
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  // The run id the previous holder recorded ("" when none).
  const std::string& previous_run() const { return previous_run_; }
  // Record this run's id in the lock file (best effort).
  void record(const std::string& run_id);

 private:
  int fd_ = -1;
  std::string note_;
  std::string previous_run_;
};

}  // namespace kdem
