#pragma once
// The radical (Laguerre, power) Voronoi cell of one grain, computed in a device function.
//
// The cell of grain i (centre x_i, radius R_i) inside a container box is
//   { x in box : |x - x_i|^2 - R_i^2 <= |x - x_j|^2 - R_j^2 for all j }.
// It is built as Voro++ does, one grain at a time: start from the container box and clip it by
// the radical plane of each neighbour j. In coordinates y = x - x_i (relative to the grain,
// which keeps the arithmetic at the scale of the cell) with r = x_j - x_i, d = |r|:
//   keep  y . n <= t,   n = r / d,   t = (d^2 + R_i^2 - R_j^2) / (2 d)
// (PHYSICS.md: 2 x.(x_j - x_i) = |x_j|^2 - |x_i|^2 - R_j^2 + R_i^2 in absolute coordinates).
// t is the signed distance of the plane from x_i (negative: x_i lies outside its own cell, which
// happens for a small grain next to a large one).
//
// Termination bound (used by the tessellation driver, boundary/laguerre_tessellation.hpp): the
// cell lies in the ball |y| <= rho, rho = the distance of its farthest vertex. A neighbour can cut
// only if t < rho. For a neighbour at distance d with radius R_j <= R_max,
//   t >= f(d) = (d^2 + R_i^2 - R_max^2) / (2 d),
// and f is increasing in d (f' = (1 + (R_max^2 - R_i^2)/d^2)/2 > 0). So no neighbour at distance
// d >= D can cut once f(D) >= rho, i.e. once
//   D >= rho + sqrt(rho^2 + R_max^2 - R_i^2)        (equal radii: D >= 2 rho, the classic bound).
// laguerre::search_bound() returns that D.
//
// Representation: vertices (relative coordinates) and faces as vertex loops, counter-clockwise
// seen from outside (so sum_k v_k x v_{k+1} = 2 a n), each face with a tag: the neighbour's index
// (>= 0) or a container side (laguerre::side_tag, -1 .. -6 = xlo, xhi, ylo, yhi, zlo, zhi, the
// convention of Voro++'s neighbour lists). Each face keeps its exact unit normal (r / d for a
// neighbour, +-e for a container side).
//
// Clipping by a plane (clip()): signed distances s_v = n . v - t; s_v > eps is outside,
// |s_v| <= eps is on the plane and kept as is. Each face is clipped on its own
// (Sutherland-Hodgman); an edge from strictly inside to strictly outside gets a new vertex,
// shared with the other face of that edge through a small edge map (the point is computed from
// the ordered pair (lo index, hi index), so both faces get the same bits). The new face (the cap)
// is made of the kept vertices on the plane (new ones and old "on" ones), ordered by angle around
// their centroid in the plane (the cap is convex), near-duplicates (within eps) merged. Unused
// vertices are compacted away after each cut.
//
// Tolerance: eps = tol_rel x rho (the current cell size), tol_rel = 1e-12: far above the rounding
// of relative coordinates (~1e-16 rho) and far below the 1e-9 agreement the tests ask for. A
// vertex within eps of a plane is treated as on it, so near-coplanar neighbours, degree-4+
// vertices (lattices) and planes through existing vertices make no slivers and no duplicate
// vertices. A cut that leaves fewer than 4 faces or no volume makes the cell empty (a grain
// whose power cell vanishes, as Voro++ also reports: no cell).
//
// Buffers are fixed-size arrays (template parameter Cap); every write is checked and an
// overflow sets `overflow` and stops the cell (the driver retries the grain with the next larger
// capacity: no silent truncation).
#include "core/math.hpp"
#include "core/types.hpp"
#include "core/vec3.hpp"

