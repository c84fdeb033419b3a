#include "boundary/laguerre_tessellation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "boundary/laguerre_cell.hpp"
#include "core/error.hpp"
#include "core/math.hpp"

namespace kdem {

namespace {

template <class V>
void ensure(V& view, std::size_t n) {
  if (view.extent(0) < n) view = V(Kokkos::view_alloc(Kokkos::WithoutInitializing, view.label()), n + n / 8 + 16);
}

struct Grid {
  real lo[3];
  real cell[3];
  real inv[3];
  int nb[3];
  real hmin;
};

// One cell per work item. Cap: buffer capacities (laguerre::Capacity).
template <class Cap>
struct CellKernel {
  // Candidates waiting for their turn (more for the larger capacities; a cell that needs more
  // goes to the next capacity).
  static constexpr int max_candidates = Cap::max_faces >= 256 ? 256 : 128;
  static constexpr int cache_max = 128;  // cached candidates per point (reuse); more: not cached
  static constexpr real no_limit = real(1e300);

  VecView x;
  RealView radius;
  IntView cells;
  bool use_cells;
  IntView todo;  // work item w computes cell todo(w) (retries); empty: cell w
  bool use_todo;
  IntView bin_offsets, bin_items;
  Grid g;
  real lo[3], hi[3];
  real r_max_all;
  bool stop_interior;
  IntView side_mask;  // per cell: the container sides of interest (stop_interior); empty: all six
  bool use_side_mask;
  RealView give_up;  // per cell: known distance (TessellationInput::give_up); empty: none
  bool use_give_up;
  bool screen;  // stop_interior: the planar pre-test of the sides (side_empty)
  bool seeded;
  IntView seed_offset, seed_count, seed_neighbor;
  bool tight_check;
  real tight_lo[3], tight_hi[3];
  // Outputs per cell.
  RealView volume, area, cell_rho;
  IntView n_faces, sides, status;
  // Overflowing cells are appended here for the next capacity.
  IntView overflow_list;
  Kokkos::View<int, MemSpace> overflow_count;
  // Faces.
  int face_mode;  // 0 none, 1 all, 2 neighbours from face_min
  int face_min;
  Kokkos::View<int, MemSpace> face_counter;
  int face_capacity;
  IntView face_offset, face_count, face_neighbor;
  RealView face_area;
  VecView face_normal;
  // Polygons.
  bool polygons;
  Kokkos::View<int, MemSpace> vertex_counter;
  int vertex_capacity;
  IntView face_vertex_offset, face_vertex_count;
  VecView face_vertex;
  // Stored cells (Faces::all): complete cells packed for a later seeded pass.
  bool store;
  Kokkos::View<int, MemSpace> store_icounter, store_rcounter;
  int store_icap, store_rcap;
  IntView store_ioff, store_roff, store_point, store_first_face, store_ibuf, face_cell;
  VecView store_centre;
  RealView store_rbuf;
  // Seeded pass from stored cells: the seeds of cell k are the faces of a stored cell, which is
  // restored instead of clipping the container by them (see compute()).
  bool from_store;
  int load_ncells, load_face_cells;
  IntView load_ioff, load_roff, load_point, load_first_face, load_ibuf, load_face_cell;
  RealView load_rbuf;
  VecView load_centre;
  int grown_sides;  // container sides that differ from the tight box (loaded cells: outside)
  // Reuse between computes (TessellationOptions::reuse_skin): per point i < reuse_n, the points
  // within cache_len(i) of it at the reference positions ref_x (cache_pool[cache_off(i), +
  // cache_cnt(i)), cache_cnt(i) < 0: none); every point has moved at most delta_max since.
  bool reuse;
  int reuse_n;
  VecView ref_x;
  IntView cache_off, cache_cnt, cache_pool;
  RealView cache_len;
  int pool_cap;
  Kokkos::View<int, MemSpace> pool_counter;
  real delta_max, skin;
  IntView reuse_stats;  // [0] cells computed from their cache, [1] caches that did not suffice

  // Distance from xi within which every point lies in the bins of rings < ring (ring >= 1)
  // around bin b: the nearest face of that block of bins that has bins beyond it (no_limit:
  // the block is the whole grid).
  KOKKOS_INLINE_FUNCTION real covered(const Vec3& xi, const int b[3], const int ring) const {
    real D = no_limit;
    for (int d = 0; d < 3; ++d) {
      if (b[d] - ring + 1 > 0) D = math::min(D, xi[d] - (g.lo[d] + (b[d] - ring + 1) * g.cell[d]));
      if (b[d] + ring < g.nb[d]) D = math::min(D, g.lo[d] + (b[d] + ring) * g.cell[d] - xi[d]);
    }
    return math::max(D, real(0));
  }

  // A t below that of every point at distance >= D (t >= f(D), f increasing: header of
  // laguerre_cell.hpp), with a margin for the rounding of the bins' faces and of t.
  KOKKOS_INLINE_FUNCTION real t_floor(const real D, const real ri) const {
    if (!(D > 0)) return -no_limit;
    if (D >= real(1e299)) return no_limit;
    const real De = D * real(1 - 1e-9);
    return (De * De + ri * ri - r_max_all * r_max_all) / (2 * De) - real(1e-9) * (D + ri + r_max_all);
  }

  // Calls f(j) for the points of the bins at Chebyshev distance `ring` from bin b (bins in
  // increasing index, points in increasing index), while f returns true.
  template <class F>
  KOKKOS_INLINE_FUNCTION void visit_ring(const int b[3], const int ring, F&& f) const {
    for (int dz = -ring; dz <= ring; ++dz) {
      const int cz = b[2] + dz;
      if (cz < 0 || cz >= g.nb[2]) continue;
      const bool zface = dz == -ring || dz == ring;
      for (int dy = -ring; dy <= ring; ++dy) {
        const int cy = b[1] + dy;
        if (cy < 0 || cy >= g.nb[1]) continue;
        const bool full = zface || dy == -ring || dy == ring || ring == 0;
        const int step = full ? 1 : 2 * ring;
        for (int dx = -ring; dx <= ring; dx += step) {
          const int cx = b[0] + dx;
          if (cx < 0 || cx >= g.nb[0]) continue;
          const int bin = (cz * g.nb[1] + cy) * g.nb[0] + cx;
          for (int s = bin_offsets(bin); s < bin_offsets(bin + 1); ++s)
            if (!f(bin_items(s))) return;
        }
      }
    }
  }

  // |x_j - xi|^2, the one expression both the search and the reuse path use (same rounding).
  KOKKOS_INLINE_FUNCTION real dist2(const int j, const Vec3& xi) const {
    const real rx = x(j, 0) - xi.x, ry = x(j, 1) - xi.y, rz = x(j, 2) - xi.z;
    return rx * rx + ry * ry + rz * rz;
  }

  KOKKOS_INLINE_FUNCTION bool all_bins(const int b[3], const int ring) const {
    return b[0] - ring < 0 && b[1] - ring < 0 && b[2] - ring < 0 && b[0] + ring >= g.nb[0] && b[1] + ring >= g.nb[1] &&
           b[2] + ring >= g.nb[2];
  }

