#pragma once
// Portable random numbers for the grain generator: std::mt19937_64's sequence is fixed by the
// standard; the distributions are not, so the transforms are kdem's own and give the same
// values on every platform.
#include <cmath>
#include <cstdint>
#include <random>

#include "core/math.hpp"

namespace kdem {

class PortableRng {
 public:
  explicit PortableRng(std::uint64_t seed) : eng_(seed) {}
  double uniform() { return static_cast<double>(eng_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double open_uniform() {  // (0, 1)
    double u = uniform();
    while (u <= 0.0) u = uniform();
    return u;
  }
  double normal() {  // Box-Muller, one value per call
    const double u1 = open_uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::pi * u2);
  }
  // An index in [0, n) (n >= 1), uniform up to 2^-53 relative.
  std::uint64_t index(std::uint64_t n) {
    const auto k = static_cast<std::uint64_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1;
  }

 private:
  std::mt19937_64 eng_;
};

}  // namespace kdem