namespace kdem::laguerre {

// Container sides as face tags (Voro++ convention): xlo -1, xhi -2, ylo -3, yhi -4, zlo -5, zhi -6.
KOKKOS_INLINE_FUNCTION constexpr int side_tag(int axis, int hi) { return -1 - (2 * axis + hi); }
// 0..5 for a side tag (axis = s / 2, hi = s % 2).
KOKKOS_INLINE_FUNCTION constexpr int side_index(int tag) { return -1 - tag; }

constexpr real tol_rel = 1e-12;

// Distance beyond which no neighbour (radius <= r_max_all) can cut a cell of size rho
// belonging to a grain of radius ri (see the header comment).
KOKKOS_INLINE_FUNCTION real search_bound(real rho, real ri, real r_max_all) {
  const real q = rho * rho + r_max_all * r_max_all - ri * ri;
  return rho + math::sqrt(q > 0 ? q : real(0));
}

// Buffer capacities: vertices, faces, loop entries (sum of face sizes).
template <int V, int F, int L>
struct Capacity {
  static constexpr int max_vertices = V;
  static constexpr int max_faces = F;
  static constexpr int max_loop = L;
};
using CapacitySmall = Capacity<128, 64, 512>;
using CapacityLarge = Capacity<512, 256, 2048>;
using CapacityHuge = Capacity<2048, 1024, 8192>;

template <class Cap>
struct Cell {
  static constexpr int MV = Cap::max_vertices;
  static constexpr int MF = Cap::max_faces;
  static constexpr int ML = Cap::max_loop;
  static constexpr int max_cut_edges = MV;

  // Vertices, relative to the grain centre.
  real vx[MV], vy[MV], vz[MV];
  int nv = 0;
  // Faces: loop of face f is loop[fstart[f] .. fstart[f+1]).
  int fstart[MF + 1];
  int loop[ML];
  int ftag[MF];
  real fnx[MF], fny[MF], fnz[MF];
  int nf = 0;
  bool overflow = false;
  bool empty = false;
  real rho = 0;  // distance of the farthest vertex
  real eps = 0;  // current tolerance

  // Scratch for clip().
  real s_[MV];
  int remap_[MV];
  int nloop_[ML];
  int nfstart_[MF + 1];
  int nftag_[MF];
  real nfn_[MF][3];
  int cut_a_[max_cut_edges], cut_b_[max_cut_edges], cut_v_[max_cut_edges];
  int cap_[MV];
  real cap_key_[MV];

  // The container box [lo, hi] in coordinates relative to the grain centre c.
  KOKKOS_INLINE_FUNCTION void init_box(const Vec3& lo, const Vec3& hi) {
    overflow = false;
    empty = false;
    nv = 8;
    for (int v = 0; v < 8; ++v) {
      vx[v] = (v & 1) ? hi.x : lo.x;
      vy[v] = (v & 2) ? hi.y : lo.y;
      vz[v] = (v & 4) ? hi.z : lo.z;
    }
    // Counter-clockwise from outside; vertex index = ix + 2 iy + 4 iz.
    const int loops[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    nf = 6;
    for (int f = 0; f < 6; ++f) {
      fstart[f] = 4 * f;
      for (int k = 0; k < 4; ++k) loop[4 * f + k] = loops[f][k];
      ftag[f] = side_tag(f / 2, f % 2);
      const real sgn = (f % 2) ? real(1) : real(-1);
      fnx[f] = (f / 2 == 0) ? sgn : real(0);
      fny[f] = (f / 2 == 1) ? sgn : real(0);
      fnz[f] = (f / 2 == 2) ? sgn : real(0);
    }
    fstart[6] = 24;
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
      empty = true;
      nv = nf = 0;
      fstart[0] = 0;
    }
    update_size();
  }

  KOKKOS_INLINE_FUNCTION void update_size() {
    real m = 0;
    for (int v = 0; v < nv; ++v) {
      const real r2 = vx[v] * vx[v] + vy[v] * vy[v] + vz[v] * vz[v];
      if (r2 > m) m = r2;
    }
    rho = math::sqrt(m);
    eps = tol_rel * rho;
  }

  KOKKOS_INLINE_FUNCTION int face_size(int f) const { return fstart[f + 1] - fstart[f]; }