  // Caches, for point i (cell certified with rho_eps = rho + eps), the points within
  // len = search_bound(rho_eps) + skin of it at the reference positions (a superset of those
  // that can cut its cell while the grains stay within the skin).
  KOKKOS_INLINE_FUNCTION void build_cache(const int i, const Vec3& xi, const int b[3], const real rho_eps,
                                          const real ri) const {
    const real len = laguerre::search_bound(rho_eps, ri, r_max_all) * real(1 + 1e-9) + skin;
    const Vec3 ci = load(ref_x, i);
    const real reach = (len + norm(xi - ci) + delta_max) * real(1 + 1e-9);  // (current positions)
    const real len2 = len * len;
    int list[cache_max];
    int n = 0;
    bool full = false;
    for (int ring = 0;; ++ring) {
      if (ring >= 1 && (covered(xi, b, ring) >= reach || all_bins(b, ring))) break;
      visit_ring(b, ring, [&](const int j) {
        if (j == i || j >= reuse_n) return true;
        const real rx = ref_x(j, 0) - ci.x, ry = ref_x(j, 1) - ci.y, rz = ref_x(j, 2) - ci.z;
        if (!(rx * rx + ry * ry + rz * rz < len2)) return true;
        if (n == cache_max) {
          full = true;
          return false;
        }
        list[n++] = j;
        return true;
      });
      if (full) break;
    }
    if (full) {
      cache_cnt(i) = -1;
      return;
    }
    const int off = Kokkos::atomic_fetch_add(&pool_counter(), n);
    if (off + n > pool_cap) {  // (the host grows the pool for the next compute)
      cache_cnt(i) = -1;
      return;
    }
    for (int q = 0; q < n; ++q) cache_pool(off + q) = list[q];
    cache_off(i) = off;
    cache_len(i) = len;
    cache_cnt(i) = n;
  }

  KOKKOS_INLINE_FUNCTION int bin_coord(int d, real v) const {
    const int b = static_cast<int>(math::floor((v - g.lo[d]) * g.inv[d]));
    return math::imin(g.nb[d] - 1, math::imax(0, b));
  }

  // Conservative test that the cell of point i (at xi, radius ri, in bin b) has no face on
  // container side s. The cell's face on side s is the power diagram of the side's plane: the
  // points y of the side's rectangle with |y - x_i|^2 - R_i^2 <= |y - x_j|^2 - R_j^2 for every j,
  // a convex polygon cut from the rectangle by one half-plane per neighbour. Clipping by the
  // half-planes of some neighbours only (those within screen_rings bins on the side's half) gives
  // a superset; each half-plane is widened by tol (1e-9 of the rectangle's size, far above the
  // rounding and the cell's 1e-12 tolerance), so `true` means that the face is empty by a margin:
  // the full cell cannot touch side s. `false` (not shown empty, or polygon buffer full): the
  // cell is computed as before.
  static constexpr int screen_rings = 2;
  static constexpr int screen_max = 32;
  KOKKOS_INLINE_FUNCTION bool side_empty(const int i, const Vec3& xi, const real ri, const int b[3],
                                         const int s) const {
    const int d = s / 2, up = s % 2;
    const int u = d == 0 ? 1 : 0, v = d == 2 ? 1 : 2;
    const real h = (up ? hi[d] : lo[d]) - xi[d];
    real pu[screen_max], pv[screen_max], qu[screen_max], qv[screen_max];
    pu[0] = lo[u] - xi[u], pv[0] = lo[v] - xi[v];
    pu[1] = hi[u] - xi[u], pv[1] = lo[v] - xi[v];
    pu[2] = hi[u] - xi[u], pv[2] = hi[v] - xi[v];
    pu[3] = lo[u] - xi[u], pv[3] = hi[v] - xi[v];
    int n = 4;
    const real tol = real(1e-9) * (math::abs(h) + math::max(hi[u] - lo[u], hi[v] - lo[v]) + ri);
    const int sgn = up ? 1 : -1;
    for (int ring = 0; ring <= screen_rings; ++ring) {
      for (int o2 = -ring; o2 <= ring; ++o2) {
        for (int o1 = -ring; o1 <= ring; ++o1) {
          const bool edge = o2 == -ring || o2 == ring || o1 == -ring || o1 == ring;
          for (int od = 0; od <= ring; ++od) {  // towards the side only
            if (!edge && od != ring) continue;  // inside the ring: visited before
            int c[3];
            c[d] = b[d] + sgn * od;
            c[u] = b[u] + o1;
            c[v] = b[v] + o2;
            if (c[0] < 0 || c[0] >= g.nb[0] || c[1] < 0 || c[1] >= g.nb[1] || c[2] < 0 || c[2] >= g.nb[2]) continue;
            const int bin = (c[2] * g.nb[1] + c[1]) * g.nb[0] + c[0];
            for (int q = bin_offsets(bin); q < bin_offsets(bin + 1); ++q) {
              const int j = bin_items(q);
              if (j == i) continue;
              const real r[3] = {x(j, 0) - xi.x, x(j, 1) - xi.y, x(j, 2) - xi.z};
              const real d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
              if (!(d2 > 0)) continue;  // coincident centres: no plane (as in the cell)
              const real rj = radius(j);
              // keep a . y <= cc, widened by tol |r| (|r| <= the sum of |r_c|)
              const real au = r[u], av = r[v];
              const real cc = real(0.5) * (d2 + ri * ri - rj * rj) - h * r[d] +
                              tol * (math::abs(r[0]) + math::abs(r[1]) + math::abs(r[2]));
              bool any_out = false;
              for (int a = 0; a < n && !any_out; ++a) any_out = au * pu[a] + av * pv[a] > cc;
              if (!any_out) continue;
              int m = 0;
              for (int a = 0; a < n; ++a) {
                const int e = a + 1 == n ? 0 : a + 1;
                const real sa = au * pu[a] + av * pv[a] - cc, se = au * pu[e] + av * pv[e] - cc;
                if (sa <= 0) {
                  if (m == screen_max) return false;
                  qu[m] = pu[a], qv[m] = pv[a], ++m;
                }
                if ((sa <= 0) != (se <= 0)) {
                  if (m == screen_max) return false;
                  const real w = sa / (sa - se);
                  qu[m] = pu[a] + w * (pu[e] - pu[a]), qv[m] = pv[a] + w * (pv[e] - pv[a]), ++m;
                }
              }
              if (m == 0) return true;
              n = m;
              for (int a = 0; a < n; ++a) pu[a] = qu[a], pv[a] = qv[a];
            }
          }
        }
      }
    }
    return false;
  }

  // The planar side screen (stop_interior): true when cell i has no face on any side of `want`
  // (a superset of each face is empty), so it is interior without any 3D clipping. A grain whose
  // sphere comes within R_i / 2 of a side of interest nearly always touches it: the screen would
  // only visit all its bins to find so, and such a cell is computed in full.
  KOKKOS_INLINE_FUNCTION bool screened_out(const int i, const Vec3& xi, const real ri, const int* b,
                                           const int want) const {
    bool screened = true;
    for (int s = 0; s < 6 && screened; ++s)
      if ((want >> s) & 1) screened = ((s % 2) ? hi[s / 2] - xi[s / 2] : xi[s / 2] - lo[s / 2]) > real(1.5) * ri;
    for (int s = 0; s < 6 && screened; ++s)
      if ((want >> s) & 1) screened = side_empty(i, xi, ri, b, s);
    return screened;
  }

  // Restores into `cell` the stored cell whose faces are cell k's seeds (validated: same point,
  // same centre); false when there is none or it does not fit (cell.overflow set then).
  KOKKOS_INLINE_FUNCTION bool restore_stored(const int k, const int i, const Vec3& xi,
                                             laguerre::Cell<Cap>& cell) const {
    const int so = seed_offset(k);
    const int c = (so >= 0 && so < load_face_cells) ? load_face_cell(so) : -1;
    if (c >= 0 && c < load_ncells && load_first_face(c) == so && load_point(c) == i && load_ioff(c) >= 0 &&
        load_centre(c, 0) == xi.x && load_centre(c, 1) == xi.y && load_centre(c, 2) == xi.z)
      return cell.unpack(&load_ibuf(load_ioff(c)), &load_rbuf(load_roff(c)));
    return false;
  }

