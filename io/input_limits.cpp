#include "io/input_limits.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

void refuse_directory(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": " + what + " is a directory, not a file");
}

std::string read_text_file(const std::string& path, const std::string& what, std::int64_t max_bytes) {
  refuse_directory(path, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open " + what + ": " + std::strerror(errno));
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (static_cast<std::int64_t>(text.size()) > max_bytes)
      throw InputError(path + ": " + what + " is larger than " + format_bytes(static_cast<double>(max_bytes)) +
                       " (not a " + what + "?)");
  }
  return text;
}

namespace {

constexpr std::int64_t unknown = std::numeric_limits<std::int64_t>::max();

// A "Key: N kB" line of a /proc file, in bytes (unknown when absent).
std::int64_t proc_kb(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size() + 1, key + ":") == 0) {
      std::istringstream is(line.substr(key.size() + 1));
      long long kb = 0;
      if (is >> kb) return static_cast<std::int64_t>(kb) * 1024;
    }
  return unknown;
}

// A number in a one-line cgroup file ("max" or absent: unknown).
std::int64_t cgroup_value(const char* file) {
  std::ifstream in(file);
  long long v = 0;
  if (in >> v) return static_cast<std::int64_t>(v);
  return unknown;
}

}  // namespace

std::int64_t available_memory_bytes() {
  std::int64_t avail = proc_kb("/proc/meminfo", "MemAvailable");
  struct rlimit rl {};
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    const std::int64_t mapped = proc_kb("/proc/self/status", "VmSize");
    const std::int64_t limit = static_cast<std::int64_t>(rl.rlim_cur);
    avail = std::min(avail, mapped == unknown ? limit : std::max<std::int64_t>(0, limit - mapped));
  }
  const std::int64_t cg_max = cgroup_value("/sys/fs/cgroup/memory.max");
  const std::int64_t cg_now = cgroup_value("/sys/fs/cgroup/memory.current");
  if (cg_max != unknown && cg_now != unknown) avail = std::min(avail, std::max<std::int64_t>(0, cg_max - cg_now));
  return avail;
}

void check_memory(double bytes, const std::string& what) {
  const std::int64_t avail = available_memory_bytes();
  if (avail != unknown && bytes > static_cast<double>(avail))
    throw InputError(what + " needs about " + format_bytes(bytes) + " of memory, only " +
                     format_bytes(static_cast<double>(avail)) + " is available");
}

}  // namespace kdem
