#include "io/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace kdem {

Progress::Progress(long first_step, long last_step, long grains, bool enabled, double delay_seconds,
                   std::FILE* stream)
    : first_(first_step), last_(last_step), grains_(grains), enabled_(enabled), delay_(delay_seconds),
      stream_(stream) {
  tty_ = enabled_ && isatty(fileno(stream_));
  start_ = clock::now();
  last_print_ = start_;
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

std::string Progress::line(long step, long first, long last, long grains, double elapsed) {
  const long total = last - first;
  const long done = step - first;
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const double rate = elapsed > 0 ? static_cast<double>(done) * static_cast<double>(grains) / elapsed : 0.0;
  const double eta = done > 0 ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : -1.0;
  char buf[256];
  std::snprintf(buf, sizeof buf, "kdem: step %ld/%ld (%.1f%%)  %.3g grain-steps/s  elapsed %s  ETA %s", step, last,
                100.0 * frac, rate, format_duration(elapsed).c_str(), format_duration(eta).c_str());
  return buf;
}

void Progress::print(long step, bool final_line) {
  const double elapsed = std::chrono::duration<double>(clock::now() - start_).count();
  std::string s = line(step, first_, last_, grains_, elapsed);
  if (tty_) {
    std::string padded = s;
    if (padded.size() < last_len_) padded.append(last_len_ - padded.size(), ' ');
    std::fprintf(stream_, "\r%s%s", padded.c_str(), final_line ? "\n" : "");
    last_len_ = s.size();
  } else {
    std::fprintf(stream_, "%s\n", s.c_str());
  }
  std::fflush(stream_);
  printed_ = true;
}

void Progress::update(long step) {
  if (!enabled_) return;
  const auto now = clock::now();
  const double since_start = std::chrono::duration<double>(now - start_).count();
  if (since_start < delay_) return;
  const double since_print = std::chrono::duration<double>(now - last_print_).count();
  const double period = tty_ ? 1.0 : 10.0;
  if (printed_ && since_print < period) return;
  last_print_ = now;
  print(step, false);
}

void Progress::finish(long step) {
  if (!enabled_ || !printed_) return;
  print(step, true);
}

}  // namespace kdem