  // Clips `cell` by the planes of cell k's seed points, in their listed order.
  KOKKOS_INLINE_FUNCTION void clip_by_seeds(const int k, const Vec3& xi, const real ri,
                                            laguerre::Cell<Cap>& cell) const {
    const int sb = seed_offset(k), se = sb + seed_count(k);
    for (int q = sb; q < se && !cell.empty && !cell.overflow; ++q) {
      const int j = seed_neighbor(q);
      if (j < 0) continue;
      const Vec3 r = load(x, j) - xi;
      const real d2 = dot(r, r);
      if (!(d2 > 0)) continue;
      const real dd = math::sqrt(d2);
      const real rj = radius(j);
      cell.clip(r * (real(1) / dd), (d2 + ri * ri - rj * rj) / (2 * dd), j);
    }
  }

  // The finished cell's status, volume, area, rho, face count and sides into the outputs, then
  // its faces.
  KOKKOS_INLINE_FUNCTION void write_cell(const int k, const int i, const Vec3& xi, laguerre::Cell<Cap>& cell,
                                         const bool interior, const bool screened, const bool loaded,
                                         const bool gave_up) const {
    int st = gave_up ? cell_gave_up : cell_ok;
    real vol = 0, ar = 0;
    real fa[Cap::max_faces];  // face areas (computed once)
    int mask = 0, nout = 0;
    if (interior) {
      st |= cell_interior | (screened ? cell_screened : 0);
    } else if (cell.empty) {
      st |= cell_empty;
    } else {
      vol = cell.volume(fa);
      for (int f = 0; f < cell.nf; ++f) {
        ar += fa[f];
        if (cell.ftag[f] < 0) mask |= 1 << laguerre::side_index(cell.ftag[f]);
        if (face_mode == 1 || (face_mode == 2 && cell.ftag[f] >= face_min)) ++nout;
      }
      if (tight_check && loaded) {
        // A restored cell lies inside the first container: it reaches out of it exactly when a
        // face on a side where the containers differ is left.
        bool out = false;
        for (int f = 0; f < cell.nf && !out; ++f)
          out = cell.ftag[f] < 0 && ((grown_sides >> laguerre::side_index(cell.ftag[f])) & 1);
        if (out) st |= cell_outside;
      } else if (tight_check) {
        bool out = false;
        for (int v = 0; v < cell.nv && !out; ++v)
          out = cell.alive(v) &&
                (xi.x + cell.vx[v] < tight_lo[0] - cell.eps || xi.x + cell.vx[v] > tight_hi[0] + cell.eps ||
                 xi.y + cell.vy[v] < tight_lo[1] - cell.eps || xi.y + cell.vy[v] > tight_hi[1] + cell.eps ||
                 xi.z + cell.vz[v] < tight_lo[2] - cell.eps || xi.z + cell.vz[v] > tight_hi[2] + cell.eps);
        if (out) st |= cell_outside;
      }
    }
    volume(k) = vol;
    area(k) = ar;
    cell_rho(k) = (interior || cell.empty) ? real(0) : cell.rho;
    n_faces(k) = interior ? 0 : cell.nf;
    sides(k) = mask;
    status(k) = st;
    if (face_mode != 0) write_faces(k, i, xi, cell, interior, fa, nout);
  }

  // The cell's faces (those face_mode lists), their polygons and the packed cell (store) into
  // the outputs, at slots reserved with one atomic per cell.
  KOKKOS_INLINE_FUNCTION void write_faces(const int k, const int i, const Vec3& xi, laguerre::Cell<Cap>& cell,
                                          const bool interior, const real* fa, const int nout) const {
    const int pos = nout > 0 ? Kokkos::atomic_fetch_add(&face_counter(), nout) : 0;
    face_offset(k) = pos;
    face_count(k) = nout;
    if (nout > 0 && pos + nout <= face_capacity) {
      int q = pos;
      for (int f = 0; f < cell.nf; ++f) {
        if (!(face_mode == 1 || (face_mode == 2 && cell.ftag[f] >= face_min))) continue;
        face_neighbor(q) = cell.ftag[f];
        face_area(q) = fa[f];
        face_normal(q, 0) = cell.fnx[f];
        face_normal(q, 1) = cell.fny[f];
        face_normal(q, 2) = cell.fnz[f];
        ++q;
      }
    }
    if (polygons && nout > 0) {
      int nvo = 0;
      for (int f = 0; f < cell.nf; ++f)
        if (face_mode == 1 || (face_mode == 2 && cell.ftag[f] >= face_min)) nvo += cell.face_size(f);
      const int vpos = Kokkos::atomic_fetch_add(&vertex_counter(), nvo);
      if (pos + nout <= face_capacity && vpos + nvo <= vertex_capacity) {
        int q = pos, c = vpos;
        for (int f = 0; f < cell.nf; ++f) {
          if (!(face_mode == 1 || (face_mode == 2 && cell.ftag[f] >= face_min))) continue;
          const int m = cell.face_size(f);
          face_vertex_offset(q) = c;
          face_vertex_count(q) = m;
          for (int a = 0; a < m; ++a, ++c) {
            const int v = cell.face_vertex(f, a);
            face_vertex(c, 0) = xi.x + cell.vx[v];
            face_vertex(c, 1) = xi.y + cell.vy[v];
            face_vertex(c, 2) = xi.z + cell.vz[v];
          }
          ++q;
        }
      }
    }
    if (store) {
      int io = -1, ro = -1;
      if (!interior && !cell.empty && nout > 0) {
        const int ni = cell.packed_ints(), nr = cell.packed_reals();
        io = Kokkos::atomic_fetch_add(&store_icounter(), ni);
        ro = Kokkos::atomic_fetch_add(&store_rcounter(), nr);
        if (io + ni <= store_icap && ro + nr <= store_rcap) {
          cell.pack(&store_ibuf(io), &store_rbuf(ro));
          if (pos < face_capacity) face_cell(pos) = k;
        } else {
          io = ro = -1;
        }
      }
      store_ioff(k) = io;
      store_roff(k) = ro;
      store_point(k) = i;
      store_first_face(k) = nout > 0 ? pos : -1;
      store_centre(k, 0) = xi.x;
      store_centre(k, 1) = xi.y;
      store_centre(k, 2) = xi.z;
    }
  }

  // One cell's clipping: every cell is clipped by its neighbours in one global order, increasing
  // (t, j), whatever the search saw first (the nearest-first search only decides when a
  // candidate's turn has come: once no unseen point can have a smaller t). The clips that cut are
  // then the same, in the same order, for any superset of the points the search would find (a
  // clip that does not cut changes nothing), which is what lets a cell computed from its cached
  // candidates (reuse) equal the searched one bit for bit.
  struct Clipper {
    const CellKernel& kern;
    laguerre::Cell<Cap>& cell;
    const Vec3 xi;
    const real ri;
    const bool loaded;
    const int want;
    bool& interior;               // stop_interior: no container face (on a side of interest) is left
    real cand_t[max_candidates];  // candidates waiting for their turn
    int cand_j[max_candidates];
    int nc = 0;
    bool cand_full = false;
    // Only t in the window [t_lo, t_hi) is taken (the search's sweep); a candidate beyond it is noted.
    real t_lo = -no_limit, t_hi = no_limit;
    bool beyond = false;

