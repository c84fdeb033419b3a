#pragma once
// Scratch folders of a test program, unique to the process. Two test runs at the same time (two
// build folders, or ctest -j running several cases of one program as separate processes) used
// to share fixed names under TMPDIR and deleted each other's files; now every process has its
// own root, $TMPDIR/kdem-test-<pid>.XXXXXX (mkdtemp), made on first use and removed with all
// it holds when the program exits normally (KDEM_KEEP_TEST_DIRS=1 in the environment keeps it,
// and prints its name, for a look after a failure). A program that crashes leaves its root
// behind: the name says which process it was.
//
// Not for MPI tests whose ranks must share one folder (every rank is a process of its own):
// those get a folder in the build tree from tests/mpi/CMakeLists.txt.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace kdem::test {

namespace detail {

class ScratchRoot {
 public:
  ScratchRoot() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / ("kdem-test-" + std::to_string(::getpid()) + ".XXXXXX")).string();
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    if (::mkdtemp(buf.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = buf.data();
  }
  ~ScratchRoot() {
    const char* keep = std::getenv("KDEM_KEEP_TEST_DIRS");
    if (keep != nullptr && *keep != '\0' && std::string(keep) != "0") {
      std::fprintf(stderr, "[kdem test] scratch kept: %s\n", path_.c_str());
      return;
    }
    std::error_code ec;  // never throw from a destructor at exit
    std::filesystem::remove_all(path_, ec);
  }
  ScratchRoot(const ScratchRoot&) = delete;
  ScratchRoot& operator=(const ScratchRoot&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace detail

// This process's scratch root (created on first call, removed at exit).
inline const std::filesystem::path& scratch_root() {
  static const detail::ScratchRoot root;
  return root.path();
}

// scratch_root()/<name>: a path in this process's root, nothing created (for a file, or a folder
// the code under test must create itself).
inline std::filesystem::path scratch_path(const std::string& name) { return scratch_root() / name; }

// scratch_root()/<name>, emptied and created.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = scratch_path(name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace kdem::test
