#include "io/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "io/number_format.hpp"

namespace kdem {

namespace {

std::string percent(long done, long total) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%",
                total > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total) : 100.0);
  return buf;
}

// Seconds left at the rate so far; negative (shown "?") before the first step.
double eta(double elapsed, long done, long total) {
  return done > 0 ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : -1.0;
}

double rate(long steps, long grains, double seconds) {
  return seconds > 0 ? static_cast<double>(steps) * static_cast<double>(grains) / seconds : 0.0;
}

}  // namespace

Progress::Progress(long first_step, long last_step, long grains, bool enabled, double delay_seconds, std::FILE* stream,
                   double log_interval)
    : first_(first_step),
      last_(last_step),
      grains_(grains),
      enabled_(enabled),
      delay_(delay_seconds),
      log_interval_(log_interval),
      stream_(stream) {
  tty_ = enabled_ && isatty(fileno(stream_));
  start_ = clock::now();
  last_print_ = start_;
  watch_step_ = first_;
  watch_time_ = start_;
  phase_clock_ = start_;
}

double Progress::seconds_since(clock::time_point t) const {
  return std::chrono::duration<double>(clock::now() - t).count();
}

std::string Progress::format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = static_cast<long>(std::lround(s));
  char buf[64];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

std::string Progress::line(const LineInput& in) {
  std::string s = "kdem: ";
  double r = 0;
  if (in.phase >= 0) {
    s += "phase " + std::to_string(in.phase + 1) + "/" + std::to_string(in.phase_count) + " " + in.phase_name + ": ";
    if (in.phase_until) {
      s += std::to_string(in.phase_taken) + " steps (<= " + std::to_string(in.phase_steps) + ")";
      if (!in.until_text.empty()) s += ", until " + in.until_text;
    } else {
      // The ETA counts the phase's steps left at its rate since it was first seen.
      const long left = in.phase_steps - in.phase_taken;
      const double e =
          in.phase_done > 0 ? in.phase_elapsed * static_cast<double>(left) / static_cast<double>(in.phase_done) : -1.0;
      s += std::to_string(in.phase_taken) + "/" + std::to_string(in.phase_steps) + " steps (" +
           percent(in.phase_taken, in.phase_steps) + "), ETA " + format_duration(e);
    }
    r = rate(in.phase_done, in.grains, in.phase_elapsed);
    s += " | step " + std::to_string(in.step) + ", elapsed " + format_duration(in.elapsed);
  } else {
    const long done = in.step - in.first, total = in.last - in.first;
    s += "step " + std::to_string(in.step) + "/" + std::to_string(in.last) + " (" + percent(done, total) + "), ETA " +
         format_duration(eta(in.elapsed, done, total));
    r = rate(done, in.grains, in.elapsed);
    s += " | elapsed " + format_duration(in.elapsed);
  }
  s += ", " + format_short(r) + " grain-steps/s";
  if (!in.physics.empty()) s += " | " + in.physics;
  return s;
}

void Progress::set_phases(const std::vector<PhaseSpec>& phases, const std::vector<std::string>& thermo_columns,
                          const std::vector<PhaseRecord>& records_so_far, const SceneVariables& scene_vars) {
  phases_ = phases;
  until_.clear();
  for (const auto& p : phases_) until_.emplace_back(p.until, thermo_columns, scene_vars);
  started_ = records_so_far.size();
  ended_ = 0;
  while (ended_ < records_so_far.size() && !records_so_far[ended_].reason.empty()) ++ended_;
  if (ended_ < started_) {  // a restart inside a phase: watched from the first step
    phase_start_step_ = records_so_far[ended_].start_step;
    phase_start_time_ = records_so_far[ended_].start_time;
  }
}

void Progress::row(const ThermoValues& r) {
  if (!enabled_) return;
  last_row_ = r;
  columns_.capture(r);
}

std::string Progress::until_values(std::size_t k) const {
  if (k >= until_.size() || until_[k].empty()) return "";
  double step = 0, time = 0;
  for (const auto& kv : last_row_) {
    if (kv.first == "step") step = kv.second;
    if (kv.first == "time") time = kv.second;
  }
  return until_[k].format(last_row_, time - phase_start_time_, step - static_cast<double>(phase_start_step_));
}

