#include "io/series_frames.hpp"

#include <sys/wait.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#include <unistd.h>
#include <csignal>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/kdem_config.hpp"

namespace kdem {

namespace fs = std::filesystem;

std::string series_frame_name(long step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%012ld", step);
  return buf;
}

namespace {
// step of "<12 digits>.h5", -1 otherwise.
long frame_file_step(const std::string& name) {
  if (name.size() != 15 || name.compare(12, 3, ".h5") != 0) return -1;
  const std::string digits = name.substr(0, 12);
  if (digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(digits);
}
}  // namespace

std::vector<std::pair<long, std::string>> series_frame_files(const std::string& frames_dir) {
  std::vector<std::pair<long, std::string>> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(frames_dir, ec)) {
    const long s = frame_file_step(e.path().filename().string());
    if (s >= 0 && e.is_regular_file(ec)) out.emplace_back(s, e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

#if KDEM_HAVE_HDF5

void write_series_header(const h5::File& f, const SeriesHeader& header) {
  h5::write_attribute(f, f.id(), "format", std::string("kdem-series"));
  h5::write_attribute(f, f.id(), "format_version", static_cast<std::int64_t>(1));
  h5::write_attribute(f, f.id(), "kdem_version", std::string(KDEM_VERSION));
  if (!header.run_id.empty()) h5::write_attribute(f, f.id(), "run_id", header.run_id);
  h5::write_attribute(f, f.id(), "fields", header.fields);
}

namespace {

bool is_series(const h5::File& f) {
  return h5::has_attribute(f.id(), "format") && h5::read_attribute_string(f, f.id(), "format") == "kdem-series" &&
         h5::exists(f.id(), "frames");
}

bool other_run(const h5::File& f, const std::string& run_id) {
  return !run_id.empty() && h5::has_attribute(f.id(), "run_id") &&
         h5::read_attribute_string(f, f.id(), "run_id") != run_id;
}

// The frame names of a series' /frames group, every one a 12-digit step.
std::vector<std::string> frame_names(const h5::File& f, const std::string& path) {
  h5::Id frames = h5::open_group(f, f.id(), "frames");
  std::vector<std::string> names = h5::list(f, frames);
  for (const auto& n : names)
    if (n.size() != 12 || n.find_first_not_of("0123456789") != std::string::npos)
      throw InputError(path + ": frame '" + n + "' is not a step");
  return names;
}

// The split itself (in the child process): 0 kept, 2 unusable, 3 other run.
int split_here(const std::string& series, const std::string& frames_dir, long step, const std::string& run_id) {
  h5::File in = h5::File::open_read(series);
  if (!is_series(in)) return 2;
  if (other_run(in, run_id)) return 3;
  SeriesHeader header;
  header.fields = h5::read_attribute_string(in, in.id(), "fields");
  if (h5::has_attribute(in.id(), "run_id")) header.run_id = h5::read_attribute_string(in, in.id(), "run_id");
  const std::string tmp = frames_dir + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) return 2;
  h5::Id frames = h5::open_group(in, in.id(), "frames");
  for (const auto& name : frame_names(in, series)) {
    if (std::stol(name) >= step) continue;
    h5::File out = h5::File::create(tmp + "/" + name + ".h5", Comm::self());
    write_series_header(out, header);
    h5::Id dst = h5::create_group(out, out.id(), "frames");
    h5::copy(in, frames, name, out, dst, name);
    dst.reset();
    out.close();
  }
  frames.reset();
  fs::rename(tmp, frames_dir, ec);
  return ec ? 2 : 0;
}

// Runs fn in a child process (HDF5 can crash on a damaged file, and after a failed write on a
// full disk, e.g. inside H5Ocopy): its return value, or 2 with the message of its InputError
// (or of its crash) in *message. Without a child process (fork fails) fn runs here.
template <class F>
int in_child(F&& fn, std::string* message) {
  std::fflush(nullptr);
  int fds[2] = {-1, -1};
  const bool piped = pipe(fds) == 0;
  const pid_t parent = getpid();
  const pid_t pid = piped ? fork() : -1;
  if (pid == 0) {
    // The child holds the output folder's lock with the parent (a shared open file): it must
    // not outlive a killed parent, or a restart right after the kill would find the folder in
    // use.
#ifdef __linux__
    prctl(PR_SET_PDEATHSIG, SIGKILL);
#endif
    if (getppid() != parent) _exit(2);
    close(fds[0]);
    int rc = 2;
    try {
      rc = fn();
    } catch (const std::exception& e) {
      const std::string m = e.what();
      [[maybe_unused]] const ssize_t written = write(fds[1], m.data(), m.size());
      rc = 2;
    }
    _exit(rc);  // no atexit handlers: the parent's HDF5 and MPI state are not the child's
  }
  if (pid < 0) {
    if (piped) {
      close(fds[0]);
      close(fds[1]);
    }
    try {
      return fn();
    } catch (const std::exception& e) {
      if (message) *message = e.what();
      return 2;
    }
  }
  close(fds[1]);
  std::string text;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0, rc = 2;
  if (waitpid(pid, &status, 0) == pid && WIFEXITED(status))
    rc = WEXITSTATUS(status);
  else if (text.empty())
    text = "HDF5 crashed (signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0) + ")";
  if (message) *message = text;
  return rc;
}

}  // namespace

SeriesResume trim_series_frames(const std::string& frames_dir, long step, const std::string& run_id) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(frames_dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 4 && n.compare(n.size() - 4, 4, ".tmp") == 0) fs::remove(e.path(), ec);  // a frame cut by a kill
  }
  try {
    for (const auto& [s, path] : series_frame_files(frames_dir)) {
      if (s >= step) {
        fs::remove(path, ec);
        continue;
      }
      h5::File f = h5::File::open_read(path);
      if (!is_series(f) || frame_names(f, path) != std::vector<std::string>{series_frame_name(s)})
        return SeriesResume::unusable;
      if (other_run(f, run_id)) return SeriesResume::other_run;
    }
  } catch (const InputError&) {
    return SeriesResume::unusable;
  }
  return SeriesResume::kept;
}

