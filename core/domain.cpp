#include "core/domain.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/grain_buffer.hpp"
#include "core/pair_state.hpp"

namespace kdem {

namespace {

const char* axis_name(int d) { return d == 0 ? "x" : (d == 1 ? "y" : "z"); }

// Message tags: one range per axis and side, so swaps can never be confused.
int message_tag(int kind, int axis, int side) { return 1000 * kind + 100 * axis + 10 * side; }

// The box and sub-domain as kernels see them (Kokkos::Array: std::array's operator[] is not
// callable on a CUDA device).
struct DeviceBox {
  Kokkos::Array<real, 3> lo, hi, sub_lo, sub_hi;
  Kokkos::Array<int, 3> periodic, last_along;  // last_along: this rank ends the box on that axis
};

DeviceBox device_box(const DomainSettings& s, const Decomposition& dec) {
  DeviceBox b;
  for (int d = 0; d < 3; ++d) {
    b.lo[d] = s.lo[d];
    b.hi[d] = s.hi[d];
    b.sub_lo[d] = dec.sub_lo[d];
    b.sub_hi[d] = dec.sub_hi[d];
    b.periodic[d] = s.periodic[d] ? 1 : 0;
    b.last_along[d] = dec.at_global_hi(d) ? 1 : 0;
  }
  return b;
}

// Adds the wall-clock time of its scope, less the collectives inside it, to `acc`.
struct ExchangeTimer {
  double& acc;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double c0 = Comm::collective_seconds();
  explicit ExchangeTimer(double& a) : acc(a) {}
  ~ExchangeTimer() {
    acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() -
           (Comm::collective_seconds() - c0);
  }
};

}  // namespace

Domain::Domain(const DomainSettings& s, Comm comm)
    : settings_(s), comm_(comm), dec_(decompose(comm, s.lo, s.hi, s.periodic, s.grid)) {}

void Domain::check_width(real width) const {
  for (int d = 0; d < 3; ++d) {
    if (settings_.periodic[d] && length(d) < 2 * width) {
      std::ostringstream msg;
      msg << "[domain] periodic: the box is " << length(d) << " long along " << axis_name(d)
          << ", shorter than twice the interaction width " << width
          << " (2 R_max + skin); enlarge the box or make the axis non-periodic";
      throw InputError(msg.str());
    }
    const real sub = dec_.sub_hi[d] - dec_.sub_lo[d];
    if (dec_.dims[d] > 1 && sub < width) {
      std::ostringstream msg;
      msg << "[domain] grid: " << dec_.dims[d] << " ranks along " << axis_name(d) << " make sub-domains " << sub
          << " long, shorter than the interaction width " << width << " (2 R_max + skin); use fewer ranks along "
          << axis_name(d) << " ([domain] grid)";
      throw InputError(msg.str());
    }
  }
}

void Domain::keep_owned(Particles& p) const {
  if (!comm_.parallel()) return;
  const auto x = p.x;
  const DeviceBox s = device_box(settings_, dec_);
  // Grains given outside a periodic box are first brought into it, so that one rank owns each.
  Kokkos::parallel_for(
      "kdem::core::wrap_initial", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        for (int d = 0; d < 3; ++d) {
          if (!s.periodic[d] || !math::isfinite(x(i, d))) continue;
          const real L = s.hi[d] - s.lo[d];
          real xd = x(i, d);
          xd -= L * math::floor((xd - s.lo[d]) / L);
          if (xd >= s.hi[d]) xd = s.lo[d];
          x(i, d) = xd;
        }
      });
  IntView keep("kdem::domain::keep", p.n_local);
  Kokkos::parallel_for(
      "kdem::core::keep_owned", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int i) {
        bool mine = true;
        for (int d = 0; d < 3; ++d) {
          const real xd = x(i, d);
          // The last sub-domain along an axis also owns grains exactly on the box's hi face.
          const bool below_hi = xd < s.sub_hi[d] || (s.last_along[d] && xd <= s.sub_hi[d]);
          mine = mine && xd >= s.sub_lo[d] && below_hi;
        }
        keep(i) = mine ? 1 : 0;
      });
  compact_owned(p, keep);
}

