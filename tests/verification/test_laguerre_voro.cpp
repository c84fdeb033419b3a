// Laguerre (radical Voronoi) cells against Voro++'s container_poly (an independent, widely used
// implementation; test-only dependency, Debian voro++-dev): for random polydisperse point sets in
// a container box, every cell's volume and total face area agree to 1e-9 relative, the
// neighbour sets (container sides included) match, and the volumes sum to the container volume.
// Faces whose area is below 1e-9 of their cell's surface are ignored in the neighbour comparison:
// whether such a sliver exists is decided by rounding in either code (a degenerate contact of
// four or more planes), and it changes no volume or area at the 1e-9 level.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <voro++/voro++.hh>

#include "boundary/laguerre_cell.hpp"
#include "laguerre_harness.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using namespace kdem::lagtest;

namespace {

struct VoroCells {
  std::vector<double> volume, area;
  std::vector<std::vector<int>> nbr;
  std::vector<std::vector<double>> farea;
  std::vector<bool> has;
};

VoroCells voro(const Points& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const int n = static_cast<int>(p.size());
  const int nb = std::max(1, static_cast<int>(std::cbrt(n / 5.0)));
  voro::container_poly con(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], nb, nb, nb, false, false, false, 8);
  for (int i = 0; i < n; ++i) con.put(i, p.x[i], p.y[i], p.z[i], p.r[i]);
  VoroCells v;
  v.volume.assign(n, 0);
  v.area.assign(n, 0);
  v.nbr.resize(n);
  v.farea.resize(n);
  v.has.assign(n, false);
  voro::c_loop_all cl(con);
  voro::voronoicell_neighbor c;
  if (cl.start()) do {
      if (con.compute_cell(c, cl)) {
        const int id = cl.pid();
        v.has[id] = true;
        v.volume[id] = c.volume();
        v.area[id] = c.surface_area();
        c.neighbors(v.nbr[id]);
        c.face_areas(v.farea[id]);
      }
    } while (cl.inc());
  return v;
}

struct Compare {
  double max_vol_err = 0, max_area_err = 0, volume_sum = 0;
  int neighbour_mismatch = 0, missing = 0, cells = 0;
};

Compare compare(const Points& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  const HostCells k = tessellate(p, lo, hi, true);
  const VoroCells v = voro(p, lo, hi);
  Compare c;
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i) {
    const bool kdem_has = !(k.status[i] & cell_empty);
    if (kdem_has != v.has[i]) {
      // An empty cell in one code must be (numerically) empty in the other.
      const double vol = kdem_has ? k.volume[i] : v.volume[i];
      if (vol > 1e-12 * (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]) / n) ++c.missing;
      continue;
    }
    if (!kdem_has) continue;
    ++c.cells;
    c.volume_sum += k.volume[i];
    c.max_vol_err = std::max(c.max_vol_err, std::abs(k.volume[i] - v.volume[i]) / v.volume[i]);
    c.max_area_err = std::max(c.max_area_err, std::abs(k.area[i] - v.area[i]) / v.area[i]);
    const double small = 1e-9 * v.area[i];
    std::set<int> a, b;
    for (std::size_t f = 0; f < k.nbr[i].size(); ++f)
      if (k.farea[i][f] > small) a.insert(k.nbr[i][f]);
    for (std::size_t f = 0; f < v.nbr[i].size(); ++f)
      if (v.farea[i][f] > small) b.insert(v.nbr[i][f]);
    if (a != b) ++c.neighbour_mismatch;
  }
  return c;
}

VoroCells voro_cells(const Points& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  return voro(p, lo, hi);
}

void check(const Compare& c, double box_volume, const char* what) {
  std::printf(
      "%s: cells %d, max rel volume err %.3e, max rel area err %.3e, volume sum rel err %.3e, "
      "neighbour mismatches %d, empty-cell mismatches %d\n",
      what, c.cells, c.max_vol_err, c.max_area_err, std::abs(c.volume_sum - box_volume) / box_volume,
      c.neighbour_mismatch, c.missing);
  CHECK(c.max_vol_err < 1e-9);
  CHECK(c.max_area_err < 1e-9);
  CHECK(std::abs(c.volume_sum - box_volume) / box_volume < 1e-11);
  CHECK(c.neighbour_mismatch == 0);
  CHECK(c.missing == 0);
}

}  // namespace