void Progress::out(const std::string& text, bool progress_line) {
  std::string s;
  if (!tty_) {
    s = text + "\n";
  } else if (progress_line) {
    std::string t = text;
    struct winsize ws {};
    if (ioctl(fileno(stream_), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 1 && t.size() >= ws.ws_col) t.resize(ws.ws_col - 1);
    s = "\r" + t;
    if (t.size() < shown_len_) s.append(shown_len_ - t.size(), ' ');
    shown_len_ = t.size();
  } else {
    if (shown_len_ > 0) s = "\r" + std::string(shown_len_, ' ') + "\r";
    s += text + "\n";
    shown_len_ = 0;
  }
  std::fputs(s.c_str(), stream_);
  std::fflush(stream_);
}

void Progress::phase_started(std::size_t k, const PhaseRecord& r, long step) {
  const PhaseSpec* p = k < phases_.size() ? &phases_[k] : nullptr;
  std::string s = "kdem: phase " + std::to_string(k + 1) + "/" + std::to_string(phases_.size()) + " " + r.name +
                  ": starts at step " + std::to_string(r.start_step) + " (t = " + format_short(r.start_time) + " s)";
  if (p) {
    s += ", at most " + std::to_string(p->steps) + " steps";
    if (!p->until.empty()) s += ", until " + p->until;
  }
  if (r.grains_removed) s += ", " + std::to_string(r.grains_removed) + " grains removed";
  if (r.bonds_installed) s += ", " + std::to_string(r.bonds_installed) + " bonds installed";
  out(s, false);
  grains_ -= r.grains_removed;
  phase_start_step_ = r.start_step;
  phase_start_time_ = r.start_time;
  watch_step_ = step;
  watch_time_ = clock::now();
  phase_clock_ = watch_time_;
  phase_seen_start_ = true;
}

void Progress::phase_ended(std::size_t k, const PhaseRecord& r) {
  std::string why = r.reason.empty() ? "run.steps reached" : "ended by " + r.reason;
  if (r.reason == "until") {
    const std::string v = until_values(k);
    if (!v.empty()) why += ": " + v;
  }
  std::string s = "kdem: phase " + r.name + ": steps " + std::to_string(r.start_step) + " to " +
                  std::to_string(r.end_step) + " (" + why +
                  (r.grains_removed ? ", " + std::to_string(r.grains_removed) + " grains removed" : "") +
                  (r.bonds_installed ? ", " + std::to_string(r.bonds_installed) + " bonds installed" : "") + ")";
  if (phase_seen_start_) s += " in " + format_duration(seconds_since(phase_clock_));
  out(s, false);
  phase_seen_start_ = false;
}

void Progress::announce(long step, const std::vector<PhaseRecord>& records, bool final_records) {
  for (std::size_t i = std::min(started_, ended_); i < records.size(); ++i) {
    if (i >= started_) {
      phase_started(i, records[i], step);
      started_ = i + 1;
    }
    if (i == ended_ && (final_records || !records[i].reason.empty())) {
      phase_ended(i, records[i]);
      ended_ = i + 1;
    }
  }
}

void Progress::print_progress(long step) {
  LineInput in;
  in.step = step;
  in.first = first_;
  in.last = last_;
  in.grains = grains_;
  in.elapsed = seconds_since(start_);
  in.physics = columns_.text();
  if (!phases_.empty()) {
    if (started_ == ended_ || started_ == 0) return;  // between phases: the next line is a phase line
    const std::size_t k = started_ - 1;
    const PhaseSpec& p = phases_[k];
    in.phase = static_cast<int>(k);
    in.phase_count = static_cast<int>(phases_.size());
    in.phase_name = p.name;
    in.phase_taken = step - phase_start_step_;
    in.phase_steps = std::min(p.steps, last_ - phase_start_step_);
    in.phase_done = step - watch_step_;
    in.phase_elapsed = seconds_since(watch_time_);
    in.phase_until = !p.until.empty();
    in.until_text = until_values(k);
    if (in.until_text.empty() && in.phase_until) in.until_text = "\"" + p.until + "\"";
  }
  out(line(in), tty_);
  printed_ = true;
}

void Progress::update(long step, const std::vector<PhaseRecord>& records) {
  if (!enabled_) return;
  if (records.size() != started_ || (ended_ < records.size() && !records[ended_].reason.empty()))
    announce(step, records, false);
  const auto now = clock::now();
  if (std::chrono::duration<double>(now - start_).count() < delay_) return;
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  if (printed_ && since_print < (tty_ ? 1.0 : log_interval_)) return;
  last_print_ = now;
  print_progress(step);
}

void Progress::finish(long step, const std::vector<PhaseRecord>& records) {
  if (!enabled_) return;
  announce(step, records, true);
  abandon();
}

void Progress::abandon() {
  if (!enabled_ || !tty_ || shown_len_ == 0) return;
  const std::string s = "\r" + std::string(shown_len_, ' ') + "\r";
  std::fputs(s.c_str(), stream_);
  std::fflush(stream_);
  shown_len_ = 0;
}

}  // namespace kdem