void Domain::migrate(Particles& p, const std::vector<PairState*>& pair_states, long step) const {
  ExchangeTimer timer(stats_.seconds);
  ++stats_.migrations;
  p.n_ghost = 0;
  const auto x = p.x;
  const int n = p.n_local;
  const DeviceBox s = device_box(settings_, dec_);

  // 1. Wrap periodic axes held by one rank (several ranks: the move across the seam wraps);
  //    find a grain outside a closed axis.
  Kokkos::Array<int, 3> wrap_here;
  for (int d = 0; d < 3; ++d) wrap_here[d] = settings_.periodic[d] && dec_.dims[d] == 1 ? 1 : 0;
  int first_bad = n;
  Kokkos::parallel_reduce(
      "kdem::core::wrap_and_check", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& bad) {
        for (int d = 0; d < 3; ++d) {
          real xd = x(i, d);
          if (!math::isfinite(xd)) {
            if (i < bad) bad = i;
            return;
          }
          if (wrap_here[d]) {
            const real L = s.hi[d] - s.lo[d];
            // Between rebuilds a grain moves less than the skin, and grains given outside the
            // box are wrapped by the readers: a grain more than a box length outside ran away
            // (a blown-up run), reported below. Else one shift, in O(1).
            if (xd < s.lo[d] - L || xd >= s.hi[d] + L) {
              if (i < bad) bad = i;
              return;
            }
            if (xd < s.lo[d])
              xd += L;
            else if (xd >= s.hi[d])
              xd -= L;
            if (xd < s.lo[d] || xd >= s.hi[d]) xd = s.lo[d];  // rounding of the shift
            x(i, d) = xd;
          } else if (!s.periodic[d] && (xd < s.lo[d] || xd > s.hi[d])) {
            if (i < bad) bad = i;
          }
        }
      },
      Kokkos::Min<int>(first_bad));
  {
    // Every rank must stop together: the smallest offending tag over all ranks, its position
    // summed from the rank that has it.
    std::int64_t bad_tag = std::numeric_limits<std::int64_t>::max();
    std::vector<double> where(3, 0.0);
    if (first_bad < n) {
      auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(x, first_bad, Kokkos::ALL));
      auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, first_bad));
      bad_tag = ht();
      for (int d = 0; d < 3; ++d) where[d] = hx(d);
    }
    const std::int64_t global_bad = comm_.min(bad_tag);
    if (global_bad != std::numeric_limits<std::int64_t>::max()) {
      if (bad_tag != global_bad) where.assign(3, 0.0);
      comm_.sum_in_place(where);
      std::ostringstream msg;
      msg.precision(17);
      msg << "step " << step << ": grain tag " << global_bad;
      const bool finite = std::isfinite(where[0]) && std::isfinite(where[1]) && std::isfinite(where[2]);
      if (!finite) {
        msg << " has a non-finite position (" << where[0] << ", " << where[1] << ", " << where[2]
            << "): the simulation became unstable (time step too large, or a force was NaN)";
      } else {
        for (int d = 0; d < 3; ++d) {
          if (s.periodic[d]) {
            const real L = s.hi[d] - s.lo[d];
            if (where[d] < s.lo[d] - L || where[d] >= s.hi[d] + L)
              msg << " ran away along periodic " << axis_name(d) << " (" << axis_name(d) << " = " << where[d]
                  << ", more than a box length outside [" << s.lo[d] << ", " << s.hi[d]
                  << "]): the simulation became unstable (time step too large, or a force or velocity far too large)";
            continue;
          }
          if (where[d] < s.lo[d])
            msg << " left the domain through " << axis_name(d) << "-lo (" << axis_name(d) << " = " << where[d] << " < "
                << s.lo[d] << ")";
          else if (where[d] > s.hi[d])
            msg << " left the domain through " << axis_name(d) << "-hi (" << axis_name(d) << " = " << where[d] << " > "
                << s.hi[d] << ")";
        }
      }
      throw NumericalError(msg.str());
    }
  }
  if (!comm_.parallel()) return;

  // 2. Per axis, move grains outside the sub-domain to the face neighbour.
  for (int d = 0; d < 3; ++d) {
    if (dec_.dims[d] == 1) continue;
    const int n_now = p.n_local;
    const auto xs = p.x;
    const real sub_lo = dec_.sub_lo[d], sub_hi = dec_.sub_hi[d];
    // The last sub-domain of a closed axis keeps grains exactly on the box's hi face.
    const bool keep_hi_face = dec_.at_global_hi(d) && !settings_.periodic[d];
    IntView side_of("kdem::domain::side_of", n_now);  // 0 stay, 1 to lo, 2 to hi
    Kokkos::parallel_for(
        "kdem::core::migrate_flag", Kokkos::RangePolicy<ExecSpace>(0, n_now), KOKKOS_LAMBDA(const int i) {
          const real xd = xs(i, d);
          side_of(i) = xd < sub_lo ? 1 : ((xd >= sub_hi && !keep_hi_face) ? 2 : 0);
        });
    GrainBuffer out[2];
    std::vector<std::vector<tag_t>> tags_out(2);
    for (int side = 0; side < 2; ++side) {
      IntView index("kdem::domain::migrate_index", n_now);
      int count = 0;
      const int want = side + 1;
      Kokkos::parallel_scan(
          "kdem::core::migrate_select", Kokkos::RangePolicy<ExecSpace>(0, n_now),
          KOKKOS_LAMBDA(const int i, int& k, const bool final) {
            if (side_of(i) != want) return;
            if (final) index(k) = i;
            ++k;
          },
          count);
      // Crossing the periodic seam: positions move into the neighbour's frame.
      real shift = 0;
      if (side == 0 && dec_.at_global_lo(d)) shift = length(d);
      if (side == 1 && dec_.at_global_hi(d)) shift = -length(d);
      out[side] = pack_grains(p, index, count, d, shift);
      auto htags = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(out[side].ints, Kokkos::ALL, 0));
      for (int k = 0; k < count; ++k) tags_out[side].push_back(htags(k));
      std::sort(tags_out[side].begin(), tags_out[side].end());
    }
    IntView keep("kdem::domain::keep", n_now);
    Kokkos::parallel_for(
        "kdem::core::migrate_keep", Kokkos::RangePolicy<ExecSpace>(0, n_now),
        KOKKOS_LAMBDA(const int i) { keep(i) = side_of(i) == 0 ? 1 : 0; });
    compact_owned(p, keep);

    const int n_reals = GrainBuffer::base_reals + p.aux_columns();
    for (int side = 0; side < 2; ++side) {
      // Side 0 goes to the lo neighbour while the hi neighbour's side-0 grains arrive.
      const int to = dec_.neighbor[d][side], from = dec_.neighbor[d][1 - side];
      const GrainBuffer in = exchange(comm_, out[side], to, from, n_reals, message_tag(1, d, side));
      if (to >= 0 && to != comm_.rank()) {
        stats_.migrated_grains += out[side].count;
        stats_.migrate_messages += 4;
        stats_.migrate_bytes +=
            static_cast<double>(out[side].count) * (n_reals * sizeof(real) + GrainBuffer::n_ints * 8);
      }
      const int first = p.n_local;
      p.reserve(first + in.count);
      unpack_grains(p, in, first);
      p.n_local += in.count;
      for (PairState* ps : pair_states) ps->move_rows(comm_, tags_out[side], to, from, message_tag(2, d, side));
    }
  }
  for (PairState* ps : pair_states) ps->drop_unowned(p);
}