TEST_CASE("single cell: a box and one cutting plane") {
  laguerre::Cell<laguerre::CapacitySmall> cell;
  cell.init_box(Vec3{-1, -1, -1}, Vec3{1, 1, 1});
  cell.finalize();
  CHECK(std::abs(cell.volume() - 8.0) < 1e-14);
  // Plane x = 0.5 (neighbour on +x).
  cell.clip(Vec3{1, 0, 0}, 0.5, 7);
  cell.finalize();
  CHECK(std::abs(cell.volume() - 6.0) < 1e-14);
  CHECK(cell.nf == 6);
  // A diagonal cut through the corner region, then a plane through existing vertices.
  const real s = 1 / std::sqrt(3.0);
  cell.clip(Vec3{s, s, s}, 0.0, 8);
  REQUIRE(!cell.empty);
  cell.finalize();
  real area = 0;
  for (int f = 0; f < cell.nf; ++f) area += cell.face_area(f);
  CHECK(area > 0);
  cell.clip(Vec3{0, 0, 1}, 1.0, 9);  // coincides with the zhi face: no cut
  cell.finalize();
  bool has9 = false;
  for (int f = 0; f < cell.nf; ++f) has9 = has9 || cell.ftag[f] == 9;
  CHECK(!has9);
  // Everything cut away.
  cell.clip(Vec3{1, 0, 0}, -5.0, 10);
  CHECK(cell.empty);
}

TEST_CASE("single cell: planes through edges and vertices (on-plane vertices, edges in the plane)") {
  // The cube [-1, 1]^3 cut by x + y <= 0: the plane contains the two cube edges at (1, -1, z)
  // and (-1, 1, z); the faces x = 1 and y = 1 touch it along an edge only and disappear. Left:
  // a triangular prism (volume 4) with faces xlo, ylo, zlo, zhi and the cut (area 2 sqrt(8)).
  laguerre::Cell<laguerre::CapacitySmall> cell;
  cell.init_box(Vec3{-1, -1, -1}, Vec3{1, 1, 1});
  const real h = 1 / std::sqrt(2.0);
  CHECK(cell.clip(Vec3{h, h, 0}, 0.0, 7));
  cell.finalize();
  REQUIRE(!cell.overflow);
  CHECK(cell.nf == 5);
  CHECK(std::abs(cell.volume() - 4.0) < 1e-14);
  real cut_area = 0;
  for (int f = 0; f < cell.nf; ++f) {
    CHECK(cell.ftag[f] != laguerre::side_tag(0, 1));
    CHECK(cell.ftag[f] != laguerre::side_tag(1, 1));
    if (cell.ftag[f] == 7) cut_area += cell.face_area(f);
  }
  CHECK(std::abs(cut_area - 2 * std::sqrt(8.0)) < 1e-14);
  CHECK(cell.has_side(1 << 0));   // xlo left
  CHECK(!cell.has_side(1 << 1));  // xhi gone
  CHECK(!cell.has_side(1 << 3));  // yhi gone
  // x >= -1 + 1e-14 lies within the tolerance (1e-12 of the cell size) of the face xlo: no cut.
  CHECK(!cell.clip(Vec3{-1, 0, 0}, 1.0 - 1e-14, 8));
  // x - z <= 0 passes through the prism's vertices (-1, -1, -1), (-1, 1, -1) and (1, -1, 1):
  // on-plane vertices next to cut edges.
  const real q = 1 / std::sqrt(2.0);
  CHECK(cell.clip(Vec3{q, 0, -q}, 0.0, 9));
  cell.finalize();
  REQUIRE(!cell.overflow);
  REQUIRE(!cell.empty);
  // Volume of {x + y <= 0, x <= z} in the cube: for x in [-1, 1], z in [x, 1] (length 1 - x)
  // and y in [-1, -x] (length 1 - x): the integral of (1 - x)^2 over [-1, 1] = 8/3.
  CHECK(std::abs(cell.volume() - 8.0 / 3.0) < 1e-13);
  // Packed and restored: the same faces, areas and volume.
  std::vector<int> ib(cell.packed_ints());
  std::vector<real> rb(cell.packed_reals());
  cell.pack(ib.data(), rb.data());
  laguerre::Cell<laguerre::CapacitySmall> copy;
  REQUIRE(copy.unpack(ib.data(), rb.data()));
  copy.finalize();
  CHECK(copy.nf == cell.nf);
  CHECK(std::abs(copy.volume() - cell.volume()) < 1e-15);
  CHECK(copy.has_side(1 << 4) == cell.has_side(1 << 4));
}

