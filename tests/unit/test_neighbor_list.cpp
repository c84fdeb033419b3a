// Neighbour list against a brute-force O(N^2) search, with and without periodic axes.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"

using namespace kdem;

namespace {

GrainSet random_polydisperse(int n, real box, real rmin, real rmax, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(0, box), ur(rmin, rmax);
  GrainSet g;
  g.resize(n);
  for (int i = 0; i < n; ++i) {
    g.x[i] = u(rng);
    g.y[i] = u(rng);
    g.z[i] = u(rng);
    g.radius[i] = ur(rng);
    // Tags deliberately not in index order.
    g.tag[i] = (static_cast<tag_t>(i) * 7919) % n;
  }
  return g;
}

// Minimum-image distance along periodic axes (box >= 2 cutoffs, so one image at most).
real periodic_delta(real d, real L, bool periodic) {
  if (!periodic) return d;
  if (d > L / 2) return d - L;
  if (d < -L / 2) return d + L;
  return d;
}

// Brute force: set of unordered tag pairs within R_i + R_j + reach.
std::set<std::pair<tag_t, tag_t>> brute_force(const GrainSet& g, const DomainSettings& ds, real reach) {
  std::set<std::pair<tag_t, tag_t>> pairs;
  const int n = static_cast<int>(g.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const real dx = periodic_delta(g.x[i] - g.x[j], ds.hi[0] - ds.lo[0], ds.periodic[0]);
      const real dy = periodic_delta(g.y[i] - g.y[j], ds.hi[1] - ds.lo[1], ds.periodic[1]);
      const real dz = periodic_delta(g.z[i] - g.z[j], ds.hi[2] - ds.lo[2], ds.periodic[2]);
      const real cut = g.radius[i] + g.radius[j] + reach;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        pairs.insert({std::min(g.tag[i], g.tag[j]), std::max(g.tag[i], g.tag[j])});
    }
  return pairs;
}

// Builds `list` (new or reused from an earlier build) over g and checks it against brute force.
// Returns the longest row.
int build_and_check(NeighborList& list, const GrainSet& g, const DomainSettings& ds, real rmin, real rmax) {
  const int n = static_cast<int>(g.size());
  Particles p;
  load_grains(p, g, {1000.0});
  const real reach = 0.2 * rmin;
  const real width = 2 * rmax + reach;
  Domain domain(ds);
  domain.check_width(width);
  domain.build_ghosts(p, width);
  list.build(p, domain, reach, width);

  auto offsets = Kokkos::create_mirror_view_and_copy(HostSpace(), list.offsets);
  auto nbrs = Kokkos::create_mirror_view_and_copy(HostSpace(), list.neighbors);
  auto prow = Kokkos::create_mirror_view_and_copy(HostSpace(), list.pair_row);
  auto coffs = Kokkos::create_mirror_view_and_copy(HostSpace(), list.col_offsets);
  auto cpairs = Kokkos::create_mirror_view_and_copy(HostSpace(), list.col_pairs);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);

  // Each owned-owned pair exactly once; each straddling pair once per owned row.
  std::map<std::pair<tag_t, tag_t>, int> seen;
  for (int i = 0; i < p.n_local; ++i) {
    tag_t last = -1;
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = nbrs(k);
      REQUIRE(prow(k) == i);
      REQUIRE(tag(j) > last);  // sorted by partner tag, no duplicates
      last = tag(j);
      if (j < p.n_local) REQUIRE(tag(i) < tag(j));
      const auto key = std::make_pair(std::min(tag(i), tag(j)), std::max(tag(i), tag(j)));
      seen[key] += (j < p.n_local) ? 2 : 1;  // owned pair counts for both sides at once
    }
  }
  const auto expected = brute_force(g, ds, reach);
  REQUIRE(expected.size() > static_cast<std::size_t>(n));  // the test has real work
  REQUIRE(seen.size() == expected.size());
  for (const auto& pr : expected) {
    INFO("pair " << pr.first << "-" << pr.second);
    REQUIRE(seen.count(pr) == 1);
    REQUIRE(seen[pr] == 2);
  }
  // Transpose: every pair with an owned column appears in that column, sorted by row tag.
  int col_entries = 0;
  for (int j = 0; j < p.n_local; ++j) {
    tag_t last = -1;
    for (int c = coffs(j); c < coffs(j + 1); ++c) {
      const int k = cpairs(c);
      REQUIRE(nbrs(k) == j);
      REQUIRE(tag(prow(k)) > last);
      last = tag(prow(k));
      ++col_entries;
    }
  }
  int owned_pairs = 0;
  for (int k = 0; k < list.n_pairs; ++k) owned_pairs += nbrs(k) < p.n_local ? 1 : 0;
  REQUIRE(col_entries == owned_pairs);
  int longest = 0;
  for (int i = 0; i < p.n_local; ++i) longest = std::max(longest, static_cast<int>(offsets(i + 1) - offsets(i)));
  return longest;
}

DomainSettings unit_box(real box, bool periodic) {
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {box, box, box};
  ds.periodic = {periodic, periodic, periodic};
  return ds;
}

void check_against_brute_force(bool periodic, real rmin, real rmax, unsigned seed) {
  const real box = 1.0;
  NeighborList list;
  build_and_check(list, random_polydisperse(1500, box, rmin, rmax, seed), unit_box(box, periodic), rmin, rmax);
}

}  // namespace

TEST_CASE("neighbour list equals brute force, closed box", "[nlist]") {
  check_against_brute_force(false, 0.02, 0.05, 1);
}

TEST_CASE("neighbour list equals brute force, periodic box", "[nlist]") {
  check_against_brute_force(true, 0.02, 0.05, 2);
}

TEST_CASE("neighbour list equals brute force, size ratio 1:10", "[nlist]") {
  check_against_brute_force(true, 0.008, 0.08, 3);
}

// The list searches the bins once per rebuild, into rows of the previous build's longest row
// plus head room, and searches again when a row outgrows that (core/neighbor_list.cpp): one
// list object rebuilt over a sparse packing (first build: counted), the same packing (head
// room), a packing compressed to 0.55 of the box (rows outgrow the head room: the retry), and
// the sparse one again (rows far shorter than the scratch) must equal brute force every time.
TEST_CASE("neighbour list rebuilt through head room, overflow and shrink equals brute force", "[nlist]") {
  const real rmin = 0.02, rmax = 0.05;
  NeighborList list;
  const GrainSet sparse = random_polydisperse(1500, 1.0, rmin, rmax, 4);
  const GrainSet dense = random_polydisperse(1500, 0.55, rmin, rmax, 4);
  const int first = build_and_check(list, sparse, unit_box(1.0, true), rmin, rmax);
  REQUIRE(build_and_check(list, sparse, unit_box(1.0, true), rmin, rmax) == first);
  const int compressed = build_and_check(list, dense, unit_box(0.55, true), rmin, rmax);
  INFO("longest row: sparse " << first << ", compressed " << compressed);
  REQUIRE(compressed > first + first / 4 + 4);  // the overflow path was taken
  REQUIRE(build_and_check(list, sparse, unit_box(1.0, true), rmin, rmax) == first);
}

TEST_CASE("periodic box shorter than two interaction widths is refused", "[nlist]") {
  DomainSettings ds;
  ds.hi = {0.1, 1, 1};
  ds.periodic = {true, false, false};
  Domain d(ds);
  REQUIRE_THROWS(d.check_width(0.06));
  REQUIRE_NOTHROW(d.check_width(0.05));
}
