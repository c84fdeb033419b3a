#pragma once
// Shared helpers of the Laguerre/membrane tests: random polydisperse point sets and a host
// wrapper around LaguerreTessellator.
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "boundary/laguerre_tessellation.hpp"
#include "core/types.hpp"

namespace kdem::lagtest {

struct Points {
  std::vector<real> x, y, z, r;
  std::size_t size() const { return r.size(); }
  void push(real a, real b, real c, real rad) {
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
    r.push_back(rad);
  }
};

// Random sequential addition of non-overlapping spheres in [0, L]^3 (centres at least r from the
// faces), radii uniform in [r_min, r_max], the larger ones placed first (so the size ratio is
// reached); stops at `n` grains or when `max_tries` placements in a row fail.
inline Points random_packing(int n, real L, real r_min, real r_max, std::uint64_t seed, bool overlap_allowed = false) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(0, 1);
  std::vector<real> radii(n);
  for (auto& r : radii) r = r_min + (r_max - r_min) * u(rng);
  std::sort(radii.begin(), radii.end(), [](real a, real b) { return a > b; });
  Points p;
  // Grid of cells of size 2 r_max for overlap checks.
  const real h = 2 * r_max;
  const int nc = std::max(1, static_cast<int>(L / h));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(nc) * nc * nc);
  auto cell = [&](real v) { return std::min(nc - 1, std::max(0, static_cast<int>(v / L * nc))); };
  for (int k = 0; k < n; ++k) {
    const real r = radii[k];
    for (int attempt = 0; attempt < 20000; ++attempt) {
      const real a = r + (L - 2 * r) * u(rng), b = r + (L - 2 * r) * u(rng), c = r + (L - 2 * r) * u(rng);
      bool ok = true;
      if (!overlap_allowed) {
        const int ca = cell(a), cb = cell(b), cc = cell(c);
        for (int dz = -1; dz <= 1 && ok; ++dz)
          for (int dy = -1; dy <= 1 && ok; ++dy)
            for (int dx = -1; dx <= 1 && ok; ++dx) {
              const int ix = ca + dx, iy = cb + dy, iz = cc + dz;
              if (ix < 0 || iy < 0 || iz < 0 || ix >= nc || iy >= nc || iz >= nc) continue;
              for (int j : grid[(static_cast<std::size_t>(iz) * nc + iy) * nc + ix]) {
                const real ex = p.x[j] - a, ey = p.y[j] - b, ez = p.z[j] - c;
                const real s = p.r[j] + r;
                if (ex * ex + ey * ey + ez * ez < s * s) {
                  ok = false;
                  break;
                }
              }
            }
      }
      if (!ok) continue;
      grid[(static_cast<std::size_t>(cell(c)) * nc + cell(b)) * nc + cell(a)].push_back(static_cast<int>(p.size()));
      p.push(a, b, c, r);
      break;
    }
  }
  return p;
}

struct HostCells {
  std::vector<real> volume, area;
  std::vector<int> n_faces, sides, status;
  // faces per cell: (neighbour, area, normal)
  std::vector<std::vector<int>> nbr;
  std::vector<std::vector<real>> farea;
  std::vector<std::vector<std::array<real, 3>>> fnormal;
  Tessellation raw;
};

inline void to_device(const Points& p, VecView& x, RealView& r) {
  const int n = static_cast<int>(p.size());
  x = VecView("x", n);
  r = RealView("r", n);
  auto hx = Kokkos::create_mirror_view(x);
  auto hr = Kokkos::create_mirror_view(r);
  for (int i = 0; i < n; ++i) {
    hx(i, 0) = p.x[i];
    hx(i, 1) = p.y[i];
    hx(i, 2) = p.z[i];
    hr(i) = p.r[i];
  }
  Kokkos::deep_copy(x, hx);
  Kokkos::deep_copy(r, hr);
}

inline HostCells tessellate(const Points& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi,
                            bool faces = true, bool stop_when_interior = false) {
  TessellationInput in;
  to_device(p, in.x, in.radius);
  in.n_points = in.n_cells = static_cast<int>(p.size());
  in.lo = lo;
  in.hi = hi;
  TessellationOptions opt;
  opt.faces = faces ? TessellationOptions::Faces::all : TessellationOptions::Faces::none;
  opt.stop_when_interior = stop_when_interior;
  LaguerreTessellator tess;
  HostCells h;
  tess.compute(in, opt, h.raw);
  const int n = in.n_cells;
  auto cp = [&](auto& dst, auto view) {
    auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), view);
    dst.assign(hv.data(), hv.data() + n);
  };
  cp(h.volume, h.raw.volume);
  cp(h.area, h.raw.area);
  cp(h.n_faces, h.raw.n_faces);
  cp(h.sides, h.raw.sides);
  cp(h.status, h.raw.status);
  if (faces) {
    auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), h.raw.face_offset);
    auto cnt = Kokkos::create_mirror_view_and_copy(HostSpace(), h.raw.face_count);
    auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), h.raw.face_neighbor);
    auto fa = Kokkos::create_mirror_view_and_copy(HostSpace(), h.raw.face_area);
    auto fn = Kokkos::create_mirror_view_and_copy(HostSpace(), h.raw.face_normal);
    h.nbr.resize(n);
    h.farea.resize(n);
    h.fnormal.resize(n);
    for (int k = 0; k < n; ++k)
      for (int q = off(k); q < off(k) + cnt(k); ++q) {
        h.nbr[k].push_back(nb(q));
        h.farea[k].push_back(fa(q));
        h.fnormal[k].push_back({fn(q, 0), fn(q, 1), fn(q, 2)});
      }
  }
  return h;
}

}  // namespace kdem::lagtest