    KOKKOS_INLINE_FUNCTION Clipper(const CellKernel& k, laguerre::Cell<Cap>& c, const Vec3& x_i, const real r_i,
                                   const bool was_loaded, const int sides_wanted, bool& is_interior)
        : kern(k), cell(c), xi(x_i), ri(r_i), loaded(was_loaded), want(sides_wanted), interior(is_interior) {}
    KOKKOS_INLINE_FUNCTION bool stopped() const { return cell.empty || cell.overflow || interior || cand_full; }
    // Sorts the first n waiting candidates by plane distance, ties by index (deterministic).
    KOKKOS_INLINE_FUNCTION void sort_candidates(const int n) {
      for (int a = 1; a < n; ++a) {
        const real t = cand_t[a];
        const int j = cand_j[a];
        int c = a - 1;
        while (c >= 0 && (cand_t[c] > t || (cand_t[c] == t && cand_j[c] > j))) {
          cand_t[c + 1] = cand_t[c];
          cand_j[c + 1] = cand_j[c];
          --c;
        }
        cand_t[c + 1] = t;
        cand_j[c + 1] = j;
      }
    }
    // Keeps, of the waiting candidates from `first` on, those that can still cut (t < rho + eps:
    // rho only shrinks), moved to the front.
    KOKKOS_INLINE_FUNCTION void keep_cutting(const int first) {
      int q = 0;
      const real keep = cell.rho + cell.eps;
      for (int a = first; a < nc; ++a)
        if (cand_t[a] < keep) cand_t[q] = cand_t[a], cand_j[q] = cand_j[a], ++q;
      nc = q;
    }
    // Clips, in increasing (t, j), the waiting candidates with t < below; drops the others that
    // can no longer cut (t >= rho + eps: rho only shrinks).
    KOKKOS_INLINE_FUNCTION void settle(const real below) {
      int p = 0;
      for (int a = 0; a < nc; ++a)
        if (cand_t[a] < below) {
          const real t = cand_t[a];
          const int j = cand_j[a];
          cand_t[a] = cand_t[p], cand_j[a] = cand_j[p];
          cand_t[p] = t, cand_j[p] = j;
          ++p;
        }
      sort_candidates(p);
      for (int a = 0; a < p && !stopped(); ++a) {
        const int j = cand_j[a];
        const Vec3 r = load(kern.x, j) - xi;
        const real dd = norm(r);
        const Vec3 nj = r * (real(1) / dd);
        const bool cut = cell.clip(nj, cand_t[a], j);
        if (!cut && loaded) cell.take_over_side(nj, cand_t[a], j);
        if (cut && kern.stop_interior) interior = !cell.empty && !cell.has_side(want);
      }
      keep_cutting(p);
    }
    // Appends point j as a candidate if its plane can cut the current cell (within the window).
    KOKKOS_INLINE_FUNCTION void consider(const int j, const real d2) {
      if (!(d2 > 0)) return;  // coincident centres: no plane (both grains share the cell)
      const real rj = kern.radius(j);
      const real dd = math::sqrt(d2);
      const real t = (d2 + ri * ri - rj * rj) / (2 * dd);
      if (!(t < cell.rho + cell.eps)) return;  // cannot cut the current cell
      if (t < t_lo) return;                    // clipped in an earlier sweep
      if (!(t < t_hi)) {
        beyond = true;
        return;
      }
      if (nc == max_candidates) keep_cutting(0);
      if (nc == max_candidates) {
        // Still full: this sweep keeps the smaller half (t below the median); the others come
        // in a later sweep (the search is repeated for t >= the new t_hi).
        sort_candidates(nc);
        const real h = cand_t[max_candidates / 2];
        if (!(h > t_lo) || !(h > cand_t[0])) {  // (all equal: no split; the next capacity)
          cand_full = true;
          return;
        }
        int q = 0;
        while (q < nc && cand_t[q] < h) ++q;
        nc = q;
        t_hi = h;
        beyond = true;
        if (!(t < t_hi)) return;
      }
      cand_t[nc] = t;
      cand_j[nc] = j;
      ++nc;
    }
  };

  // Reuse: the points within cache_len(i) of point i at the epoch's reference positions, so
  // every other point is now at least R_now away; below t_floor(R_now) the cached candidates
  // are in their global order, and once the cell's certificate search_bound(rho + eps) lies
  // within R_now no other point can cut it: the cell is the searched one (same clips). Else
  // (the grains moved too far for this cell) the cell is reset to the box, to be searched.
  KOKKOS_INLINE_FUNCTION bool clip_by_cache(Clipper& c, const int i, const Vec3& box_lo, const Vec3& box_hi) const {
    laguerre::Cell<Cap>& cell = c.cell;
    const Vec3& xi = c.xi;
    bool reused = false;
    const Vec3 di = xi - load(ref_x, i);
    const real r_now = (cache_len(i) - norm(di) - delta_max) * real(1 - 1e-9);
    if (r_now > 0) {
      const int co = cache_off(i), cn = cache_cnt(i);
      for (int q = 0; q < cn && !c.cand_full; ++q) {
        const int j = cache_pool(co + q);
        c.consider(j, dist2(j, xi));
      }
      if (!c.cand_full) {
        c.settle(t_floor(r_now, c.ri));
        if (c.stopped() || laguerre::search_bound(cell.rho + cell.eps, c.ri, r_max_all) * real(1 + 1e-9) <= r_now) {
          c.settle(no_limit);
          reused = true;
        }
      }
      if (!reused) {  // start again with the search
        cell.init_box(box_lo, box_hi);
        c.nc = 0;
        c.cand_full = false;
        c.interior = false;
        Kokkos::atomic_add(&reuse_stats(1), 1);
      } else {
        Kokkos::atomic_add(&reuse_stats(0), 1);
      }
    }
    return reused;
  }

  // Sweeps of the search: each clips the candidates with t in [t_lo, t_hi) in order; a sweep
  // whose buffer filled up lowered t_hi, and the next one searches again for t >= it (rare:
  // cells that reach far through empty space, with many candidates waiting). Returns true when
  // the cell gave up at the known distance (its rho stays that of the cell clipped so far).
  KOKKOS_INLINE_FUNCTION bool clip_by_search(Clipper& c, const int i, const int* b, const real known) const {
    const Vec3& xi = c.xi;
    bool gave_up = false;
    for (int sweep = 0; !c.stopped() && !gave_up; ++sweep) {
      if (sweep > 0) {
        if (!c.beyond) break;
        c.t_lo = c.t_hi;
        c.t_hi = no_limit;
        c.beyond = false;
        c.nc = 0;
      }
      for (int ring = 0;; ++ring) {
        if (c.stopped()) break;
        if (ring >= 1) {
          const real D = covered(xi, b, ring);  // every point within D has been seen
          const real tf = t_floor(D, c.ri);
          c.settle(tf);  // their turn has come
          if (c.stopped()) break;
          if (c.beyond && tf >= c.t_hi) break;  // this sweep's window is done
          const real bound = laguerre::search_bound(c.cell.rho, c.ri, r_max_all);
          if (D >= bound) break;
          if (known > 0 && D >= known) {  // (bound > D >= known: the certificate leaves it)
            gave_up = true;
            break;
          }
          if (all_bins(b, ring)) break;  // every bin visited
        }
        // A point at distance >= search_bound(rho + eps) has t >= rho + eps (header of
        // laguerre_cell.hpp) and would be skipped below: reject it before the square root (the
        // margin covers rounding; rho only shrinks, so the bound stays valid within the ring).
        const real dcut = laguerre::search_bound(c.cell.rho + c.cell.eps, c.ri, r_max_all) * real(1 + 1e-9);
        const real dcut2 = dcut * dcut;
        visit_ring(b, ring, [&](const int j) {
          if (j == i) return true;
          const real d2 = dist2(j, xi);
          if (d2 < dcut2) c.consider(j, d2);
          return !c.cand_full;
        });
      }
      // The certified cell: the rest in order (a given-up cell keeps its rho: it stays flagged).
      if (!gave_up && !c.stopped()) c.settle(no_limit);
    }
    return gave_up;
  }

