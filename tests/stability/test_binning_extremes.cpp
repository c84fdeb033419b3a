// Neighbour list completeness at extreme size ratios (1:10, 1:50) and for grains placed exactly
// on bin boundaries, against a brute-force O(N^2) search; the bin count stays bounded by the
// box volume over the bin volume (the largest grain sets the bin size).
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"
#include "tests/support/grain_sets.hpp"

using namespace kdem;

namespace {

using test::cube_box;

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

  const auto expected = test::brute_force_pairs(g, ds, reach);
  REQUIRE(!expected.empty());
  // Exactly the pairs within the cut, each once from both sides.
  test::require_same_pairs(test::listed_pairs(p, list), expected);
  // Bins: at most (box / width + 3)^3 (ghost layers included); never one bin per grain.
  double bound = 1;
  for (int d = 0; d < 3; ++d) bound *= std::floor((ds.hi[d] - ds.lo[d]) / width) + 3;
  INFO("bins " << list.bins << " bound " << bound << " max per bin " << list.max_per_bin);
  REQUIRE(list.bins > 0);
  REQUIRE(list.bins <= bound);
}

// A few large grains (radius rmax) among many small ones (radius uniform in [rmin, 2 rmin)).
GrainSet big_and_small(int n, real box, real rmin, real rmax, unsigned seed, int n_big) {
  return test::random_grains(n, box, rmin, 2 * rmin, seed, n_big, rmax);
}

}  // namespace

TEST_CASE("size ratio 1:10, closed and periodic: neighbour list = brute force", "[stability][nlist]") {
  for (bool periodic : {false, true})
    check(big_and_small(1500, 1.0, 0.005, 0.05, 11, 20), cube_box(1.0, periodic), 0.001);
}

TEST_CASE("size ratio 1:50, periodic: neighbour list = brute force, bins bounded", "[stability][nlist]") {
  check(big_and_small(3000, 1.0, 0.002, 0.1, 12, 5), cube_box(1.0, true), 0.0004);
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
  for (bool periodic : {false, true}) check(g, cube_box(m * s, periodic), reach);
}