void Domain::build_ghosts(Particles& p, real width) {
  ExchangeTimer timer(stats_.seconds);
  ++stats_.ghost_builds;
  stats_.ghosts_received = 0;
  p.n_ghost = 0;
  swaps_.clear();
  for (int d = 0; d < 3; ++d) {
    if (dec_.neighbor[d][0] < 0 && dec_.neighbor[d][1] < 0) continue;
    // Both swaps of an axis send from the grains present before the axis (owned and earlier
    // axes' ghosts): this axis' own new ghosts are not sent again (that would, with one rank,
    // copy a grain onto itself).
    const int n_src = p.n_total();
    for (int side = 0; side < 2; ++side) {
      Swap sw;
      sw.axis = d;
      sw.side = side;
      sw.send_to = dec_.neighbor[d][side];
      sw.recv_from = dec_.neighbor[d][1 - side];
      if (side == 0 && dec_.at_global_lo(d)) sw.shift = length(d);
      if (side == 1 && dec_.at_global_hi(d)) sw.shift = -length(d);
      int count = 0;
      if (sw.send_to >= 0) {
        const auto x = p.x;
        // One rank along the axis: the sub-domain is the box, read from the settings (a
        // deforming periodic cell moves them, boundary/periodic_cell.hpp).
        const real sub_lo = dec_.dims[d] == 1 ? settings_.lo[d] : dec_.sub_lo[d];
        const real sub_hi = dec_.dims[d] == 1 ? settings_.hi[d] : dec_.sub_hi[d];
        const real bound = side == 0 ? sub_lo + width : sub_hi - width;
        const bool near_lo = side == 0;
        sw.send_index = IntView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::domain::send_index"), n_src);
        const auto index = sw.send_index;
        Kokkos::parallel_scan(
            "kdem::core::ghost_select", Kokkos::RangePolicy<ExecSpace>(0, n_src),
            KOKKOS_LAMBDA(const int i, int& k, const bool final) {
              const real xd = x(i, d);
              if (!(near_lo ? (xd < bound) : (xd >= bound))) return;
              if (final) index(k) = i;
              ++k;
            },
            count);
      }
      sw.send_count = count;
      const GrainBuffer out = pack_grains(p, sw.send_index, count, d, sw.shift);
      const int n_reals = GrainBuffer::base_reals + p.aux_columns();
      const GrainBuffer in = sw.send_to >= 0 || sw.recv_from >= 0
                                 ? exchange(comm_, out, sw.send_to, sw.recv_from, n_reals, message_tag(3, d, side))
                                 : GrainBuffer{};
      if (sw.send_to >= 0 && sw.send_to != comm_.rank()) {
        stats_.build_messages += 4;
        stats_.build_bytes += static_cast<double>(count) * (n_reals * sizeof(real) + GrainBuffer::n_ints * 8);
      }
      if (sw.recv_from >= 0 && sw.recv_from != comm_.rank()) stats_.ghosts_received += in.count;
      sw.recv_first = p.n_total();
      sw.recv_count = in.count;
      allocate_update_rows(sw, comm_.rank());
      p.reserve(sw.recv_first + in.count);
      unpack_grains(p, in, sw.recv_first);
      p.n_ghost += in.count;
      swaps_.push_back(sw);
    }
  }
}

