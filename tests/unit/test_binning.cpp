// core/binning.hpp: bin_grains against an independent host computation (bounds, bin sizes,
// every grain in the bin that contains its centre, counts and offsets consistent, items a
// permutation grouped by bin), and the coarsening cap on a sparse sample.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/binning.hpp"

using namespace kdem;

namespace {

VecView make_positions(const std::vector<real>& xyz) {
  const int n = static_cast<int>(xyz.size() / 3);
  VecView x("x", n);
  auto h = Kokkos::create_mirror_view(x);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) h(i, d) = xyz[3 * i + d];
  Kokkos::deep_copy(x, h);
  return x;
}

void check_bins(const std::vector<real>& xyz, real min_cell, double max_bins) {
  const int n = static_cast<int>(xyz.size() / 3);
  const GrainBins b = bin_grains(make_positions(xyz), n, min_cell, max_bins);
  REQUIRE(b.n_bins == b.nx * b.ny * b.nz);
  REQUIRE(b.n_bins <= std::max(max_bins, 1.0));
  real lo[3], hi[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] = hi[d] = xyz[d];
    for (int i = 0; i < n; ++i) {
      lo[d] = std::min(lo[d], xyz[3 * i + d]);
      hi[d] = std::max(hi[d], xyz[3 * i + d]);
    }
    REQUIRE(b.lo[d] == lo[d]);
    const int nb = d == 0 ? b.nx : (d == 1 ? b.ny : b.nz);
    REQUIRE(b.cell[d] >= min_cell * (1 - 1e-12));              // a neighbour search stays correct
    REQUIRE(nb * b.cell[d] >= (hi[d] - lo[d]) * (1 - 1e-12));  // the grid covers the box
  }
  auto bin_of = Kokkos::create_mirror_view_and_copy(HostSpace(), b.bin_of);
  auto offsets = Kokkos::create_mirror_view_and_copy(HostSpace(), b.offsets);
  auto items = Kokkos::create_mirror_view_and_copy(HostSpace(), b.items);
  auto counts = Kokkos::create_mirror_view_and_copy(HostSpace(), b.counts);
  REQUIRE(offsets(0) == 0);
  REQUIRE(offsets(b.n_bins) == n);
  std::vector<int> seen(n, 0);
  for (int bin = 0; bin < b.n_bins; ++bin) {
    REQUIRE(offsets(bin + 1) - offsets(bin) == counts(bin));
    for (int s = offsets(bin); s < offsets(bin + 1); ++s) {
      const int i = items(s);
      REQUIRE(bin_of(i) == bin);
      ++seen[i];
    }
  }
  for (int i = 0; i < n; ++i) {
    REQUIRE(seen[i] == 1);
    // The bin containing the centre, computed here from the grid (clamped at the upper face).
    int idx[3];
    for (int d = 0; d < 3; ++d) {
      const int nb = d == 0 ? b.nx : (d == 1 ? b.ny : b.nz);
      const real rel = (xyz[3 * i + d] - lo[d]) / b.cell[d];
      idx[d] = std::min(nb - 1, std::max(0, static_cast<int>(std::floor(rel))));
      // Away from bin faces the two computations must agree exactly.
      if (std::abs(rel - std::round(rel)) > 1e-9) {
        const int got = d == 0 ? bin_of(i) % b.nx : (d == 1 ? (bin_of(i) / b.nx) % b.ny : bin_of(i) / (b.nx * b.ny));
        REQUIRE(got == idx[d]);
      }
    }
  }
}

}  // namespace

TEST_CASE("bin_grains: dense random cloud, cells of the requested size") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<real> u(0, 1);
  std::vector<real> xyz;
  for (int i = 0; i < 3000; ++i)
    for (int d = 0; d < 3; ++d) xyz.push_back(u(rng) * (d == 2 ? 0.5 : 1.0));
  check_bins(xyz, 0.1, 8.0 * 3000);
  const GrainBins b = bin_grains(make_positions(xyz), 3000, 0.1, 8.0 * 3000);
  // 1 / 0.1 bins across (minus at most one to round down), 0.5 / 0.1 along z.
  CHECK(b.nx >= 9);
  CHECK(b.nx <= 10);
  CHECK(b.nz >= 4);
  CHECK(b.nz <= 5);
}

TEST_CASE("bin_grains: a sparse sample is coarsened to the bin cap") {
  std::vector<real> xyz = {0, 0, 0, 100, 100, 100, 50, 1, 99, 3, 97, 42};
  check_bins(xyz, 0.01, 8.0 * 4);  // 1e12 bins at the requested size: must be capped
  const GrainBins b = bin_grains(make_positions(xyz), 4, 0.01, 32);
  CHECK(b.n_bins <= 32);
}

TEST_CASE("bin_grains: flat and single-grain samples") {
  check_bins({0, 0, 1, 1, 0, 1, 2, 0, 1, 3, 0, 1}, 0.5, 100);  // y and z of zero width
  check_bins({0.3, 0.4, 0.5}, 0.1, 27);
  const GrainBins b = bin_grains(make_positions({0.3, 0.4, 0.5}), 1, 0.1, 27);
  CHECK(b.n_bins == 1);
}