  KOKKOS_INLINE_FUNCTION void operator()(const int w) const {
    const int k = use_todo ? todo(w) : w;
    const int i = use_cells ? cells(k) : k;
    const Vec3 xi = load(x, i);
    const real ri = radius(i);
    laguerre::Cell<Cap> cell;
    const Vec3 box_lo{lo[0] - xi.x, lo[1] - xi.y, lo[2] - xi.z}, box_hi{hi[0] - xi.x, hi[1] - xi.y, hi[2] - xi.z};
    cell.init_box(box_lo, box_hi);

    const int b[3] = {bin_coord(0, xi.x), bin_coord(1, xi.y), bin_coord(2, xi.z)};
    bool interior = false;  // stop_interior: no container face (on a side of interest) is left
    const int want = use_side_mask ? side_mask(k) : 63;
    const bool screened = stop_interior && screen && screened_out(i, xi, ri, b, want);
    interior = screened;
    const bool loaded = from_store && !interior && restore_stored(k, i, xi, cell);
    if (!loaded && cell.overflow) {
      const int slot = Kokkos::atomic_fetch_add(&overflow_count(), 1);
      overflow_list(slot) = k;
      return;
    }
    if (seeded && !loaded && !interior) clip_by_seeds(k, xi, ri, cell);
    Clipper c(*this, cell, xi, ri, loaded, want, interior);
    const real known = use_give_up ? give_up(k) : real(0);
    const bool may_reuse = reuse && !seeded && !interior && !(known > 0) && i < reuse_n;
    const bool reused = may_reuse && cache_cnt(i) >= 0 && clip_by_cache(c, i, box_lo, box_hi);
    const bool gave_up = !reused && clip_by_search(c, i, b, known);
    if (c.cand_full) cell.overflow = true;  // (the next capacity holds more candidates)
    if (may_reuse && !reused && !gave_up && !cell.overflow) build_cache(i, xi, b, cell.rho + cell.eps, ri);
    if (!interior) cell.finalize();  // lists the faces (may overflow)
    if (cell.overflow) {
      const int slot = Kokkos::atomic_fetch_add(&overflow_count(), 1);
      overflow_list(slot) = k;
      return;
    }
    write_cell(k, i, xi, cell, interior, screened, loaded, gave_up);
  }
};

template <class Cap>
int run_level(const char* label, CellKernel<Cap> kernel, int n_work) {
  Kokkos::deep_copy(kernel.overflow_count, 0);
  if (n_work > 0) Kokkos::parallel_for(label, Kokkos::RangePolicy<ExecSpace>(0, n_work), kernel);
  int over = 0;
  Kokkos::deep_copy(over, kernel.overflow_count);
  return over;
}

}  // namespace

std::size_t Tessellation::memory_bytes() const {
  return (volume.span() + area.span() + rho.span() + face_area.span() + face_normal.span() + face_vertex.span()) *
             sizeof(real) +
         (n_faces.span() + sides.span() + status.span() + face_offset.span() + face_count.span() +
          face_neighbor.span() + face_vertex_offset.span() + face_vertex_count.span()) *
             sizeof(int);
}

std::size_t LaguerreTessellator::memory_bytes() const {
  return (bin_offsets_.span() + bin_items_.span() + bin_counts_.span() + bin_of_.span() + retry_.span() +
          retry_next_.span() + store_ioff_.span() + store_roff_.span() + store_point_.span() +
          store_first_face_.span() + store_ibuf_.span() + face_cell_.span() + cache_off_.span() + cache_cnt_.span() +
          cache_pool_.span()) *
             sizeof(int) +
         (store_rbuf_.span() + store_centre_.span() + ref_x_.span() + cache_len_.span()) * sizeof(real);
}

namespace {

// The bin grid over the container and the points' bounding box (about one binned point per bin,
// at most 2 per point), and the largest radius of all points.
Grid make_grid(const TessellationInput& in, const TessellationOptions& opt, int nbin_points, real& r_max_all) {
  const int np = in.n_points;
  const auto x = in.x;
  const auto radius = in.radius;
  Grid g;
  r_max_all = 0;
  {
    Kokkos::MinMaxScalar<real> mm[3];
    for (int d = 0; d < 3; ++d) {
      mm[d].min_val = in.lo[d];
      mm[d].max_val = in.hi[d];
      if (np > 0) {
        Kokkos::MinMaxScalar<real> r;
        Kokkos::parallel_reduce(
            "kdem::boundary::laguerre_bounds", Kokkos::RangePolicy<ExecSpace>(0, np),
            KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<real>& acc) {
              if (x(i, d) < acc.min_val) acc.min_val = x(i, d);
              if (x(i, d) > acc.max_val) acc.max_val = x(i, d);
            },
            Kokkos::MinMax<real>(r));
        mm[d].min_val = std::min(mm[d].min_val, r.min_val);
        mm[d].max_val = std::max(mm[d].max_val, r.max_val);
      }
    }
    if (np > 0)
      Kokkos::parallel_reduce(
          "kdem::boundary::laguerre_max_radius", Kokkos::RangePolicy<ExecSpace>(0, np),
          KOKKOS_LAMBDA(const int i, real& mx) {
            if (radius(i) > mx) mx = radius(i);
          },
          Kokkos::Max<real>(r_max_all));
    double vol = 1;
    for (int d = 0; d < 3; ++d) vol *= mm[d].max_val - mm[d].min_val;
    real h = opt.bin_size > 0 ? opt.bin_size : std::cbrt(vol / std::max(nbin_points, 1));
    for (int attempt = 0; attempt < 200; ++attempt) {
      double total = 1;
      for (int d = 0; d < 3; ++d) {
        const real ext = mm[d].max_val - mm[d].min_val;
        g.nb[d] = std::max(1, static_cast<int>(std::floor(ext / h)));
        total *= g.nb[d];
      }
      if (total <= std::max(2.0 * nbin_points, 27.0)) break;  // cap the bins near the point count
      h *= 1.1;
    }
    g.hmin = std::numeric_limits<real>::infinity();
    for (int d = 0; d < 3; ++d) {
      g.lo[d] = mm[d].min_val;
      g.cell[d] = (mm[d].max_val - mm[d].min_val) / g.nb[d];
      g.inv[d] = 1 / g.cell[d];
      g.hmin = std::min(g.hmin, g.cell[d]);
    }
  }
  return g;
}

// Points [sb, np) into the grid's bins: bin_items lists each bin's points in ascending index,
// bin_offsets(b) .. bin_offsets(b + 1) (a counting sort, then each bin sorted by index).
void bin_points(const VecView& x, const Grid& g, int sb, int np, IntView& bin_counts, IntView& bin_offsets,
                IntView& bin_of_point, IntView& bin_items) {
  const int n_bins = g.nb[0] * g.nb[1] * g.nb[2];
  ensure(bin_counts, n_bins);
  ensure(bin_offsets, static_cast<std::size_t>(n_bins) + 1);
  ensure(bin_of_point, np);
  ensure(bin_items, np);
  const auto counts = bin_counts, offsets = bin_offsets, bin_of = bin_of_point, items = bin_items;
  Kokkos::deep_copy(Kokkos::subview(counts, std::make_pair(0, n_bins)), 0);
  Kokkos::parallel_for(
      "kdem::boundary::laguerre_bin", Kokkos::RangePolicy<ExecSpace>(sb, np), KOKKOS_LAMBDA(const int i) {
        int c[3];
        for (int d = 0; d < 3; ++d) {
          const int q = static_cast<int>(math::floor((x(i, d) - g.lo[d]) * g.inv[d]));
          c[d] = math::imin(g.nb[d] - 1, math::imax(0, q));
        }
        const int bin = (c[2] * g.nb[1] + c[1]) * g.nb[0] + c[0];
        bin_of(i) = bin;
        Kokkos::atomic_add(&counts(bin), 1);
      });
  Kokkos::parallel_scan(
      "kdem::boundary::laguerre_bin_scan", Kokkos::RangePolicy<ExecSpace>(0, n_bins),
      KOKKOS_LAMBDA(const int b, int& sum, const bool final) {
        const int c = counts(b);
        if (final) offsets(b) = sum;
        sum += c;
        if (final && b == n_bins - 1) offsets(n_bins) = sum;
      });
  Kokkos::deep_copy(Kokkos::subview(counts, std::make_pair(0, n_bins)), 0);
  Kokkos::parallel_for(
      "kdem::boundary::laguerre_bin_fill", Kokkos::RangePolicy<ExecSpace>(sb, np), KOKKOS_LAMBDA(const int i) {
        const int bin = bin_of(i);
        const int slot = Kokkos::atomic_fetch_add(&counts(bin), 1);
        items(offsets(bin) + slot) = i;
      });
  Kokkos::parallel_for(
      "kdem::boundary::laguerre_bin_sort", Kokkos::RangePolicy<ExecSpace>(0, n_bins), KOKKOS_LAMBDA(const int b) {
        const int begin = offsets(b), end = offsets(b + 1);
        for (int a = begin + 1; a < end; ++a) {
          const int item = items(a);
          int c = a - 1;
          while (c >= begin && items(c) > item) {
            items(c + 1) = items(c);
            --c;
          }
          items(c + 1) = item;
        }
      });
}

// The cell counts of `out` by status (empty, screened, outside the tight container).
void count_cell_statuses(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out) {
  const int ncell = in.n_cells;
  const auto status = out.status;
  int emp = 0;
  Kokkos::parallel_reduce(
      "kdem::boundary::laguerre_empty", Kokkos::RangePolicy<ExecSpace>(0, ncell),
      KOKKOS_LAMBDA(const int k, int& e) {
        if (status(k) & cell_empty) ++e;
      },
      emp);
  out.empty = emp;
  int scr = 0;
  if (opt.stop_when_interior && opt.screen_sides)
    Kokkos::parallel_reduce(
        "kdem::boundary::laguerre_screened", Kokkos::RangePolicy<ExecSpace>(0, ncell),
        KOKKOS_LAMBDA(const int k, int& c) {
          if (status(k) & cell_screened) ++c;
        },
        scr);
  out.screened = scr;
  int outs = 0;
  if (in.tight_check)
    Kokkos::parallel_reduce(
        "kdem::boundary::laguerre_outside", Kokkos::RangePolicy<ExecSpace>(0, ncell),
        KOKKOS_LAMBDA(const int k, int& o) {
          if (status(k) & cell_outside) ++o;
        },
        outs);
  out.outside = outs;
}

}  // namespace

