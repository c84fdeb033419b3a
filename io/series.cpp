#include "io/series.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/bond_events.hpp"
#include "io/cell_volume.hpp"
#include "io/hdf5_io.hpp"

namespace kdem {

const std::vector<std::string>& series_field_names() {
  static const std::vector<std::string> names = {"position", "velocity", "angular_velocity", "force", "torque",
                                                 "radius",   "mass",     "inertia",          "material", "tag",
                                                 "group_mask", "bond_count", "cell_volume", "aux"};
  return names;
}

const std::vector<std::string>& default_series_fields() {
  static const std::vector<std::string> names = {"tag", "position", "velocity", "radius"};
  return names;
}

#if !KDEM_HAVE_HDF5

struct SeriesWriter::Impl {};
SeriesWriter::SeriesWriter(const std::string& dir, std::vector<std::string>, const Comm&, long,
                           std::shared_ptr<CellVolumes>, const std::string&) {
  throw InputError(dir + "/series.h5: [output] series_every needs HDF5, and this kdem was built without it");
}
SeriesWriter::~SeriesWriter() = default;
void SeriesWriter::write(const Simulation&) {}
void SeriesWriter::finish() {}
bool SeriesWriter::keep_frames_up_to(const std::string&, long, std::vector<std::string>*, const std::string&) {
  return false;
}

#else

struct SeriesWriter::Impl {
  h5::File file;
  explicit Impl(h5::File f) : file(std::move(f)) {}
};

namespace {
std::string frame_name(long step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%012ld", step);
  return buf;
}

// Drops the frames from `step` on from the series file at `path`: 0; 2 when the file is not a
// usable series, 3 when it holds another run_id than `run_id` (not empty). Throws InputError
// when HDF5 reports a failure.
int drop_frames_after(const std::string& path, long step, const std::string& run_id) {
  h5::File f = h5::File::open_write(path, Comm::self());
  if (!h5::has_attribute(f.id(), "format") || h5::read_attribute_string(f, f.id(), "format") != "kdem-series" ||
      !h5::exists(f.id(), "frames"))
    return 2;
  if (!run_id.empty() && h5::has_attribute(f.id(), "run_id") && h5::read_attribute_string(f, f.id(), "run_id") != run_id)
    return 3;
  h5::Id frames = h5::open_group(f, f.id(), "frames");
  for (const auto& name : h5::list(f, frames)) {
    if (name.empty() || name.size() > 18 || name.find_first_not_of("0123456789") != std::string::npos) return 2;
    if (std::stol(name) >= step) h5::remove(f, frames, name);
  }
  frames.reset();
  f.close();
  return 0;
}
}  // namespace

bool SeriesWriter::keep_frames_up_to(const std::string& path, long step, std::vector<std::string>* notes,
                                     const std::string& run_id) {
  // A series left by a killed run may be damaged in ways that crash HDF5 itself (not an error
  // it reports): the frames are dropped in a child process, and a file the child could not
  // handle is set aside, so that the restart goes on with a new series.
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    int rc = 2;
    try {
      rc = drop_frames_after(path, step, run_id);
    } catch (...) {
      rc = 2;
    }
    _exit(rc);  // no atexit handlers: the parent's HDF5 and MPI state are not the child's
  }
  int status = 0, rc = 2;
  if (pid > 0 && waitpid(pid, &status, 0) == pid && WIFEXITED(status)) rc = WEXITSTATUS(status);
  if (pid < 0) {  // no child process: do it here
    try {
      rc = drop_frames_after(path, step, run_id);
    } catch (const InputError&) {
      rc = 2;
    }
  }
  if (rc == 0) return true;
  const bool other = rc == 3;
  const std::string aside = path + (other ? ".other-run" : ".damaged");
  std::rename(path.c_str(), aside.c_str());
  if (notes)
    notes->push_back(path + (other ? ": the series was written by another run than the checkpoint's (run_id differs)"
                                   : ": the series of the run being continued cannot be read (damaged by a kill?)") +
                     "; set aside as " + aside + ", a new series starts at step " + std::to_string(step));
  return false;
}

SeriesWriter::SeriesWriter(const std::string& dir, std::vector<std::string> fields, const Comm& comm, long resume_step,
                           std::shared_ptr<CellVolumes> cells, const std::string& run_id)
    : path_(dir + "/series.h5"), fields_(std::move(fields)), cells_(std::move(cells)) {
  if (fields_.empty()) fields_ = default_series_fields();
  for (const auto& field : fields_)
    if (field == "cell_volume" && !cells_) cells_ = std::make_shared<CellVolumes>();
  const std::string tmp = path_ + ".tmp";
  bool resume = false;
  if (resume_step >= 0) {
    // Continue the series of the run being restarted (rank 0 moves and repairs the file; all
    // agree).
    std::int64_t usable = 0;
    if (comm.is_root()) {
      std::error_code ec;
      bool found = true;
      if (std::filesystem::exists(path_, ec)) found = std::rename(path_.c_str(), tmp.c_str()) == 0;
      else found = std::filesystem::exists(tmp, ec);  // a run that was killed
      usable = found && keep_frames_up_to(tmp, resume_step, &notes_, run_id);
    }
    resume = comm.max(usable) > 0;
  }
  if (resume) {
    impl_ = std::make_unique<Impl>(h5::File::open_write(tmp, comm));
    h5::Id frames = h5::open_group(impl_->file, impl_->file.id(), "frames");
    frames_ = static_cast<long>(h5::list(impl_->file, frames).size());
    return;
  }
  impl_ = std::make_unique<Impl>(h5::File::create(tmp, comm));
  h5::File& f = impl_->file;
  h5::write_attribute(f, f.id(), "format", std::string("kdem-series"));
  h5::write_attribute(f, f.id(), "format_version", static_cast<std::int64_t>(1));
  h5::write_attribute(f, f.id(), "kdem_version", std::string(KDEM_VERSION));
  if (!run_id.empty()) h5::write_attribute(f, f.id(), "run_id", run_id);
  std::string list;
  for (const auto& s : fields_) list += (list.empty() ? "" : ",") + s;
  h5::write_attribute(f, f.id(), "fields", list);
  h5::create_group(f, f.id(), "frames");
}

