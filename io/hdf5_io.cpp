#include "io/hdf5_io.hpp"

#if KDEM_HAVE_HDF5
#include <algorithm>
#include <cerrno>
#include <cstring>

#include "core/error.hpp"
#include "io/input_limits.hpp"
#include "io/output_file.hpp"

namespace kdem::h5 {

void quiet() {
  static bool done = false;
  if (done) return;
  // No clean-up at exit: a file whose close failed (disk full) stays half open in the library,
  // and HDF5's exit handler crashes on it (H5F__close_cb). kdem closes every file it writes
  // (File::close) before the process ends; the operating system reclaims the rest.
  H5dont_atexit();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  done = true;
}

namespace {
herr_t innermost(unsigned n, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::string*>(data);
  // The walk starts at the innermost frame (H5E_WALK_UPWARD): keep the first description.
  if (n == 0 && e && e->desc) *out = e->desc;
  return 0;
}

Id check(hid_t id, herr_t (*close)(hid_t), const File& f, const std::string& what) {
  if (id < 0) f.fail(what);
  return Id(id, close);
}

void check_ok(herr_t rc, const File& f, const std::string& what) {
  if (rc < 0) f.fail(what);
}

Id dxpl_for(const File& f) {
  Id p(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
#ifdef H5_HAVE_PARALLEL
  // Collective transfers: required for filtered (compressed, checksummed) parallel writes.
  if (f.parallel()) H5Pset_dxpl_mpio(p, H5FD_MPIO_COLLECTIVE);
#else
  (void)f;
#endif
  return p;
}
}  // namespace

std::string last_error() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &msg);
  return msg;
}

namespace {
bool parallel_failure = false;
}  // namespace

bool parallel_write_failed() { return parallel_failure; }

void File::fail(const std::string& what) const {
  const int err = errno;
  if (parallel_) parallel_failure = true;
  const std::string e = last_error();
  H5Eclear2(H5E_DEFAULT);
  // A full disk or a file size limit: say so, not HDF5's description of the failed write.
  if (err == ENOSPC || err == EDQUOT || err == EFBIG)
    throw InputError(path_ + ": " + what + ": " + write_error_text(err));
  throw InputError(path_ + ": " + what + (e.empty() ? "" : " (HDF5: " + e + ")"));
}

File File::create(const std::string& path, const Comm& comm) {
  quiet();
  File f(path, comm);
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // Superblock v2+ / new object headers: HDF5 checksums every piece of metadata, so a
  // corrupted header is detected on open (data is checksummed with Fletcher32, see Filter).
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
#ifdef H5_HAVE_PARALLEL
  if (comm.parallel()) {
    H5Pset_fapl_mpio(fapl, comm.handle(), MPI_INFO_NULL);
    f.parallel_ = true;
  }
#endif
  f.file_ = check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose, f, "cannot create file");
  return f;
}

File File::open_read(const std::string& path) {
  quiet();
  File f(path, Comm::self());
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(path + ": not an HDF5 file (missing, truncated or corrupted)");
  }
  f.file_ = check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, f,
                  "cannot open (truncated or corrupted HDF5 file)");
  return f;
}

File File::open_write(const std::string& path, const Comm& comm) {
  quiet();
  File f(path, comm);
  Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
#ifdef H5_HAVE_PARALLEL
  if (comm.parallel()) {
    H5Pset_fapl_mpio(fapl, comm.handle(), MPI_INFO_NULL);
    f.parallel_ = true;
  }
#endif
  f.file_ = check(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl), H5Fclose, f, "cannot open for writing");
  return f;
}

std::uint64_t File::recorded_digest() {
  const std::uint64_t mine = digest_ ? digest_->value() : 0;
  digest_.reset();
  // Summed in two 32-bit halves (no overflow of the signed reduction), then modulo 2^64.
  const auto lo = static_cast<std::uint64_t>(comm_.sum(static_cast<std::int64_t>(mine & 0xffffffffu)));
  const auto hi = static_cast<std::uint64_t>(comm_.sum(static_cast<std::int64_t>(mine >> 32)));
  return lo + (hi << 32);
}

