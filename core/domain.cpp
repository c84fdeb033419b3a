#include "core/domain.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace kdem {

namespace {

const char* axis_name(int d) { return d == 0 ? "x" : (d == 1 ? "y" : "z"); }

// First offending grain of a check, reduced as the smallest index (deterministic message).
struct FirstBad {
  int index;
  int code;  // 0 = finite position outside a closed axis, 1 = non-finite position
};

}  // namespace

void Domain::check_width(real width) const {
  for (int d = 0; d < 3; ++d) {
    if (settings_.periodic[d] && length(d) < 2 * width) {
      std::ostringstream msg;
      msg << "[domain] periodic: the box is " << length(d) << " long along " << axis_name(d)
          << ", shorter than twice the interaction width " << width
          << " (2 R_max + skin); enlarge the box or make the axis non-periodic";
      throw InputError(msg.str());
    }
  }
}

void Domain::wrap_and_check(Particles& p, long step) const {
  const auto x = p.x;
  const int n = p.n_local;
  const real lo0 = settings_.lo[0], lo1 = settings_.lo[1], lo2 = settings_.lo[2];
  const real hi0 = settings_.hi[0], hi1 = settings_.hi[1], hi2 = settings_.hi[2];
  const bool per0 = settings_.periodic[0], per1 = settings_.periodic[1], per2 = settings_.periodic[2];
  int first_bad = n;
  Kokkos::parallel_reduce(
      "kdem::core::wrap_and_check", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& bad) {
        const real lo[3] = {lo0, lo1, lo2};
        const real hi[3] = {hi0, hi1, hi2};
        const bool per[3] = {per0, per1, per2};
        for (int d = 0; d < 3; ++d) {
          real xd = x(i, d);
          if (!math::isfinite(xd)) {
            if (i < bad) bad = i;
            return;
          }
          if (per[d]) {
            const real L = hi[d] - lo[d];
            // A grain moves less than the skin between rebuilds, so one shift suffices; the
            // loop only guards against a grain given far outside the box at start.
            while (xd < lo[d]) xd += L;
            while (xd >= hi[d]) xd -= L;
            x(i, d) = xd;
          } else if (xd < lo[d] || xd > hi[d]) {
            if (i < bad) bad = i;
          }
        }
      },
      Kokkos::Min<int>(first_bad));
  if (first_bad >= n) return;
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), x);
  auto htag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  std::ostringstream msg;
  msg.precision(17);
  msg << "step " << step << ": grain tag " << htag(first_bad);
  bool finite = true;
  for (int d = 0; d < 3; ++d) finite = finite && std::isfinite(hx(first_bad, d));
  if (!finite) {
    msg << " has a non-finite position (" << hx(first_bad, 0) << ", " << hx(first_bad, 1) << ", "
        << hx(first_bad, 2) << "): the simulation became unstable (time step too large?)";
  } else {
    for (int d = 0; d < 3; ++d) {
      if (settings_.periodic[d]) continue;
      if (hx(first_bad, d) < settings_.lo[d])
        msg << " left the domain through " << axis_name(d) << "-lo (" << axis_name(d) << " = " << hx(first_bad, d)
            << " < " << settings_.lo[d] << ")";
      else if (hx(first_bad, d) > settings_.hi[d])
        msg << " left the domain through " << axis_name(d) << "-hi (" << axis_name(d) << " = " << hx(first_bad, d)
            << " > " << settings_.hi[d] << ")";
    }
  }
  throw NumericalError(msg.str());
}

void Domain::build_ghosts(Particles& p, real width) const {
  p.n_ghost = 0;
  for (int d = 0; d < 3; ++d) {
    if (!settings_.periodic[d]) continue;
    const real lo = settings_.lo[d], hi = settings_.hi[d], L = hi - lo;
    // Images of every grain present before this axis (owned and earlier axes' ghosts), so
    // edges and corners are covered by the per-axis sequence; this axis' own new images are
    // not imaged again (that would copy a grain onto itself).
    const int n_src = p.n_total();
    for (int side = 0; side < 2; ++side) {
      const auto x = p.x;
      // side 0: near lo, image shifted by +L; side 1: near hi, shifted by -L.
      const real bound = side == 0 ? lo + width : hi - width;
      const real shift = side == 0 ? L : -L;
      const bool near_lo = side == 0;
      int count = 0;
      Kokkos::parallel_reduce(
          "kdem::core::ghost_count", Kokkos::RangePolicy<ExecSpace>(0, n_src),
          KOKKOS_LAMBDA(const int i, int& c) {
            const real xd = x(i, d);
            if (near_lo ? (xd < bound) : (xd >= bound)) ++c;
          },
          count);
      if (count == 0) continue;
      const int first = p.n_total();
      p.reserve(first + count);
      p.reserve_ghosts(p.n_ghost + count);
      const int n_local = p.n_local;
      const auto px = p.x, pv = p.v, pw = p.w, shifts = p.ghost_shift;
      const auto rad = p.radius, mass = p.mass, inertia = p.inertia;
      const auto mat = p.material;
      const auto tag = p.tag;
      const auto mask = p.group_mask;
      const auto src = p.ghost_source;
      const auto aux = p.aux;
      const int n_aux = p.aux_columns();
      Kokkos::parallel_scan(
          "kdem::core::ghost_fill", Kokkos::RangePolicy<ExecSpace>(0, n_src),
          KOKKOS_LAMBDA(const int i, int& offset, const bool final) {
            const real xd = px(i, d);
            if (!(near_lo ? (xd < bound) : (xd >= bound))) return;
            if (final) {
              const int g = first + offset;
              const int gi = g - n_local;
              // Ghost of a ghost keeps the owned source; shifts accumulate.
              const int owner = i < n_local ? i : src(i - n_local);
              src(gi) = owner;
              for (int e = 0; e < 3; ++e) {
                const real prev = i < n_local ? real(0) : shifts(i - n_local, e);
                shifts(gi, e) = prev + (e == d ? shift : real(0));
              }
              for (int e = 0; e < 3; ++e) {
                px(g, e) = px(owner, e) + shifts(gi, e);
                pv(g, e) = pv(owner, e);
                pw(g, e) = pw(owner, e);
              }
              rad(g) = rad(owner);
              mass(g) = mass(owner);
              inertia(g) = inertia(owner);
              mat(g) = mat(owner);
              tag(g) = tag(owner);
              mask(g) = mask(owner);
              for (int c = 0; c < n_aux; ++c) aux(g, c) = aux(owner, c);
            }
            ++offset;
          });
      p.n_ghost += count;
    }
  }
}

void Domain::update_ghosts(Particles& p) const {
  if (p.n_ghost == 0) return;
  const int n_local = p.n_local;
  const auto x = p.x, v = p.v, w = p.w, shifts = p.ghost_shift;
  const auto src = p.ghost_source;
  Kokkos::parallel_for(
      "kdem::core::ghost_update", Kokkos::RangePolicy<ExecSpace>(0, p.n_ghost),
      KOKKOS_LAMBDA(const int gi) {
        const int g = n_local + gi;
        const int owner = src(gi);
        for (int e = 0; e < 3; ++e) {
          x(g, e) = x(owner, e) + shifts(gi, e);
          v(g, e) = v(owner, e);
          w(g, e) = w(owner, e);
        }
      });
}

}  // namespace kdem
