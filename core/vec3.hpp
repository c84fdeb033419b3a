#pragma once
// A small value type for 3-vectors in kernels (registers, not memory).
#include "core/math.hpp"
#include "core/types.hpp"

namespace kdem {

struct Vec3 {
  real x = 0, y = 0, z = 0;

  KOKKOS_INLINE_FUNCTION Vec3() = default;
  KOKKOS_INLINE_FUNCTION constexpr Vec3(real a, real b, real c) : x(a), y(b), z(c) {}

  KOKKOS_INLINE_FUNCTION real operator[](int d) const { return d == 0 ? x : (d == 1 ? y : z); }
  KOKKOS_INLINE_FUNCTION Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  KOKKOS_INLINE_FUNCTION Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  KOKKOS_INLINE_FUNCTION Vec3& operator*=(real s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
};

KOKKOS_INLINE_FUNCTION Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator*(real s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
KOKKOS_INLINE_FUNCTION Vec3 operator*(const Vec3& a, real s) { return {s * a.x, s * a.y, s * a.z}; }
KOKKOS_INLINE_FUNCTION real dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
KOKKOS_INLINE_FUNCTION Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
KOKKOS_INLINE_FUNCTION real norm2(const Vec3& a) { return dot(a, a); }
KOKKOS_INLINE_FUNCTION real norm(const Vec3& a) { return math::sqrt(dot(a, a)); }

// Row access into an N x 3 view.
template <class V>
KOKKOS_INLINE_FUNCTION Vec3 load(const V& v, int i) {
  return {v(i, 0), v(i, 1), v(i, 2)};
}
template <class V>
KOKKOS_INLINE_FUNCTION void store(const V& v, int i, const Vec3& a) {
  v(i, 0) = a.x;
  v(i, 1) = a.y;
  v(i, 2) = a.z;
}
template <class V>
KOKKOS_INLINE_FUNCTION void add_to(const V& v, int i, const Vec3& a) {
  v(i, 0) += a.x;
  v(i, 1) += a.y;
  v(i, 2) += a.z;
}

}  // namespace kdem