void File::close() {
  if (!file_.valid()) return;
  const hid_t id = file_.get();
  if (H5Fflush(id, H5F_SCOPE_GLOBAL) < 0) {
    file_.reset();
    fail("cannot write (flush failed)");
  }
  // Released first, so that a failing close is not retried by the destructor.
  if (H5Fclose(file_.release()) < 0) fail("cannot close (write failed)");
}

Id create_group(const File& f, hid_t loc, const std::string& name) {
  Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  return check(H5Gcreate2(loc, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, f,
               "cannot create group " + name);
}

Id open_group(const File& f, hid_t loc, const std::string& name) {
  if (!exists(loc, name)) throw InputError(f.path() + ": group '" + name + "' is missing");
  return check(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Gclose, f, "cannot open group " + name);
}

bool exists(hid_t loc, const std::string& path) {
  // H5Lexists needs every intermediate link to exist: test component by component.
  std::string sofar;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t slash = path.find('/', start);
    const std::string part = path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      sofar += (sofar.empty() ? "" : "/") + part;
      const htri_t e = H5Lexists(loc, sofar.c_str(), H5P_DEFAULT);
      if (e <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

std::vector<std::string> list(const File& f, hid_t group) {
  // H5Gget_info + H5Lget_name_by_idx: the same API in HDF5 1.10 and 1.12+.
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) f.fail("cannot list group");
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    const ssize_t n = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, nullptr, 0, H5P_DEFAULT);
    if (n < 0) f.fail("cannot list group");
    std::string s(static_cast<std::size_t>(n) + 1, '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, k, s.data(), s.size(), H5P_DEFAULT);
    s.resize(static_cast<std::size_t>(n));
    names.push_back(s);
  }
  return names;
}

void remove(const File& f, hid_t loc, const std::string& name) {
  check_ok(H5Ldelete(loc, name.c_str(), H5P_DEFAULT), f, "cannot delete " + name);
}

namespace {

herr_t attribute_name(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

// Every attribute of `from` onto `to`, with its type and bytes.
void copy_attributes(const File& src, hid_t from, const File& dst, hid_t to) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  check_ok(H5Aiterate2(from, H5_INDEX_NAME, H5_ITER_INC, &idx, attribute_name, &names), src, "cannot list attributes");
  for (const auto& name : names) {
    Id a = check(H5Aopen(from, name.c_str(), H5P_DEFAULT), H5Aclose, src, "cannot open attribute " + name);
    Id type = check(H5Aget_type(a), H5Tclose, src, "type of attribute " + name);
    Id space = check(H5Aget_space(a), H5Sclose, src, "space of attribute " + name);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    std::vector<unsigned char> bytes(static_cast<std::size_t>(n < 0 ? 0 : n) * H5Tget_size(type));
    check_ok(H5Aread(a, type, bytes.data()), src, "cannot read attribute " + name);
    Id b = check(H5Acreate2(to, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, dst,
                 "cannot create attribute " + name);
    check_ok(H5Awrite(b, type, bytes.data()), dst, "cannot write attribute " + name);
  }
}

// A dataset with its creation properties (chunks, filters), its chunks as stored (no
// decompression) and its attributes.
void copy_dataset(const File& src, hid_t from, const std::string& name, const File& dst, hid_t to_loc) {
  Id d = check(H5Dopen2(from, name.c_str(), H5P_DEFAULT), H5Dclose, src, "cannot open dataset " + name);
  Id type = check(H5Dget_type(d), H5Tclose, src, "type of " + name);
  Id space = check(H5Dget_space(d), H5Sclose, src, "dataspace of " + name);
  Id dcpl = check(H5Dget_create_plist(d), H5Pclose, src, "creation properties of " + name);
  // Chunks are allocated as they are written (a parallel writer allocates them all up front).
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_INCR);
  Id out = check(H5Dcreate2(to_loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose, dst,
                 "cannot create dataset " + name);
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    hsize_t chunks = 0;
    check_ok(H5Dget_num_chunks(d, space, &chunks), src, "chunks of " + name);
    std::vector<unsigned char> buf;
    for (hsize_t k = 0; k < chunks; ++k) {
      hsize_t offset[8] = {0};
      unsigned mask = 0;
      haddr_t addr = 0;
      hsize_t size = 0;
      check_ok(H5Dget_chunk_info(d, space, k, offset, &mask, &addr, &size), src, "chunk of " + name);
      buf.resize(static_cast<std::size_t>(size));
      check_ok(H5Dread_chunk(d, H5P_DEFAULT, offset, &mask, buf.data()), src, "cannot read a chunk of " + name);
      check_ok(H5Dwrite_chunk(out, H5P_DEFAULT, mask, offset, static_cast<std::size_t>(size), buf.data()), dst,
               "cannot write dataset " + name);
    }
  } else if (H5Sget_simple_extent_npoints(space) > 0) {
    std::vector<unsigned char> buf(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(type));
    check_ok(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), src, "cannot read dataset " + name);
    check_ok(H5Dwrite(out, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), dst, "cannot write dataset " + name);
  }
  copy_attributes(src, d, dst, out);
}

void copy_group(const File& src, hid_t from, const File& dst, hid_t to, int depth) {
  if (depth > 32) throw InputError(src.path() + ": groups nested too deeply");
  copy_attributes(src, from, dst, to);
  for (const auto& name : list(src, from)) {
    Id obj = check(H5Oopen(from, name.c_str(), H5P_DEFAULT), H5Oclose, src, "cannot open " + name);
    if (H5Iget_type(obj) == H5I_GROUP) {
      Id g = check(H5Gcreate2(to, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, dst,
                   "cannot create group " + name);
      copy_group(src, obj, dst, g, depth + 1);
    } else if (H5Iget_type(obj) == H5I_DATASET) {
      copy_dataset(src, from, name, dst, to);
    } else {
      throw InputError(src.path() + ": unexpected object " + name);
    }
  }
}

}  // namespace

void copy(const File& src, hid_t src_loc, const std::string& name, const File& dst, hid_t dst_loc,
          const std::string& dst_name) {
  Id from = open_group(src, src_loc, name);
  Id to = create_group(dst, dst_loc, dst_name);
  copy_group(src, from, dst, to, 0);
}

void scan_counts(const Comm& comm, std::int64_t n, std::int64_t& offset, std::int64_t& total) {
  offset = 0;
  total = n;
#if KDEM_HAVE_MPI
  if (comm.parallel()) {
    // Every rank needs its offset and the total to place its rows (one small allgather).
    std::vector<std::int64_t> all(static_cast<std::size_t>(comm.size()));
    MPI_Allgather(&n, 1, MPI_INT64_T, all.data(), 1, MPI_INT64_T, comm.handle());
    total = 0;
    for (int r = 0; r < comm.size(); ++r) {
      if (r == comm.rank()) offset = total;
      total += all[static_cast<std::size_t>(r)];
    }
  }
#else
  (void)comm;
#endif
}

template <class T>
std::int64_t write_rows(const File& f, hid_t loc, const std::string& name, const T* data, std::int64_t rows, int cols,
                        Filter filter) {
  std::int64_t offset = 0, total = 0;
  scan_counts(f.comm(), rows, offset, total);
  const int rank = cols > 0 ? 2 : 1;
  const hsize_t dims[2] = {static_cast<hsize_t>(total), static_cast<hsize_t>(cols > 0 ? cols : 1)};
  Id space = check(H5Screate_simple(rank, dims, nullptr), H5Sclose, f, "dataspace of " + name);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // An empty dataset cannot be chunked to its size: it is stored contiguous, without filters.
  if (filter != Filter::none && total > 0) {
    // Chunks of about 64 Ki values (at least one row); never larger than the dataset.
    const hsize_t width = dims[1];
    hsize_t chunk_rows = std::max<hsize_t>(1, 65536 / width);
    chunk_rows = std::min<hsize_t>(chunk_rows, std::max<hsize_t>(1, dims[0]));
    const hsize_t chunk[2] = {chunk_rows, width};
    H5Pset_chunk(dcpl, rank, chunk);
    if (filter == Filter::compress) {
      H5Pset_shuffle(dcpl);
      H5Pset_deflate(dcpl, 4);
    }
    H5Pset_fletcher32(dcpl);
    // Parallel HDF5 allocates filtered chunks at creation (early allocation is required).
    if (f.parallel()) H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY);
  }
  Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  Id dset = check(H5Dcreate2(loc, name.c_str(), Type<T>::file(), space, lcpl, dcpl, H5P_DEFAULT), H5Dclose, f,
                  "cannot create dataset " + name);
  Id fspace = check(H5Dget_space(dset), H5Sclose, f, "dataspace of " + name);
  const hsize_t start[2] = {static_cast<hsize_t>(offset), 0};
  const hsize_t count[2] = {static_cast<hsize_t>(rows), dims[1]};
  Id mspace = check(H5Screate_simple(rank, count, nullptr), H5Sclose, f, "memory space of " + name);
  if (rows > 0) {
    check_ok(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), f, "selection in " + name);
  } else {
    H5Sselect_none(fspace);
    H5Sselect_none(mspace);
  }
  // An empty dataset has no storage to write to (parallel HDF5 fails with "addr overflow" on
  // a zero-size contiguous write); every rank knows the total, so all skip together.
  if (total > 0) {
    Id dxpl = dxpl_for(f);
    check_ok(H5Dwrite(dset, Type<T>::mem(), mspace, fspace, dxpl, rows > 0 ? data : nullptr), f,
             "cannot write dataset " + name);
  }
  if (ContentDigest* d = f.digest()) {
    const std::string path = object_path(dset);
    if (f.comm().is_root()) d->dataset(path, Type<T>::file(), std::vector<std::uint64_t>(dims, dims + rank));
    d->elements(path, data, sizeof(T), static_cast<std::size_t>(rows * dims[1]),
                static_cast<std::uint64_t>(offset) * dims[1]);
  }
  return total;
}