  // Clip by { y : y . n <= t } (n unit), the new face tagged `tag`. Returns true if the plane cut
  // the cell. On overflow sets `overflow` (the cell is then unusable).
  KOKKOS_INLINE_FUNCTION bool clip(const Vec3& n, real t, int tag) {
    if (empty || overflow) return false;
    if (!(t < rho + eps)) return false;  // the plane lies beyond the farthest vertex
    bool any_out = false, any_in = false;
    for (int v = 0; v < nv; ++v) {
      const real s = n.x * vx[v] + n.y * vy[v] + n.z * vz[v] - t;
      s_[v] = s;
      any_out = any_out || s > eps;
      any_in = any_in || s < -eps;
    }
    if (!any_out) return false;
    if (!any_in) {  // nothing of the cell survives with positive thickness
      make_empty();
      return true;
    }
    const int nv_old = nv;
    int ncut = 0;
    int nnf = 0, nl = 0;
    for (int f = 0; f < nf; ++f) {
      const int b0 = fstart[f], m = fstart[f + 1] - b0;
      const int start = nl;
      for (int k = 0; k < m; ++k) {
        const int a = loop[b0 + k], b = loop[b0 + (k + 1 == m ? 0 : k + 1)];
        const real sa = s_[a], sb = s_[b];
        if (sa <= eps) {
          if (nl >= ML) return fail();
          nloop_[nl++] = a;
        }
        if ((sa < -eps && sb > eps) || (sa > eps && sb < -eps)) {
          const int lo = a < b ? a : b, hi = a < b ? b : a;
          int nvtx = -1;
          for (int c = 0; c < ncut; ++c)
            if (cut_a_[c] == lo && cut_b_[c] == hi) {
              nvtx = cut_v_[c];
              break;
            }
          if (nvtx < 0) {
            if (ncut >= max_cut_edges || nv >= MV) return fail();
            const real sl = s_[lo], sh = s_[hi];
            const real w = sl / (sl - sh);
            nvtx = nv++;
            vx[nvtx] = vx[lo] + w * (vx[hi] - vx[lo]);
            vy[nvtx] = vy[lo] + w * (vy[hi] - vy[lo]);
            vz[nvtx] = vz[lo] + w * (vz[hi] - vz[lo]);
            s_[nvtx] = 0;
            cut_a_[ncut] = lo;
            cut_b_[ncut] = hi;
            cut_v_[ncut] = nvtx;
            ++ncut;
          }
          if (nl >= ML) return fail();
          nloop_[nl++] = nvtx;
        }
      }
      if (nl - start >= 3) {
        nfstart_[nnf] = start;
        nftag_[nnf] = ftag[f];
        nfn_[nnf][0] = fnx[f];
        nfn_[nnf][1] = fny[f];
        nfn_[nnf][2] = fnz[f];
        ++nnf;
      } else {
        nl = start;  // the face vanished (outside, or touching along an edge or at a vertex)
      }
    }
    // The cap: every kept vertex on the plane (cut vertices and old vertices within eps).
    int nc = 0;
    for (int v = 0; v < nv; ++v) remap_[v] = 0;
    for (int k = 0; k < nl; ++k) remap_[nloop_[k]] = 1;  // used by a kept face
    for (int v = 0; v < nv; ++v)
      if (remap_[v] && (v >= nv_old || (s_[v] >= -eps && s_[v] <= eps))) cap_[nc++] = v;
    if (nc >= 3) {
      // Angular order about the centroid, counter-clockwise about n (the outward normal).
      real cx = 0, cy = 0, cz = 0;
      for (int k = 0; k < nc; ++k) {
        cx += vx[cap_[k]];
        cy += vy[cap_[k]];
        cz += vz[cap_[k]];
      }
      cx /= nc;
      cy /= nc;
      cz /= nc;
      // In-plane basis (u, w) with u x w = n.
      Vec3 u = math::abs(n.x) < real(0.6) ? Vec3{0, n.z, -n.y} : Vec3{n.y, -n.x, 0};
      u *= real(1) / norm(u);
      const Vec3 w = cross(n, u);
      for (int k = 0; k < nc; ++k) {
        const int v = cap_[k];
        const Vec3 p{vx[v] - cx, vy[v] - cy, vz[v] - cz};
        const real pu = dot(p, u), pw = dot(p, w);
        const real den = math::abs(pu) + math::abs(pw);
        // Pseudo-angle in [0, 4), monotonic in the angle (no atan2 needed).
        real key = 0;
        if (den > 0) {
          const real q = pu / den;
          key = pw >= 0 ? 1 - q : 3 + q;
        }
        cap_key_[k] = key;
      }
      for (int a = 1; a < nc; ++a) {  // insertion sort (caps are small)
        const int item = cap_[a];
        const real key = cap_key_[a];
        int b = a - 1;
        while (b >= 0 && cap_key_[b] > key) {
          cap_[b + 1] = cap_[b];
          cap_key_[b + 1] = cap_key_[b];
          --b;
        }
        cap_[b + 1] = item;
        cap_key_[b + 1] = key;
      }
      // Merge near-duplicates (consecutive in angle, and last vs first).
      int m = 0;
      for (int k = 0; k < nc; ++k) {
        const int v = cap_[k];
        if (m > 0 && near(v, cap_[m - 1])) continue;
        cap_[m++] = v;
      }
      while (m > 1 && near(cap_[m - 1], cap_[0])) --m;
      if (m >= 3) {
        if (nnf >= MF || nl + m > ML) return fail();
        nfstart_[nnf] = nl;
        nftag_[nnf] = tag;
        nfn_[nnf][0] = n.x;
        nfn_[nnf][1] = n.y;
        nfn_[nnf][2] = n.z;
        ++nnf;
        for (int k = 0; k < m; ++k) nloop_[nl++] = cap_[k];
      }
    }
    nfstart_[nnf] = nl;
    if (nnf < 4) {
      make_empty();
      return true;
    }
    // Compact the vertices used by the kept faces, copy faces back.
    int nvn = 0;
    for (int v = 0; v < nv; ++v) {
      if (remap_[v]) {
        vx[nvn] = vx[v];
        vy[nvn] = vy[v];
        vz[nvn] = vz[v];
        remap_[v] = nvn++;
      } else {
        remap_[v] = -1;
      }
    }
    // (The cap may have dropped merged vertices; they stay used by their other faces.)
    nv = nvn;
    for (int k = 0; k < nl; ++k) loop[k] = remap_[nloop_[k]];
    for (int f = 0; f <= nnf; ++f) fstart[f] = nfstart_[f];
    for (int f = 0; f < nnf; ++f) {
      ftag[f] = nftag_[f];
      fnx[f] = nfn_[f][0];
      fny[f] = nfn_[f][1];
      fnz[f] = nfn_[f][2];
    }
    nf = nnf;
    update_size();
    return true;
  }

