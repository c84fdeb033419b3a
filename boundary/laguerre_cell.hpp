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

// Buffer capacities: vertex slots, faces, vertices per face.
template <int V, int F, int D>
struct Capacity {
  static constexpr int max_vertices = V;
  static constexpr int max_faces = F;
  static constexpr int max_face_vertices = D;
};
using CapacitySmall = Capacity<128, 64, 24>;
using CapacityLarge = Capacity<512, 256, 48>;
using CapacityHuge = Capacity<2048, 1024, 64>;

template <class Cap>
struct Cell {
  static constexpr int MV = Cap::max_vertices;
  static constexpr int MF = Cap::max_faces;
  static constexpr int MD = Cap::max_face_vertices;

  // Vertex slots [0, nv), relative to the grain centre; a slot is live when alive_[v] (slots of
  // vertices cut away are reused by later cuts, so no clip renumbers the faces).
  real vx[MV], vy[MV], vz[MV];
  int nv = 0;
  // Faces [0, nf): face f's loop is fv[f * MD .. f * MD + fdeg[f]).
  int fdeg[MF];
  int fv[MF * MD];
  int ftag[MF];
  real fnx[MF], fny[MF], fnz[MF];
  int nf = 0;
  bool overflow = false;
  bool empty = false;
  real rho = 0;  // distance of the farthest vertex
  real eps = 0;  // current tolerance

  // Scratch for clip().
  real s_[MV];
  unsigned char alive_[MV];
  int used_[MV];   // == stamp_: referenced by a kept face in the current clip
  int free_[MV];   // dead slots
  int nfree_ = 0;
  int stamp_ = 0;
  int tmp_[2 * MD + 2];
  int cut_a_[MV], cut_b_[MV], cut_v_[MV];
  int cap_[MV];
  real cap_key_[MV];

  KOKKOS_INLINE_FUNCTION bool alive(int v) const { return alive_[v] != 0; }
  KOKKOS_INLINE_FUNCTION int face_size(int f) const { return fdeg[f]; }
  // k-th vertex (slot index) of face f, counter-clockwise seen from outside.
  KOKKOS_INLINE_FUNCTION int face_vertex(int f, int k) const { return fv[f * MD + k]; }

  // The container box [lo, hi] in coordinates relative to the grain centre c.
  KOKKOS_INLINE_FUNCTION void init_box(const Vec3& lo, const Vec3& hi) {
    overflow = false;
    empty = false;
    nv = 8;
    nfree_ = 0;
    for (int v = 0; v < 8; ++v) {
      vx[v] = (v & 1) ? hi.x : lo.x;
      vy[v] = (v & 2) ? hi.y : lo.y;
      vz[v] = (v & 4) ? hi.z : lo.z;
      alive_[v] = 1;
      used_[v] = 0;
    }
    stamp_ = 0;
    // Counter-clockwise from outside; vertex index = ix + 2 iy + 4 iz.
    const int loops[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
    nf = 6;
    for (int f = 0; f < 6; ++f) {
      fdeg[f] = 4;
      for (int k = 0; k < 4; ++k) fv[f * MD + k] = loops[f][k];
      ftag[f] = side_tag(f / 2, f % 2);
      const real sgn = (f % 2) ? real(1) : real(-1);
      fnx[f] = (f / 2 == 0) ? sgn : real(0);
      fny[f] = (f / 2 == 1) ? sgn : real(0);
      fnz[f] = (f / 2 == 2) ? sgn : real(0);
    }
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
      make_empty();
      return;
    }
    update_size();
  }

  KOKKOS_INLINE_FUNCTION void update_size() {
    real m = 0;
    for (int v = 0; v < nv; ++v) {
      if (!alive_[v]) continue;
      const real r2 = vx[v] * vx[v] + vy[v] * vy[v] + vz[v] * vz[v];
      if (r2 > m) m = r2;
    }
    rho = math::sqrt(m);
    eps = tol_rel * rho;
  }