TEST_CASE("lattice (degenerate vertices of degree 6) matches Voro++") {
  Points p;
  const int m = 8;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int c = 0; c < m; ++c) p.push(a + 0.5, b + 0.5, c + 0.5, 0.3 + 0.1 * ((a + b + c) % 2));
  const std::array<real, 3> lo{0, 0, 0}, hi{real(m), real(m), real(m)};
  const Compare c = compare(p, lo, hi);
  check(c, m * m * m, "simple cubic with alternating radii");
}

TEST_CASE("random polydisperse packings (size ratio 1:10) match Voro++") {
  SECTION("2000 grains, non-overlapping, radii 0.1..1") {
    const real L = 18;
    const Points p = random_packing(2000, L, 0.1, 1.0, 11);
    REQUIRE(p.size() == 2000);
    check(compare(p, {0, 0, 0}, {L, L, L}), L * L * L, "RSA 2000, 1:10");
  }
  SECTION("5000 grains, non-overlapping, radii 0.3..1") {
    const real L = 27;
    const Points p = random_packing(5000, L, 0.3, 1.0, 12);
    REQUIRE(p.size() == 5000);
    check(compare(p, {0, 0, 0}, {L, L, L}), L * L * L, "RSA 5000, 1:3.3");
  }
  SECTION("3000 overlapping grains (centres outside their cells, empty cells)") {
    const real L = 10;
    const Points p = random_packing(3000, L, 0.1, 1.0, 13, true);
    check(compare(p, {0, 0, 0}, {L, L, L}), L * L * L, "random overlapping 3000, 1:10");
  }
  SECTION("container larger than the sample, elongated") {
    const real L = 12;
    Points p = random_packing(1500, L, 0.2, 0.8, 14);
    check(compare(p, {-2, -1, -3}, {L + 2, L + 1, 2 * L}), (L + 4) * (L + 2) * (2 * L + 3), "sample in a larger box");
  }
}

