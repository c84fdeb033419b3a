#pragma once
// Portable math shim: Kokkos 3.4 has its math functions in Kokkos::Experimental, Kokkos 4+
// in Kokkos::, and Kokkos 5 removed the Experimental ones. Every kernel calls kdem::math::.
#include <Kokkos_Core.hpp>

#include "core/types.hpp"

#if KOKKOS_VERSION >= 30700
#define KDEM_KOKKOS_MATH Kokkos
#else
#define KDEM_KOKKOS_MATH Kokkos::Experimental
#endif

namespace kdem::math {

KOKKOS_INLINE_FUNCTION real sqrt(real x) { return KDEM_KOKKOS_MATH::sqrt(x); }
KOKKOS_INLINE_FUNCTION real cbrt(real x) { return KDEM_KOKKOS_MATH::cbrt(x); }
KOKKOS_INLINE_FUNCTION real pow(real x, real y) { return KDEM_KOKKOS_MATH::pow(x, y); }
KOKKOS_INLINE_FUNCTION real exp(real x) { return KDEM_KOKKOS_MATH::exp(x); }
KOKKOS_INLINE_FUNCTION real log(real x) { return KDEM_KOKKOS_MATH::log(x); }
KOKKOS_INLINE_FUNCTION real abs(real x) { return x < real(0) ? -x : x; }
KOKKOS_INLINE_FUNCTION real floor(real x) { return KDEM_KOKKOS_MATH::floor(x); }
KOKKOS_INLINE_FUNCTION bool isfinite(real x) { return KDEM_KOKKOS_MATH::isfinite(x); }
KOKKOS_INLINE_FUNCTION real min(real a, real b) { return a < b ? a : b; }
KOKKOS_INLINE_FUNCTION real max(real a, real b) { return a > b ? a : b; }
KOKKOS_INLINE_FUNCTION int imin(int a, int b) { return a < b ? a : b; }
KOKKOS_INLINE_FUNCTION int imax(int a, int b) { return a > b ? a : b; }

constexpr real pi = 3.14159265358979323846;

}  // namespace kdem::math