void Domain::allocate_update_rows(Swap& sw, int rank) {
  const auto alloc = [](const std::string& label, int rows) {
    return GhostRows(Kokkos::view_alloc(Kokkos::WithoutInitializing, label), rows, 9);
  };
  const bool to_self = sw.send_to == rank && sw.recv_from == rank;
  sw.send_rows = to_self ? GhostRows() : alloc("kdem::domain::ghost_send", sw.send_count);
  sw.recv_rows = to_self ? GhostRows() : alloc("kdem::domain::ghost_recv", sw.recv_count);
  sw.send_host = Kokkos::create_mirror_view(sw.send_rows);
  sw.recv_host = Kokkos::create_mirror_view(sw.recv_rows);
}

void Domain::shift_image_velocities(Particles& p, const Kokkos::Array<real, 3>& length_rate) const {
  const auto v = p.v;
  for (const Swap& sw : swaps_) {
    if (sw.shift == 0 || sw.send_to != comm_.rank() || sw.recv_from != comm_.rank()) continue;
    const auto index = sw.send_index;
    const int axis = sw.axis, first = sw.recv_first;
    const real add = sw.shift > 0 ? length_rate[axis] : -length_rate[axis];
    // Sources precede their images (earlier swaps or owned grains) and already hold their own
    // terms: an image of an image gets both.
    Kokkos::parallel_for(
        "kdem::core::ghost_image_velocity", Kokkos::RangePolicy<ExecSpace>(0, sw.send_count),
        KOKKOS_LAMBDA(const int k) {
          const int i = index(k);
          for (int d = 0; d < 3; ++d) v(first + k, d) = v(i, d) + (d == axis ? add : real(0));
        });
  }
}

