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
// Representation (edge-based, the idea of Voro++'s voronoicell; written from that description):
// every vertex (relative coordinates) carries its edges in counter-clockwise order seen from
// outside the cell: ed[v][k] is the k-th neighbour vertex, bk[v][k] the index of v in the list of
// ed[v][k] (so ed[ed[v][k]][bk[v][k]] == v), and fc[v][k] the face to the left of the directed
// edge v -> ed[v][k]: the face that leaves v along edge k and arrives at v along edge k + 1.
// Walking a face counter-clockwise (seen from outside): arriving at u along its edge l, leave
// along edge l - 1. Faces exist only as ids in these tables, each id with its tag (the
// neighbour's index (>= 0) or a container side, laguerre::side_tag: -1 .. -6 = xlo, xhi, ylo,
// yhi, zlo, zhi, the convention of Voro++'s neighbour lists) and its exact unit normal (r / d for
// a neighbour, +-e for a container side). finalize() lists the face loops (counter-clockwise from
// outside, so sum_k v_k x v_{k+1} = 2 a n) for the areas, the volume and the output.
//
// Clipping by a plane (clip()): signed distances s_v = n . v - t; s_v > eps is outside ("out"),
// everything else is kept, |s_v| <= eps being "on" the plane. The new face is traced from one
// edge that leaves the kept part (a crossing edge u -> w, u kept, w out): the next crossing
// counter-clockwise around the new face is found by walking the face left of w -> u backwards
// through out vertices (at an out vertex x reached along its edge j, go on along edge j + 1) to
// the next kept vertex. Each crossing gives the new face one corner: a new vertex on the edge
// when u is strictly inside, u itself when u is on the plane (consecutive crossings at the same
// on vertex give one corner). A new vertex has degree 3 (the kept end and its two neighbours on
// the new face); an on vertex loses its run of out edges and gains its two neighbours on the new
// face (an edge that lies in the plane and already exists is reused, and the face between, now a
// 2-gon, disappears). All out vertices are then dropped. So a cut costs the distances plus work
// in proportion to the edges it crosses and removes: no face is clipped one by one, nothing is
// sorted. Before anything is changed the cut is checked for consistency (one closed cycle through
// every crossing edge, each on vertex's out edges one contiguous run met consecutively, degree
// >= 3 everywhere, no doubled edge); a cut that fails it (a tolerance artefact: vertices within
// rounding of each other or of the plane classified inconsistently) is retried with the "on"
// band widened 16x (up to 3 times), and a cut that still fails marks the cell `overflow` (the
// driver's retry, then an error: never a silently wrong cell).
//
// Tolerance: eps = tol_rel x rho (the current cell size), tol_rel = 1e-12: far above the rounding
// of relative coordinates (~1e-16 rho) and far below the 1e-9 agreement the tests ask for. A
// vertex within eps of a plane is treated as on it, so near-coplanar neighbours, degree-4+
// vertices (lattices) and planes through existing vertices make no slivers; a plane with no
// vertex beyond eps does not cut, one with none inside -eps leaves no cell (empty: a grain whose
// power cell vanishes, as Voro++ also reports: no cell).
//
// Buffers are fixed-size arrays (template parameter Cap: vertex slots, face ids, edges per
// vertex); every write is checked and an overflow sets `overflow` and stops the cell (the driver
// retries the grain with the next larger capacity: no silent truncation). The vertex table stays
// dense (a removed vertex's slot is filled by the last vertex, whose neighbours are redirected),
// so the distance loop has no holes; face ids are compacted when their table is full. The cell
// also keeps which container sides still carry a face (has_side(), updated from the faces a cut
// touches) and its farthest vertex (rho is recomputed only when that vertex is cut away).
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

// Buffer capacities: vertex slots, face ids (and listed faces), edges per vertex (<= 32).
template <int V, int F, int D>
struct Capacity {
  static constexpr int max_vertices = V;
  static constexpr int max_faces = F;
  static constexpr int max_degree = D;
  static_assert(D >= 3 && D <= 32, "vertex degree bound: 3 .. 32 (visited masks are 32 bits)");
  static_assert(V <= 32767 && F <= 32767, "vertex and face numbers are stored as short");
};
using CapacitySmall = Capacity<128, 64, 12>;
using CapacityLarge = Capacity<512, 256, 16>;
// (A cell's buffers are per-thread memory on a GPU, where a kernel may use at most 512 KB:
// CapacityHuge is ~490 KB.)
using CapacityHuge = Capacity<2048, 1024, 20>;

template <class Cap>
struct Cell {
  static constexpr int MV = Cap::max_vertices;
  static constexpr int MF = Cap::max_faces;
  static constexpr int MD = Cap::max_degree;
  static constexpr int ML = 4 * MV;  // corners of all listed faces (= directed edges)