template <class T>
void write_replicated(const File& f, hid_t loc, const std::string& name, const std::vector<T>& data, int cols) {
  const int w = cols > 0 ? cols : 1;
  const std::int64_t rows =
      f.comm().rank() == 0 ? static_cast<std::int64_t>(data.size() / static_cast<std::size_t>(w)) : 0;
  write_rows<T>(f, loc, name, data.data(), rows, cols, Filter::checksum);
}

template <class T>
std::vector<T> read_all(const File& f, hid_t loc, const std::string& name, std::vector<std::int64_t>* dims_out,
                        int expected_rank) {
  if (!exists(loc, name)) throw InputError(f.path() + ": dataset '" + name + "' is missing");
  Id dset = check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, f, "cannot open dataset " + name);
  Id type = check(H5Dget_type(dset), H5Tclose, f, "type of " + name);
  if (H5Tget_class(type) != Type<T>::cls())
    throw InputError(f.path() + ": dataset '" + name + "' has an unexpected element type");
  Id space = check(H5Dget_space(dset), H5Sclose, f, "dataspace of " + name);
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0 || rank > 8) f.fail("dataspace of " + name);
  if (expected_rank >= 0 && rank != expected_rank)
    throw InputError(f.path() + ": dataset '" + name + "' has " + std::to_string(rank) + " dimensions, expected " +
                     std::to_string(expected_rank));
  hsize_t dims[8] = {0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::size_t n = 1;
  if (dims_out) dims_out->clear();
  for (int d = 0; d < rank; ++d) {
    n *= static_cast<std::size_t>(dims[d]);
    if (dims_out) dims_out->push_back(static_cast<std::int64_t>(dims[d]));
  }
  // A dataset may declare more rows than the file holds (sparse, unallocated chunks).
  check_memory(static_cast<double>(n) * sizeof(T), f.path() + ": dataset '" + name + "'");
  std::vector<T> out(n);
  if (n > 0)
    check_ok(H5Dread(dset, Type<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), f,
             "cannot read dataset " + name + " (corrupted or truncated data)");
  return out;
}

