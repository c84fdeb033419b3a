#include "io/run_outputs.hpp"

#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "core/error.hpp"
#include "io/cell_volume.hpp"
#include "io/contact_frame.hpp"
#include "io/contact_vtk.hpp"
#include "io/output_file.hpp"
#include "io/series.hpp"
#include "io/thermo_log.hpp"
#include "io/vtk_output.hpp"

namespace kdem {

CheckpointInfo restart_simulation(const std::string& file, const Scene& scene, Simulation& sim,
                                  const StateHolders& extras) {
  std::string path = file;
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    path = latest_checkpoint(file);
    if (path.empty()) throw InputError("--restart " + file + ": no complete checkpoint-<step>.h5 in this directory");
  } else if (!std::filesystem::exists(file, ec)) {
    throw InputError("--restart " + file + ": no such file");
  }
  return read_checkpoint(path, sim, scene, extras);
}

RunStart start_simulation(const std::string& restart, const Scene& scene, Simulation& sim, const StateHolders& extras) {
  RunStart start;
  if (restart.empty()) {
    sim.setup();
    return start;
  }
  start.info = restart_simulation(restart, scene, sim, extras);
  start.step = start.info.step;
  return start;
}

std::string new_run_id(const std::string& scene_text, const std::vector<std::string>& overrides, std::int64_t start,
                       std::int64_t pid) {
  // FNV-1a, 64 bits: the same scene and overrides give the same first part on every machine.
  std::uint64_t h = 1469598103934665603ULL;
  auto mix = [&](const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
    h = (h ^ 0xffu) * 1099511628211ULL;  // separator
  };
  mix(scene_text);
  for (const auto& o : overrides) mix(o);
  char buf[96];
  const std::time_t now = static_cast<std::time_t>(start);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char when[32];
  std::strftime(when, sizeof when, "%Y%m%dT%H%M%SZ", &utc);
  std::snprintf(buf, sizeof buf, "%016llx-%s-%ld", static_cast<unsigned long long>(h), when, static_cast<long>(pid));
  return buf;
}

std::string run_identity(const RunStart& start, const Scene& scene, const std::vector<std::string>& overrides,
                         const Comm& comm) {
  if (start.step >= 0 && !start.info.run_id.empty()) return start.info.run_id;
  const std::int64_t t = comm.max(static_cast<std::int64_t>(std::time(nullptr)));
  const std::int64_t pid = comm.sum(comm.is_root() ? static_cast<std::int64_t>(getpid()) : std::int64_t{0});
  return new_run_id(scene.source_text, overrides, t, pid);
}

ContinuedThermo continued_thermo(const RunStart& start, const std::string& dir, const std::vector<std::string>& columns,
                                 const std::string& file) {
  ContinuedThermo c;
  if (start.step < 0) return c;
  std::error_code ec;
  const std::filesystem::path from = std::filesystem::path(start.info.path).parent_path();
  if (!std::filesystem::equivalent(from.empty() ? std::filesystem::path(".") : from, dir, ec)) return c;
  c.continued = ThermoLog::earlier_rows(dir, columns, start.step, c.rows, c.has_step, file);
  return c;
}

namespace {
// The step of a VTK frame file "<kind>_<step>.vtp", "<kind>_<step>.pvtp" or a piece
// "<kind>_<step>_<rank>.vtp" (kind: letters), -1 for any other name.
long vtk_frame_step(const std::string& name) {
  std::size_t i = 0;
  while (i < name.size() && std::isalpha(static_cast<unsigned char>(name[i]))) ++i;
  if (i == 0 || i >= name.size() || name[i] != '_') return -1;
  const std::size_t digits = ++i;
  while (i < name.size() && std::isdigit(static_cast<unsigned char>(name[i]))) ++i;
  if (i == digits || i - digits > 18) return -1;
  const long step = std::stol(name.substr(digits, i - digits));
  std::string rest = name.substr(i);
  if (rest.size() > 1 && rest[0] == '_') {
    std::size_t k = 1;
    while (k < rest.size() && std::isdigit(static_cast<unsigned char>(rest[k]))) ++k;
    if (k == 1) return -1;
    rest = rest.substr(k);
  }
  return rest == ".vtp" || rest == ".pvtp" ? step : -1;
}

// Removes the VTK files of step `step` from vtk_dir: the frames of a restart step that the
// continued run does not write again (off its interval).
void remove_vtk_frame(const std::string& vtk_dir, long step) {
  std::error_code ec;
  std::vector<std::filesystem::path> doomed;
  for (const auto& e : std::filesystem::directory_iterator(vtk_dir, ec))
    if (vtk_frame_step(e.path().filename().string()) == step) doomed.push_back(e.path());
  for (const auto& p : doomed) std::filesystem::remove(p, ec);
}
}  // namespace