  // Vertices [0, nv), relative to the grain centre (kept dense: a removed vertex's slot is
  // filled by the last vertex).
  real vx[MV], vy[MV], vz[MV];
  int nv = 0;
  // Listed faces (after finalize()): [0, nf), tag, exact unit normal, loop.
  int nf = 0;
  int ftag[MF];
  real fnx[MF], fny[MF], fnz[MF];
  bool overflow = false;
  bool empty = false;
  real rho = 0;  // distance of the farthest vertex
  real eps = 0;  // current tolerance

  // Edge tables (see the header comment).
  unsigned char deg_[MV];
  short ed_[MV * MD];  // (short: the per-thread memory of the largest capacity stays < 512 KB)
  unsigned char bk_[MV * MD];
  short fc_[MV * MD];
  // Face ids [0, nid_): tag and normal.
  int nid_ = 0;
  int tag_[MF];
  real nx_[MF], ny_[MF], nz_[MF];
  // Face loops of finalize().
  int foff_[MF + 1];
  int floop_[ML];

  real r2_[MV];         // |v|^2
  int far_ = 0;         // the farthest vertex (rho^2 = r2_[far_])
  int side_alive_ = 0;  // bit s: a face on container side s is left

  // Scratch for clip().
  real s_[MV];
  int out_[MV];              // the out vertices of a cut
  int posn_[MV], posp_[MV];  // corners: index of the edge to the next / previous corner
  int stamp_ = 0;
  int vst_[MV];                   // == stamp_: vm_/vpos_ valid for this cut
  unsigned int vm_[MV];           // crossings (edge bits) met; finalize(): directed edges listed
  int vpos_[MV];                  // corner index of an on vertex; pack(): new vertex number
  int cu_[MV], ck_[MV];           // crossings in the order met: kept vertex, its edge index
  int pv_[MV];                    // corners of the new face: vertex (>= 0) or -(crossing + 1) (new)
  int run_lo_[MV], run_len_[MV];  // on-vertex corners: their run of out edges
  int fmap_[MF];                  // face id remapping (compaction, pack)
  int tmp_e_[MD + 2], tmp_f_[MD + 2];
  unsigned char tmp_b_[MD + 2];
  int pk_e_ = 0, pk_f_ = 0, pk_nv_ = -1, pk_nid_ = -1, pk_stamp_ = -1;
  bool pk_valid_ = false;

  KOKKOS_INLINE_FUNCTION bool alive(int v) const { return v >= 0 && v < nv; }
  KOKKOS_INLINE_FUNCTION int degree(int v) const { return deg_[v]; }
  KOKKOS_INLINE_FUNCTION int face_size(int f) const { return foff_[f + 1] - foff_[f]; }
  // k-th vertex (slot index) of listed face f, counter-clockwise seen from outside.
  KOKKOS_INLINE_FUNCTION int face_vertex(int f, int k) const { return floop_[foff_[f] + k]; }

