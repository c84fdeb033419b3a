#pragma once
// Grain sets and boxes shared by the neighbour-list and grain-source tests (test_neighbor_list,
// test_binning_extremes, test_grain_sources), and the brute-force O(N^2) oracle the neighbour
// list is checked against. Header-only; the checks use Catch2's macros.
#include <catch2/catch_test_macros.hpp>

#include <Kokkos_Core.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"

namespace kdem::test {

using TagPair = std::pair<tag_t, tag_t>;  // (smaller tag, larger tag)

// The cube [0, L]^3, periodic on every axis or on none, no gravity.
inline DomainSettings cube_box(real L, bool periodic) {
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {periodic, periodic, periodic};
  return ds;
}

// n grains with centres uniform in [0, box)^3 (seeded), the first n_big of radius r_big, the others
// uniform in [rmin, rmax); tags a permutation of 0..n-1 not in index order ((7919 i) mod n).
// Per grain the generator draws x, y, z, then the radius (none for a big grain).
inline GrainSet random_grains(int n, real box, real rmin, real rmax, unsigned seed, int n_big = 0, real r_big = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(0, box), ur(rmin, rmax);
  GrainSet g;
  g.resize(n);
  for (int i = 0; i < n; ++i) {
    g.x[i] = u(rng);
    g.y[i] = u(rng);
    g.z[i] = u(rng);
    g.radius[i] = i < n_big ? r_big : ur(rng);
    g.tag[i] = (static_cast<tag_t>(i) * 7919) % n;
  }
  return g;
}

// Minimum-image difference along an axis of length L (one image at most: box >= 2 cut-offs).
inline real min_image(real d, real L, bool periodic) {
  if (!periodic) return d;
  if (d > L / 2) return d - L;
  if (d < -L / 2) return d + L;
  return d;
}

// Brute force: every unordered tag pair closer than R_i + R_j + reach (minimum image).
inline std::set<TagPair> brute_force_pairs(const GrainSet& g, const DomainSettings& ds, real reach) {
  std::set<TagPair> pairs;
  const int n = static_cast<int>(g.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const real dx = min_image(g.x[i] - g.x[j], ds.hi[0] - ds.lo[0], ds.periodic[0]);
      const real dy = min_image(g.y[i] - g.y[j], ds.hi[1] - ds.lo[1], ds.periodic[1]);
      const real dz = min_image(g.z[i] - g.z[j], ds.hi[2] - ds.lo[2], ds.periodic[2]);
      const real cut = g.radius[i] + g.radius[j] + reach;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        pairs.insert({std::min(g.tag[i], g.tag[j]), std::max(g.tag[i], g.tag[j])});
    }
  return pairs;
}

// The list's pairs by tags, each counted 2 when both grains are owned (one entry serves both)
// and 1 per owned row otherwise (a pair with a ghost); a complete list counts every pair 2.
inline std::map<TagPair, int> listed_pairs(const Particles& p, const NeighborList& list) {
  auto offsets = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list.offsets);
  auto nbrs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), list.neighbors);
  auto tag = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.tag);
  std::map<TagPair, int> seen;
  for (int i = 0; i < p.n_local; ++i)
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = nbrs(k);
      seen[{std::min(tag(i), tag(j)), std::max(tag(i), tag(j))}] += (j < p.n_local) ? 2 : 1;
    }
  return seen;
}

// The list holds exactly the expected pairs, each once from both sides (count 2).
inline void require_same_pairs(const std::map<TagPair, int>& seen, const std::set<TagPair>& expected) {
  REQUIRE(seen.size() == expected.size());
  for (const auto& pr : expected) {
    INFO("pair " << pr.first << "-" << pr.second);
    const auto it = seen.find(pr);
    REQUIRE(it != seen.end());
    REQUIRE(it->second == 2);
  }
}

}  // namespace kdem::test