SeriesWriter::~SeriesWriter() = default;  // an unfinished series stays DIR/series.h5.tmp

void SeriesWriter::write(const Simulation& sim) {
  if (!impl_) throw std::logic_error("SeriesWriter::write after finish");
  h5::File& f = impl_->file;
  const Particles& p = sim.particles();
  const int n = p.n_local;
  const std::string name = "frames/" + frame_name(sim.current_step());
  if (h5::exists(f.id(), name)) h5::remove(f, f.id(), name);
  h5::Id g = h5::create_group(f, f.id(), name);
  const auto sub = std::make_pair(0, n);
  std::vector<double> buf;
  auto vec = [&](const char* field, const VecView& view) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(view, sub, Kokkos::ALL));
    buf.resize(static_cast<std::size_t>(n) * 3);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d < 3; ++d) buf[static_cast<std::size_t>(i) * 3 + d] = h(i, d);
    h5::write_rows<double>(f, g, field, buf.data(), n, 3, h5::Filter::compress);
  };
  auto scal = [&](const char* field, const RealView& view) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(view, sub));
    buf.assign(h.data(), h.data() + n);
    h5::write_rows<double>(f, g, field, buf.data(), n, 0, h5::Filter::compress);
  };
  std::int64_t total = 0, offset = 0;
  h5::scan_counts(sim.comm(), n, offset, total);
  for (const auto& field : fields_) {
    if (field == "position") vec("position", p.x);
    else if (field == "velocity") vec("velocity", p.v);
    else if (field == "angular_velocity") vec("angular_velocity", p.w);
    else if (field == "force") vec("force", p.f);
    else if (field == "torque") vec("torque", p.torque);
    else if (field == "radius") scal("radius", p.radius);
    else if (field == "mass") scal("mass", p.mass);
    else if (field == "inertia") scal("inertia", p.inertia);
    else if (field == "material") {
      auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.material, sub));
      std::vector<std::int32_t> b(h.data(), h.data() + n);
      h5::write_rows<std::int32_t>(f, g, "material", b.data(), n, 0, h5::Filter::compress);
    } else if (field == "tag") {
      auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, sub));
      std::vector<std::int64_t> b(h.data(), h.data() + n);
      h5::write_rows<std::int64_t>(f, g, "tag", b.data(), n, 0, h5::Filter::compress);
    } else if (field == "group_mask") {
      auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.group_mask, sub));
      std::vector<std::uint32_t> b(h.data(), h.data() + n);
      h5::write_rows<std::uint32_t>(f, g, "group_mask", b.data(), n, 0, h5::Filter::compress);
    } else if (field == "bond_count") {
      const std::vector<std::int32_t> b = intact_bonds_per_grain(sim);
      h5::write_rows<std::int32_t>(f, g, "bond_count", b.data(), n, 0, h5::Filter::compress);
    } else if (field == "cell_volume") {
      // Radical (Laguerre) cell volumes: tessellated here, only on the frames that are written.
      const std::vector<double>& v = cells_->at_step(sim);
      h5::write_rows<double>(f, g, "cell_volume", v.data(), n, 0, h5::Filter::compress);
      const CellVolumeContainer& c = cells_->container();
      h5::write_replicated<double>(f, g, "cell_volume_container",
                                   {c.lo[0], c.lo[1], c.lo[2], c.hi[0], c.hi[1], c.hi[2]}, 3);
      h5::write_attribute(f, g, "cell_volume_recomputed", static_cast<std::int64_t>(cells_->recomputed()));
    } else if (field == "aux") {
      h5::Id ag = h5::create_group(f, g, "aux");
      if (p.aux_columns() > 0) {
        auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux);
        const auto& af = p.aux_fields();
        for (std::size_t k = 0; k < af.size(); ++k) {
          const int first = af[k].second, count = (k + 1 < af.size() ? af[k + 1].second : p.aux_columns()) - first;
          buf.resize(static_cast<std::size_t>(n) * count);
          for (int i = 0; i < n; ++i)
            for (int c = 0; c < count; ++c) buf[static_cast<std::size_t>(i) * count + c] = h(i, first + c);
          h5::write_rows<double>(f, ag, af[k].first, buf.data(), n, count, h5::Filter::compress);
        }
      }
    } else {
      throw InputError("[output] series_fields: unknown field \"" + field + "\"");
    }
  }
  h5::write_attribute(f, g, "step", static_cast<std::int64_t>(sim.current_step()));
  h5::write_attribute(f, g, "time", sim.time());
  h5::write_attribute(f, g, "grains", total);
  g.reset();
  // Each frame reaches the disk before the run goes on (a killed run keeps its frames).
  if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0) f.fail("cannot write frame " + name);
  ++frames_;
}

void SeriesWriter::finish() {
  if (!impl_) return;
  const Comm comm = impl_->file.comm();
  impl_->file.close();
  impl_.reset();
  comm.barrier();  // every rank has closed the file before rank 0 renames it
  std::string err;
  if (comm.is_root() && std::rename((path_ + ".tmp").c_str(), path_.c_str()) != 0)
    err = "cannot rename " + path_ + ".tmp to " + path_;
  comm.barrier();
  if (!err.empty()) throw InputError(err);
}

#endif

}  // namespace kdem
