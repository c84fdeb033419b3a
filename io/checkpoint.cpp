#include "io/checkpoint.hpp"

#include "boundary/periodic_cell.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <sstream>
#include <unordered_map>

#include "contact/bond_stage.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "core/pair_state.hpp"
#include "io/hdf5_io.hpp"
#include "io/input_limits.hpp"
#include "io/number_format.hpp"

namespace kdem {

std::string checkpoint_path(const std::string& dir, long step) {
  return dir + "/checkpoint-" + std::to_string(step) + ".h5";
}

namespace {

// step of "checkpoint-<step>.h5" (complete files only), -1 otherwise.
long checkpoint_step(const std::string& name) {
  const std::string pre = "checkpoint-", suf = ".h5";
  if (name.size() <= pre.size() + suf.size() || name.compare(0, pre.size(), pre) != 0 ||
      name.compare(name.size() - suf.size(), suf.size(), suf) != 0)
    return -1;
  const std::string digits = name.substr(pre.size(), name.size() - pre.size() - suf.size());
  if (digits.empty() || digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(digits);
}

std::vector<std::pair<long, std::string>> list_checkpoints(const std::string& dir) {
  std::vector<std::pair<long, std::string>> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const long s = checkpoint_step(e.path().filename().string());
    if (s >= 0 && e.is_regular_file(ec)) out.emplace_back(s, e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::string latest_checkpoint(const std::string& dir) {
  const auto all = list_checkpoints(dir);
  return all.empty() ? std::string() : all.back().second;
}

void prune_checkpoints(const std::string& dir, int keep, long up_to_step) {
  auto all = list_checkpoints(dir);
  all.erase(std::remove_if(all.begin(), all.end(), [&](const auto& c) { return c.first > up_to_step; }), all.end());
  const std::size_t k = static_cast<std::size_t>(std::max(keep, 1));
  for (std::size_t i = 0; i + k < all.size(); ++i) std::remove(all[i].second.c_str());
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 4 && n.compare(n.size() - 4, 4, ".tmp") == 0 && checkpoint_step(n.substr(0, n.size() - 4)) >= 0)
      std::remove(e.path().string().c_str());
  }
}

void prepare_checkpoint(Simulation& sim) {
  sim.rebuild_now();
  // Bond breakages recorded since the last thermo row are published now (counts, event sink):
  // the checkpoint holds the counts, and a restart must not miss events it never saw.
  if (BondedStage* b = sim.find_stage<BondedStage>()) b->publish_events(sim);
}

#if !KDEM_HAVE_HDF5

bool checkpoints_available() { return false; }
namespace {
[[noreturn]] void no_hdf5(const std::string& what) {
  throw InputError(what + ": checkpoints need HDF5, and this kdem was built without it (KDEM_ENABLE_HDF5=OFF)");
}
}  // namespace
void write_checkpoint(const std::string& path, const Simulation&, const Scene&, const StateHolders&,
                      const std::string&) {
  no_hdf5(path);
}
CheckpointInfo read_checkpoint(const std::string& path, Simulation&, const Scene&, const StateHolders&) {
  no_hdf5(path);
}
CheckpointInfo inspect_checkpoint(const std::string& path) { no_hdf5(path); }
std::vector<std::pair<std::string, std::vector<unsigned char>>> hdf5_dataset_bytes(const std::string& path) {
  no_hdf5(path);
}
std::string CheckpointSchedule::write(Simulation&, const Scene&, const StateHolders&) {
  no_hdf5("[output] checkpoint_every");
}

#else

bool checkpoints_available() { return true; }

namespace {

const char* const format_name = "kdem-checkpoint";
const char* const digest_attribute = "content_digest";

// Stage state as named datasets and attributes of one HDF5 group (core/state_io.hpp).
class H5StateWriter final : public StateWriter {
 public:
  H5StateWriter(const h5::File& f, hid_t g) : f_(f), g_(g) {}
  void write(const std::string& name, const std::vector<double>& v) override { h5::write_replicated(f_, g_, name, v); }
  void write(const std::string& name, const std::vector<std::int64_t>& v) override {
    h5::write_replicated(f_, g_, name, v);
  }
  void attribute(const std::string& name, double v) override { h5::write_attribute(f_, g_, name, v); }
  void attribute(const std::string& name, std::int64_t v) override { h5::write_attribute(f_, g_, name, v); }
  void attribute(const std::string& name, const std::string& v) override { h5::write_attribute(f_, g_, name, v); }

 private:
  const h5::File& f_;
  hid_t g_;
};

class H5StateReader final : public StateReader {
 public:
  H5StateReader(const h5::File& f, hid_t g, std::string where) : f_(f), g_(g), where_(std::move(where)) {}
  bool has(const std::string& name) const override { return h5::exists(g_, name) || h5::has_attribute(g_, name); }
  std::vector<double> read_doubles(const std::string& name) const override {
    return h5::read_all<double>(f_, g_, name);
  }
  std::vector<std::int64_t> read_ints(const std::string& name) const override {
    return h5::read_all<std::int64_t>(f_, g_, name);
  }
  double attribute_double(const std::string& name) const override { return h5::read_attribute_double(f_, g_, name); }
  std::int64_t attribute_int(const std::string& name) const override { return h5::read_attribute_int(f_, g_, name); }
  std::string attribute_string(const std::string& name) const override {
    return h5::read_attribute_string(f_, g_, name);
  }

 private:
  const h5::File& f_;
  hid_t g_;
  std::string where_;
};

// Aux fields as (name, first column, column count).
struct AuxField {
  std::string name;
  int first = 0, count = 0;
};
std::vector<AuxField> aux_layout(const Particles& p) {
  std::vector<AuxField> out;
  const auto& f = p.aux_fields();
  for (std::size_t k = 0; k < f.size(); ++k) {
    const int next = k + 1 < f.size() ? f[k + 1].second : p.aux_columns();
    out.push_back({f[k].first, f[k].second, next - f[k].second});
  }
  return out;
}

std::string stage_group(std::size_t i) { return "stages/" + std::to_string(i); }

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return "[" + s + "]";
}

}  // namespace

namespace {

// The checkpoint's attributes and its replicated datasets (box, periodicity, gravity, scene text).
void write_checkpoint_header(h5::File& f, const Simulation& sim, const Scene& scene, const std::string& run_id) {
  const Comm& comm = sim.comm();
  const hid_t root = f.id();
  h5::write_attribute(f, root, "format", std::string(format_name));
  h5::write_attribute(f, root, "format_version", static_cast<std::int64_t>(checkpoint_format_version));
  h5::write_attribute(f, root, "kdem_version", std::string(KDEM_VERSION));
  h5::write_attribute(f, root, "git_hash", std::string(KDEM_GIT_HASH));
  h5::write_attribute(f, root, "step", static_cast<std::int64_t>(sim.current_step()));
  h5::write_attribute(f, root, "time", sim.time());
  h5::write_attribute(f, root, "dt", static_cast<double>(sim.dt()));
  h5::write_attribute(f, root, "ranks", static_cast<std::int64_t>(comm.size()));
  h5::write_attribute(f, root, "rebuilds", static_cast<std::int64_t>(sim.rebuild_count()));
  h5::write_attribute(f, root, "scene_path", scene.source_path);
  if (!run_id.empty()) h5::write_attribute(f, root, "run_id", run_id);
  const auto& ds = sim.domain().settings();
  std::vector<double> box = {ds.lo[0], ds.lo[1], ds.lo[2], ds.hi[0], ds.hi[1], ds.hi[2]};
  h5::write_replicated(f, root, "domain/box", box, 3);
  h5::write_replicated(f, root, "domain/periodic",
                       std::vector<std::int64_t>{ds.periodic[0], ds.periodic[1], ds.periodic[2]});
  h5::write_replicated(f, root, "domain/gravity", std::vector<double>{ds.gravity.x, ds.gravity.y, ds.gravity.z});
  const std::vector<std::uint8_t> text(scene.source_text.begin(), scene.source_text.end());
  h5::write_replicated(f, root, "scene_text", text);
}

// This rank's owned grains in local order (restart on the same rank count keeps it), their
// count per rank and the aux columns, one dataset per registered field.
void write_checkpoint_grains(h5::File& f, const Particles& p) {
  const int n = p.n_local;
  const hid_t root = f.id();
  const auto sub = std::make_pair(0, n);
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, sub, Kokkos::ALL));
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.v, sub, Kokkos::ALL));
  auto w = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.w, sub, Kokkos::ALL));
  auto fo = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.f, sub, Kokkos::ALL));
  auto to = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.torque, sub, Kokkos::ALL));
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.radius, sub));
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.mass, sub));
  auto in = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.inertia, sub));
  auto mat = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.material, sub));
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, sub));
  auto gm = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.group_mask, sub));
  // Host copies are contiguous (LayoutRight rows of 3), so they are written as they are.
  std::vector<double> buf3(static_cast<std::size_t>(n) * 3);
  auto vec = [&](const std::string& name, const auto& h) {
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) buf3[static_cast<std::size_t>(i) * 3 + d] = h(i, d);
    h5::write_rows<double>(f, root, "grains/" + name, buf3.data(), n, 3, h5::Filter::checksum);
  };
  vec("x", x);
  vec("v", v);
  vec("w", w);
  vec("f", fo);
  vec("torque", to);
  std::vector<double> buf1(static_cast<std::size_t>(n));
  auto scal = [&](const std::string& name, const auto& h) {
    for (int i = 0; i < n; ++i) buf1[static_cast<std::size_t>(i)] = h(i);
    h5::write_rows<double>(f, root, "grains/" + name, buf1.data(), n, 0, h5::Filter::checksum);
  };
  scal("radius", r);
  scal("mass", m);
  scal("inertia", in);
  std::vector<std::int32_t> mats(mat.data(), mat.data() + n);
  h5::write_rows<std::int32_t>(f, root, "grains/material", mats.data(), n, 0, h5::Filter::checksum);
  std::vector<std::int64_t> tags(tag.data(), tag.data() + n);
  const std::int64_t total =
      h5::write_rows<std::int64_t>(f, root, "grains/tag", tags.data(), n, 0, h5::Filter::checksum);
  std::vector<std::uint32_t> masks(gm.data(), gm.data() + n);
  h5::write_rows<std::uint32_t>(f, root, "grains/group_mask", masks.data(), n, 0, h5::Filter::checksum);
  h5::Id grains = h5::open_group(f, root, "grains");
  h5::write_attribute(f, grains, "count", total);
  // Owned grains per rank, in rank order (information; restart does not need it).
  std::int64_t nl = n;
  h5::write_rows<std::int64_t>(f, root, "grains/rank_counts", &nl, 1, 0, h5::Filter::checksum);
  // Aux columns, one dataset per registered field.
  h5::Id auxg = h5::create_group(f, root, "grains/aux");
  const auto layout = aux_layout(p);
  if (!layout.empty()) {
    auto aux = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
    for (const auto& af : layout) {
      std::vector<double> b(static_cast<std::size_t>(n) * af.count);
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < af.count; ++c) b[static_cast<std::size_t>(i) * af.count + c] = aux(i, af.first + c);
      h5::write_rows<double>(f, auxg, af.name, b.data(), n, af.count, h5::Filter::checksum);
    }
  }
}

