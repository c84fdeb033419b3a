#include "io/hdf5_digest.hpp"

#if KDEM_HAVE_HDF5
#include <cstring>

#include "core/error.hpp"
#include "io/hdf5_io.hpp"
#include "io/input_limits.hpp"

namespace kdem::h5 {

namespace {

// MurmurHash3's 64-bit finaliser: a bijection of 64-bit words.
std::uint64_t fmix(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ULL;
  k ^= k >> 33;
  return k;
}

struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  }
  void str(const std::string& s) {
    bytes(s.data(), s.size());
    word(s.size());
  }
  void word(std::uint64_t v) { bytes(&v, sizeof v); }
  std::uint64_t done() const { return fmix(h); }
};

// What identifies an element type: class, size, and sign for integers.
void add_type(Fnv& f, hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  f.word(static_cast<std::uint64_t>(cls));
  f.word(H5Tget_size(type));
  f.word(cls == H5T_INTEGER ? static_cast<std::uint64_t>(H5Tget_sign(type)) : 0);
}

std::uint64_t path_key(const std::string& path) {
  Fnv f;
  f.str(path);
  return f.done();
}

std::string join(const std::string& parent, const std::string& name) {
  return parent == "/" ? "/" + name : parent + "/" + name;
}

}  // namespace

std::string object_path(hid_t obj) {
  const ssize_t n = H5Iget_name(obj, nullptr, 0);
  if (n <= 0) return "/";
  std::string s(static_cast<std::size_t>(n) + 1, '\0');
  H5Iget_name(obj, s.data(), s.size());
  s.resize(static_cast<std::size_t>(n));
  return s;
}

void ContentDigest::dataset(const std::string& path, hid_t type, const std::vector<std::uint64_t>& dims) {
  Fnv f;
  f.str(path);
  add_type(f, type);
  f.word(dims.size());
  for (std::uint64_t d : dims) f.word(d);
  terms_[path + "#shape"] = f.done();
}

void ContentDigest::elements(const std::string& path, const void* data, std::size_t elem_size, std::size_t count,
                             std::uint64_t first) {
  const std::uint64_t key = path_key(path);
  const auto* c = static_cast<const unsigned char*>(data);
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t bits = 0;
    Fnv wide;  // elements wider than 8 bytes (not written by kdem): folded first
    if (elem_size <= 8) {
      std::memcpy(&bits, c + i * elem_size, elem_size);
    } else {
      wide.bytes(c + i * elem_size, elem_size);
      bits = wide.done();
    }
    // For a given path and index a bijection of the element's bits.
    const std::uint64_t where = fmix(key + 0x9e3779b97f4a7c15ULL * (first + i + 1));
    sum += fmix(where ^ fmix(bits ^ 0xc2b2ae3d27d4eb4fULL));
  }
  terms_[path + "#data"] += sum;
}

void ContentDigest::attribute(const std::string& path, const std::string& name, hid_t type, const void* bytes,
                              std::size_t size) {
  Fnv f;
  f.str(path);
  f.str(name);
  add_type(f, type);
  f.word(size);
  f.bytes(bytes, size);
  terms_[path + "@" + name] = f.done();
}

std::uint64_t ContentDigest::value() const {
  std::uint64_t v = 0;
  for (const auto& [k, t] : terms_) v += t;
  return v;
}

namespace {

struct Walk {
  const File& f;
  std::string skip;
  ContentDigest d;
};

herr_t collect_name(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

void digest_attributes(Walk& w, hid_t obj, const std::string& path) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names) < 0)
    w.f.fail("cannot read the attributes of " + path);
  for (const auto& name : names) {
    if (path == "/" && name == w.skip) continue;
    Id a(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
    if (!a.valid()) w.f.fail("cannot open attribute " + name + " of " + path);
    Id type(H5Aget_type(a), H5Tclose);
    Id space(H5Aget_space(a), H5Sclose);
    if (!type.valid() || !space.valid()) w.f.fail("cannot read attribute " + name + " of " + path);
    const hssize_t points = H5Sget_simple_extent_npoints(space);
    const std::size_t size = static_cast<std::size_t>(points < 0 ? 0 : points) * H5Tget_size(type);
    std::vector<unsigned char> bytes(size);
    if (H5Tis_variable_str(type) > 0 || H5Tdetect_class(type, H5T_VLEN) > 0) {
      bytes.clear();  // not a kdem attribute: its type alone enters (kdem writes none)
    } else if (size > 0 && H5Aread(a, type, bytes.data()) < 0) {
      w.f.fail("cannot read attribute " + name + " of " + path);
    }
    w.d.attribute(path, name, type, bytes.data(), bytes.size());
  }
}

void digest_dataset(Walk& w, hid_t dset, const std::string& path) {
  Id type(H5Dget_type(dset), H5Tclose);
  Id space(H5Dget_space(dset), H5Sclose);
  if (!type.valid() || !space.valid()) w.f.fail("cannot read dataset " + path);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > 8) w.f.fail("dataspace of " + path);
  hsize_t dims[8] = {0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<std::uint64_t> shape(dims, dims + rank);
  w.d.dataset(path, type, shape);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const std::size_t es = H5Tget_size(type);
  if (n <= 0) return;
  check_memory(static_cast<double>(n) * static_cast<double>(es), w.f.path() + ": dataset '" + path + "'");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(n) * es);
  if (H5Dread(dset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0)
    w.f.fail("cannot read dataset " + path + " (corrupted or truncated data)");
  w.d.elements(path, bytes.data(), es, static_cast<std::size_t>(n), 0);
}

void digest_group(Walk& w, hid_t group, const std::string& path, int depth) {
  if (depth > 32) throw InputError(w.f.path() + ": groups nested too deeply at " + path);
  digest_attributes(w, group, path);
  for (const auto& name : list(w.f, group)) {
    const std::string p = join(path, name);
    Id obj(H5Oopen(group, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!obj.valid()) w.f.fail("cannot open " + p);
    const H5I_type_t t = H5Iget_type(obj);
    if (t == H5I_GROUP) {
      digest_group(w, obj, p, depth + 1);
    } else if (t == H5I_DATASET) {
      digest_attributes(w, obj, p);
      digest_dataset(w, obj, p);
    } else {
      throw InputError(w.f.path() + ": unexpected object " + p);
    }
  }
}

}  // namespace

std::uint64_t content_digest(const File& f, const std::string& skip) {
  Walk w{f, skip, {}};
  digest_group(w, f.id(), "/", 0);
  return w.d.value();
}

}  // namespace kdem::h5
#endif