SeriesResume split_series(const std::string& series, const std::string& frames_dir, long step,
                          const std::string& run_id) {
  // A series.h5 has its final name only when whole, but it may have been damaged since (or be
  // no kdem file at all): split in a child process.
  const int rc = in_child([&] { return split_here(series, frames_dir, step, run_id); }, nullptr);
  if (rc != 0) {
    std::error_code ec;
    fs::remove_all(frames_dir + ".tmp", ec);
  }
  return rc == 0 ? SeriesResume::kept : rc == 3 ? SeriesResume::other_run : SeriesResume::unusable;
}

void retire_frames(const std::string& frames_dir) {
  std::error_code ec;
  const std::string done = frames_dir + ".done";
  fs::remove_all(done, ec);
  fs::rename(frames_dir, done, ec);
  std::error_code ec2;
  fs::remove_all(ec ? frames_dir : done, ec2);  // (rename failed: delete in place, as before)
}

void assemble_series(const std::string& frames_dir, const std::string& series, const SeriesHeader& header) {
  const std::string tmp = series + ".tmp";
  auto assemble = [&] {
    h5::File out = h5::File::create(tmp, Comm::self());
    write_series_header(out, header);
    h5::Id dst = h5::create_group(out, out.id(), "frames");
    for (const auto& [step, path] : series_frame_files(frames_dir)) {
      h5::File in = h5::File::open_read(path);
      const std::string name = series_frame_name(step);
      h5::Id frames = h5::open_group(in, in.id(), "frames");
      // The frame's datasets are copied as stored (compressed chunks are not decoded).
      h5::copy(in, frames, name, out, dst, name);
    }
    dst.reset();
    out.close();
    return 0;
  };
  // In a child process: HDF5 can crash inside H5Ocopy when a write fails (a full disk).
  std::string message;
  if (in_child(assemble, &message) != 0) {
    std::remove(tmp.c_str());
    throw InputError(message.empty() ? tmp + ": cannot write the series" : message);
  }
  if (std::rename(tmp.c_str(), series.c_str()) != 0) throw InputError("cannot rename " + tmp + " to " + series);
}

#endif

}  // namespace kdem
