#pragma once
// Error types. Their exit codes are part of the command-line contract (SCENES.md):
// 2 = bad input, 3 = numerical failure.
#include <stdexcept>
#include <string>

namespace kdem {

// Bad input: a scene key, a grain file, a checkpoint. The message names file, line and key.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  static constexpr int exit_code = 2;
};

// Numerical failure during a run (NaN/Inf, overlap limit, dt above critical, grain lost).
// The message names the step and the grain tags involved.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  static constexpr int exit_code = 3;
};

}  // namespace kdem