TEST_CASE("face polygons: ordered corners on the face plane, area and normal from the corners") {
  // The polygons (TessellationOptions::polygons, for VTK output) against the face areas and
  // normals of the same tessellation and the total surface areas of Voro++ (independent).
  const real L = 14;
  const Points p = random_packing(1200, L, 0.15, 1.0, 31);
  const std::array<real, 3> lo{-0.5, 0, 0}, hi{L, L + 0.5, L};
  TessellationInput in;
  to_device(p, in.x, in.radius);
  in.n_points = in.n_cells = static_cast<int>(p.size());
  in.lo = lo;
  in.hi = hi;
  TessellationOptions opt;
  opt.faces = TessellationOptions::Faces::all;
  opt.polygons = true;
  LaguerreTessellator tess;
  Tessellation t;
  tess.compute(in, opt, t);
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_offset);
  auto cnt = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_count);
  auto fa = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_area);
  auto fn = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_normal);
  auto voff = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_vertex_offset);
  auto vcnt = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_vertex_count);
  auto vx = Kokkos::create_mirror_view_and_copy(HostSpace(), t.face_vertex);
  const VoroCells v = voro_cells(p, lo, hi);
  double worst_area = 0, worst_normal = 0, worst_plane = 0, worst_cell = 0;
  int convex_bad = 0, faces = 0;
  for (int k = 0; k < in.n_cells; ++k) {
    double cell_area = 0;
    for (int q = off(k); q < off(k) + cnt(k); ++q) {
      ++faces;
      const int b = voff(q), m = vcnt(q);
      if (m < 3) ++convex_bad;
      // Newell's vector: 2 a n for a planar polygon, counter-clockwise about n.
      double a[3] = {0, 0, 0};
      for (int c = 0; c < m; ++c) {
        const int e = b + (c + 1) % m;
        a[0] += (vx(b + c, 1) - vx(e, 1)) * (vx(b + c, 2) + vx(e, 2));
        a[1] += (vx(b + c, 2) - vx(e, 2)) * (vx(b + c, 0) + vx(e, 0));
        a[2] += (vx(b + c, 0) - vx(e, 0)) * (vx(b + c, 1) + vx(e, 1));
      }
      const double area = 0.5 * std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      cell_area += area;
      worst_area = std::max(worst_area, std::abs(area - fa(q)) / v.area[k]);
      if (fa(q) > 1e-6 * v.area[k]) {
        double dn = 0;
        for (int d = 0; d < 3; ++d) dn = std::max(dn, std::abs(0.5 * a[d] / area - fn(q, d)));
        worst_normal = std::max(worst_normal, dn);
      }
      // Every corner on the face plane; consecutive edges turn the same way (convex, ordered).
      double h0 = 0;
      for (int d = 0; d < 3; ++d) h0 += fn(q, d) * vx(b, d);
      for (int c = 0; c < m; ++c) {
        double h = 0;
        for (int d = 0; d < 3; ++d) h += fn(q, d) * vx(b + c, d);
        worst_plane = std::max(worst_plane, std::abs(h - h0) / std::sqrt(v.area[k]));
        const int c1 = b + (c + 1) % m, c2 = b + (c + 2) % m;
        double e1[3], e2[3];
        for (int d = 0; d < 3; ++d) {
          e1[d] = vx(c1, d) - vx(b + c, d);
          e2[d] = vx(c2, d) - vx(c1, d);
        }
        const double turn = fn(q, 0) * (e1[1] * e2[2] - e1[2] * e2[1]) + fn(q, 1) * (e1[2] * e2[0] - e1[0] * e2[2]) +
                            fn(q, 2) * (e1[0] * e2[1] - e1[1] * e2[0]);
        if (turn < -1e-9 * v.area[k]) ++convex_bad;
      }
    }
    if (v.has[k]) worst_cell = std::max(worst_cell, std::abs(cell_area - v.area[k]) / v.area[k]);
  }
  std::printf(
      "polygons: %d faces, %d corners; worst |area(corners) - face area| / cell area %.3e, normal %.3e, "
      "corner off plane %.3e, cell surface vs Voro++ %.3e, non-convex turns %d\n",
      faces, t.total_face_vertices, worst_area, worst_normal, worst_plane, worst_cell, convex_bad);
  CHECK(faces == t.total_faces);
  CHECK(worst_area < 1e-12);
  CHECK(worst_normal < 1e-9);
  CHECK(worst_plane < 1e-12);
  CHECK(worst_cell < 1e-9);
  CHECK(convex_bad == 0);
  // Without the option nothing is written.
  Tessellation t2;
  opt.polygons = false;
  tess.compute(in, opt, t2);
  CHECK(t2.total_face_vertices == 0);
  CHECK(t2.face_vertex.extent(0) == 0);
}

TEST_CASE("boundary detection that stops interior cells early finds the same boundary cells") {
  const real L = 18;
  const Points p = random_packing(2000, L, 0.1, 1.0, 21);
  const std::array<real, 3> lo{-0.5, 0, 0}, hi{L, L + 0.5, L};
  const HostCells full = tessellate(p, lo, hi, false, false);
  const HostCells fast = tessellate(p, lo, hi, false, true);
  int boundary = 0, differ = 0, interior = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (full.sides[i]) ++boundary;
    if (fast.status[i] & cell_interior) ++interior;
    if (full.sides[i] != fast.sides[i]) ++differ;
    if (full.sides[i]) CHECK(std::abs(full.volume[i] - fast.volume[i]) <= 1e-12 * full.volume[i]);
  }
  std::printf("boundary cells %d, stopped early as interior %d, side masks differing %d\n", boundary, interior, differ);
  CHECK(boundary > 0);
  CHECK(interior + boundary == static_cast<int>(p.size()));
  CHECK(differ == 0);
}

