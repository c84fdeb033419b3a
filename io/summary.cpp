#include "io/summary.hpp"

#include <sys/resource.h>

#include "io/json_writer.hpp"
#include "io/output_file.hpp"

namespace kdem {

std::int64_t peak_rss_bytes() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return static_cast<std::int64_t>(ru.ru_maxrss) * 1024;  // Linux: kilobytes
}

std::string summary_json(const RunSummary& s) {
  JsonWriter w;
  w.begin_object();
  w.key("kdem_version").value(s.kdem_version);
  if (!s.git_hash.empty()) w.key("git_hash").value(s.git_hash);
  w.key("status").value(s.status);
  if (!s.error.empty()) w.key("error").value(s.error);
  w.key("scene").value(s.scene);
  w.key("backend").value(s.backend);
  w.key("threads").value(s.threads);
  w.key("ranks").value(s.ranks);
  w.key("grid").begin_array();
  for (int g : s.grid) w.value(g);
  w.end_array();
  w.key("grains").value(s.grains);
  if (s.grains_final >= 0) w.key("grains_final").value(s.grains_final);
  w.key("steps").value(s.steps);
  w.key("steps_requested").value(s.steps_requested);
  w.key("dt").value(s.dt);
  w.key("critical_dt").value(s.critical_dt);
  w.key("critical_dt_basis").value(s.critical_dt_basis);
  w.key("setup_seconds").value(s.setup_seconds);
  w.key("wall_seconds").value(s.wall_seconds);
  w.key("particle_steps_per_second").value(s.particle_steps_per_second);
  w.key("peak_memory_bytes").value(s.peak_memory_bytes);
  w.key("peak_memory_source").value("getrusage ru_maxrss (whole process, host memory)");
  w.key("simulation_memory_bytes").value(s.simulation_memory_bytes);
  w.key("memory_bytes_per_grain")
      .value(s.grains > 0 ? static_cast<double>(s.simulation_memory_bytes) / static_cast<double>(s.grains) : 0.0);
  w.key("rebuilds").value(s.rebuilds);
  if (!s.end_reason.empty()) w.key("end_reason").value(s.end_reason);
  w.key("files").begin_array();
  for (const auto& f : s.files) {
    w.begin_object();
    w.key("path").value(f.path);
    w.key("bytes").value(f.bytes);
    w.end_object();
  }
  w.end_array();
  w.key("stages").begin_array();
  for (const auto& st : s.stages) w.value(st);
  w.end_array();
  if (!s.phases.empty()) {
    w.key("phases").begin_array();
    for (const auto& ph : s.phases) {
      w.begin_object();
      w.key("name").value(ph.name);
      w.key("start_step").value(ph.start_step);
      w.key("end_step").value(ph.end_step);
      w.key("start_time").value(ph.start_time);
      w.key("end_time").value(ph.end_time);
      w.key("ended_by").value(ph.ended_by);
      w.key("grains_removed").value(ph.grains_removed);
      w.end_object();
    }
    w.end_array();
  }
  w.key("final").begin_object();
  for (const auto& kv : s.final_thermo) w.key(kv.first).value(kv.second);
  w.end_object();
  w.end_object();
  return w.str();
}

void write_summary(const std::string& path, const RunSummary& s) { write_file_atomic(path, summary_json(s)); }

}  // namespace kdem
