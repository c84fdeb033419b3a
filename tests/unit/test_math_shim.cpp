// The math shim and Vec3 evaluated inside kernels on the default execution space, against
// values known exactly, plus the generated config header. Proves the test framework: Kokkos is
// initialised by the listener, kernels run, and a wrong result fails.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <Kokkos_Core.hpp>

#include <cstdio>
#include <string>

#include "core/kdem_config.hpp"
#include "core/kdem_git_hash.hpp"
#include "core/math.hpp"
#include "core/vec3.hpp"
#include "io/checkpoint.hpp"
#if KDEM_HAVE_MPI
#include <mpi.h>
#endif

using namespace kdem;

TEST_CASE("Kokkos is initialised by the listener", "[framework]") {
  REQUIRE(Kokkos::is_initialized());
  REQUIRE(ExecSpace().concurrency() >= 1);
}

TEST_CASE("math shim on the device", "[math]") {
  // sum over i of sqrt(i^2) == sum of i; cbrt(i^3) == i; exp(log(i)) == i.
  const int n = 1000;
  real s_sqrt = 0, s_cbrt = 0, s_explog = 0;
  Kokkos::parallel_reduce(
      "kdem::tests::math_sqrt", Kokkos::RangePolicy<ExecSpace>(1, n + 1),
      KOKKOS_LAMBDA(const int i, real& acc) {
        const real x = static_cast<real>(i);
        acc += math::sqrt(x * x);
      },
      s_sqrt);
  Kokkos::parallel_reduce(
      "kdem::tests::math_cbrt", Kokkos::RangePolicy<ExecSpace>(1, n + 1),
      KOKKOS_LAMBDA(const int i, real& acc) {
        const real x = static_cast<real>(i);
        acc += math::cbrt(x * x * x);
      },
      s_cbrt);
  Kokkos::parallel_reduce(
      "kdem::tests::math_exp_log", Kokkos::RangePolicy<ExecSpace>(1, n + 1),
      KOKKOS_LAMBDA(const int i, real& acc) { acc += math::exp(math::log(static_cast<real>(i))); }, s_explog);
  const real expected = 0.5 * n * (n + 1);
  CHECK(s_sqrt == expected);  // sqrt of a perfect square is exact in IEEE arithmetic
  CHECK(s_cbrt == Catch::Approx(expected).epsilon(1e-12));
  CHECK(s_explog == Catch::Approx(expected).epsilon(1e-12));
  CHECK(math::abs(-2.5) == 2.5);
  CHECK(math::min(1.0, -1.0) == -1.0);
  CHECK(math::max(1.0, -1.0) == 1.0);
  CHECK(math::floor(-0.5) == -1.0);
  CHECK_FALSE(math::isfinite(1.0 / math::sqrt(0.0)));
}

TEST_CASE("Vec3 cross and dot on the device", "[vec3]") {
  // a_i = (i, 1, 0), b = (0, 0, 1): a x b = (1, -i, 0); (a x b).a = 0; |a x b|^2 = 1 + i^2.
  const int n = 200;
  real s_dot = 0, s_norm2 = 0, s_orth = 0;
  Kokkos::parallel_reduce(
      "kdem::tests::vec3_dot", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, real& acc) {
        const Vec3 c = cross(Vec3(static_cast<real>(i), 1, 0), Vec3(0, 0, 1));
        acc += dot(c, Vec3(1, 0, 0));  // 1 each
      },
      s_dot);
  Kokkos::parallel_reduce(
      "kdem::tests::vec3_norm2", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, real& acc) {
        acc += norm2(cross(Vec3(static_cast<real>(i), 1, 0), Vec3(0, 0, 1)));  // 1 + i^2
      },
      s_norm2);
  Kokkos::parallel_reduce(
      "kdem::tests::vec3_orthogonal", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, real& acc) {
        const Vec3 a(static_cast<real>(i), 1, 0), b(0, 0, 1);
        const Vec3 c = cross(a, b);
        acc += math::abs(dot(c, a)) + math::abs(dot(c, b));  // 0
      },
      s_orth);
  CHECK(s_dot == real(n));
  // sum_{i<n} (1 + i^2) = n + (n-1) n (2n-1) / 6
  CHECK(s_norm2 == real(n) + real(n - 1) * n * (2 * n - 1) / 6);
  CHECK(s_orth == 0);
  const Vec3 e = cross(Vec3(1, 0, 0), Vec3(0, 1, 0));
  CHECK(e.x == 0);
  CHECK(e.y == 0);
  CHECK(e.z == 1);
  CHECK(norm(Vec3(3, 4, 12)) == 13);
}

TEST_CASE("generated config header agrees with what was built", "[config]") {
  // The version string is the three numbers.
  CHECK(std::string(KDEM_VERSION) == std::to_string(KDEM_VERSION_MAJOR) + "." + std::to_string(KDEM_VERSION_MINOR) +
                                         "." + std::to_string(KDEM_VERSION_PATCH));
  // The Kokkos version recorded at configure time is the one whose headers this unit compiles
  // against (KOKKOS_VERSION = major * 10000 + minor * 100 + patch).
  int major = -1, minor = -1, patch = -1;
  REQUIRE(std::sscanf(KDEM_KOKKOS_VERSION_BUILT, "%d.%d.%d", &major, &minor, &patch) == 3);
  CHECK(major * 10000 + minor * 100 + patch == KOKKOS_VERSION);
  // HDF5 compiled in <=> checkpoints can be written.
  CHECK(static_cast<bool>(KDEM_HAVE_HDF5) == kdem::checkpoints_available());
#if KDEM_HAVE_MPI
  // MPI compiled in: its header is reachable and a standard version.
  CHECK(MPI_VERSION >= 2);
#endif
  // The hash: git's 12-digit short form, or "unknown" outside a checkout.
  const std::string hash = KDEM_GIT_HASH;
  CHECK((hash == "unknown" || (hash.size() == 12 && hash.find_first_not_of("0123456789abcdef") == std::string::npos)));
}