TEST_CASE("the planar side screen and per-cell side masks keep every cell that touches a side of interest") {
  // Complete cells (no early stop) are the oracle: with stop_when_interior, a cell with a face on
  // a side of interest must come out complete (same sides, same volume), every other one
  // interior. Three point sets: polydisperse 1:10 in a loose box, the same with the container at
  // the grains' extent (the membrane's container: outermost cells touch at a tangent plane), and
  // an FCC block at its extent (degenerate: many coplanar planes and degree-4 vertices).
  struct Case {
    const char* name;
    Points p;
    std::array<real, 3> lo, hi;
  };
  std::vector<Case> cases;
  {
    const real L = 18;
    Points p = random_packing(2000, L, 0.1, 1.0, 21);
    cases.push_back({"polydisperse, loose box", p, {-0.5, 0, 0}, {L, L + 0.5, L}});
    std::array<real, 3> lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
    for (std::size_t i = 0; i < p.size(); ++i) {
      const real c[3] = {p.x[i], p.y[i], p.z[i]};
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], c[d] - p.r[i]);
        hi[d] = std::max(hi[d], c[d] + p.r[i]);
      }
    }
    cases.push_back({"polydisperse, container at the grains' extent", p, lo, hi});
  }
  {
    Points p;
    const real a = 2 * std::sqrt(2.0);  // touching unit spheres
    const int m = 7;
    const real off[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int iz = 0; iz < m; ++iz)
      for (int iy = 0; iy < m; ++iy)
        for (int ix = 0; ix < m; ++ix)
          for (const auto& o : off) p.push((ix + o[0]) * a, (iy + o[1]) * a, (iz + o[2]) * a, 1.0);
    const real top = (m - 0.5) * a + 1;
    cases.push_back({"FCC block at its extent", p, {-1, -1, -1}, {top, top, top}});
  }
  for (const Case& c : cases) {
    const int n = static_cast<int>(c.p.size());
    TessellationInput in;
    to_device(c.p, in.x, in.radius);
    in.n_points = in.n_cells = n;
    in.lo = c.lo;
    in.hi = c.hi;
    LaguerreTessellator tess;
    Tessellation full, scr, plain;
    TessellationOptions opt;
    tess.compute(in, opt, full);
    opt.stop_when_interior = true;
    opt.screen_sides = false;
    tess.compute(in, opt, plain);
    // Per-cell masks: all six sides for a third of the cells, one random side or none for the rest.
    std::mt19937 rng(5);
    IntView mask("mask", n);
    auto hm = Kokkos::create_mirror_view(mask);
    for (int i = 0; i < n; ++i) hm(i) = i % 3 == 0 ? 63 : (i % 3 == 1 ? 1 << (rng() % 6) : 0);
    Kokkos::deep_copy(mask, hm);
    for (int masked = 0; masked < 2; ++masked) {
      TessellationInput inm = in;
      if (masked) inm.side_mask = mask;
      opt.screen_sides = true;
      tess.compute(inm, opt, scr);
      TessellationOptions o2 = opt;
      o2.screen_sides = false;
      tess.compute(inm, o2, plain);
      const auto fs = Kokkos::create_mirror_view_and_copy(HostSpace(), full.sides);
      const auto fv = Kokkos::create_mirror_view_and_copy(HostSpace(), full.volume);
      const auto ss = Kokkos::create_mirror_view_and_copy(HostSpace(), scr.sides);
      const auto sst = Kokkos::create_mirror_view_and_copy(HostSpace(), scr.status);
      const auto sv = Kokkos::create_mirror_view_and_copy(HostSpace(), scr.volume);
      const auto ps = Kokkos::create_mirror_view_and_copy(HostSpace(), plain.sides);
      const auto pst = Kokkos::create_mirror_view_and_copy(HostSpace(), plain.status);
      int touching = 0, wrong = 0, screened = 0, plain_wrong = 0;
      for (int i = 0; i < n; ++i) {
        const int want = masked ? hm(i) : 63;
        const bool touches = (fs(i) & want) != 0;
        touching += touches ? 1 : 0;
        if (sst(i) & cell_screened) ++screened;
        if (touches) {
          if ((sst(i) & cell_interior) || ss(i) != fs(i) || std::abs(sv(i) - fv(i)) > 1e-12 * fv(i)) ++wrong;
          if ((pst(i) & cell_interior) || ps(i) != fs(i)) ++plain_wrong;
        } else {
          if (!(sst(i) & cell_interior)) ++wrong;
          if (!(pst(i) & cell_interior)) ++plain_wrong;
        }
      }
      std::printf("%s%s: %d cells, %d touch a side of interest, %d screened out without clipping, %d wrong\n", c.name,
                  masked ? " (per-cell masks)" : "", n, touching, screened, wrong);
      CHECK(touching > 0);
      CHECK(wrong == 0);
      CHECK(plain_wrong == 0);
      CHECK(scr.screened == screened);
      // The screen must do its job: most of the cells that do not touch are screened out.
      CHECK(screened > (n - touching) / 2);
    }
  }
}

