#pragma once
// Thin RAII layer over the HDF5 C API for checkpoints (io/checkpoint) and the time series
// (io/series). Internal to kdem_io: only compiled when KDEM_HAVE_HDF5 (parallel HDF5, MPI-IO).
//
//  - HDF5's automatic error printing is switched off (h5::quiet()); every failing call becomes
//    a kdem::InputError naming the file, the object and HDF5's innermost message.
//  - Files opened with h5::File::create on a Comm of several ranks use the MPI-IO driver: a
//    dataset of per-rank row blocks is written collectively, each rank at the offset given by
//    the exclusive scan of the row counts (write_rows). Small replicated data (the same on
//    every rank) is written by rank 0 only (write_replicated).
//  - Reading (h5::File::open_read) is per rank with the default driver: every rank reads what
//    it needs independently (restart on any rank count; fine for moderate grain counts).
#include "core/kdem_config.hpp"

#if KDEM_HAVE_HDF5
#include <hdf5.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/comm.hpp"
#include "io/hdf5_digest.hpp"

namespace kdem::h5 {

// Turn off HDF5's error-stack printing (idempotent; every entry point calls it).
void quiet();
// HDF5's innermost error description of the current thread's stack ("" when none).
std::string last_error();

// True once a write to a parallel file failed on this rank (File::fail): from then on no HDF5
// identifier is closed (Id::reset releases it unclosed). Closing a parallel file or dataset
// is collective, and the other ranks may be waiting in another collective of the failed write
// (a full disk seen by one rank): a close would wait for them for ever, while the failing rank
// must reach the exit agreement (drivers/kdem.cpp), which ends the job.
bool parallel_write_failed();

// A closable HDF5 identifier (file, group, dataset, dataspace, property list, type).
class Id {
 public:
  Id() = default;
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Id& operator=(Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      close_ = o.close_;
      o.id_ = -1;
    }
    return *this;
  }
  ~Id() { reset(); }
  hid_t release() {
    const hid_t r = id_;
    id_ = -1;
    return r;
  }
  void reset() {
    if (id_ >= 0 && close_ && !parallel_write_failed()) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

class File {
 public:
  // Create (truncate) `path` for writing; collective over comm when comm.parallel().
  static File create(const std::string& path, const Comm& comm);
  // Open an existing file for reading on this rank only.
  static File open_read(const std::string& path);
  // Open an existing file for reading and writing; collective over comm when comm.parallel().
  static File open_write(const std::string& path, const Comm& comm);

  hid_t id() const { return file_.get(); }
  const std::string& path() const { return path_; }
  const Comm& comm() const { return comm_; }
  bool parallel() const { return parallel_; }
  // Flush and close; throws InputError when HDF5 reports a failure (disk full, ...).
  void close();
  ~File() = default;
  File(File&&) = default;

  // Errors name the file: "<path>: <what> (HDF5: <message>)".
  [[noreturn]] void fail(const std::string& what) const;

  // From now on every dataset and attribute written through this File enters its content
  // digest (io/hdf5_digest.hpp).
  void record_content() { digest_ = std::make_shared<ContentDigest>(); }
  ContentDigest* digest() const { return digest_.get(); }
  // The digest of everything written since record_content(), the sum over the ranks; stops
  // recording. Collective.
  std::uint64_t recorded_digest();

 private:
  File(std::string path, const Comm& comm) : path_(std::move(path)), comm_(comm) {}
  std::string path_;
  Comm comm_;
  bool parallel_ = false;
  Id file_;
  std::shared_ptr<ContentDigest> digest_;
};

// Element types kdem stores.
template <class T>
struct Type;
template <>
struct Type<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static H5T_class_t cls() { return H5T_FLOAT; }
};
template <>
struct Type<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};
template <>
struct Type<std::uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};
template <>
struct Type<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};
template <>
struct Type<std::uint32_t> {
  static hid_t mem() { return H5T_NATIVE_UINT32; }
  static hid_t file() { return H5T_STD_U32LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};
template <>
struct Type<std::uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
  static H5T_class_t cls() { return H5T_INTEGER; }
};

enum class Filter { none, checksum, compress };

// Groups. `name` may be a path relative to loc ("a/b").
Id create_group(const File& f, hid_t loc, const std::string& name);
Id open_group(const File& f, hid_t loc, const std::string& name);
bool exists(hid_t loc, const std::string& path);
// Names of the links directly under a group, in creation-independent (name) order.
std::vector<std::string> list(const File& f, hid_t group);
void remove(const File& f, hid_t loc, const std::string& name);
// Copies the group `name` under src_loc of `src` to `dst_name` under dst_loc of `dst`, with
// its attributes and everything below it; datasets with their creation properties and their
// chunks as stored (compressed chunks are not decoded). Not H5Ocopy: that crashes inside HDF5
// 1.10 when a write fails (a full disk).
void copy(const File& src, hid_t src_loc, const std::string& name, const File& dst, hid_t dst_loc,
          const std::string& dst_name);

// Row-block dataset (rows x cols, cols = 0: 1-D): this rank's `rows` rows at the offset of the
// exclusive scan over ranks. Collective when the file is parallel. Returns the total rows.
template <class T>
std::int64_t write_rows(const File& f, hid_t loc, const std::string& name, const T* data, std::int64_t rows, int cols,
                        Filter filter);
// Dataset of values that every rank holds identically: rank 0's copy is written. Collective.
template <class T>
void write_replicated(const File& f, hid_t loc, const std::string& name, const std::vector<T>& data, int cols = 0);
// Whole dataset; dims receives its shape. InputError when absent, of another type class or rank.
template <class T>
std::vector<T> read_all(const File& f, hid_t loc, const std::string& name, std::vector<std::int64_t>* dims = nullptr,
                        int expected_rank = -1);
// Raw bytes of a dataset in its file type (tests compare checkpoints byte for byte).
std::vector<unsigned char> read_raw(const File& f, hid_t loc, const std::string& name);

// Attributes on any object (written by rank 0's value under MPI; attributes are collective
// metadata, so every rank must call with the same value).
void write_attribute(const File& f, hid_t obj, const std::string& name, double v);
void write_attribute(const File& f, hid_t obj, const std::string& name, std::int64_t v);
void write_attribute(const File& f, hid_t obj, const std::string& name, const std::string& v);
bool has_attribute(hid_t obj, const std::string& name);
double read_attribute_double(const File& f, hid_t obj, const std::string& name);
std::int64_t read_attribute_int(const File& f, hid_t obj, const std::string& name);
std::string read_attribute_string(const File& f, hid_t obj, const std::string& name);

// Exclusive scan and total of a per-rank count (1 rank: {0, n}).
void scan_counts(const Comm& comm, std::int64_t n, std::int64_t& offset, std::int64_t& total);

}  // namespace kdem::h5
#endif
