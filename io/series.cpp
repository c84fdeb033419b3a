#include "io/series.hpp"

#include <cstdio>
#include <exception>
#include <filesystem>

#include "boundary/periodic_cell.hpp"
#include "core/error.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/bond_events.hpp"
#include "io/cell_volume.hpp"
#include "io/contact_frame.hpp"
#include "io/hdf5_io.hpp"
#include "io/series_frames.hpp"

namespace kdem {

const std::vector<std::string>& series_field_names() {
  static const std::vector<std::string> names = {
      "position", "velocity", "angular_velocity", "force",      "torque",      "radius", "mass",   "inertia",
      "material", "tag",      "group_mask",       "bond_count", "cell_volume", "aux",    "stress", "contacts"};
  return names;
}

const std::vector<std::string>& default_series_fields() {
  static const std::vector<std::string> names = {"tag", "position", "velocity", "radius"};
  return names;
}

#if !KDEM_HAVE_HDF5

SeriesWriter::SeriesWriter(const std::string& dir, std::vector<std::string>, const Comm& comm, long,
                           std::shared_ptr<CellVolumes>, const std::string&, std::shared_ptr<ContactFrame>)
    : comm_(comm) {
  throw InputError(dir + "/series.h5: [output] series_every needs HDF5, and this kdem was built without it");
}
SeriesWriter::~SeriesWriter() = default;
void SeriesWriter::write(const Simulation&) {}
void SeriesWriter::finish() {}
bool SeriesWriter::finish_after_failure() { return false; }

#else

namespace {

// Runs fn on rank 0; its InputError is thrown on every rank (the others with a short message),
// so that no rank goes on alone into the next collective.
template <class F>
void on_rank0(const Comm& comm, F&& fn) {
  std::string what;
  std::int64_t failed = 0;
  if (comm.is_root()) {
    try {
      fn();
    } catch (const InputError& e) {
      what = e.what();
      failed = 1;
    }
  }
  if (comm.max(failed) > 0) throw InputError(comm.is_root() ? what : "rank 0 could not write the series");
}

// The group "contacts" of a frame: this rank's contacts as rows (docs/output.md "Contacts").
void write_contacts(const h5::File& f, hid_t frame, const ContactRecords& c) {
  h5::Id g = h5::create_group(f, frame, "contacts");
  const auto n = static_cast<std::int64_t>(c.size());
  const auto z = h5::Filter::compress;
  const std::int64_t total = h5::write_rows<std::int64_t>(f, g, "tag_i", c.tag_i.data(), n, 0, z);
  h5::write_rows<std::int64_t>(f, g, "tag_j", c.tag_j.data(), n, 0, z);
  h5::write_rows<double>(f, g, "point", c.point.data(), n, 3, z);
  h5::write_rows<double>(f, g, "normal", c.normal.data(), n, 3, z);
  h5::write_rows<double>(f, g, "force", c.force.data(), n, 3, z);
  h5::write_rows<double>(f, g, "normal_force", c.normal_force.data(), n, 0, z);
  h5::write_rows<double>(f, g, "tangential_force", c.tangential.data(), n, 3, z);
  h5::write_rows<double>(f, g, "branch", c.branch.data(), n, 3, z);
  h5::write_rows<double>(f, g, "overlap", c.overlap.data(), n, 0, z);
  h5::write_rows<std::uint8_t>(f, g, "sliding", c.sliding.data(), n, 0, z);
  h5::write_rows<std::uint8_t>(f, g, "bonded", c.bonded.data(), n, 0, z);
  h5::write_attribute(f, g, "count", total);
}

SeriesHeader series_header(const std::vector<std::string>& fields, const std::string& run_id) {
  SeriesHeader h;
  for (const auto& s : fields) h.fields += (h.fields.empty() ? "" : ",") + s;
  h.run_id = run_id;
  return h;
}

}  // namespace

SeriesWriter::SeriesWriter(const std::string& dir, std::vector<std::string> fields, const Comm& comm, long resume_step,
                           std::shared_ptr<CellVolumes> cells, const std::string& run_id,
                           std::shared_ptr<ContactFrame> contacts)
    : path_(dir + "/series.h5"),
      frames_dir_(dir + "/series.h5.frames"),
      run_id_(run_id),
      comm_(comm),
      fields_(std::move(fields)),
      cells_(std::move(cells)),
      contacts_(std::move(contacts)) {
  if (fields_.empty()) fields_ = default_series_fields();
  bool want_contacts = false, want_stress = false;
  for (const auto& field : fields_) {
    if (field == "cell_volume" && !cells_) cells_ = std::make_shared<CellVolumes>();
    want_contacts = want_contacts || field == "contacts";
    want_stress = want_stress || field == "stress";
  }
  if ((want_contacts || want_stress) && !contacts_)
    contacts_ = std::make_shared<ContactFrame>(want_contacts, want_stress);
  std::int64_t kept = 0;
  on_rank0(comm_, [&] {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::remove_all(frames_dir_ + ".tmp", ec);   // a split cut short by a kill
    fs::remove(path_ + ".tmp", ec);             // an assembly cut short by a kill
    fs::remove_all(frames_dir_ + ".done", ec);  // a retired frames folder whose deletion a kill cut short
    SeriesResume r = SeriesResume::unusable;
    std::string from;
    if (resume_step >= 0 && fs::is_directory(frames_dir_, ec)) {
      // A killed run's frames (a series.h5 beside them is older: replaced when this run ends).
      from = frames_dir_;
      r = trim_series_frames(frames_dir_, resume_step, run_id_);
    } else if (resume_step >= 0 && fs::exists(path_, ec)) {
      // A finished run's series: its frames before the restart step go into a frames folder.
      from = path_;
      r = split_series(path_, frames_dir_, resume_step, run_id_);
      if (r == SeriesResume::kept) fs::remove(path_, ec);
    }
    if (!from.empty() && r != SeriesResume::kept) {
      const bool other = r == SeriesResume::other_run;
      const std::string aside = from + (other ? ".other-run" : ".damaged");
      fs::remove_all(aside, ec);
      fs::rename(from, aside, ec);
      notes_.push_back(from +
                       (other ? ": the series was written by another run than the checkpoint's (run_id differs)"
                              : ": the series of the run being continued cannot be read (damaged?)") +
                       "; set aside as " + aside + ", a new series starts at step " + std::to_string(resume_step));
    }
    if (r != SeriesResume::kept) fs::remove_all(frames_dir_, ec);  // a fresh run: no stale frames
    fs::create_directories(frames_dir_, ec);
    if (!fs::is_directory(frames_dir_, ec)) throw InputError(frames_dir_ + ": cannot create the series' frames folder");
    kept = static_cast<std::int64_t>(series_frame_files(frames_dir_).size());
  });
  frames_ = static_cast<long>(comm_.max(kept));
}

SeriesWriter::~SeriesWriter() = default;  // an unfinished series stays DIR/series.h5.frames

void SeriesWriter::write(const Simulation& sim) {
  if (finished_) throw std::logic_error("SeriesWriter::write after finish");
  const std::string frame = series_frame_name(sim.current_step());
  const std::string file = frames_dir_ + "/" + frame + ".h5";
  // A frame that cannot be written (a full disk) leaves no .tmp behind (rank 0 removes it).
  struct RemoveOnFailure {
    std::string tmp;
    bool mine;
    ~RemoveOnFailure() {
      if (mine && std::uncaught_exceptions() > 0) std::remove(tmp.c_str());
    }
  } remove_on_failure{file + ".tmp", comm_.is_root()};
  h5::File f = h5::File::create(file + ".tmp", comm_);
  write_series_header(f, series_header(fields_, run_id_));
  const Particles& p = sim.particles();
  const int n = p.n_local;
  const std::string name = "frames/" + frame;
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
    if (field == "position")
      vec("position", p.x);
    else if (field == "velocity")
      vec("velocity", p.v);
    else if (field == "angular_velocity")
      vec("angular_velocity", p.w);
    else if (field == "force")
      vec("force", p.f);
    else if (field == "torque")
      vec("torque", p.torque);
    else if (field == "radius")
      scal("radius", p.radius);
    else if (field == "mass")
      scal("mass", p.mass);
    else if (field == "inertia")
      scal("inertia", p.inertia);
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
    } else if (field == "stress") {
      const std::vector<double>& s = contacts_->grain_stress(sim);
      h5::write_rows<double>(f, g, "stress", s.data(), n, 9, h5::Filter::compress);
    } else if (field == "contacts") {
      write_contacts(f, g, contacts_->contacts(sim));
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
  // A deforming periodic cell: the frame's box (the scene's [domain] box is only the first).
  if (sim.find_stage<PeriodicCellStage>() != nullptr) {
    const DomainSettings& box = sim.domain().settings();
    for (int d = 0; d < 3; ++d) {
      const std::string axis = d == 0 ? "x" : (d == 1 ? "y" : "z");
      h5::write_attribute(f, g, "box_lo_" + axis, box.lo[d]);
      h5::write_attribute(f, g, "box_hi_" + axis, box.hi[d]);
    }
  }
  g.reset();
  f.close();
  // The frame gets its name only when whole (every rank has closed the file: H5Fclose is
  // collective); a frame of the same step (a restart writing it again) is replaced.
  on_rank0(comm_, [&] {
    if (std::rename((file + ".tmp").c_str(), file.c_str()) != 0)
      throw InputError("cannot rename " + file + ".tmp to " + file);
  });
  ++frames_;
}

void SeriesWriter::finish() {
  if (finished_) return;
  finished_ = true;
  on_rank0(comm_, [&] {
    assemble_series(frames_dir_, path_, series_header(fields_, run_id_));
    retire_frames(frames_dir_);
  });
}

bool SeriesWriter::finish_after_failure() {
  if (finished_) return true;
  finished_ = true;
  if (!comm_.is_root()) return true;
  try {
    assemble_series(frames_dir_, path_, series_header(fields_, run_id_));
  } catch (const InputError&) {
    return false;
  }
  retire_frames(frames_dir_);
  return true;
}

#endif

}  // namespace kdem
