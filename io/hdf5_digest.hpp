#pragma once
// Content digest of an HDF5 file (checkpoints): one 64-bit value over every dataset (its path,
// element type, shape and each element with its index) and every attribute (the path of its
// object, its name, type and value). It is a sum of one term per element and per attribute,
// so the ranks' parts of a collectively written file add up, and the order of writing does not
// matter: a reader walking the file in name order (content_digest) gets the value the writer
// recorded (ContentDigest) exactly when it reads the same values. Each element's term is a
// bijection of its bits for a given path and index, so any single changed value, type, shape,
// name or missing object changes the digest. Element bytes are those of the file's
// little-endian types (kdem writes native little-endian values).
#include "core/kdem_config.hpp"

#if KDEM_HAVE_HDF5
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace kdem::h5 {

class File;

class ContentDigest {
 public:
  // A dataset at `path` (absolute, "/grains/x") of element type `type` and shape `dims`.
  void dataset(const std::string& path, hid_t type, const std::vector<std::uint64_t>& dims);
  // `count` elements of `elem_size` bytes each, the first being element `first` of the
  // dataset at `path` in row-major order.
  void elements(const std::string& path, const void* data, std::size_t elem_size, std::size_t count,
                std::uint64_t first);
  // An attribute `name` of the object at `path`, of type `type`, with `bytes` (its value).
  void attribute(const std::string& path, const std::string& name, hid_t type, const void* bytes, std::size_t size);
  // This process' sum (a parallel file: add the ranks' sums).
  std::uint64_t value() const;

 private:
  std::map<std::string, std::uint64_t> terms_;  // by object: rewriting an object replaces its term
};

// The digest of everything in the open file `f`, read back (every dataset and attribute; the
// root attribute `skip` left out). InputError when HDF5 cannot read something.
std::uint64_t content_digest(const File& f, const std::string& skip);

// The absolute path of an HDF5 object ("/" for the root group).
std::string object_path(hid_t obj);

}  // namespace kdem::h5
#endif