// Stages: name, pair states (non-zero entries of this rank), own state.
void write_checkpoint_stages(h5::File& f, const Simulation& sim) {
  const hid_t root = f.id();
  const auto& stages = sim.stages();
  h5::write_attribute(f, root, "stage_count", static_cast<std::int64_t>(stages.size()));
  for (std::size_t s = 0; s < stages.size(); ++s) {
    h5::Id g = h5::create_group(f, root, stage_group(s));
    h5::write_attribute(f, g, "name", stages[s]->name());
    const auto states = const_cast<Stage&>(*stages[s]).pair_states();
    h5::write_attribute(f, g, "pair_states", static_cast<std::int64_t>(states.size()));
    for (std::size_t k = 0; k < states.size(); ++k) {
      const PairState& ps = *states[k];
      const int width = ps.width(), ne = ps.entries();
      auto hk = Kokkos::create_mirror_view_and_copy(HostSpace(), ps.keys);
      auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), ps.values);
      std::vector<std::uint64_t> keys;
      std::vector<double> vals;
      for (int e = 0; e < ne; ++e) {
        bool active = false;
        for (int c = 0; c < width; ++c) active = active || hv(e, c) != real(0);
        if (!active) continue;  // an all-zero entry is not carried by remap either
        keys.push_back(hk(e));
        for (int c = 0; c < width; ++c) vals.push_back(hv(e, c));
      }
      const std::string ks = "pair_state_" + std::to_string(k);
      const std::int64_t rows = static_cast<std::int64_t>(keys.size());
      h5::write_rows<std::uint64_t>(f, g, ks + "/keys", keys.data(), rows, 0, h5::Filter::checksum);
      h5::write_rows<double>(f, g, ks + "/values", vals.data(), rows, std::max(width, 1), h5::Filter::checksum);
      h5::Id pg = h5::open_group(f, g, ks);
      h5::write_attribute(f, pg, "width", static_cast<std::int64_t>(width));
    }
    h5::Id sg = h5::create_group(f, g, "state");
    H5StateWriter sw(f, sg);
    stages[s]->save_state(sw);
  }
}

}  // namespace