TEST_CASE("reuse between computes (TessellationOptions::reuse_skin) gives the searched cells bit for bit") {
  // The membrane's first pass at update_every = 1: the same points again and again, moved a
  // little. Each compute with reuse is compared with a fresh tessellator (no reuse, so every cell
  // searched) on the same points: every per-cell output and face must be identical, not close
  // (restarts and rank counts must not see what was reused). Moves: tiny ones (reused), larger
  // ones (per-cell fallbacks with a small skin), one beyond the skin and a permutation of the
  // points (both a new epoch).
  const real L = 13;
  const Points p0 = random_packing(1200, L, 0.3, 1.0, 33);
  const std::array<real, 3> lo{-0.5, 0, 0}, hi{L, L + 0.5, L};
  auto host = [](auto v, int n) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), v);
    return std::vector<typename decltype(v)::value_type>(h.data(), h.data() + n);
  };
  for (const real skin : {real(0.2), real(0.004)}) {  // (the second: epochs last until a move of one skin)
    for (const bool first_pass : {false, true}) {
      Points p = p0;
      std::mt19937_64 rng(5);
      std::uniform_real_distribution<real> u(-1, 1);
      LaguerreTessellator reuse_tess;
      Tessellation a;
      long reused = 0, fallbacks = 0, resets = 0, cells = 0;
      const real moves[] = {0, 1e-4, 1e-4, 1e-3, 1e-3, 3e-3, 3e-3, 0.01, 0.5, 1e-4, -1, 1e-4, 1e-4};
      for (const real move : moves) {
        if (move < 0) {  // a permutation: same positions, other indices
          std::vector<int> perm(p.size());
          for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<int>(i);
          std::shuffle(perm.begin(), perm.end(), rng);
          Points q;
          for (int i : perm) q.push(p.x[i], p.y[i], p.z[i], p.r[i]);
          p = q;
        } else {
          for (std::size_t i = 0; i < p.size(); ++i) {
            p.x[i] += move * u(rng);
            p.y[i] += move * u(rng);
            p.z[i] += move * u(rng);
          }
        }
        TessellationInput in;
        to_device(p, in.x, in.radius);
        in.n_points = in.n_cells = static_cast<int>(p.size());
        in.lo = lo;
        in.hi = hi;
        TessellationOptions opt;
        opt.faces = TessellationOptions::Faces::all;
        opt.stop_when_interior = first_pass;
        Tessellation b;
        LaguerreTessellator fresh;
        fresh.compute(in, opt, b);
        opt.reuse_skin = skin;
        if (skin < 0.1) opt.reuse_restart = 1;
        reuse_tess.compute(in, opt, a);
        reused += a.reused;
        fallbacks += a.reuse_fallbacks;
        resets += a.reuse_reset ? 1 : 0;
        const int n = in.n_cells;
        cells += n;
        CHECK(host(a.volume, n) == host(b.volume, n));
        CHECK(host(a.area, n) == host(b.area, n));
        CHECK(host(a.rho, n) == host(b.rho, n));
        CHECK(host(a.n_faces, n) == host(b.n_faces, n));
        CHECK(host(a.sides, n) == host(b.sides, n));
        CHECK(host(a.status, n) == host(b.status, n));
        REQUIRE(a.total_faces == b.total_faces);
        const auto ao = host(a.face_offset, n), bo = host(b.face_offset, n), ac = host(a.face_count, n),
                   bc = host(b.face_count, n);
        const auto an = host(a.face_neighbor, a.total_faces), bn = host(b.face_neighbor, b.total_faces);
        const auto aa = host(a.face_area, a.total_faces), ba = host(b.face_area, b.total_faces);
        auto anv = Kokkos::create_mirror_view_and_copy(HostSpace(), a.face_normal);
        auto bnv = Kokkos::create_mirror_view_and_copy(HostSpace(), b.face_normal);
        int bad = 0;
        for (int k = 0; k < n; ++k) {
          if (ac[k] != bc[k]) {
            ++bad;
            continue;
          }
          for (int q = 0; q < ac[k]; ++q) {
            const int qa = ao[k] + q, qb = bo[k] + q;
            if (an[qa] != bn[qb] || aa[qa] != ba[qb] || anv(qa, 0) != bnv(qb, 0) || anv(qa, 1) != bnv(qb, 1) ||
                anv(qa, 2) != bnv(qb, 2))
              ++bad;
          }
        }
        CHECK(bad == 0);
      }
      std::printf(
          "reuse, skin %.3g R_max, %s: %ld cells, %ld from their cache, %ld caches that did not suffice, "
          "%ld new epochs\n",
          skin, first_pass ? "boundary cells (stop when interior)" : "complete cells", cells, reused, fallbacks,
          resets);
      CHECK(reused > cells / 8);
      CHECK(resets >= 3);  // the first compute, the move beyond the skin, the permutation
      if (skin < 0.1) CHECK(fallbacks > 0);
    }
  }
}