// The state one compute() passes from phase to phase.
struct LaguerreTessellator::ComputeFrame {
  int np = 0, ncell = 0;
  int sb = 0;  // binned points: [sb, np)
  Grid g;
  real r_max_all = 0;
  int face_mode = 0;  // 0: no faces, 1: every face, 2: faces to neighbours from face_min_neighbour
  bool store = false, seeded = false, load = false;
  int grown_sides = 0;
  bool reuse = false;
  real delta_max = 0;
  IntView reuse_stats;
  bool polygons = false;
  Kokkos::View<int, MemSpace> vertex_counter{"kdem::laguerre::vertex_counter"};
  Kokkos::View<int, MemSpace> store_icounter{"kdem::laguerre::store_icounter"};
  Kokkos::View<int, MemSpace> store_rcounter{"kdem::laguerre::store_rcounter"};
  Kokkos::View<int, MemSpace> overflow_count{"kdem::laguerre::overflow_count"};
  Kokkos::View<int, MemSpace> face_counter{"kdem::laguerre::face_counter"};
};

void LaguerreTessellator::compute(const TessellationInput& in, const TessellationOptions& opt, Tessellation& out) {
  ComputeFrame f;
  f.np = in.n_points;
  f.ncell = in.n_cells;
  f.sb = std::max(0, std::min(in.search_begin, f.np));
  for (int d = 0; d < 3; ++d)
    if (!(in.hi[d] > in.lo[d]))
      throw InputError("membrane/voronoi: the container box is empty along axis " + std::to_string(d));
  f.g = make_grid(in, opt, f.np - f.sb, f.r_max_all);
  bin_points(in.x, f.g, f.sb, f.np, bin_counts_, bin_offsets_, bin_of_, bin_items_);
  prepare_outputs(in, opt, out, f);
  begin_reuse(opt, out, f, in.x);
  f.polygons = f.face_mode != 0 && opt.polygons;
  if (f.polygons && out.face_vertex.extent(0) == 0)
    ensure(out.face_vertex, static_cast<std::size_t>(6) * out.face_neighbor.extent(0) + 64);
  run_cell_passes(in, opt, out, f);
  finish_compute(in, out, f);
  count_cell_statuses(in, opt, out);
}

// The output views sized for this compute, the face mode, and whether the cells are stored (a
// Faces::all compute) or restored (a seeded compute of the stored face lists).
void LaguerreTessellator::prepare_outputs(const TessellationInput& in, const TessellationOptions& opt,
                                          Tessellation& out, ComputeFrame& f) {
  const int ncell = f.ncell;
  ensure(out.volume, ncell);
  ensure(out.area, ncell);
  ensure(out.n_faces, ncell);
  ensure(out.sides, ncell);
  ensure(out.status, ncell);
  ensure(out.rho, ncell);
  f.face_mode = opt.faces == TessellationOptions::Faces::none  ? 0
                : opt.faces == TessellationOptions::Faces::all ? 1
                                                               : 2;
  const int face_mode = f.face_mode;
  if (face_mode != 0) {
    ensure(out.face_offset, ncell);
    ensure(out.face_count, ncell);
    if (out.face_neighbor.extent(0) == 0) {
      const std::size_t guess = static_cast<std::size_t>(face_mode == 1 ? 16 : 2) * ncell + 64;
      ensure(out.face_neighbor, guess);
      ensure(out.face_area, guess);
      ensure(out.face_normal, guess);
    }
  }
  ensure(retry_, ncell);
  ensure(retry_next_, ncell);

  // Stored cells: written by a Faces::all compute; read by a seeded compute (with tight_check
  // against the same container) whose seeds are exactly those face lists. A restored cell is
  // the first container clipped by every real plane; the seeded pass then only clips it by the
  // searched points, and a plane that coincides with a container face takes that face over.
  // Within the first container this is the cell that clipping the (grown) container by the
  // seeds and the searched points gives; a cell left with a face on a side where the two
  // containers differ reaches out of the first one (cell_outside, as the vertex test says).
  f.store = face_mode == 1;
  f.seeded = in.seed_offset.extent(0) > 0;
  const bool store = f.store, seeded = f.seeded;
  if (!store && stored_valid_ && out.face_neighbor.data() == stored_faces_ptr_) stored_valid_ = false;
  f.load = seeded && in.tight_check && stored_valid_ && in.seed_neighbor.data() == stored_faces_ptr_ &&
           in.tight_lo == stored_lo_ && in.tight_hi == stored_hi_;
  int& grown_sides = f.grown_sides;
  for (int d = 0; d < 3; ++d) {
    if (in.lo[d] != in.tight_lo[d]) grown_sides |= 1 << (2 * d);
    if (in.hi[d] != in.tight_hi[d]) grown_sides |= 1 << (2 * d + 1);
  }
  if (store) {
    stored_valid_ = false;
    ensure(store_ioff_, ncell);
    ensure(store_roff_, ncell);
    ensure(store_point_, ncell);
    ensure(store_first_face_, ncell);
    ensure(store_centre_, ncell);
    if (store_ibuf_.extent(0) == 0) {
      ensure(store_ibuf_, static_cast<std::size_t>(160) * ncell + 256);
      ensure(store_rbuf_, static_cast<std::size_t>(160) * ncell + 256);
    }
  }
}