void write_checkpoint(const std::string& path, const Simulation& sim, const Scene& scene, const StateHolders& extras,
                      const std::string& run_id) {
  const Particles& p = sim.particles();
  const Comm& comm = sim.comm();
  const std::string tmp = path + ".tmp";
  // A write that fails (a full disk) leaves no PATH.tmp behind: rank 0 removes it (a rank
  // failing alone cannot tell the others; the exit agreement ends the job then).
  struct RemoveOnFailure {
    const std::string& tmp;
    bool mine;
    ~RemoveOnFailure() {
      if (mine && std::uncaught_exceptions() > 0) std::remove(tmp.c_str());
    }
  } remove_on_failure{tmp, comm.is_root()};
  {
    h5::File f = h5::File::create(tmp, comm);
    f.record_content();  // every dataset and attribute below enters the content digest
    write_checkpoint_header(f, sim, scene, run_id);
    write_checkpoint_grains(f, p);
    write_checkpoint_stages(f, sim);
    const hid_t root = f.id();
    h5::Id xg = h5::create_group(f, root, "extras");
    for (const auto& [name, holder] : extras) {
      h5::Id g = h5::create_group(f, xg, name);
      H5StateWriter sw(f, g);
      holder->save_state(sw);
    }
    // Written last: a file that has it went through every write above.
    h5::write_attribute(f, root, "complete", static_cast<std::int64_t>(1));
    // The digest of all of the above (read back and compared before a restart goes on).
    const std::uint64_t digest = f.recorded_digest();
    h5::write_attribute(f, root, digest_attribute, static_cast<std::int64_t>(digest));
    xg.reset();
    f.close();
  }
  // Every rank has closed the file (H5Fclose is collective); rank 0 renames it.
  comm.barrier();
  std::string err;
  if (comm.is_root() && std::rename(tmp.c_str(), path.c_str()) != 0) err = "cannot rename " + tmp + " to " + path;
  comm.barrier();
  if (!err.empty()) throw InputError(err);
}