std::vector<unsigned char> read_raw(const File& f, hid_t loc, const std::string& name) {
  if (!exists(loc, name)) throw InputError(f.path() + ": dataset '" + name + "' is missing");
  Id dset = check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, f, "cannot open dataset " + name);
  Id type = check(H5Dget_type(dset), H5Tclose, f, "type of " + name);
  Id space = check(H5Dget_space(dset), H5Sclose, f, "dataspace of " + name);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  check_memory(static_cast<double>(n) * static_cast<double>(H5Tget_size(type)), f.path() + ": dataset '" + name + "'");
  std::vector<unsigned char> out(static_cast<std::size_t>(n) * H5Tget_size(type));
  if (n > 0) check_ok(H5Dread(dset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), f, "cannot read " + name);
  return out;
}

#define KDEM_H5_INSTANTIATE(T)                                                                                      \
  template std::int64_t write_rows<T>(const File&, hid_t, const std::string&, const T*, std::int64_t, int, Filter); \
  template void write_replicated<T>(const File&, hid_t, const std::string&, const std::vector<T>&, int);            \
  template std::vector<T> read_all<T>(const File&, hid_t, const std::string&, std::vector<std::int64_t>*, int);
KDEM_H5_INSTANTIATE(double)
KDEM_H5_INSTANTIATE(std::int64_t)
KDEM_H5_INSTANTIATE(std::uint64_t)
KDEM_H5_INSTANTIATE(std::int32_t)
KDEM_H5_INSTANTIATE(std::uint32_t)
KDEM_H5_INSTANTIATE(std::uint8_t)
#undef KDEM_H5_INSTANTIATE