#ifdef KDEM_EXE
TEST_CASE("kdem voronoi: per-grain volume, faces, surface area and boundary flag match Voro++") {
  // The command-line tool (drivers/voronoi_tool.cpp) on a grain file, column by column against
  // Voro++ on the same container: volume and surface area to 1e-9, number of faces and the
  // boundary flag exactly, sides mask = the container walls among Voro++'s neighbours.
  namespace fs = std::filesystem;
  const real L = 12;
  const Points p = random_packing(800, L, 0.2, 1.0, 41);
  const std::array<real, 3> lo{-0.3, 0, -0.2}, hi{L, L + 0.4, L};
  const fs::path dir = test::fresh_dir("kdem_test_voronoi_cli");
  {
    std::ofstream f(dir / "grains.csv");
    f << "x,y,z,radius,tag\n";
    char line[256];
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g,%zu\n", p.x[i], p.y[i], p.z[i], p.r[i], 100 + i);
      f << line;
    }
  }
  char box[256];
  std::snprintf(box, sizeof box, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  const std::string cmd = "OMP_NUM_THREADS=1 OMP_PROC_BIND=false '" + std::string(KDEM_EXE) + "' voronoi '" +
                          (dir / "grains.csv").string() + "' --container " + box + " --out '" +
                          (dir / "cells.csv").string() + "' --threads 1 > '" + (dir / "log.txt").string() + "'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(dir / "cells.csv");
  std::string header;
  std::getline(in, header);
  CHECK(header == "tag,x,y,z,radius,volume,faces,surface_area,boundary,sides,solid_fraction");
  const VoroCells v = voro_cells(p, lo, hi);
  int rows = 0, bad_faces = 0, bad_boundary = 0, bad_sides = 0, bad_tag = 0;
  double worst_vol = 0, worst_area = 0, worst_fraction = 0;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string item; std::getline(ss, item, ',');) c.push_back(item);
    REQUIRE(c.size() == 11);
    const int i = rows++;
    REQUIRE(i < static_cast<int>(p.size()));
    if (std::stol(c[0]) != 100 + i) ++bad_tag;
    REQUIRE(v.has[i]);
    const double vol = std::stod(c[5]), area = std::stod(c[7]), frac = std::stod(c[10]);
    const int faces = std::stoi(c[6]), boundary = std::stoi(c[8]), sides = std::stoi(c[9]);
    worst_vol = std::max(worst_vol, std::abs(vol - v.volume[i]) / v.volume[i]);
    worst_area = std::max(worst_area, std::abs(area - v.area[i]) / v.area[i]);
    const double sphere = 4.0 / 3.0 * M_PI * p.r[i] * p.r[i] * p.r[i];
    worst_fraction = std::max(worst_fraction, std::abs(frac - sphere / v.volume[i]) / (sphere / v.volume[i]));
    if (faces != static_cast<int>(v.nbr[i].size())) ++bad_faces;
    int walls = 0;
    for (int n : v.nbr[i])
      if (n < 0) walls |= 1 << (-1 - n);  // Voro++: -1..-6 = xlo, xhi, ylo, yhi, zlo, zhi
    if (boundary != (walls != 0 ? 1 : 0)) ++bad_boundary;
    if (sides != walls) ++bad_sides;
  }
  std::printf(
      "kdem voronoi vs Voro++: %d rows, worst rel volume %.3e, surface area %.3e, solid fraction %.3e, face "
      "count mismatches %d, boundary flag mismatches %d, sides mismatches %d\n",
      rows, worst_vol, worst_area, worst_fraction, bad_faces, bad_boundary, bad_sides);
  CHECK(rows == static_cast<int>(p.size()));
  CHECK(bad_tag == 0);
  CHECK(worst_vol < 1e-9);
  CHECK(worst_area < 1e-9);
  CHECK(worst_fraction < 1e-9);
  CHECK(bad_faces == 0);
  CHECK(bad_boundary == 0);
  CHECK(bad_sides == 0);
  fs::remove_all(dir);
}
#endif