  // Area of face f (from its loop and its exact normal).
  KOKKOS_INLINE_FUNCTION real face_area(int f) const {
    const int b0 = fstart[f], m = fstart[f + 1] - b0;
    real ax = 0, ay = 0, az = 0;
    const int v0 = loop[b0];
    for (int k = 1; k + 1 < m; ++k) {
      const int a = loop[b0 + k], b = loop[b0 + k + 1];
      const real ux = vx[a] - vx[v0], uy = vy[a] - vy[v0], uz = vz[a] - vz[v0];
      const real wx = vx[b] - vx[v0], wy = vy[b] - vy[v0], wz = vz[b] - vz[v0];
      ax += uy * wz - uz * wy;
      ay += uz * wx - ux * wz;
      az += ux * wy - uy * wx;
    }
    return real(0.5) * (ax * fnx[f] + ay * fny[f] + az * fnz[f]);
  }

  // Volume by the divergence theorem about the grain centre (valid with the centre outside).
  KOKKOS_INLINE_FUNCTION real volume() const {
    real vol = 0;
    for (int f = 0; f < nf; ++f) {
      const int v0 = loop[fstart[f]];
      const real h = fnx[f] * vx[v0] + fny[f] * vy[v0] + fnz[f] * vz[v0];
      vol += face_area(f) * h;
    }
    return vol / 3;
  }

 private:
  KOKKOS_INLINE_FUNCTION bool near(int a, int b) const {
    const real dx = vx[a] - vx[b], dy = vy[a] - vy[b], dz = vz[a] - vz[b];
    return dx * dx + dy * dy + dz * dz <= eps * eps;
  }
  KOKKOS_INLINE_FUNCTION void make_empty() {
    empty = true;
    nv = 0;
    nf = 0;
    fstart[0] = 0;
    rho = 0;
  }
  KOKKOS_INLINE_FUNCTION bool fail() {
    overflow = true;
    return false;
  }
};

}  // namespace kdem::laguerre