void LaguerreTessellator::begin_reuse(const TessellationOptions& opt, Tessellation& out, ComputeFrame& f,
                                      const VecView& x) {
  // Reuse (TessellationOptions::reuse_skin): a new epoch (reference positions = these, no
  // cache) when the points are not those of the last epoch (another count, or any point moved
  // more than reuse_restart x the skin: an index now naming another grain moves it far), or the pool
  // of cached candidates ran out (reuse_restart: the fraction of the skin).
  const int np = f.np, ncell = f.ncell;
  f.reuse = opt.reuse_skin > 0 && f.sb == 0 && !f.seeded && np > 0;
  const bool reuse = f.reuse;
  real& delta_max = f.delta_max;
  delta_max = 0;
  f.reuse_stats = IntView("kdem::laguerre::reuse_stats", 2);
  out.reuse_reset = false;
  if (reuse) {
    bool reset = !ref_valid_ || ref_n_ != np || pool_short_;
    if (!reset) {
      const auto rx = ref_x_;
      Kokkos::parallel_reduce(
          "kdem::boundary::laguerre_moved", Kokkos::RangePolicy<ExecSpace>(0, np),
          KOKKOS_LAMBDA(const int j, real& mx) {
            const real a = x(j, 0) - rx(j, 0), b = x(j, 1) - rx(j, 1), c = x(j, 2) - rx(j, 2);
            const real d = math::sqrt(a * a + b * b + c * c);
            if (!(d <= mx)) mx = d;  // (NaN: reset)
          },
          Kokkos::Max<real>(delta_max));
      reset = !(delta_max <= opt.reuse_restart * ref_skin_);
    }
    if (reset) {
      const std::size_t want_pool = static_cast<std::size_t>(pool_short_ ? 2 * cache_pool_.extent(0) : 0) +
                                    static_cast<std::size_t>(40) * ncell + 1024;
      ensure(ref_x_, np);
      ensure(cache_off_, np);
      ensure(cache_cnt_, np);
      ensure(cache_len_, np);
      if (cache_pool_.extent(0) < want_pool)
        cache_pool_ = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, cache_pool_.label()), want_pool);
      const auto rx = ref_x_;
      const auto cc = cache_cnt_;
      Kokkos::parallel_for(
          "kdem::boundary::laguerre_reference", Kokkos::RangePolicy<ExecSpace>(0, np), KOKKOS_LAMBDA(const int j) {
            for (int d = 0; d < 3; ++d) rx(j, d) = x(j, d);
            cc(j) = -1;
          });
      Kokkos::deep_copy(pool_counter_, 0);
      ref_valid_ = true;
      ref_n_ = np;
      ref_skin_ = opt.reuse_skin * f.r_max_all;
      pool_short_ = false;
      delta_max = 0;
      out.reuse_reset = true;
    }
  }
}

// Every input, option, output and buffer of this compute into a cell kernel of any capacity.
template <class Kernel>
void LaguerreTessellator::configure(Kernel& kernel, const TessellationInput& in, const TessellationOptions& opt,
                                    const Tessellation& out, const ComputeFrame& f) const {
  kernel.x = in.x;
  kernel.radius = in.radius;
  kernel.cells = in.cells;
  kernel.use_cells = in.cells.extent(0) > 0;
  kernel.bin_offsets = bin_offsets_;
  kernel.bin_items = bin_items_;
  kernel.g = f.g;
  for (int d = 0; d < 3; ++d) {
    kernel.lo[d] = in.lo[d];
    kernel.hi[d] = in.hi[d];
  }
  kernel.r_max_all = f.r_max_all;
  kernel.stop_interior = opt.stop_when_interior;
  kernel.side_mask = in.side_mask;
  kernel.use_side_mask = in.side_mask.extent(0) > 0;
  kernel.give_up = in.give_up;
  kernel.use_give_up = in.give_up.extent(0) > 0;
  kernel.screen = opt.screen_sides;
  kernel.seeded = in.seed_offset.extent(0) > 0;
  kernel.seed_offset = in.seed_offset;
  kernel.seed_count = in.seed_count;
  kernel.seed_neighbor = in.seed_neighbor;
  kernel.tight_check = in.tight_check;
  for (int d = 0; d < 3; ++d) {
    kernel.tight_lo[d] = in.tight_lo[d];
    kernel.tight_hi[d] = in.tight_hi[d];
  }
  kernel.volume = out.volume;
  kernel.area = out.area;
  kernel.cell_rho = out.rho;
  kernel.n_faces = out.n_faces;
  kernel.sides = out.sides;
  kernel.status = out.status;
  kernel.overflow_count = f.overflow_count;
  kernel.face_mode = f.face_mode;
  kernel.face_min = opt.face_min_neighbour;
  kernel.face_counter = f.face_counter;
  kernel.face_capacity = static_cast<int>(out.face_neighbor.extent(0));
  kernel.face_offset = out.face_offset;
  kernel.face_count = out.face_count;
  kernel.face_neighbor = out.face_neighbor;
  kernel.face_area = out.face_area;
  kernel.face_normal = out.face_normal;
  kernel.polygons = f.polygons;
  kernel.vertex_counter = f.vertex_counter;
  kernel.vertex_capacity = static_cast<int>(out.face_vertex.extent(0));
  kernel.face_vertex_offset = out.face_vertex_offset;
  kernel.face_vertex_count = out.face_vertex_count;
  kernel.face_vertex = out.face_vertex;
  kernel.store = f.store;
  kernel.store_icounter = f.store_icounter;
  kernel.store_rcounter = f.store_rcounter;
  kernel.store_icap = static_cast<int>(store_ibuf_.extent(0));
  kernel.store_rcap = static_cast<int>(store_rbuf_.extent(0));
  kernel.store_ioff = store_ioff_;
  kernel.store_roff = store_roff_;
  kernel.store_point = store_point_;
  kernel.store_first_face = store_first_face_;
  kernel.store_ibuf = store_ibuf_;
  kernel.store_rbuf = store_rbuf_;
  kernel.store_centre = store_centre_;
  kernel.face_cell = face_cell_;
  kernel.from_store = f.load;
  kernel.load_ncells = stored_cells_;
  kernel.load_face_cells = std::min(stored_faces_, static_cast<int>(face_cell_.extent(0)));
  kernel.load_ioff = store_ioff_;
  kernel.load_roff = store_roff_;
  kernel.load_point = store_point_;
  kernel.load_first_face = store_first_face_;
  kernel.load_ibuf = store_ibuf_;
  kernel.load_rbuf = store_rbuf_;
  kernel.load_centre = store_centre_;
  kernel.load_face_cell = face_cell_;
  kernel.grown_sides = f.grown_sides;
  kernel.reuse = f.reuse;
  kernel.reuse_n = f.reuse ? f.np : 0;
  kernel.ref_x = ref_x_;
  kernel.cache_off = cache_off_;
  kernel.cache_cnt = cache_cnt_;
  kernel.cache_len = cache_len_;
  kernel.cache_pool = cache_pool_;
  kernel.pool_cap = static_cast<int>(cache_pool_.extent(0));
  kernel.pool_counter = pool_counter_;
  kernel.delta_max = f.delta_max;
  kernel.skin = ref_skin_;
  kernel.reuse_stats = f.reuse_stats;
}

