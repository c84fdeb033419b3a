#include "io/run_outputs.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "core/error.hpp"
#include "io/cell_volume.hpp"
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
  std::snprintf(buf, sizeof buf, "%016llx-%s-%ld", static_cast<unsigned long long>(h), when,
                static_cast<long>(pid));
  return buf;
}

std::string run_identity(const RunStart& start, const Scene& scene, const std::vector<std::string>& overrides,
                         const Comm& comm) {
  if (start.step >= 0 && !start.info.run_id.empty()) return start.info.run_id;
  const std::int64_t t = comm.max(static_cast<std::int64_t>(std::time(nullptr)));
  const std::int64_t pid = comm.sum(comm.is_root() ? static_cast<std::int64_t>(getpid()) : std::int64_t{0});
  return new_run_id(scene.source_text, overrides, t, pid);
}

ContinuedThermo continued_thermo(const RunStart& start, const std::string& dir, const std::vector<std::string>& columns) {
  ContinuedThermo c;
  if (start.step < 0) return c;
  std::error_code ec;
  const std::filesystem::path from = std::filesystem::path(start.info.path).parent_path();
  if (!std::filesystem::equivalent(from.empty() ? std::filesystem::path(".") : from, dir, ec)) return c;
  c.continued = ThermoLog::earlier_rows(dir, columns, start.step, c.rows, c.has_step);
  return c;
}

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
  for (const auto& field : out_.series_fields)
    if (field == "cell_volume") cells_ = std::make_shared<CellVolumes>();
  if (out_.series_every > 0)
    series_ = std::make_unique<SeriesWriter>(out_.dir, out_.series_fields, sim.comm(), restart_step, cells_, run_id);
  if (out_.vtk_every > 0) {
    vtk_ = std::make_unique<VtkWriter>(out_.dir, sim, restart_step);
    if (cells_) {
      std::shared_ptr<CellVolumes> cells = cells_;
      vtk_->add_layer(
          "grains",
          [cells](const Simulation& s, VtkMesh& mesh) {
            VtkWriter::grains_mesh(s, mesh);
            const std::vector<double>& v = cells->at_step(s);
            mesh.point_data.push_back({"cell_volume", 1, v});
            return true;
          },
          true);
    }
  }
}

RunOutputs::~RunOutputs() = default;

void RunOutputs::start(Simulation& sim) {
  // A fresh run writes the frames of step 0. A restart writes those of its step when due: the
  // run it continues may have been killed between the checkpoint and the frames of that step,
  // or while writing them (the series writer dropped that frame; a VTK frame is replaced).
  const long s = sim.current_step();
  const bool fresh = restart_step_ < 0;
  if (series_ && (fresh || s % out_.series_every == 0)) series_->write(sim);
  if (vtk_ && (fresh || s % out_.vtk_every == 0)) vtk_->write(sim);
}

std::vector<std::string> RunOutputs::notes() const {
  return series_ ? series_->notes() : std::vector<std::string>{};
}

void RunOutputs::after_step(Simulation& sim) {
  const long s = sim.current_step();
  if (schedule_.due(s)) checkpoints_.push_back(schedule_.write(sim, scene_, extras_));
  if (series_ && s % out_.series_every == 0) series_->write(sim);
  if (vtk_ && s % out_.vtk_every == 0) vtk_->write(sim);
}

void RunOutputs::finish(Simulation&) {
  if (series_) series_->finish();
}

void RunOutputs::finish_after_failure() {
  if (series_) series_->finish_after_failure();
}

}  // namespace kdem
