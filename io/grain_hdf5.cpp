#include "io/grain_hdf5.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "io/hdf5_io.hpp"
#include "io/input_limits.hpp"

namespace kdem {

#if !KDEM_HAVE_HDF5

GrainFileHdf5 read_grain_hdf5(const std::string& path, const MaterialList&, int) {
  throw InputError(
      path + ": HDF5 grain files need HDF5, and this kdem was built without it (KDEM_ENABLE_HDF5=OFF); use a CSV file");
}

#else

namespace {

// Rows of a (N, 3) dataset `vec` or of three (N) datasets `a`, `b`, `c`; false when none is there.
bool read_vectors(const h5::File& f, hid_t loc, const std::string& where, const char* vec, const char* a, const char* b,
                  const char* c, std::size_t& n, bool n_known, std::vector<real>& x, std::vector<real>& y,
                  std::vector<real>& z) {
  const bool whole = h5::exists(loc, vec);
  const bool split = h5::exists(loc, a) || h5::exists(loc, b) || h5::exists(loc, c);
  if (!whole && !split) return false;
  if (whole && split)
    throw InputError(f.path() + ": " + where + "gives both '" + vec + "' and '" + a + "'/'" + b + "'/'" + c +
                     "': give one of them");
  auto check_rows = [&](std::size_t rows, const std::string& name) {
    if (!n_known) {
      n = rows;
      n_known = true;
    } else if (rows != n) {
      throw InputError(f.path() + ": " + where + "dataset '" + name + "' has " + std::to_string(rows) +
                       " rows, expected " + std::to_string(n) + " (one per grain)");
    }
  };
  if (whole) {
    std::vector<std::int64_t> dims;
    const std::vector<double> v = h5::read_all<double>(f, loc, vec, &dims);
    if (dims.size() != 2 || dims[1] != 3)
      throw InputError(f.path() + ": " + where + "dataset '" + vec + "' must have shape (grains, 3)");
    check_rows(static_cast<std::size_t>(dims[0]), vec);
    x.resize(n);
    y.resize(n);
    z.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = v[3 * i];
      y[i] = v[3 * i + 1];
      z[i] = v[3 * i + 2];
    }
    return true;
  }
  for (const auto& [name, out] : {std::pair<const char*, std::vector<real>*>{a, &x}, {b, &y}, {c, &z}}) {
    if (!h5::exists(loc, name))
      throw InputError(f.path() + ": " + where + "dataset '" + name + "' is missing (with '" + a + "', '" + b + "', '" +
                       c + "' all three are needed)");
    std::vector<std::int64_t> dims;
    *out = h5::read_all<double>(f, loc, name, &dims, 1);
    check_rows(static_cast<std::size_t>(dims[0]), name);
  }
  return true;
}

template <class T>
std::vector<T> read_column(const h5::File& f, hid_t loc, const std::string& where, const char* name, std::size_t n,
                           const char* expected) {
  std::vector<std::int64_t> dims;
  std::vector<T> v;
  try {
    v = h5::read_all<T>(f, loc, name, &dims, 1);
  } catch (const InputError& e) {
    // With the reader's reason (it names the file first): the dataset may also be unreadable.
    std::string why = e.what();
    if (why.rfind(f.path() + ": ", 0) == 0) why.erase(0, f.path().size() + 2);
    throw InputError(f.path() + ": " + where + "dataset '" + name + "' must be a 1-D array of " + expected + " (" +
                     why + ")");
  }
  if (v.size() != n)
    throw InputError(f.path() + ": " + where + "dataset '" + name + "' has " + std::to_string(v.size()) +
                     " rows, expected " + std::to_string(n) + " (one per grain)");
  return v;
}

GrainSet read_grains_at(const h5::File& f, hid_t loc, const std::string& where, const MaterialList& materials,
                        int default_material) {
  GrainSet g;
  std::size_t n = 0;
  if (!read_vectors(f, loc, where, "position", "x", "y", "z", n, false, g.x, g.y, g.z))
    throw InputError(f.path() + ": " + where +
                     "no grain positions: expected a dataset 'position' (grains, 3) or 'x', 'y', 'z'");
  if (!h5::exists(loc, "radius"))
    throw InputError(f.path() + ": " + where + "dataset 'radius' is missing (one radius per grain)");
  if (n == 0) throw InputError(f.path() + ": " + where + "no grains: the datasets are empty");
  g.radius = read_column<double>(f, loc, where, "radius", n, "numbers");
  if (!read_vectors(f, loc, where, "velocity", "vx", "vy", "vz", n, true, g.vx, g.vy, g.vz))
    g.vx = g.vy = g.vz = std::vector<real>(n, 0);
  if (!read_vectors(f, loc, where, "angular_velocity", "wx", "wy", "wz", n, true, g.wx, g.wy, g.wz))
    g.wx = g.wy = g.wz = std::vector<real>(n, 0);
  g.material.assign(n, default_material);
  if (h5::exists(loc, "material")) {
    const auto m = read_column<std::int64_t>(f, loc, where, "material", n, "integer material indices");
    for (std::size_t i = 0; i < n; ++i) {
      if (m[i] < 0 || m[i] >= static_cast<std::int64_t>(materials.size()))
        throw InputError(f.path() + ": " + where + "row " + std::to_string(i) + ": material index " +
                         std::to_string(m[i]) + " is out of range (there are " + std::to_string(materials.size()) +
                         " materials)");
      g.material[i] = static_cast<int>(m[i]);
    }
  }
  g.tag.resize(n);
  if (h5::exists(loc, "tag")) {
    const auto t = read_column<std::int64_t>(f, loc, where, "tag", n, "integer tags");
    for (std::size_t i = 0; i < n; ++i) g.tag[i] = static_cast<tag_t>(t[i]);
  } else {
    for (std::size_t i = 0; i < n; ++i) g.tag[i] = static_cast<tag_t>(i);
  }
  return g;
}

}  // namespace