namespace {
void write_attr(const File& f, hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, const void* v) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Id space = check(H5Screate(H5S_SCALAR), H5Sclose, f, "attribute space");
  Id a = check(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose, f,
               "cannot create attribute " + name);
  check_ok(H5Awrite(a, mem_type, v), f, "cannot write attribute " + name);
  // Attributes hold the same value on every rank: rank 0's enters the digest.
  if (ContentDigest* d = f.digest(); d && f.comm().is_root())
    d->attribute(object_path(obj), name, file_type, v, H5Tget_size(file_type));
}

Id open_attr(const File& f, hid_t obj, const std::string& name, H5T_class_t cls) {
  if (H5Aexists(obj, name.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw InputError(f.path() + ": attribute '" + name + "' is missing");
  }
  Id a = check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, f, "cannot open attribute " + name);
  Id t = check(H5Aget_type(a), H5Tclose, f, "type of attribute " + name);
  if (H5Tget_class(t) != cls) throw InputError(f.path() + ": attribute '" + name + "' has an unexpected type");
  return a;
}
}  // namespace

void write_attribute(const File& f, hid_t obj, const std::string& name, double v) {
  write_attr(f, obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &v);
}
void write_attribute(const File& f, hid_t obj, const std::string& name, std::int64_t v) {
  write_attr(f, obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &v);
}
void write_attribute(const File& f, hid_t obj, const std::string& name, const std::string& v) {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, std::max<std::size_t>(1, v.size()));
  H5Tset_strpad(t, H5T_STR_NULLPAD);
  std::string buf = v;
  if (buf.empty()) buf.push_back('\0');
  write_attr(f, obj, name, t, t, buf.data());
}

bool has_attribute(hid_t obj, const std::string& name) {
  const htri_t e = H5Aexists(obj, name.c_str());
  if (e < 0) H5Eclear2(H5E_DEFAULT);
  return e > 0;
}

double read_attribute_double(const File& f, hid_t obj, const std::string& name) {
  Id a = open_attr(f, obj, name, H5T_FLOAT);
  double v = 0;
  check_ok(H5Aread(a, H5T_NATIVE_DOUBLE, &v), f, "cannot read attribute " + name);
  return v;
}

std::int64_t read_attribute_int(const File& f, hid_t obj, const std::string& name) {
  Id a = open_attr(f, obj, name, H5T_INTEGER);
  std::int64_t v = 0;
  check_ok(H5Aread(a, H5T_NATIVE_INT64, &v), f, "cannot read attribute " + name);
  return v;
}

std::string read_attribute_string(const File& f, hid_t obj, const std::string& name) {
  Id a = open_attr(f, obj, name, H5T_STRING);
  Id t = check(H5Aget_type(a), H5Tclose, f, "type of attribute " + name);
  if (H5Tis_variable_str(t) > 0) throw InputError(f.path() + ": attribute '" + name + "' has an unexpected type");
  const std::size_t n = H5Tget_size(t);
  std::string s(n, '\0');
  Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt, n);
  H5Tset_strpad(mt, H5T_STR_NULLPAD);
  check_ok(H5Aread(a, mt, s.data()), f, "cannot read attribute " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

}  // namespace kdem::h5
#endif