// One pass over the cells: every cell with the small buffers, those that overflow them with the
// large, then the huge ones (a cell that overflows even those is a NumericalError).
void LaguerreTessellator::run_cell_levels(const TessellationInput& in, const TessellationOptions& opt,
                                          Tessellation& out, const ComputeFrame& f) {
  CellKernel<laguerre::CapacitySmall> k0;
  configure(k0, in, opt, out, f);
  k0.use_todo = false;
  k0.overflow_list = retry_;
  int n1 = run_level("kdem::boundary::laguerre_cells", k0, f.ncell);
  out.cells_large = n1;
  out.cells_huge = 0;
  if (n1 > 0) {
    // Sort the retry list so that the face order does not depend on the first pass' timing.
    auto r = retry_;
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(r, std::make_pair(0, n1)));
    std::sort(h.data(), h.data() + n1);
    Kokkos::deep_copy(Kokkos::subview(r, std::make_pair(0, n1)), h);
    CellKernel<laguerre::CapacityLarge> k1;
    configure(k1, in, opt, out, f);
    k1.use_todo = true;
    k1.todo = retry_;
    k1.overflow_list = retry_next_;
    const int n2 = run_level("kdem::boundary::laguerre_cells_large", k1, n1);
    out.cells_huge = n2;
    if (n2 > 0) {
      CellKernel<laguerre::CapacityHuge> k2;
      configure(k2, in, opt, out, f);
      k2.use_todo = true;
      k2.todo = retry_next_;
      k2.overflow_list = retry_;
      const int n3 = run_level("kdem::boundary::laguerre_cells_huge", k2, n2);
      if (n3 > 0) {
        auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), retry_);
        const int k = hr(0);
        int point = k;
        if (in.cells.extent(0) > 0) {
          auto hc =
              Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(in.cells, std::make_pair(k, k + 1)));
          point = hc(0);
        }
        std::ostringstream msg;
        msg << "Laguerre cell of point " << point << " needs more than " << laguerre::CapacityHuge::max_vertices
            << " vertices / " << laguerre::CapacityHuge::max_faces << " faces / " << laguerre::CapacityHuge::max_degree
            << " edges per vertex, or a cut whose classification stayed"
            << " inconsistent at every tolerance band (" << n3
            << " such cells): the packing is far more polydisperse than the cell buffers allow";
        throw NumericalError(msg.str());
      }
    }
  }
}

// After a pass: true when every face (and packed cell, polygon vertex) fitted its buffer; else
// the buffers are grown to the counted need and the pass must run again.
bool LaguerreTessellator::buffers_held_everything(Tessellation& out, const ComputeFrame& f) {
  int used = 0;
  Kokkos::deep_copy(used, f.face_counter);
  out.total_faces = used;
  bool rest_fits = true;
  if (f.store) {
    int ui = 0, ur = 0;
    Kokkos::deep_copy(ui, f.store_icounter);
    Kokkos::deep_copy(ur, f.store_rcounter);
    rest_fits = ui <= static_cast<int>(store_ibuf_.extent(0)) && ur <= static_cast<int>(store_rbuf_.extent(0));
    if (!rest_fits) {
      store_ibuf_ = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, store_ibuf_.label()), ui + ui / 8 + 16);
      store_rbuf_ = RealView(Kokkos::view_alloc(Kokkos::WithoutInitializing, store_rbuf_.label()), ur + ur / 8 + 16);
    }
  }
  if (f.polygons) {
    int uv = 0;
    Kokkos::deep_copy(uv, f.vertex_counter);
    out.total_face_vertices = uv;
    if (uv > static_cast<int>(out.face_vertex.extent(0))) {
      rest_fits = false;
      out.face_vertex =
          VecView(Kokkos::view_alloc(Kokkos::WithoutInitializing, out.face_vertex.label()), uv + uv / 8 + 16);
    }
  }
  if (used <= static_cast<int>(out.face_neighbor.extent(0))) return rest_fits;
  // Too small: grow to the exact need (plus head room) and repeat the pass.
  out.face_neighbor =
      IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, out.face_neighbor.label()), used + used / 8);
  out.face_area = RealView(Kokkos::view_alloc(Kokkos::WithoutInitializing, out.face_area.label()), used + used / 8);
  out.face_normal = VecView(Kokkos::view_alloc(Kokkos::WithoutInitializing, out.face_normal.label()), used + used / 8);
  return false;
}

// The cell passes: a second one only when the first overflowed the face, packed-cell or polygon
// buffers (grown to the exact need in between).
void LaguerreTessellator::run_cell_passes(const TessellationInput& in, const TessellationOptions& opt,
                                          Tessellation& out, ComputeFrame& f) {
  out.face_passes = 0;
  for (int pass = 0; pass < 2; ++pass) {
    ++out.face_passes;
    Kokkos::deep_copy(f.face_counter, 0);
    if (f.polygons) {
      Kokkos::deep_copy(f.vertex_counter, 0);
      ensure(out.face_vertex_offset, out.face_neighbor.extent(0));
      ensure(out.face_vertex_count, out.face_neighbor.extent(0));
    }
    if (f.store) {
      Kokkos::deep_copy(f.store_icounter, 0);
      Kokkos::deep_copy(f.store_rcounter, 0);
      ensure(face_cell_, out.face_neighbor.extent(0));
    }
    run_cell_levels(in, opt, out, f);
    if (f.face_mode == 0) break;
    if (buffers_held_everything(out, f)) break;
  }
  if (f.face_mode == 0) out.total_faces = 0;
  if (!f.polygons) out.total_face_vertices = 0;
}

// The stored cells' bookkeeping (a Faces::all compute) and the reuse counters.
void LaguerreTessellator::finish_compute(const TessellationInput& in, Tessellation& out, const ComputeFrame& f) {
  if (f.store) {
    stored_valid_ = true;
    stored_faces_ptr_ = out.face_neighbor.data();
    stored_cells_ = f.ncell;
    stored_faces_ = out.total_faces;
    stored_lo_ = in.lo;
    stored_hi_ = in.hi;
  }
  out.reused = out.reuse_fallbacks = 0;
  if (f.reuse) {
    auto hs = Kokkos::create_mirror_view_and_copy(HostSpace(), f.reuse_stats);
    out.reused = hs(0);
    out.reuse_fallbacks = hs(1);
    int used = 0;
    Kokkos::deep_copy(used, pool_counter_);
    if (used > static_cast<int>(cache_pool_.extent(0))) pool_short_ = true;
  }
}

}  // namespace kdem
