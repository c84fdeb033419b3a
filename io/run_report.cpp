#include "io/run_report.hpp"

#include <cstdio>
#include <filesystem>

#include "io/number_format.hpp"

namespace fs = std::filesystem;

namespace kdem {

namespace {

// Size of `path`, or of `path`.tmp when only that exists; -1 when neither does.
std::int64_t size_of(const fs::path& path, bool or_tmp) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return static_cast<std::int64_t>(fs::file_size(path, ec));
  if (or_tmp) {
    const fs::path tmp = path.string() + ".tmp";
    if (fs::is_regular_file(tmp, ec)) return static_cast<std::int64_t>(fs::file_size(tmp, ec));
  }
  return -1;
}

}  // namespace

std::vector<OutputFileEntry> run_output_files(const std::string& dir, const std::vector<std::string>& checkpoints) {
  std::vector<OutputFileEntry> files;
  const fs::path d(dir);
  for (const char* name : {"thermo.csv", "signals.csv", "summary.json", "bond_events.csv", "series.h5"}) {
    const std::int64_t b = size_of(d / name, std::string(name) == "bond_events.csv");
    if (b >= 0) files.push_back({name, b, ""});
  }
  for (const std::string& c : checkpoints) {
    const fs::path p(c);
    const std::int64_t b = size_of(p, false);
    if (b >= 0) files.push_back({p.filename().string(), b, ""});
  }
  std::error_code ec;
  if (fs::is_directory(d / "vtk", ec)) {
    std::int64_t bytes = 0, count = 0;
    for (const auto& e : fs::directory_iterator(d / "vtk", ec))
      if (e.is_regular_file(ec)) {
        ++count;
        bytes += static_cast<std::int64_t>(e.file_size(ec));
      }
    files.push_back({"vtk/", bytes, std::to_string(count) + " files"});
  }
  return files;
}

std::string end_reason(const std::vector<PhaseSpec>& specs, const std::vector<PhaseSummary>& phases, long steps_cap) {
  if (phases.empty()) return "run.steps reached (" + std::to_string(steps_cap) + " steps)";
  const PhaseSummary& last = phases.back();
  const std::size_t k = phases.size() - 1;
  const std::string which =
      "phase " + std::to_string(k + 1) + "/" + std::to_string(specs.size()) + " \"" + last.name + "\"";
  if (last.ended_by == "run.steps") return "run.steps (" + std::to_string(steps_cap) + ") reached in " + which;
  std::string s = which + " ended by " + last.ended_by;
  if (last.ended_by == "until" && k < specs.size()) s += " (" + specs[k].until + ")";
  if (last.ended_by == "steps" && k < specs.size()) s += " (" + std::to_string(specs[k].steps) + ")";
  return s;
}

double grain_steps(long first_step, long last_step, std::int64_t grains_first,
                   const std::vector<PhaseSummary>& phases) {
  double total = 0;
  double grains = static_cast<double>(grains_first);
  long from = first_step;
  for (const PhaseSummary& p : phases) {
    if (p.start_step < first_step || p.start_step > last_step) continue;
    total += grains * static_cast<double>(p.start_step - from);
    from = p.start_step;
    grains -= p.grains_removed;  // removed before the phase's first step
  }
  return total + grains * static_cast<double>(last_step - from);
}

std::string run_report(const RunSummary& s, const std::string& dir, long thermo_rows,
                       const std::vector<OutputFileEntry>& files) {
  char buf[512];
  std::string t = "kdem: ended: " + s.end_reason + "\n";
  std::string grains = std::to_string(s.grains_final >= 0 ? s.grains_final : s.grains) + " grains at the end";
  if (s.grains_final >= 0 && s.grains_final != s.grains)
    grains +=
        " (" + std::to_string(s.grains) + " at the start, " + std::to_string(s.grains - s.grains_final) + " removed)";
  std::snprintf(buf, sizeof buf, "; %ld steps in %.3g s, %.3g grain-steps/s\n", s.steps, s.wall_seconds,
                s.particle_steps_per_second);
  t += "kdem: " + grains + buf;
  t += "kdem: wrote " + dir + "/\n";
  for (const OutputFileEntry& f : files) {
    std::string what = f.note;
    if (f.path == "thermo.csv") what = std::to_string(thermo_rows) + " rows";
    what += (what.empty() ? "" : ", ") + format_bytes(static_cast<double>(f.bytes));
    if (f.bytes >= 1024) what += " (" + std::to_string(f.bytes) + " bytes)";
    std::snprintf(buf, sizeof buf, "  %-24s %s\n", f.path.c_str(), what.c_str());
    t += buf;
  }
  return t;
}

}  // namespace kdem
