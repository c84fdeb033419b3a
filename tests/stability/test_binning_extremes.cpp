// Neighbour list completeness at extreme size ratios (1:10, 1:50) and for grains placed exactly
// on bin boundaries, against a brute-force O(N^2) search; the bin count stays bounded by the
// box volume over the bin volume (the largest grain sets the bin size).
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"

using namespace kdem;

namespace {

real min_image(real d, real L, bool periodic) {
  if (!periodic) return d;
  if (d > L / 2) return d - L;
  if (d < -L / 2) return d + L;
  return d;
}

void check(const GrainSet& g, const DomainSettings& ds, real reach) {
  real rmax = 0;
  for (real r : g.radius) rmax = std::max(rmax, r);
  Particles p;
  load_grains(p, g, {1000.0});
  const real width = 2 * rmax + reach;
  Domain domain(ds);
  domain.check_width(width);
  domain.build_ghosts(p, width);
  NeighborList list;
  list.build(p, domain, reach, width);

  std::set<std::pair<tag_t, tag_t>> expected;
  const int n = static_cast<int>(g.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const real dx = min_image(g.x[i] - g.x[j], ds.hi[0] - ds.lo[0], ds.periodic[0]);
      const real dy = min_image(g.y[i] - g.y[j], ds.hi[1] - ds.lo[1], ds.periodic[1]);
      const real dz = min_image(g.z[i] - g.z[j], ds.hi[2] - ds.lo[2], ds.periodic[2]);
      const real cut = g.radius[i] + g.radius[j] + reach;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        expected.insert({std::min(g.tag[i], g.tag[j]), std::max(g.tag[i], g.tag[j])});
    }
  auto offsets = Kokkos::create_mirror_view_and_copy(HostSpace(), list.offsets);
  auto nbrs = Kokkos::create_mirror_view_and_copy(HostSpace(), list.neighbors);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::map<std::pair<tag_t, tag_t>, int> seen;
  for (int i = 0; i < p.n_local; ++i)
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = nbrs(k);
      seen[{std::min(tag(i), tag(j)), std::max(tag(i), tag(j))}] += (j < p.n_local) ? 2 : 1;
    }
  REQUIRE(!expected.empty());
  for (const auto& pr : expected) {
    INFO("pair " << pr.first << "-" << pr.second);
    REQUIRE(seen.count(pr) == 1);
    REQUIRE(seen[pr] == 2);
  }
  // Extra pairs beyond the cut are allowed only if within the cut (they are not: exact sets).
  REQUIRE(seen.size() == expected.size());
  // Bins: at most (box / width + 3)^3 (ghost layers included); never one bin per grain.
  double bound = 1;
  for (int d = 0; d < 3; ++d) bound *= std::floor((ds.hi[d] - ds.lo[d]) / width) + 3;
  INFO("bins " << list.bins << " bound " << bound << " max per bin " << list.max_per_bin);
  REQUIRE(list.bins > 0);
  REQUIRE(list.bins <= bound);
}

GrainSet random_grains(int n, real box, real rmin, real rmax, unsigned seed, int n_big) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(0, box), ur(rmin, 2 * rmin);
  GrainSet g;
  g.resize(n);
  for (int i = 0; i < n; ++i) {
    g.x[i] = u(rng);
    g.y[i] = u(rng);
    g.z[i] = u(rng);
    g.radius[i] = i < n_big ? rmax : ur(rng);  // a few large grains among many small ones
    g.tag[i] = (static_cast<tag_t>(i) * 7919) % n;
  }
  return g;
}

DomainSettings box(real L, bool periodic) {
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {periodic, periodic, periodic};
  return ds;
}

}  // namespace

TEST_CASE("size ratio 1:10, closed and periodic: neighbour list = brute force", "[stability][nlist]") {
  for (bool periodic : {false, true}) check(random_grains(1500, 1.0, 0.005, 0.05, 11, 20), box(1.0, periodic), 0.001);
}

TEST_CASE("size ratio 1:50, periodic: neighbour list = brute force, bins bounded", "[stability][nlist]") {
  check(random_grains(3000, 1.0, 0.002, 0.1, 12, 5), box(1.0, true), 0.0004);
}

TEST_CASE("grains exactly on bin boundaries and on the box faces", "[stability][nlist]") {
  // Bin size w = 2 R + reach = 0.125; centres on multiples of s = 3/64 = 0.375 w (exact binary
  // fractions), so every 8th plane lies exactly on a bin boundary (0.375 = 3 w) and the first on
  // the box face x = 0. No pair distance is within 0.8 % of the cut (|v|^2 s^2 vs w^2).
  const real r = 0.05, reach = 0.025, s = 3.0 / 64.0;
  const int m = 16;
  GrainSet g;
  g.resize(m * m * m);
  int i = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c, ++i) {
        g.x[i] = a * s;
        g.y[i] = b * s;
        g.z[i] = c * s;
        g.radius[i] = r;
        g.tag[i] = i;
      }
  for (bool periodic : {false, true}) check(g, box(m * s, periodic), reach);
}
