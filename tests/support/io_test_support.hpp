#pragma once
// Scaffolding shared by the I/O tests (checkpoints, restart through the kdem binary, series,
// VTK, on one or several ranks): scratch directories (tests/support/scratch.hpp, included),
// whole files, the kdem binary, HDF5 datasets compared byte for byte; the scene texts (TOML) they have in common are in
// tests/support/scene_texts.hpp (included). Header-only; the checks use Catch2's macros.
#include <catch2/catch_test_macros.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/checkpoint.hpp"
#include "tests/support/scene_texts.hpp"
#include "tests/support/scratch.hpp"  // fresh_dir, scratch_path: per-process scratch folders

namespace kdem::test {

namespace fs = std::filesystem;

inline std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Raw bytes (as hdf5_dataset_bytes returns them) as values of T.
template <class T>
std::vector<T> bytes_as(const std::vector<unsigned char>& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

// Every dataset of an HDF5 file by path ("/frames/000000000010/cell_volume").
inline std::map<std::string, std::vector<unsigned char>> hdf5_datasets(const fs::path& file) {
  const auto all = hdf5_dataset_bytes(file.string());
  return {all.begin(), all.end()};
}

// The two HDF5 files hold the same datasets, byte for byte (attributes not compared).
inline void require_same_datasets(const fs::path& a, const fs::path& b) {
  const auto da = hdf5_dataset_bytes(a.string()), db = hdf5_dataset_bytes(b.string());
  REQUIRE(da.size() == db.size());
  for (std::size_t k = 0; k < da.size(); ++k) {
    INFO("dataset " << da[k].first);
    REQUIRE(da[k].first == db[k].first);
    REQUIRE(da[k].second.size() == db[k].second.size());
    CHECK(da[k].second == db[k].second);
  }
}

// `kdem ARGS -q` run in `dir` with one thread; stdout/stderr to dir/stdout.txt, dir/stderr.txt.
struct KdemResult {
  int status;       // exit status (-1: killed by a signal)
  std::string err;  // its stderr
};
inline KdemResult run_kdem(const std::string& exe, const fs::path& dir, const std::string& args) {
  const std::string cmd =
      "cd " + dir.string() + " && OMP_NUM_THREADS=1 " + exe + " " + args + " -q >stdout.txt 2>stderr.txt";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir / "stderr.txt")};
}

}  // namespace kdem::test
