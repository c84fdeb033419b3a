#include "io/output_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace kdem {

std::string temporary_name(const std::string& path) { return path + ".tmp"; }

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = temporary_name(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write " + tmp + ": " + std::strerror(errno));
    out << content;
    out.flush();
    if (!out) {
      const int err = errno;
      out.close();
      std::remove(tmp.c_str());  // no empty or partial NAME.tmp is left behind
      throw InputError("cannot write " + tmp + ": " + write_error_text(err));
    }
  }
  commit_temporary(path);
}

void commit_temporary(const std::string& path) {
  const std::string tmp = temporary_name(path);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw InputError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
}

std::string write_error_text(int err) {
  if (err == ENOSPC || err == EDQUOT || err == EFBIG)
    return std::string("no space left for the output (") + std::strerror(err) + ")";
  return err ? std::strerror(err) : "write failed";
}

void make_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError("cannot create output directory " + dir + ": " + ec.message());
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError("output path " + dir + " exists and is not a directory");
}

OutputLock::OutputLock(const std::string& dir) {
  const std::string path = dir + "/.kdem.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError("cannot create " + path + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[256] = {0};
    const ssize_t got = ::pread(fd_, buf, sizeof buf - 1, 0);
    std::string holder = got > 0 ? std::string(buf, static_cast<std::size_t>(got)) : std::string();
    holder = holder.substr(0, holder.find('\n'));
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      throw InputError("output directory " + dir + " is in use by another kdem run" +
                       (holder.empty() ? std::string() : " (" + holder + ")") +
                       "; wait for it to end or choose another --out");
    throw InputError("cannot lock " + path + ": " + std::strerror(err));
  }
  {
    char buf[512] = {0};
    const ssize_t got = ::pread(fd_, buf, sizeof buf - 1, 0);
    const std::string before = got > 0 ? std::string(buf, static_cast<std::size_t>(got)) : std::string();
    const auto at = before.find("\nrun ");
    if (at != std::string::npos) previous_run_ = before.substr(at + 5, before.find('\n', at + 5) - at - 5);
  }
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  note_ = "pid " + std::to_string(::getpid()) + " on " + host + "\n";
  record("");
}

void OutputLock::record(const std::string& run_id) {
  if (fd_ < 0) return;
  const std::string text = note_ + (run_id.empty() ? "" : "run " + run_id + "\n");
  // Best effort: the lock is held whether or not its note reaches the disk.
  const bool noted =
      ::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, text.data(), text.size(), 0) == static_cast<ssize_t>(text.size());
  (void)noted;
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

OutputLock& OutputLock::operator=(OutputLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
    note_ = std::move(o.note_);
    previous_run_ = std::move(o.previous_run_);
  }
  return *this;
}

}  // namespace kdem