  // Clip by { y : y . n <= t } (n unit), the new face tagged `tag`. Returns true if the plane cut
  // the cell. On overflow sets `overflow` (the cell is then unusable).
  KOKKOS_INLINE_FUNCTION bool clip(const Vec3& n, real t, int tag) {
    if (empty || overflow) return false;
    if (!(t < rho + eps)) return false;
  // the plane lies beyond the farthest vertex
    // Branch-free (vectorisable): the extreme distances over the live vertices.
    real smax = -rho - eps - math::abs(t) - 1, smin = -smax;
    for (int v = 0; v < nv; ++v) {
      const real s = n.x * vx[v] + n.y * vy[v] + n.z * vz[v] - t;
      s_[v] = s;
      const bool live = alive_[v] != 0;
      smax = (live && s > smax) ? s : smax;
      smin = (live && s < smin) ? s : smin;
    }
    const bool any_out = smax > eps, any_in = smin < -eps;
    if (!any_out) return false;
    if (!any_in) {  // nothing of the cell survives with positive thickness
      make_empty();
      return true;
    }
    const int stamp = ++stamp_;
    int ncut = 0, nc = 0;
    // Faces: an untouched face (no vertex outside) stays as it is; a face with vertices outside
    // is clipped in place (Sutherland-Hodgman), or removed when fewer than 3 vertices remain.
    for (int f = 0; f < nf;) {
      int* loopf = fv + f * MD;
      const int m = fdeg[f];
      bool out = false;
      for (int k = 0; k < m; ++k) {
        const int a = loopf[k];
        if (s_[a] > eps) {
          out = true;
          break;
        }
      }
      if (!out) {
        for (int k = 0; k < m; ++k) {
          const int a = loopf[k];
          if (used_[a] != stamp) {
            used_[a] = stamp;
            if (s_[a] >= -eps) cap_[nc++] = a;  // on the plane (|s| <= eps): a cap vertex
          }
        }
        ++f;
        continue;
      }
      int q = 0;
      for (int k = 0; k < m; ++k) {
        const int a = loopf[k], b = loopf[k + 1 == m ? 0 : k + 1];
        const real sa = s_[a], sb = s_[b];
        if (sa <= eps) tmp_[q++] = a;
        if ((sa < -eps && sb > eps) || (sa > eps && sb < -eps)) {
          const int lo = a < b ? a : b, hi = a < b ? b : a;
          int nvtx = -1;
          for (int c = 0; c < ncut; ++c)
            if (cut_a_[c] == lo && cut_b_[c] == hi) {
              nvtx = cut_v_[c];
              break;
            }
          if (nvtx < 0) {
            if (ncut >= MV) return fail();
            if (nfree_ > 0) {
              nvtx = free_[--nfree_];
            } else {
              if (nv >= MV) return fail();
              nvtx = nv++;
            }
            const real sl = s_[lo], sh = s_[hi];
            const real w = sl / (sl - sh);
            vx[nvtx] = vx[lo] + w * (vx[hi] - vx[lo]);
            vy[nvtx] = vy[lo] + w * (vy[hi] - vy[lo]);
            vz[nvtx] = vz[lo] + w * (vz[hi] - vz[lo]);
            s_[nvtx] = 0;
            alive_[nvtx] = 2;  // new in this clip
            used_[nvtx] = stamp;
            cut_a_[ncut] = lo;
            cut_b_[ncut] = hi;
            cut_v_[ncut] = nvtx;
            ++ncut;
            cap_[nc++] = nvtx;
          }
          tmp_[q++] = nvtx;
        }
        if (q > MD) return fail();
      }
      if (q >= 3) {
        for (int k = 0; k < q; ++k) {
          const int a = tmp_[k];
          loopf[k] = a;
          if (used_[a] != stamp) {
            used_[a] = stamp;
            if (s_[a] >= -eps) cap_[nc++] = a;
          }
        }
        fdeg[f] = q;
        ++f;
      } else {
        // The face vanished (outside, or touching along an edge or at a vertex): the last face
        // takes its slot (and is examined next).
        --nf;
        if (f != nf) {
          const int* src = fv + nf * MD;
          const int ml = fdeg[nf];
          for (int k = 0; k < ml; ++k) loopf[k] = src[k];
          fdeg[f] = ml;
          ftag[f] = ftag[nf];
          fnx[f] = fnx[nf];
          fny[f] = fny[nf];
          fnz[f] = fnz[nf];
        }
      }
    }
    // The cap: kept vertices on the plane (cut vertices and old vertices within eps), in angular
    // order about their centroid, counter-clockwise about n (the outward normal).
    if (nc >= 3) {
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
          const real qq = pu / den;
          key = pw >= 0 ? 1 - qq : 3 + qq;
        }
        cap_key_[k] = key;
      }
      for (int a = 1; a < nc; ++a) {  // insertion sort (caps are small); ties by slot index
        const int item = cap_[a];
        const real key = cap_key_[a];
        int b = a - 1;
        while (b >= 0 && (cap_key_[b] > key || (cap_key_[b] == key && cap_[b] > item))) {
          cap_[b + 1] = cap_[b];
          cap_key_[b + 1] = cap_key_[b];
          --b;
        }
        cap_[b + 1] = item;
        cap_key_[b + 1] = key;
      }
      // Merge near-duplicates (consecutive in angle, and last vs first); the dropped ones stay
      // in their other faces.
      int m = 0;
      for (int k = 0; k < nc; ++k) {
        const int v = cap_[k];
        if (m > 0 && near(v, cap_[m - 1])) continue;
        cap_[m++] = v;
      }
      while (m > 1 && near(cap_[m - 1], cap_[0])) --m;
      if (m >= 3) {
        if (nf >= MF || m > MD) return fail();
        int* loopf = fv + nf * MD;
        for (int k = 0; k < m; ++k) loopf[k] = cap_[k];
        fdeg[nf] = m;
        ftag[nf] = tag;
        fnx[nf] = n.x;
        fny[nf] = n.y;
        fnz[nf] = n.z;
        ++nf;
      }
    }
    if (nf < 4) {
      make_empty();
      return true;
    }
    // Slots of vertices cut away (and of on-plane vertices no kept face uses) are freed; the
    // size is updated over the live ones.
    real r2max = 0;
    for (int v = 0; v < nv; ++v) {
      if (!alive_[v]) continue;
      if (alive_[v] == 2) {
        alive_[v] = 1;
      } else if (s_[v] > eps || (s_[v] >= -eps && used_[v] != stamp)) {
        alive_[v] = 0;
        free_[nfree_++] = v;
        continue;
      }
      const real r2 = vx[v] * vx[v] + vy[v] * vy[v] + vz[v] * vz[v];
      if (r2 > r2max) r2max = r2;
    }
    rho = math::sqrt(r2max);
    eps = tol_rel * rho;
    return true;
  }

  // Compact copy of the cell (for a later pass that continues from it): ints
  //   [nv, nf, deg_0 .. deg_{nf-1}, loops (renumbered live vertices), tags]
  // and reals [vertices (x, y, z) ..., normals (x, y, z) ...]. packed_ints()/packed_reals() give
  // the sizes. pack() uses the clip scratch (the cell stays valid).
  KOKKOS_INLINE_FUNCTION int live_vertices() const {
    int c = 0;
    for (int v = 0; v < nv; ++v) c += alive_[v] ? 1 : 0;
    return c;
  }
  KOKKOS_INLINE_FUNCTION int packed_ints() const {
    int c = 2 + 2 * nf;
    for (int f = 0; f < nf; ++f) c += fdeg[f];
    return c;
  }
  KOKKOS_INLINE_FUNCTION int packed_reals() const { return 3 * (live_vertices() + nf); }
  KOKKOS_INLINE_FUNCTION void pack(int* ib, real* rb) {
    int* remap = used_;  // scratch
    int m = 0;
    for (int v = 0; v < nv; ++v) {
      if (!alive_[v]) continue;
      remap[v] = m;
      rb[3 * m] = vx[v];
      rb[3 * m + 1] = vy[v];
      rb[3 * m + 2] = vz[v];
      ++m;
    }
    ib[0] = m;
    ib[1] = nf;
    int q = 2 + nf;
    for (int f = 0; f < nf; ++f) {
      ib[2 + f] = fdeg[f];
      for (int k = 0; k < fdeg[f]; ++k) ib[q++] = remap[fv[f * MD + k]];
    }
    for (int f = 0; f < nf; ++f) {
      ib[q++] = ftag[f];
      rb[3 * (m + f)] = fnx[f];
      rb[3 * (m + f) + 1] = fny[f];
      rb[3 * (m + f) + 2] = fnz[f];
    }
    stamp_ = 0;
    for (int v = 0; v < nv; ++v) used_[v] = 0;
  }
  // Restores a packed cell; false (and overflow set) if it does not fit this capacity.
  KOKKOS_INLINE_FUNCTION bool unpack(const int* ib, const real* rb) {
    overflow = false;
    empty = false;
    const int m = ib[0], nff = ib[1];
    if (m > MV || nff > MF) return fail();
    nv = m;
    nf = nff;
    nfree_ = 0;
    stamp_ = 0;
    for (int v = 0; v < m; ++v) {
      vx[v] = rb[3 * v];
      vy[v] = rb[3 * v + 1];
      vz[v] = rb[3 * v + 2];
      alive_[v] = 1;
      used_[v] = 0;
    }
    int q = 2 + nf;
    for (int f = 0; f < nf; ++f) {
      const int d = ib[2 + f];
      if (d > MD) return fail();
      fdeg[f] = d;
      for (int k = 0; k < d; ++k) fv[f * MD + k] = ib[q++];
    }
    for (int f = 0; f < nf; ++f) {
      ftag[f] = ib[q++];
      fnx[f] = rb[3 * (m + f)];
      fny[f] = rb[3 * (m + f) + 1];
      fnz[f] = rb[3 * (m + f) + 2];
    }
    if (nf < 4) make_empty();
    else update_size();
    return true;
  }

  // A plane that coincides (within eps, same orientation) with a container face takes that face
  // over: the face is retagged (the membrane's imaginary planes on the container's sides). Call
  // after clip() returned false. Returns true if a face was retagged.
  KOKKOS_INLINE_FUNCTION bool take_over_side(const Vec3& n, real t, int tag) {
    if (empty || overflow) return false;
    bool any = false;
    for (int f = 0; f < nf; ++f) {
      if (ftag[f] >= 0) continue;
      if (!(fnx[f] * n.x + fny[f] * n.y + fnz[f] * n.z > real(1) - real(1e-12))) continue;
      bool on = true;
      for (int k = 0; k < fdeg[f] && on; ++k) {
        const int v = fv[f * MD + k];
        const real s = n.x * vx[v] + n.y * vy[v] + n.z * vz[v] - t;
        on = s >= -eps && s <= eps;
      }
      if (on) {
        ftag[f] = tag;
        fnx[f] = n.x;
        fny[f] = n.y;
        fnz[f] = n.z;
        any = true;
      }
    }
    return any;
  }

  // Area of face f (from its loop and its exact normal).
  KOKKOS_INLINE_FUNCTION real face_area(int f) const {
    const int* loopf = fv + f * MD;
    const int m = fdeg[f];
    real ax = 0, ay = 0, az = 0;
    const int v0 = loopf[0];
    for (int k = 1; k + 1 < m; ++k) {
      const int a = loopf[k], b = loopf[k + 1];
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
      const int v0 = fv[f * MD];
      const real h = fnx[f] * vx[v0] + fny[f] * vy[v0] + fnz[f] * vz[v0];
      vol += face_area(f) * h;
    }
    return vol / 3;
  }
  // The same volume, with each face's area stored in areas[0, nf) (computed once).
  KOKKOS_INLINE_FUNCTION real volume(real* areas) const {
    real vol = 0;
    for (int f = 0; f < nf; ++f) {
      const int v0 = fv[f * MD];
      const real h = fnx[f] * vx[v0] + fny[f] * vy[v0] + fnz[f] * vz[v0];
      areas[f] = face_area(f);
      vol += areas[f] * h;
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
    nfree_ = 0;
    rho = 0;
  }
  KOKKOS_INLINE_FUNCTION bool fail() {
    overflow = true;
    return false;
  }
};

}  // namespace kdem::laguerre