RunOutputs::RunOutputs(const Scene& scene, Simulation& sim, long restart_step, const std::string& run_id)
    : scene_(scene),
      out_(scene.output),
      restart_step_(restart_step),
      schedule_(scene.output.dir, scene.output.checkpoint_every, scene.output.checkpoint_keep) {
  schedule_.set_run_id(run_id);
  if (sim.comm().is_root()) make_output_dir(out_.dir);
  sim.comm().barrier();  // the directory exists before any rank writes into it
  if (out_.checkpoint_every > 0 && !checkpoints_available())
    throw InputError("[output] checkpoint_every: checkpoints need HDF5, and this kdem was built without it");
  bool want_stress = false, want_contacts = false;
  for (const auto& field : out_.series_fields) {
    if (field == "cell_volume") cells_ = std::make_shared<CellVolumes>();
    want_stress = want_stress || field == "stress";
    want_contacts = want_contacts || field == "contacts";
  }
  if (want_stress || want_contacts) contacts_ = std::make_shared<ContactFrame>(want_contacts, want_stress);
  if (out_.series_every > 0)
    series_ = std::make_unique<SeriesWriter>(out_.dir, out_.series_fields, sim.comm(), restart_step, cells_, run_id,
                                             contacts_);
  if (out_.vtk_every > 0) {
    // A restart keeps the collections' frames before its step; start() writes that step's again
    // when due (or the run's last), else its files go.
    if (restart_step > 0 && restart_step % out_.vtk_every != 0 && sim.comm().is_root())
      remove_vtk_frame(out_.dir + "/vtk", restart_step);
    vtk_ = std::make_unique<VtkWriter>(out_.dir, sim, restart_step > 0 ? restart_step - 1 : restart_step);
    if (cells_ || want_stress) {
      std::shared_ptr<CellVolumes> cells = cells_;
      std::shared_ptr<ContactFrame> stress = want_stress ? contacts_ : nullptr;
      vtk_->add_layer(
          "grains",
          [cells, stress](const Simulation& s, VtkMesh& mesh) {
            VtkWriter::grains_mesh(s, mesh);
            if (cells) mesh.point_data.push_back({"cell_volume", 1, cells->at_step(s)});
            if (stress) mesh.point_data.push_back({"stress", 9, stress->grain_stress(s)});
            return true;
          },
          true);
    }
    if (want_contacts) {
      std::shared_ptr<ContactFrame> frame = contacts_;
      vtk_->add_layer(
          "contacts", [frame](const Simulation& s, VtkMesh& mesh) { return contacts_mesh(s, *frame, mesh); }, true);
    }
  }
}

RunOutputs::~RunOutputs() = default;

void RunOutputs::start(Simulation& sim, bool last) {
  // A fresh run writes the frames of step 0. A restart writes those of its step when due or
  // when it is the run's last step: the run it continues may have been killed between the
  // checkpoint and the frames of that step, or while writing them (both writers dropped the
  // frames from the restart step on).
  const long s = sim.current_step();
  const bool fresh = restart_step_ < 0;
  const bool series = series_ && (fresh || last || s % out_.series_every == 0);
  const bool vtk = vtk_ && (fresh || last || s % out_.vtk_every == 0);
  write_frames(sim, series, vtk);
}

void RunOutputs::write_frames(Simulation& sim, bool series, bool vtk) {
  if (contacts_ && (series || vtk)) ContactFrame::prepare(sim);
  if (series) series_->write(sim);
  if (vtk) vtk_->write(sim);
}

std::vector<std::string> RunOutputs::notes() const { return series_ ? series_->notes() : std::vector<std::string>{}; }

void RunOutputs::after_step(Simulation& sim, bool last) {
  const long s = sim.current_step();
  // The run's last step gets every output that is on, once, whether on its interval or not.
  if (schedule_.due(s) || (last && out_.checkpoint_every > 0 && s > 0))
    checkpoints_.push_back(schedule_.write(sim, scene_, extras_));
  write_frames(sim, series_ && (s % out_.series_every == 0 || last), vtk_ && (s % out_.vtk_every == 0 || last));
}

void RunOutputs::finish(Simulation&) {
  if (series_) series_->finish();
}

void RunOutputs::finish_after_failure() {
  if (series_) series_->finish_after_failure();
}

}  // namespace kdem