namespace {

CheckpointInfo read_header(const h5::File& f) {
  CheckpointInfo info;
  info.path = f.path();
  const hid_t root = f.id();
  if (!h5::has_attribute(root, "format") || h5::read_attribute_string(f, root, "format") != format_name)
    throw InputError(f.path() + ": not a kdem checkpoint (no format = \"" + format_name + "\" attribute)");
  info.format_version = static_cast<int>(h5::read_attribute_int(f, root, "format_version"));
  if (info.format_version != checkpoint_format_version)
    throw InputError(f.path() + ": checkpoint format version " + std::to_string(info.format_version) +
                     ", this kdem reads version " + std::to_string(checkpoint_format_version));
  info.kdem_version = h5::read_attribute_string(f, root, "kdem_version");
  if (info.kdem_version != KDEM_VERSION)
    throw InputError(f.path() + ": written by kdem " + info.kdem_version + ", this is kdem " + KDEM_VERSION +
                     " (restart with the version that wrote it)");
  if (!h5::has_attribute(root, "complete") || h5::read_attribute_int(f, root, "complete") != 1)
    throw InputError(f.path() + ": incomplete checkpoint (the run that wrote it did not finish writing it)");
  info.step = static_cast<long>(h5::read_attribute_int(f, root, "step"));
  info.time = h5::read_attribute_double(f, root, "time");
  info.dt = h5::read_attribute_double(f, root, "dt");
  info.ranks = static_cast<int>(h5::read_attribute_int(f, root, "ranks"));
  if (h5::has_attribute(root, "run_id")) info.run_id = h5::read_attribute_string(f, root, "run_id");
  h5::Id grains = h5::open_group(f, root, "grains");
  info.grains = h5::read_attribute_int(f, grains, "count");
  if (info.step < 0 || info.grains < 0 || !(info.dt > 0) || !std::isfinite(info.dt) || !std::isfinite(info.time) ||
      info.time < 0)
    throw InputError(f.path() + ": inconsistent header (step " + std::to_string(info.step) + ", grains " +
                     std::to_string(info.grains) + ", time " + format_double(info.time) + ", dt " +
                     format_double(info.dt) + ")");
  const auto text = h5::read_all<std::uint8_t>(f, root, "scene_text", nullptr, 1);
  info.scene_text.assign(text.begin(), text.end());
  const std::int64_t ns = h5::read_attribute_int(f, root, "stage_count");
  for (std::int64_t s = 0; s < ns; ++s) {
    h5::Id g = h5::open_group(f, root, stage_group(static_cast<std::size_t>(s)));
    info.stages.push_back(h5::read_attribute_string(f, g, "name"));
  }
  return info;
}

// The checks of every other grain source (io/grain_sources.cpp validate_grains): unique,
// non-negative tags; finite positions and velocities; centres inside the box along closed
// axes and within a box length of it along periodic ones (a checkpoint is written after the
// periodic wrap).
void check_grains(const std::string& path, const DomainSettings& ds, const std::vector<double>& x,
                  const std::vector<double>& v, const std::vector<double>& w, const std::vector<std::int64_t>& tag) {
  std::unordered_map<std::int64_t, std::size_t> seen;
  seen.reserve(tag.size());
  const char* axis = "xyz";
  for (std::size_t i = 0; i < tag.size(); ++i) {
    const std::string gi = path + ": grain " + std::to_string(i) + " (tag " + std::to_string(tag[i]) + ")";
    if (tag[i] < 0) throw InputError(gi + ": tag must be non-negative");
    const auto ins = seen.emplace(tag[i], i);
    if (!ins.second)
      throw InputError(gi + ": tag " + std::to_string(tag[i]) + " is already used by grain " +
                       std::to_string(ins.first->second));
    for (int d = 0; d < 3; ++d) {
      const double xd = x[i * 3 + d], L = ds.hi[d] - ds.lo[d];
      if (!std::isfinite(xd) || !std::isfinite(v[i * 3 + d]) || !std::isfinite(w[i * 3 + d]))
        throw InputError(gi + ": position or velocity is not finite");
      const double margin = ds.periodic[d] ? L : 0.0;
      if (xd < ds.lo[d] - margin || xd > ds.hi[d] + margin)
        throw InputError(gi + ": centre " + std::string(1, axis[d]) + " = " + format_double(xd) +
                         " is outside the box [" + format_double(ds.lo[d]) + ", " + format_double(ds.hi[d]) + "]");
    }
  }
}

// The content digest of the file, read back, against the one it was written with.
void verify_content(const h5::File& f) {
  if (!h5::has_attribute(f.id(), digest_attribute))
    throw InputError(f.path() + ": no content checksum (attribute " + digest_attribute + ")");
  const auto stored = static_cast<std::uint64_t>(h5::read_attribute_int(f, f.id(), digest_attribute));
  if (h5::content_digest(f, digest_attribute) != stored)
    throw InputError(f.path() +
                     ": corrupted checkpoint: its content checksum does not match what was written "
                     "(a dataset or attribute changed or is missing)");
}

template <class T>
std::vector<T> read_grain_field(const h5::File& f, const std::string& name, std::int64_t n, int cols) {
  std::vector<std::int64_t> dims;
  auto v = h5::read_all<T>(f, f.id(), "grains/" + name, &dims, cols > 0 ? 2 : 1);
  if (dims[0] != n || (cols > 0 && dims[1] != cols))
    throw InputError(f.path() + ": dataset grains/" + name + " has " + std::to_string(dims[0]) +
                     " rows, the checkpoint says " + std::to_string(n) + " grains");
  return v;
}

}  // namespace