  // The container box [lo, hi] in coordinates relative to the grain centre c.
  KOKKOS_INLINE_FUNCTION void init_box(const Vec3& lo, const Vec3& hi) {
    overflow = false;
    empty = false;
    nv = 8;
    stamp_ = 0;
    nf = 0;
    side_alive_ = 63;
    pk_valid_ = false;
    for (int v = 0; v < 8; ++v) {
      const int b[3] = {v & 1, (v >> 1) & 1, (v >> 2) & 1};
      vx[v] = b[0] ? hi.x : lo.x;
      vy[v] = b[1] ? hi.y : lo.y;
      vz[v] = b[2] ? hi.z : lo.z;
      r2_[v] = vx[v] * vx[v] + vy[v] * vy[v] + vz[v] * vz[v];
      vst_[v] = 0;
      deg_[v] = 3;
      // Counter-clockwise about the outward corner direction (sx, sy, sz): axes x, y, z when
      // sx sy sz > 0, else x, z, y.
      const bool pos = ((b[0] + b[1] + b[2]) & 1) == 1;
      const int ax[3] = {0, pos ? 1 : 2, pos ? 2 : 1};
      for (int k = 0; k < 3; ++k) {
        ed_[v * MD + k] = v ^ (1 << ax[k]);
        const int c = 3 - ax[k] - ax[(k + 1) % 3];  // the face between edges k and k + 1
        fc_[v * MD + k] = static_cast<short>(2 * c + b[c]);
      }
    }
    // Back indices: v's edge along axis a reaches u = v ^ (1 << a), of the other parity, where
    // axis a has index a (odd parity: x, y, z) or 0, 2, 1 for a = 0, 1, 2 (even: x, z, y).
    for (int v = 0; v < 8; ++v) {
      const bool u_odd = (((v & 1) + ((v >> 1) & 1) + ((v >> 2) & 1)) & 1) == 0;
      for (int k = 0; k < 3; ++k) {
        const int a = ed_[v * MD + k] ^ v;  // 1, 2 or 4
        const int axis = a == 1 ? 0 : (a == 2 ? 1 : 2);
        bk_[v * MD + k] = static_cast<unsigned char>(u_odd ? axis : (axis == 0 ? 0 : 3 - axis));
      }
    }
    nid_ = 6;
    for (int f = 0; f < 6; ++f) {
      tag_[f] = side_tag(f / 2, f % 2);
      const real sgn = (f % 2) ? real(1) : real(-1);
      nx_[f] = (f / 2 == 0) ? sgn : real(0);
      ny_[f] = (f / 2 == 1) ? sgn : real(0);
      nz_[f] = (f / 2 == 2) ? sgn : real(0);
    }
    if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
      make_empty();
      return;
    }
    update_size();
  }

  KOKKOS_INLINE_FUNCTION void update_size() {
    real m = -1;
    int f = 0;
    for (int v = 0; v < nv; ++v) {
      const bool more = r2_[v] > m;
      m = more ? r2_[v] : m;
      f = more ? v : f;
    }
    far_ = f;
    rho = math::sqrt(m > 0 ? m : real(0));
    eps = tol_rel * rho;
  }

  // Clip by { y : y . n <= t } (n unit), the new face tagged `tag`. Returns true if the plane cut
  // the cell. On overflow sets `overflow` (the cell is then unusable). Call finalize() before
  // reading the faces.
  KOKKOS_INLINE_FUNCTION bool clip(const Vec3& n, real t, int tag) {
    if (empty || overflow) return false;
    if (!(t < rho + eps)) return false;  // the plane lies beyond the farthest vertex
    // Branch-free (vectorisable): the distances and the numbers of vertices beyond +-eps.
    // (Counting in reals lets the compiler vectorise the loop; the counts are exact.)
    real nout = 0, nin = 0;
    const real ax = n.x, ay = n.y, az = n.z, e0 = eps;  // (locals: no aliasing with s_)
    const int nv0 = nv;
    for (int v = 0; v < nv0; ++v) {
      const real s = ax * vx[v] + ay * vy[v] + az * vz[v] - t;
      s_[v] = s;
      nout += s > e0 ? real(1) : real(0);
      nin += s < -e0 ? real(1) : real(0);
    }
    real e = eps;
    for (int attempt = 0; attempt < 4; ++attempt, e *= 16) {
      if (attempt > 0) {
        nout = nin = 0;
        for (int v = 0; v < nv; ++v) {
          nout += s_[v] > e ? real(1) : real(0);
          nin += s_[v] < -e ? real(1) : real(0);
        }
      }
      if (!(nout > 0)) return false;
      if (!(nin > 0)) {  // nothing of the cell survives with positive thickness
        make_empty();
        return true;
      }
      const int r = cut(n, tag, e, static_cast<int>(nout));
      if (r > 0) return true;
      if (r < 0) return fail();
    }
    return fail();  // inconsistent at every band width (not seen in the tests)
  }

  // True while a face on a container side in `sides` (bit s: side s) is left.
  KOKKOS_INLINE_FUNCTION bool has_side(int sides) const { return !empty && (side_alive_ & sides) != 0; }

  // Lists the faces: nf, ftag, fnx/fny/fnz, face_size(), face_vertex(). Sets overflow if they do
  // not fit (the driver retries with the next capacity).
  KOKKOS_INLINE_FUNCTION void finalize() {
    nf = 0;
    if (empty || overflow) return;
    for (int v = 0; v < nv; ++v) vm_[v] = 0;
    int pos = 0;
    for (int v = 0; v < nv; ++v) {
      for (int k = 0; k < deg_[v]; ++k) {
        if ((vm_[v] >> k) & 1u) continue;
        if (nf == MF) {
          fail();
          return;
        }
        const int id = fc_[v * MD + k];
        ftag[nf] = tag_[id];
        fnx[nf] = nx_[id];
        fny[nf] = ny_[id];
        fnz[nf] = nz_[id];
        foff_[nf] = pos;
        int a = v, ka = k;
        do {
          if (pos == ML) {
            fail();
            return;
          }
          vm_[a] |= 1u << ka;
          floop_[pos++] = a;
          const int b = ed_[a * MD + ka];
          const int j = bk_[a * MD + ka];
          ka = (j == 0 ? deg_[b] : j) - 1;
          a = b;
        } while (a != v || ka != k);
        ++nf;
      }
    }
    foff_[nf] = pos;
  }

  // Compact copy of the cell (for a later pass that continues from it): ints
  //   [nv, nid, deg_0 .. deg_{nv-1}, edges per vertex, back indices, face ids (renumbered),
  //    face tags]
  // and reals [vertices (x, y, z) ..., face normals (x, y, z) ...]. packed_ints()/packed_reals()
  // give the sizes.
  // (The sizes and numbering are computed once and kept until the cell changes.)
  KOKKOS_INLINE_FUNCTION int packed_ints() {
    prepare_pack();
    return 2 + nv + 3 * pk_e_ + pk_f_;
  }
  KOKKOS_INLINE_FUNCTION int packed_reals() {
    prepare_pack();
    return 3 * (nv + pk_f_);
  }
  KOKKOS_INLINE_FUNCTION void pack(int* ib, real* rb) {
    prepare_pack();
    pk_valid_ = false;
    const int m = nv, nff = pk_f_, ne = pk_e_;
    ib[0] = m;
    ib[1] = nff;
    int* degs = ib + 2;
    int* eds = degs + m;
    int* bks = eds + ne;
    int* fcs = bks + ne;
    int* tags = fcs + ne;
    int q = 0;
    for (int v = 0; v < nv; ++v) {
      rb[3 * v] = vx[v];
      rb[3 * v + 1] = vy[v];
      rb[3 * v + 2] = vz[v];
      degs[v] = deg_[v];
      for (int k = 0; k < deg_[v]; ++k, ++q) {
        eds[q] = ed_[v * MD + k];
        bks[q] = bk_[v * MD + k];
        fcs[q] = fmap_[fc_[v * MD + k]];
      }
    }
    for (int f = 0; f < nid_; ++f) {
      const int g = fmap_[f];
      if (g < 0) continue;
      tags[g] = tag_[f];
      rb[3 * (m + g)] = nx_[f];
      rb[3 * (m + g) + 1] = ny_[f];
      rb[3 * (m + g) + 2] = nz_[f];
    }
  }
  // Restores a packed cell; false (and overflow set) if it does not fit this capacity.
  KOKKOS_INLINE_FUNCTION bool unpack(const int* ib, const real* rb) {
    overflow = false;
    empty = false;
    nf = 0;
    const int m = ib[0], nff = ib[1];
    if (m > MV || nff > MF) return fail();
    const int* degs = ib + 2;
    int ne = 0;
    for (int v = 0; v < m; ++v) {
      if (degs[v] > MD) return fail();
      ne += degs[v];
    }
    const int* eds = degs + m;
    const int* bks = eds + ne;
    const int* fcs = bks + ne;
    const int* tags = fcs + ne;
    nv = m;
    stamp_ = 0;
    pk_valid_ = false;
    int q = 0;
    for (int v = 0; v < m; ++v) {
      vx[v] = rb[3 * v];
      vy[v] = rb[3 * v + 1];
      vz[v] = rb[3 * v + 2];
      r2_[v] = vx[v] * vx[v] + vy[v] * vy[v] + vz[v] * vz[v];
      vst_[v] = 0;
      deg_[v] = static_cast<unsigned char>(degs[v]);
      for (int k = 0; k < degs[v]; ++k, ++q) {
        ed_[v * MD + k] = eds[q];
        bk_[v * MD + k] = static_cast<unsigned char>(bks[q]);
        fc_[v * MD + k] = static_cast<short>(fcs[q]);
      }
    }
    nid_ = nff;
    for (int f = 0; f < nff; ++f) {
      tag_[f] = tags[f];
      nx_[f] = rb[3 * (m + f)];
      ny_[f] = rb[3 * (m + f) + 1];
      nz_[f] = rb[3 * (m + f) + 2];
    }
    side_alive_ = 0;
    for (int e = 0; e < ne; ++e) {
      const int t = tags[fcs[e]];
      side_alive_ |= t < 0 ? 1 << side_index(t) : 0;
    }
    if (m < 4)
      make_empty();
    else
      update_size();
    return true;
  }

  // A plane that coincides (within eps, same orientation) with a container face takes that face
  // over: the face is retagged (the membrane's imaginary planes on the container's sides). Call
  // after clip() returned false. Returns true if a face was retagged.
  KOKKOS_INLINE_FUNCTION bool take_over_side(const Vec3& n, real t, int tag) {
    if (empty || overflow) return false;
    bool any = false;
    for (int f = 0; f < nid_; ++f) {
      if (tag_[f] >= 0) continue;
      if (!(nx_[f] * n.x + ny_[f] * n.y + nz_[f] * n.z > real(1) - real(1e-12))) continue;
      bool found = false, on = true;
      for (int v = 0; v < nv && on; ++v) {
        bool in_face = false;
        for (int k = 0; k < deg_[v] && !in_face; ++k) in_face = fc_[v * MD + k] == f;
        if (!in_face) continue;
        found = true;
        const real s = n.x * vx[v] + n.y * vy[v] + n.z * vz[v] - t;
        on = s >= -eps && s <= eps;
      }
      if (found && on) {
        side_alive_ &= ~(1 << side_index(tag_[f]));
        tag_[f] = tag;
        nx_[f] = n.x;
        ny_[f] = n.y;
        nz_[f] = n.z;
        any = true;
      }
    }
    return any;
  }

  // Area of listed face f (from its loop and its exact normal).
  KOKKOS_INLINE_FUNCTION real face_area(int f) const {
    const int* loopf = floop_ + foff_[f];
    const int m = face_size(f);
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

  // Volume by the divergence theorem about the grain centre (valid with the centre outside);
  // needs finalize().
  KOKKOS_INLINE_FUNCTION real volume() const {
    real vol = 0;
    for (int f = 0; f < nf; ++f) {
      const int v0 = floop_[foff_[f]];
      const real h = fnx[f] * vx[v0] + fny[f] * vy[v0] + fnz[f] * vz[v0];
      vol += face_area(f) * h;
    }
    return vol / 3;
  }
  // The same volume, with each face's area stored in areas[0, nf) (computed once).
  KOKKOS_INLINE_FUNCTION real volume(real* areas) const {
    real vol = 0;
    for (int f = 0; f < nf; ++f) {
      const int v0 = floop_[foff_[f]];
      const real h = fnx[f] * vx[v0] + fny[f] * vy[v0] + fnz[f] * vz[v0];
      areas[f] = face_area(f);
      vol += areas[f] * h;
    }
    return vol / 3;
  }

  // The cut itself (clip() has computed s_ and checked that vertices lie on both sides of the
  // band [-e, e]; nout vertices lie beyond e). Returns 1 when done, 0 when the classification
  // is inconsistent (nothing was changed), -1 on overflow (nothing was changed).
  KOKKOS_INLINE_FUNCTION int cut(const Vec3& n, int tag, real e, int nout) {
    CutPlan c;
    c.stamp = ++stamp_;
    int r = find_out_vertices(e, nout, c);
    if (r == 1) r = trace_new_face(e, c);
    if (r == 1) r = check_corners(e, c);
    if (r != 1) return r;
    if (c.nnew > MV - nv) return -1;
    if (nid_ == MF) compact_faces();
    if (nid_ == MF) return -1;
    // Apply: from here on the cut cannot fail.
    const int nface = nid_++;
    tag_[nface] = tag;
    nx_[nface] = n.x;
    ny_[nface] = n.y;
    nz_[nface] = n.z;
    insert_new_vertices(c, nface);
    const int surv = relink_corners(c, nface);
    link_new_face(c);
    side_alive_ &= ~(c.touched & ~surv);
    drop_out_vertices(e, c);
    return 1;
  }

 private:
  // The steps of cut(), each called once (forced inline: the same code as one function).
  // What the steps find out and hand on.
  struct CutPlan {
    int stamp = 0;   // vst_[v] == stamp: v was met by this cut
    int no = 0;      // out vertices out_[0, no)
    int ncross = 0;  // crossing edges (out vertex -> kept vertex)
    int su = -1;     // a first crossing: the kept vertex and its edge index
    int sk = -1;
    int touched = 0;  // bit s: a face on container side s loses vertices
    int m = 0;        // corners of the new face pv_[0, m)
    int nnew = 0;     // of which new vertices
  };

  // cut() step 1: the out vertices (connected: a plane splits a convex polytope's vertex graph
  // into connected parts; checked against the count nout), the crossing edges and a first one,
  // and the container sides whose faces lose vertices. Returns 1, 0 (inconsistent) or -1
  // (overflow); changes nothing but scratch.
  KOKKOS_FORCEINLINE_FUNCTION int find_out_vertices(real e, int nout, CutPlan& c) {
    int w0 = 0;
    while (w0 < nv && !(s_[w0] > e)) ++w0;
    if (w0 == nv) return 0;
    c.no = 1;
    out_[0] = w0;
    vst_[w0] = c.stamp;
    for (int q = 0; q < c.no; ++q) {
      const int w = out_[q];
      const int d = deg_[w];
      for (int j = 0; j < d; ++j) {
        const int y = ed_[w * MD + j];
        const int t = tag_[fc_[w * MD + j]];
        c.touched |= t < 0 ? 1 << side_index(t) : 0;
        if (s_[y] > e) {
          if (vst_[y] != c.stamp) {
            vst_[y] = c.stamp;
            out_[c.no++] = y;
          }
        } else {
          if (c.su < 0) {
            c.su = y;
            c.sk = bk_[w * MD + j];
          }
          ++c.ncross;
        }
      }
    }
    if (c.no != nout || c.ncross == 0) return 0;
    if (c.ncross > MV) return -1;
    return 1;
  }

  // cut() step 2: traces the new face counter-clockwise about the plane normal from the first
  // crossing: corners pv_[0, m), each a kept vertex on the plane (>= 0) or -(crossing + 1) for
  // a new vertex on a crossing edge. Returns 1 or 0 (inconsistent); changes nothing but scratch.
  KOKKOS_FORCEINLINE_FUNCTION int trace_new_face(real e, CutPlan& c) {
    const int stamp = c.stamp;
    int m = 0, nc = 0, nnew = 0;
    int u = c.su, k = c.sk;
    int steps = 0;
    const int limit = nv * MD;
    bool tail = false;  // the cycle came back to the first corner's on vertex
    do {
      if (nc == c.ncross) return 0;
      if (vst_[u] != stamp) {
        vst_[u] = stamp;
        vm_[u] = 0;
        vpos_[u] = -1;
      }
      const unsigned int bit = 1u << k;
      if (vm_[u] & bit) return 0;
      vm_[u] |= bit;
      cu_[nc] = u;
      ck_[nc] = k;
      ++nc;
      if (s_[u] >= -e) {  // on the plane: the vertex is the corner
        if (!(m > 0 && pv_[m - 1] == u)) {
          if (vpos_[u] >= 0) {
            if (vpos_[u] != 0) return 0;
            tail = true;
          } else {
            if (tail) return 0;
            vpos_[u] = m;
            pv_[m++] = u;
          }
        }
      } else {
        if (tail) return 0;
        pv_[m++] = -nc;
        ++nnew;
      }
      int x = ed_[u * MD + k], j = bk_[u * MD + k];
      for (;;) {
        const int dx = deg_[x];
        const int j2 = j + 1 == dx ? 0 : j + 1;
        const int y = ed_[x * MD + j2];
        if (s_[y] <= e) {
          u = y;
          k = bk_[x * MD + j2];
          break;
        }
        j = bk_[x * MD + j2];
        x = y;
        if (++steps > limit) return 0;
      }
    } while (u != c.su || k != c.sk);
    if (nc != c.ncross || m < 3) return 0;
    c.m = m;
    c.nnew = nnew;
    return 1;
  }

  // cut() step 3: each on-vertex corner has one contiguous run of out edges (run_lo_, run_len_),
  // a result degree in [3, MD], no edge twice and no edge in the plane to a corner other than
  // its two neighbours on the new face. Returns 1, 0 (inconsistent) or -1 (overflow).
  KOKKOS_FORCEINLINE_FUNCTION int check_corners(real e, const CutPlan& c) {
    const int m = c.m;
    for (int i = 0; i < m; ++i) {
      const int a = pv_[i];
      if (a < 0) continue;
      const int d = deg_[a];
      const short* ea = ed_ + a * MD;
      int lo = -1, len = 0, starts = 0;
      for (int q = 0; q < d; ++q) {
        const bool o = s_[ea[q]] > e;
        const bool op = s_[ea[q == 0 ? d - 1 : q - 1]] > e;
        len += o ? 1 : 0;
        if (o && !op) {
          lo = q;
          ++starts;
        }
      }
      if (starts != 1 || len >= d) return 0;
      run_lo_[i] = lo;
      run_len_[i] = len;
      const int hi = (lo + len - 1) % d;
      const int nx = pv_[i + 1 == m ? 0 : i + 1], pr = pv_[i == 0 ? m - 1 : i - 1];
      const int before = lo == 0 ? d - 1 : lo - 1, after = hi + 1 == d ? 0 : hi + 1;
      const bool skip_n = nx >= 0 && nx == ea[before];
      const bool skip_p = pr >= 0 && pr == ea[after];
      const int nd = d - len + 2 - (skip_n ? 1 : 0) - (skip_p ? 1 : 0);
      if (nd < 3) return 0;
      if (nd > MD) return -1;
      for (int q = 0; q < d; ++q) {
        const int b = ea[q];
        if (s_[b] > e) continue;
        if ((skip_n && q == before) || (skip_p && q == after)) continue;
        if (b == nx || b == pr) return 0;                                  // a doubled edge
        if (s_[b] >= -e && vst_[b] == c.stamp && vpos_[b] >= 0) return 0;  // a chord in the plane
      }
    }
    return 1;
  }

  // cut() step 4a: a new vertex on each crossing edge from strictly inside (appended after the
  // live ones), of degree 3: the kept vertex, and (set by relink_corners) its two neighbours on
  // new face nface.
  KOKKOS_FORCEINLINE_FUNCTION void insert_new_vertices(const CutPlan& c, int nface) {
    for (int i = 0; i < c.m; ++i) {
      if (pv_[i] >= 0) continue;
      const int cr = -pv_[i] - 1;
      const int a = cu_[cr], ka = ck_[cr];
      const int w = ed_[a * MD + ka];
      const int p = nv++;
      const real sa = s_[a], sw = s_[w];
      const real wt = sa / (sa - sw);
      vx[p] = vx[a] + wt * (vx[w] - vx[a]);
      vy[p] = vy[a] + wt * (vy[w] - vy[a]);
      vz[p] = vz[a] + wt * (vz[w] - vz[a]);
      r2_[p] = vx[p] * vx[p] + vy[p] * vy[p] + vz[p] * vz[p];
      s_[p] = 0;
      vst_[p] = 0;
      deg_[p] = 3;
      ed_[p * MD] = a;
      bk_[p * MD] = static_cast<unsigned char>(ka);
      fc_[p * MD] = fc_[a * MD + (ka == 0 ? deg_[a] - 1 : ka - 1)];
      fc_[p * MD + 1] = static_cast<short>(nface);
      fc_[p * MD + 2] = fc_[a * MD + ka];
      ed_[a * MD + ka] = p;
      bk_[a * MD + ka] = 0;
      pv_[i] = p;
      run_len_[i] = -1;  // marks a new vertex
      posn_[i] = 1;
      posp_[i] = 2;
    }
  }

  // cut() step 4b: links along the new face; each on-vertex corner's run of out edges is
  // replaced by its two neighbours on the face (posn_/posp_: the edge indices to them). Returns
  // the container sides that keep a face at a corner (the crossed faces that survive).
  KOKKOS_FORCEINLINE_FUNCTION int relink_corners(const CutPlan& c, int nface) {
    const int m = c.m;
    int surv = 0;
    for (int i = 0; i < m; ++i) {
      const int a = pv_[i];
      const int nx = pv_[i + 1 == m ? 0 : i + 1], pr = pv_[i == 0 ? m - 1 : i - 1];
      if (run_len_[i] < 0) {
        ed_[a * MD + 1] = nx;
        ed_[a * MD + 2] = pr;
        const int t0 = tag_[fc_[a * MD]], t2 = tag_[fc_[a * MD + 2]];
        surv |= (t0 < 0 ? 1 << side_index(t0) : 0) | (t2 < 0 ? 1 << side_index(t2) : 0);
        continue;
      }
      const int d = deg_[a], lo = run_lo_[i], len = run_len_[i];
      const int hi = (lo + len - 1) % d;
      short* ea = ed_ + a * MD;
      const bool skip_n = nx == ea[lo == 0 ? d - 1 : lo - 1];
      const bool skip_p = pr == ea[hi + 1 == d ? 0 : hi + 1];
      const short f_hi = fc_[a * MD + hi];
      int cnt = 0;
      for (int q = 0; q < d - len; ++q) {
        int j = hi + 1 + q;
        j = j >= d ? j - d : j;
        tmp_e_[cnt] = ea[j];
        tmp_b_[cnt] = bk_[a * MD + j];
        tmp_f_[cnt] = fc_[a * MD + j];
        ++cnt;
      }
      const int kept = cnt;
      if (skip_n) {
        tmp_f_[cnt - 1] = nface;  // the in-plane edge now borders the new face
        posn_[i] = cnt - 1;
      } else {
        tmp_e_[cnt] = nx;
        tmp_b_[cnt] = 0;
        tmp_f_[cnt] = nface;
        posn_[i] = cnt;
        ++cnt;
      }
      if (skip_p) {
        posp_[i] = 0;
      } else {
        tmp_e_[cnt] = pr;
        tmp_b_[cnt] = 0;
        tmp_f_[cnt] = f_hi;
        posp_[i] = cnt;
        ++cnt;
      }
      for (int q = 0; q < cnt; ++q) {
        ea[q] = tmp_e_[q];
        bk_[a * MD + q] = tmp_b_[q];
        fc_[a * MD + q] = static_cast<short>(tmp_f_[q]);
        const int t = tag_[tmp_f_[q]];
        surv |= t < 0 ? 1 << side_index(t) : 0;
      }
      deg_[a] = static_cast<unsigned char>(cnt);
      // Kept edges to vertices off the new face: their back indices.
      for (int q = 0; q < kept; ++q) {
        if ((skip_n && q == kept - 1) || (skip_p && q == 0)) continue;
        bk_[ea[q] * MD + tmp_b_[q]] = static_cast<unsigned char>(q);
      }
    }
    return surv;
  }

  // cut() step 4c: the back indices of the edges along the new face.
  KOKKOS_FORCEINLINE_FUNCTION void link_new_face(const CutPlan& c) {
    for (int i = 0; i < c.m; ++i) {
      const int i1 = i + 1 == c.m ? 0 : i + 1;
      const int a = pv_[i], b = pv_[i1];
      bk_[a * MD + posn_[i]] = static_cast<unsigned char>(posp_[i1]);
      bk_[b * MD + posp_[i1]] = static_cast<unsigned char>(posn_[i]);
    }
  }

  // cut() step 5: drops the out vertices (each slot is filled by the last live vertex) and
  // updates rho when the farthest vertex was cut off or moved.
  KOKKOS_FORCEINLINE_FUNCTION void drop_out_vertices(real e, const CutPlan& c) {
    const bool far_cut = s_[far_] > e;
    for (int q = 0; q < c.no; ++q) deg_[out_[q]] = 0;  // dead
    for (int q = 0; q < c.no; ++q) {
      const int h = out_[q];
      while (nv > 0 && deg_[nv - 1] == 0) --nv;
      if (h >= nv) continue;
      move_vertex(nv - 1, h);
      --nv;
    }
    while (nv > 0 && deg_[nv - 1] == 0) --nv;
    if (far_cut || far_ >= nv) update_size();  // (far_ >= nv: moved, not expected)
  }

  // Moves vertex a into the free slot h (the neighbours' edges follow).
  KOKKOS_INLINE_FUNCTION void move_vertex(int a, int h) {
    vx[h] = vx[a];
    vy[h] = vy[a];
    vz[h] = vz[a];
    r2_[h] = r2_[a];
    s_[h] = s_[a];
    vst_[h] = vst_[a];
    const int d = deg_[a];
    deg_[h] = static_cast<unsigned char>(d);
    for (int k = 0; k < d; ++k) {
      const int b = ed_[a * MD + k];
      const int j = bk_[a * MD + k];
      ed_[h * MD + k] = b;
      bk_[h * MD + k] = static_cast<unsigned char>(j);
      fc_[h * MD + k] = fc_[a * MD + k];
      ed_[b * MD + j] = h;
    }
    deg_[a] = 0;
    if (far_ == a) far_ = h;
  }
  // Renumbers the face ids in use (order kept), freeing the ids of faces that were cut away.
  KOKKOS_INLINE_FUNCTION void compact_faces() {
    for (int f = 0; f < nid_; ++f) fmap_[f] = -1;
    for (int v = 0; v < nv; ++v)
      for (int k = 0; k < deg_[v]; ++k) fmap_[fc_[v * MD + k]] = 0;
    int g = 0;
    for (int f = 0; f < nid_; ++f) {
      if (fmap_[f] < 0) continue;
      fmap_[f] = g;
      tag_[g] = tag_[f];
      nx_[g] = nx_[f];
      ny_[g] = ny_[f];
      nz_[g] = nz_[f];
      ++g;
    }
    for (int v = 0; v < nv; ++v)
      for (int k = 0; k < deg_[v]; ++k) fc_[v * MD + k] = static_cast<short>(fmap_[fc_[v * MD + k]]);
    nid_ = g;
  }
  // Face id numbers of the packed copy (fmap_) and its sizes.
  KOKKOS_INLINE_FUNCTION void prepare_pack() {
    if (pk_valid_ && pk_nv_ == nv && pk_nid_ == nid_ && pk_stamp_ == stamp_) return;
    pk_valid_ = true;
    pk_nv_ = nv;
    pk_nid_ = nid_;
    pk_stamp_ = stamp_;
    int ne = 0;
    for (int f = 0; f < nid_; ++f) fmap_[f] = -1;
    for (int v = 0; v < nv; ++v) {
      ne += deg_[v];
      for (int k = 0; k < deg_[v]; ++k) fmap_[fc_[v * MD + k]] = 0;
    }
    int g = 0;
    for (int f = 0; f < nid_; ++f)
      if (fmap_[f] >= 0) fmap_[f] = g++;
    pk_e_ = ne;
    pk_f_ = g;
  }
  KOKKOS_INLINE_FUNCTION void make_empty() {
    empty = true;
    nv = 0;
    nf = 0;
    rho = 0;
    side_alive_ = 0;
  }
  KOKKOS_INLINE_FUNCTION bool fail() {
    overflow = true;
    return false;
  }
};

}  // namespace kdem::laguerre
