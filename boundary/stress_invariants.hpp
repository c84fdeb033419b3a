#pragma once
// Invariants of a symmetric 3 x 3 stress tensor (compression positive, Pa), as a lab-test
// paper reports them. Host code (Eigen's self-adjoint eigensolver); no Kokkos.
#include <array>

namespace kdem {

struct StressInvariants {
  // Principal stresses s1 >= s2 >= s3 (Pa).
  std::array<double, 3> principal{};
  // Unit vector along s1. The eigenvector's sign is fixed so that its component of largest
  // magnitude is positive (the first such one on a tie): the same direction on every rank count.
  std::array<double, 3> direction_1{};
  double p = 0;    // mean stress (s1 + s2 + s3) / 3
  double q = 0;    // deviator stress sqrt(3 J2) = sqrt(((s1-s2)^2 + (s2-s3)^2 + (s3-s1)^2) / 2)
  double eta = 0;  // stress ratio q / p (0 where p = 0)
  double b = 0;    // intermediate principal stress ratio (s2 - s3) / (s1 - s3) (0 where s1 = s3)
};

// `sigma` row-major (sigma[3 a + b]); its symmetric part (sigma + sigma^T) / 2 is used. Where
// s1 - s3 <= 1e-12 |s1| the principal directions are not defined: direction_1 is then the
// eigensolver's first vector after the sign rule, and b = 0.
StressInvariants stress_invariants(const std::array<double, 9>& sigma);

}  // namespace kdem
