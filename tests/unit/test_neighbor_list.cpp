// Neighbour list against a brute-force O(N^2) search, with and without periodic axes.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"
#include "tests/support/grain_sets.hpp"

using namespace kdem;

namespace {

using test::cube_box;

// Radii uniform in [rmin, rmax), tags deliberately not in index order.
GrainSet random_polydisperse(int n, real box, real rmin, real rmax, unsigned seed) {
  return test::random_grains(n, box, rmin, rmax, seed);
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

  // Rows: sorted by partner tag, no duplicates, an owned-owned pair only in its smaller tag's row.
  for (int i = 0; i < p.n_local; ++i) {
    tag_t last = -1;
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = nbrs(k);
      REQUIRE(prow(k) == i);
      REQUIRE(tag(j) > last);  // sorted by partner tag, no duplicates
      last = tag(j);
      if (j < p.n_local) REQUIRE(tag(i) < tag(j));
    }
  }
  // Each owned-owned pair exactly once; each straddling pair once per owned row: = brute force.
  const auto expected = test::brute_force_pairs(g, ds, reach);
  REQUIRE(expected.size() > static_cast<std::size_t>(n));  // the test has real work
  test::require_same_pairs(test::listed_pairs(p, list), expected);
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

void check_against_brute_force(bool periodic, real rmin, real rmax, unsigned seed) {
  const real box = 1.0;
  NeighborList list;
  build_and_check(list, random_polydisperse(1500, box, rmin, rmax, seed), cube_box(box, periodic), rmin, rmax);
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
  const int first = build_and_check(list, sparse, cube_box(1.0, true), rmin, rmax);
  REQUIRE(build_and_check(list, sparse, cube_box(1.0, true), rmin, rmax) == first);
  const int compressed = build_and_check(list, dense, cube_box(0.55, true), rmin, rmax);
  INFO("longest row: sparse " << first << ", compressed " << compressed);
  REQUIRE(compressed > first + first / 4 + 4);  // the overflow path was taken
  REQUIRE(build_and_check(list, sparse, cube_box(1.0, true), rmin, rmax) == first);
}

TEST_CASE("periodic box shorter than two interaction widths is refused", "[nlist]") {
  DomainSettings ds;
  ds.hi = {0.1, 1, 1};
  ds.periodic = {true, false, false};
  Domain d(ds);
  REQUIRE_THROWS(d.check_width(0.06));
  REQUIRE_NOTHROW(d.check_width(0.05));
}
