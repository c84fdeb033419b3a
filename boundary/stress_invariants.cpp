#include "boundary/stress_invariants.hpp"

// Host code only: in a CUDA build this file still goes through nvcc (every kdem unit does), where
// Eigen would mark its functions __host__ __device__ and warn about its constexpr helpers.
#define EIGEN_NO_CUDA
#include <Eigen/Eigenvalues>

#include <cmath>

namespace kdem {

StressInvariants stress_invariants(const std::array<double, 9>& sigma) {
  Eigen::Matrix3d m;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) m(a, c) = 0.5 * (sigma[3 * a + c] + sigma[3 * c + a]);
  // compute() (Jacobi/QL iterations) rather than computeDirect(): accurate to round-off also
  // for nearly equal principal values.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(m, Eigen::ComputeEigenvectors);
  const Eigen::Vector3d ev = solver.eigenvalues();  // ascending
  StressInvariants r;
  r.principal = {ev(2), ev(1), ev(0)};
  Eigen::Vector3d d = solver.eigenvectors().col(2);
  int big = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(d(a)) > std::abs(d(big))) big = a;
  if (d(big) < 0) d = -d;
  r.direction_1 = {d(0), d(1), d(2)};
  const double s1 = ev(2), s2 = ev(1), s3 = ev(0);
  r.p = m.trace() / 3.0;
  // From the tensor's deviator (not the eigenvalues): exact for a tensor already diagonal.
  const Eigen::Matrix3d dev = m - r.p * Eigen::Matrix3d::Identity();
  r.q = std::sqrt(1.5 * dev.cwiseProduct(dev).sum());
  r.eta = r.p != 0 ? r.q / r.p : 0.0;
  const double spread = s1 - s3;
  r.b = spread > 1e-12 * std::abs(s1) && spread > 0 ? (s2 - s3) / spread : 0.0;
  return r;
}

}  // namespace kdem
