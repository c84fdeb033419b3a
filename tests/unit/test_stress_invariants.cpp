// Principal stresses and invariants of known tensors (boundary/stress_invariants.hpp): diagonal
// tensors rotated by known rotations, the isotropic and axisymmetric limits.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>

#include "boundary/stress_invariants.hpp"

using Catch::Approx;
using kdem::stress_invariants;

namespace {

using M3 = std::array<double, 9>;

// R diag(d) R^T with R the rotation by `angle` about the unit axis `u` (Rodrigues).
M3 rotated_diagonal(const std::array<double, 3>& d, const std::array<double, 3>& u, double angle, M3* rot = nullptr) {
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const M3 r = {t * u[0] * u[0] + c,        t * u[0] * u[1] - s * u[2], t * u[0] * u[2] + s * u[1],
                t * u[0] * u[1] + s * u[2], t * u[1] * u[1] + c,        t * u[1] * u[2] - s * u[0],
                t * u[0] * u[2] - s * u[1], t * u[1] * u[2] + s * u[0], t * u[2] * u[2] + c};
  M3 m{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int k = 0; k < 3; ++k) m[3 * a + b] += r[3 * a + k] * d[k] * r[3 * b + k];
  if (rot) *rot = r;
  return m;
}

std::array<double, 3> unit(double x, double y, double z) {
  const double n = std::sqrt(x * x + y * y + z * z);
  return {x / n, y / n, z / n};
}

}  // namespace

TEST_CASE("a rotated diagonal tensor: its principal values, the direction of s1 and p, q, eta, b") {
  M3 r{};
  const auto axis = unit(1, 2, 3);
  const M3 sigma = rotated_diagonal({300e3, 100e3, 200e3}, axis, 0.7, &r);
  const auto inv = stress_invariants(sigma);
  CHECK(inv.principal[0] == Approx(300e3).epsilon(1e-12));
  CHECK(inv.principal[1] == Approx(200e3).epsilon(1e-12));
  CHECK(inv.principal[2] == Approx(100e3).epsilon(1e-12));
  CHECK(inv.p == Approx(200e3).epsilon(1e-14));
  CHECK(inv.q == Approx(std::sqrt(3e10)).epsilon(1e-12));  // sqrt((1e10 + 1e10 + 4e10) / 2)
  CHECK(inv.eta == Approx(std::sqrt(3e10) / 200e3).epsilon(1e-12));
  CHECK(inv.b == Approx(0.5).epsilon(1e-10));
  // s1 lies along R e_x (column 0 of R), with the sign rule: largest component positive.
  std::array<double, 3> e = {r[0], r[3], r[6]};
  int big = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(e[a]) > std::abs(e[big])) big = a;
  const double sign = e[big] < 0 ? -1.0 : 1.0;
  for (int a = 0; a < 3; ++a) CHECK(inv.direction_1[a] == Approx(sign * e[a]).margin(1e-12));
  CHECK(inv.direction_1[big] > 0);
}

TEST_CASE("only the symmetric part counts") {
  M3 sigma = rotated_diagonal({5.0, 2.0, 1.0}, unit(0, 0, 1), 0.3);
  const auto sym = stress_invariants(sigma);
  sigma[1] += 0.25;  // an antisymmetric part
  sigma[3] -= 0.25;
  const auto inv = stress_invariants(sigma);
  for (int a = 0; a < 3; ++a) CHECK(inv.principal[a] == Approx(sym.principal[a]).epsilon(1e-14));
  CHECK(inv.q == Approx(sym.q).epsilon(1e-14));
}

TEST_CASE("isotropic, triaxial compression and extension limits") {
  const auto iso = stress_invariants({100e3, 0, 0, 0, 100e3, 0, 0, 0, 100e3});
  CHECK(iso.p == Approx(100e3));
  CHECK(iso.q == 0.0);
  CHECK(iso.eta == 0.0);
  CHECK(iso.b == 0.0);  // s1 = s3: not defined, reported 0
  // Triaxial compression (s2 = s3): b = 0, q = s1 - s3; along z.
  const auto tc = stress_invariants({100e3, 0, 0, 0, 100e3, 0, 0, 0, 250e3});
  CHECK(tc.q == Approx(150e3).epsilon(1e-14));
  CHECK(tc.b == Approx(0.0).margin(1e-12));
  CHECK(tc.direction_1[2] == Approx(1.0));
  CHECK(tc.eta == Approx(150e3 / 150e3));
  // Triaxial extension (s1 = s2): b = 1.
  const auto te = stress_invariants({250e3, 0, 0, 0, 250e3, 0, 0, 0, 100e3});
  CHECK(te.b == Approx(1.0).epsilon(1e-12));
  CHECK(te.q == Approx(150e3).epsilon(1e-14));
  // Zero stress: nothing divides by zero.
  const auto zero = stress_invariants({});
  CHECK(zero.eta == 0.0);
  CHECK(zero.b == 0.0);
  CHECK(std::isfinite(zero.direction_1[0]));
}