namespace {
void collect_datasets(const h5::File& f, hid_t group, const std::string& prefix,
                      std::vector<std::pair<std::string, std::vector<unsigned char>>>& out) {
  for (const auto& name : h5::list(f, group)) {
    h5::Id obj(H5Oopen(group, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!obj.valid()) f.fail("cannot open " + prefix + name);
    const H5I_type_t t = H5Iget_type(obj);
    if (t == H5I_GROUP) {
      collect_datasets(f, obj, prefix + name + "/", out);
    } else if (t == H5I_DATASET) {
      out.emplace_back(prefix + name, h5::read_raw(f, group, name));
    }
  }
}
}  // namespace

std::vector<std::pair<std::string, std::vector<unsigned char>>> hdf5_dataset_bytes(const std::string& path) {
  h5::File f = h5::File::open_read(path);
  std::vector<std::pair<std::string, std::vector<unsigned char>>> out;
  collect_datasets(f, f.id(), "", out);
  std::sort(out.begin(), out.end());
  return out;
}

CheckpointInfo inspect_checkpoint(const std::string& path) {
  h5::File f = h5::File::open_read(path);
  return read_header(f);
}

namespace {

// The grain datasets of a checkpoint, every grain of the file (rows in file order).
struct CheckpointGrains {
  std::int64_t n = 0;
  std::vector<double> x, v, w, force, torque;  // n x 3, row-major
  std::vector<double> radius, mass, inertia;
  std::vector<std::int32_t> material;
  std::vector<std::int64_t> tag;
  std::vector<std::uint32_t> group_mask;
};

// Refuses a checkpoint whose stages, box or periodicity differ from the scene's; returns the
// stage names. A deforming periodic cell takes the checkpoint's box (its rates are restored with
// the stage's state).
std::vector<std::string> check_stages_and_box(const h5::File& f, const std::string& path, Simulation& sim,
                                              const CheckpointInfo& info) {
  std::vector<std::string> names;
  for (const auto& s : sim.stages()) names.push_back(s->name());
  if (names != info.stages)
    throw InputError(path + ": the checkpoint's stages " + join(info.stages) + " differ from the scene's " +
                     join(names) + " (restart with the scene that wrote it)");
  const hid_t root = f.id();
  const auto& ds = sim.domain().settings();
  const auto box = h5::read_all<double>(f, root, "domain/box");
  const auto per = h5::read_all<std::int64_t>(f, root, "domain/periodic");
  if (box.size() != 6 || per.size() != 3) throw InputError(path + ": malformed domain/box or domain/periodic");
  bool same = true;
  for (int d = 0; d < 3; ++d) {
    if ((per[d] != 0) != ds.periodic[d])
      throw InputError(path + ": the checkpoint's box or periodicity differs from the scene's [domain]");
    same = same && box[d] == ds.lo[d] && box[3 + d] == ds.hi[d];
  }
  if (sim.find_stage<PeriodicCellStage>() != nullptr) {
    DomainSettings& moving = sim.domain().settings();
    for (int d = 0; d < 3; ++d) {
      moving.lo[d] = box[d];
      moving.hi[d] = box[3 + d];
    }
  } else if (!same)
    throw InputError(path + ": the checkpoint's box or periodicity differs from the scene's [domain]");
  return names;
}

// Every grain of the file, validated as any grain source is (box, finite values, unique tags,
// materials the scene defines, positive radius, mass and inertia); the memory is checked first.
CheckpointGrains read_grains(const h5::File& f, const std::string& path, std::int64_t n, const DomainSettings& ds,
                             const Scene& scene) {
  if (n > 2000000000LL) throw InputError(path + ": too many grains for one rank to read");
  // Every rank reads every grain: 5 vectors, 3 scalars, material, tag and group mask each.
  check_memory(static_cast<double>(n) * (15 * sizeof(double) + 3 * sizeof(double) + 16),
               path + ": the checkpoint's " + std::to_string(n) + " grains");
  CheckpointGrains g;
  g.n = n;
  g.x = read_grain_field<double>(f, "x", n, 3);
  g.v = read_grain_field<double>(f, "v", n, 3);
  g.w = read_grain_field<double>(f, "w", n, 3);
  g.force = read_grain_field<double>(f, "f", n, 3);
  g.torque = read_grain_field<double>(f, "torque", n, 3);
  g.radius = read_grain_field<double>(f, "radius", n, 0);
  g.mass = read_grain_field<double>(f, "mass", n, 0);
  g.inertia = read_grain_field<double>(f, "inertia", n, 0);
  g.material = read_grain_field<std::int32_t>(f, "material", n, 0);
  g.tag = read_grain_field<std::int64_t>(f, "tag", n, 0);
  g.group_mask = read_grain_field<std::uint32_t>(f, "group_mask", n, 0);
  check_grains(path, ds, g.x, g.v, g.w, g.tag);
  const int n_mat = static_cast<int>(scene.materials.size());
  for (std::int64_t i = 0; i < n; ++i) {
    if (g.material[i] < 0 || (n_mat > 0 && g.material[i] >= n_mat))
      throw InputError(path + ": grain " + std::to_string(g.tag[i]) + " has material " + std::to_string(g.material[i]) +
                       ", the scene defines " + std::to_string(n_mat));
    if (!(g.radius[i] > 0) || !(g.mass[i] > 0) || !(g.inertia[i] > 0))
      throw InputError(path + ": grain " + std::to_string(g.tag[i]) + " has a non-positive radius, mass or inertia");
  }
  return g;
}

// The particles hold exactly the file's grains, in file order, as local grains.
void fill_particles(Particles& p, const CheckpointGrains& g) {
  const int ni = static_cast<int>(g.n);
  p.n_local = 0;
  p.n_ghost = 0;
  p.reserve(ni);
  auto hx = Kokkos::create_mirror_view(p.x);
  auto hv = Kokkos::create_mirror_view(p.v);
  auto hw = Kokkos::create_mirror_view(p.w);
  auto hf = Kokkos::create_mirror_view(p.f);
  auto ht = Kokkos::create_mirror_view(p.torque);
  auto hr = Kokkos::create_mirror_view(p.radius);
  auto hm = Kokkos::create_mirror_view(p.mass);
  auto hI = Kokkos::create_mirror_view(p.inertia);
  auto hmat = Kokkos::create_mirror_view(p.material);
  auto htag = Kokkos::create_mirror_view(p.tag);
  auto hgm = Kokkos::create_mirror_view(p.group_mask);
  for (int i = 0; i < ni; ++i) {
    for (int d = 0; d < 3; ++d) {
      const std::size_t k = static_cast<std::size_t>(i) * 3 + d;
      hx(i, d) = g.x[k];
      hv(i, d) = g.v[k];
      hw(i, d) = g.w[k];
      hf(i, d) = g.force[k];
      ht(i, d) = g.torque[k];
    }
    hr(i) = g.radius[i];
    hm(i) = g.mass[i];
    hI(i) = g.inertia[i];
    hmat(i) = g.material[i];
    htag(i) = g.tag[i];
    hgm(i) = g.group_mask[i];
  }
  Kokkos::deep_copy(p.x, hx);
  Kokkos::deep_copy(p.v, hv);
  Kokkos::deep_copy(p.w, hw);
  Kokkos::deep_copy(p.f, hf);
  Kokkos::deep_copy(p.torque, ht);
  Kokkos::deep_copy(p.radius, hr);
  Kokkos::deep_copy(p.mass, hm);
  Kokkos::deep_copy(p.inertia, hI);
  Kokkos::deep_copy(p.material, hmat);
  Kokkos::deep_copy(p.tag, htag);
  Kokkos::deep_copy(p.group_mask, hgm);
  p.n_local = ni;
}

// The time step and gravity continue the checkpoint's. The scene (with its --set overrides and
// the [[phase]]s begun so far) must give the same: a different one would be ignored or would
// skip the critical-step check of the scene's, so it is refused.
void check_dt_and_gravity(const h5::File& f, const std::string& path, Simulation& sim, const CheckpointInfo& info) {
  if (static_cast<double>(sim.dt()) != info.dt)
    throw InputError(path + ": the checkpoint was written with dt = " + format_double(info.dt) +
                     " s, the scene with its --set overrides gives dt = " + format_double(sim.dt()) +
                     " s; a restart continues the checkpoint's time step (change run.dt, or a setting the "
                     "automatic dt follows, in a new run instead)");
  sim.run_settings().dt = info.dt;
  const auto g = h5::read_all<double>(f, f.id(), "domain/gravity");
  if (g.size() != 3) throw InputError(path + ": malformed domain/gravity");
  const Vec3 scene_g = sim.domain().settings().gravity;
  if (scene_g.x != g[0] || scene_g.y != g[1] || scene_g.z != g[2])
    throw InputError(
        path + ": the checkpoint was written with gravity [" + format_double(g[0]) + ", " + format_double(g[1]) + ", " +
        format_double(g[2]) + "], the scene with its --set overrides gives [" + format_double(scene_g.x) + ", " +
        format_double(scene_g.y) + ", " + format_double(scene_g.z) + "]; a restart continues the checkpoint's gravity");
}

// After keep_owned (which moves grains as migration does, without their forces): the saved
// forces and torques of this rank's grains, found through the tags.
void restore_owned_forces(Particles& p, const CheckpointGrains& g) {
  std::unordered_map<tag_t, std::size_t> row_of;
  row_of.reserve(static_cast<std::size_t>(g.n));
  for (std::int64_t i = 0; i < g.n; ++i) row_of.emplace(g.tag[i], static_cast<std::size_t>(i));
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  auto hf = Kokkos::create_mirror_view(p.f);
  auto hq = Kokkos::create_mirror_view(p.torque);
  Kokkos::deep_copy(hf, p.f);
  Kokkos::deep_copy(hq, p.torque);
  for (int i = 0; i < p.n_local; ++i) {
    const std::size_t row = row_of.at(ht(i));
    for (int d = 0; d < 3; ++d) {
      hf(i, d) = g.force[row * 3 + d];
      hq(i, d) = g.torque[row * 3 + d];
    }
  }
  Kokkos::deep_copy(p.f, hf);
  Kokkos::deep_copy(p.torque, hq);
}

// The sorted tags of this rank's local grains.
std::vector<tag_t> owned_tags(const Particles& p) {
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::vector<tag_t> owned(ht.data(), ht.data() + p.n_local);
  std::sort(owned.begin(), owned.end());
  return owned;
}

// Pair states: the entries with an owned grain at either end (the list of this rank's rows finds
// a pair under either key order; duplicates from two former owners are identical).
void read_pair_states(const h5::File& f, const std::string& path, Simulation& sim,
                      const std::vector<std::string>& names, const std::vector<tag_t>& owned) {
  auto is_owned = [&](tag_t t) { return std::binary_search(owned.begin(), owned.end(), t); };
  const auto& stages = sim.stages();
  for (std::size_t s = 0; s < stages.size(); ++s) {
    h5::Id g = h5::open_group(f, f.id(), stage_group(s));
    const auto states = stages[s]->pair_states();
    const std::int64_t nps = h5::read_attribute_int(f, g, "pair_states");
    if (nps != static_cast<std::int64_t>(states.size()))
      throw InputError(path + ": stage " + names[s] + " has " + std::to_string(nps) +
                       " pair states in the checkpoint, " + std::to_string(states.size()) + " in this build");
    for (std::size_t k = 0; k < states.size(); ++k) {
      const std::string ks = "pair_state_" + std::to_string(k);
      h5::Id pg = h5::open_group(f, g, ks);
      const int width = static_cast<int>(h5::read_attribute_int(f, pg, "width"));
      if (width != states[k]->width())
        throw InputError(path + ": stage " + names[s] + " pair state " + std::to_string(k) + " has " +
                         std::to_string(width) + " values per pair, this build " + std::to_string(states[k]->width()));
      std::vector<std::int64_t> kd, vd;
      const auto keys = h5::read_all<std::uint64_t>(f, pg, "keys", &kd, 1);
      const auto vals = h5::read_all<double>(f, pg, "values", &vd, 2);
      if (vd[0] != kd[0] || vd[1] != std::max(width, 1))
        throw InputError(path + ": stage " + names[s] + " " + ks + ": keys and values disagree in size");
      std::vector<pair_key_t> mine_k;
      std::vector<real> mine_v;
      for (std::size_t e = 0; e < keys.size(); ++e) {
        const tag_t row = static_cast<tag_t>(keys[e] >> 32), partner = static_cast<tag_t>(keys[e] & 0xffffffffu);
        if (!is_owned(row) && !is_owned(partner)) continue;
        mine_k.push_back(keys[e]);
        for (int c = 0; c < width; ++c) mine_v.push_back(vals[e * static_cast<std::size_t>(width) + c]);
      }
      states[k]->assign(mine_k, mine_v);
    }
  }
}

// Aux columns (registered by the stages at setup): by name, grain by grain through the tags;
// the file must hold exactly the scene's fields. Refreshes the ghosts' copies.
void read_aux(const h5::File& f, const std::string& path, Simulation& sim, const CheckpointGrains& g) {
  Particles& p = sim.particles();
  const auto layout = aux_layout(p);
  h5::Id auxg = h5::open_group(f, f.id(), "grains/aux");
  std::vector<std::string> have = h5::list(f, auxg);
  std::sort(have.begin(), have.end());
  std::vector<std::string> want;
  for (const auto& af : layout) want.push_back(af.name);
  std::sort(want.begin(), want.end());
  if (have != want)
    throw InputError(path + ": the checkpoint's per-grain aux fields " + join(have) + " differ from the scene's " +
                     join(want));
  if (layout.empty()) return;
  std::unordered_map<tag_t, int> local;
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  for (int i = 0; i < p.n_local; ++i) local.emplace(ht(i), i);
  auto aux = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
  for (const auto& af : layout) {
    std::vector<std::int64_t> dims;
    const auto vals = h5::read_all<double>(f, auxg, af.name, &dims, 2);
    if (dims[0] != g.n || dims[1] != af.count)
      throw InputError(path + ": aux field " + af.name + " has shape " + std::to_string(dims[0]) + " x " +
                       std::to_string(dims[1]) + ", expected " + std::to_string(g.n) + " x " +
                       std::to_string(af.count));
    for (std::int64_t i = 0; i < g.n; ++i) {
      const auto it = local.find(g.tag[i]);
      if (it == local.end()) continue;
      for (int c = 0; c < af.count; ++c) aux(it->second, af.first + c) = vals[i * af.count + c];
    }
  }
  Kokkos::deep_copy(p.aux, aux);
  // Ghost copies of the aux columns were taken at setup, before the values were known.
  sim.rebuild_now();
}

}  // namespace

CheckpointInfo read_checkpoint(const std::string& path, Simulation& sim, const Scene& scene,
                               const StateHolders& extras) {
  if (sim.is_set_up()) throw std::logic_error("read_checkpoint: the simulation is already set up");
  h5::File f = h5::File::open_read(path);
  CheckpointInfo info = read_header(f);

  // Extra state first (the phase runner re-applies the settings of the phases begun so far,
  // which may add stages, e.g. damping): before the stage check and before setup.
  for (const auto& [name, holder] : extras) {
    h5::Id g = h5::open_group(f, f.id(), "extras/" + name);
    H5StateReader sr(f, g, name);
    holder->load_state(sr);
  }
  const std::vector<std::string> names = check_stages_and_box(f, path, sim, info);
  if (scene.source_text != info.scene_text)
    info.notes.push_back(path +
                         ": the scene text differs from the one the checkpoint was written with; "
                         "restarting with the checkpoint's state and the current scene's settings");

  // Grains: every rank reads all of them and keeps its sub-domain's (as from a scene).
  const CheckpointGrains grains = read_grains(f, path, info.grains, sim.domain().settings(), scene);
  Particles& p = sim.particles();
  fill_particles(p, grains);
  sim.set_step_and_time(info.step, info.time);
  check_dt_and_gravity(f, path, sim, info);
  // Own the sub-domain's grains now (setup repeats it: a no-op then), to pick the pair entries.
  sim.domain().keep_owned(p);
  if (sim.comm().parallel()) restore_owned_forces(p, grains);
  read_pair_states(f, path, sim, names, owned_tags(p));

  // Ghosts, list, remap of the restored entries; no forces (the saved ones are used).
  sim.setup(false);
  read_aux(f, path, sim, grains);

  // Stage state, after setup (so that it overrides what setup initialised).
  const auto& stages = sim.stages();
  for (std::size_t s = 0; s < stages.size(); ++s) {
    h5::Id g = h5::open_group(f, f.id(), stage_group(s) + "/state");
    H5StateReader sr(f, g, names[s]);
    stages[s]->load_state(sr);
  }
  // Before the run uses any of it: everything read above (every dataset and attribute of the
  // file, read back once more) is what the writer wrote. The specific checks above come first,
  // so that a crafted file gets their message.
  verify_content(f);
  return info;
}

std::string CheckpointSchedule::write(Simulation& sim, const Scene& scene, const StateHolders& extras) {
  prepare_checkpoint(sim);
  const std::string path = checkpoint_path(dir_, sim.current_step());
  write_checkpoint(path, sim, scene, extras, run_id_);
  if (sim.comm().is_root()) prune_checkpoints(dir_, keep_, sim.current_step());
  sim.comm().barrier();  // no rank goes on while rank 0 may still delete files it could open
  return path;
}

#endif

}  // namespace kdem