void Domain::update_ghosts(Particles& p) const {
  ExchangeTimer timer(stats_.seconds);
  ++stats_.ghost_updates;
  const auto x = p.x, v = p.v, w = p.w;
  for (const Swap& sw : swaps_) {
    const int count = sw.send_count;
    const auto out = sw.send_rows;
    const auto index = sw.send_index;
    const int axis = sw.axis;
    // The image shift is one box length now (the box of a deforming periodic cell changes
    // between rebuilds; a fixed box gives the build's shift exactly).
    const real shift = sw.shift > 0 ? length(axis) : (sw.shift < 0 ? -length(axis) : real(0));
    const int first = sw.recv_first;
    const bool to_self = sw.send_to == comm_.rank() && sw.recv_from == comm_.rank();
    if (to_self) {
      // A periodic image of this rank's own grains: one copy kernel. The sources (grains
      // present before this axis' swaps) and the images [first, first + count) are disjoint.
      Kokkos::parallel_for(
          "kdem::core::ghost_copy", Kokkos::RangePolicy<ExecSpace>(0, count), KOKKOS_LAMBDA(const int k) {
            const int i = index(k);
            for (int d = 0; d < 3; ++d) {
              x(first + k, d) = x(i, d) + (d == axis ? shift : real(0));
              v(first + k, d) = v(i, d);
              w(first + k, d) = w(i, d);
            }
          });
      continue;
    }
    Kokkos::parallel_for(
        "kdem::core::ghost_pack", Kokkos::RangePolicy<ExecSpace>(0, count), KOKKOS_LAMBDA(const int k) {
          const int i = index(k);
          for (int d = 0; d < 3; ++d) {
            out(k, d) = x(i, d) + (d == axis ? shift : real(0));
            out(k, 3 + d) = v(i, d);
            out(k, 6 + d) = w(i, d);
          }
        });
    exchange_rows(comm_, sw.send_rows, sw.send_host, sw.recv_rows, sw.recv_host, sw.send_to, sw.recv_from,
                  message_tag(4, sw.axis, sw.side));
    if (sw.send_to >= 0 && sw.send_to != comm_.rank()) {
      stats_.update_messages += 1;
      stats_.update_bytes += static_cast<double>(count) * 9 * sizeof(real);
    }
    const auto in = sw.recv_rows;
    Kokkos::parallel_for(
        "kdem::core::ghost_unpack", Kokkos::RangePolicy<ExecSpace>(0, sw.recv_count), KOKKOS_LAMBDA(const int k) {
          for (int d = 0; d < 3; ++d) {
            x(first + k, d) = in(k, d);
            v(first + k, d) = in(k, 3 + d);
            w(first + k, d) = in(k, 6 + d);
          }
        });
  }
}

std::size_t Domain::ghost_update_bytes() const {
  std::size_t b = 0;
  for (const Swap& sw : swaps_)
    if (sw.send_to >= 0 && sw.send_to != comm_.rank()) b += static_cast<std::size_t>(sw.send_count) * 9 * sizeof(real);
  return b;
}

}  // namespace kdem
