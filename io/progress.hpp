#pragma once
// A progress line with ETA on stderr. Silent for the first `delay` seconds (short runs print
// nothing), then at most one update per second: rewritten in place on a terminal, one line
// every 10 s otherwise (log files stay readable).
#include <chrono>
#include <cstdio>
#include <string>

namespace kdem {

class Progress {
 public:
  Progress(long first_step, long last_step, long grains, bool enabled, double delay_seconds = 2.0,
           std::FILE* stream = stderr);
  // Cheap to call every step: reads the clock, prints only when due.
  void update(long step);
  // Ends the line (on a terminal) if anything was printed.
  void finish(long step);

  // The text of one line, for tests: "step 100/1000 (10.0%)  2.1e+05 grain-steps/s  ETA 0:42".
  static std::string line(long step, long first, long last, long grains, double elapsed_s);
  static std::string format_duration(double seconds);  // "1:02:03", "4:05", "0:07"

 private:
  using clock = std::chrono::steady_clock;
  void print(long step, bool final_line);
  long first_, last_, grains_;
  bool enabled_;
  bool tty_ = false;
  bool printed_ = false;
  double delay_;
  std::FILE* stream_;
  clock::time_point start_;
  clock::time_point last_print_;
  std::size_t last_len_ = 0;
};

}  // namespace kdem