GrainFileHdf5 read_grain_hdf5(const std::string& path, const MaterialList& materials, int default_material) {
  refuse_directory(path, "grain file");
  h5::File f = h5::File::open_read(path);
  const hid_t root = f.id();
  GrainFileHdf5 out;
  if (h5::has_attribute(root, "format") && h5::read_attribute_string(f, root, "format") == "kdem-series") {
    if (!h5::exists(root, "frames")) throw InputError(path + ": a kdem series without frames");
    h5::Id frames = h5::open_group(f, root, "frames");
    const std::vector<std::string> names = h5::list(f, frames);
    if (names.empty()) throw InputError(path + ": a kdem series without frames");
    const std::string last = names.back();  // zero-padded steps: name order = step order
    h5::Id frame = h5::open_group(f, frames, last);
    const std::string where = "frame " + last + ": ";
    for (const char* need : {"position", "radius"})
      if (!h5::exists(frame, need))
        throw InputError(path + ": " + where + "the series has no '" + need +
                         "' field (add it to [output] series_fields of the run that wrote it)");
    out.grains = read_grains_at(f, frame, where, materials, default_material);
    const std::int64_t step = h5::has_attribute(frame, "step") ? h5::read_attribute_int(f, frame, "step") : -1;
    out.source = "series frame " + std::to_string(step) + " of " + path;
    return out;
  }
  static const char* const allowed[] = {"position", "x",  "y",  "z",  "radius",           "velocity", "vx", "vy",
                                        "vz",       "wx", "wy", "wz", "angular_velocity", "material", "tag"};
  for (const std::string& name : h5::list(f, root))
    if (std::none_of(std::begin(allowed), std::end(allowed), [&](const char* a) { return name == a; }))
      throw InputError(path + ": unknown dataset '" + name +
                       "'; allowed: position or x, y, z; radius; velocity or vx, vy, vz; angular_velocity or wx, "
                       "wy, wz; material; tag");
  out.grains = read_grains_at(f, root, "", materials, default_material);
  out.source = path;
  return out;
}

#endif

}  // namespace kdem
