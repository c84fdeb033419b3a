#include "io/cell_volume.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>

#include "boundary/membrane_stage.hpp"
#include "boundary/wall_stage.hpp"
#include "core/error.hpp"
#include "core/grain_extent.hpp"

namespace kdem {


CellVolumeContainer cell_volume_container(const Simulation& sim) {
  CellVolumeContainer c;
  const auto& box = sim.domain().settings();
  std::array<real, 3> centre_lo, centre_hi, sphere_lo, sphere_hi;
  global_grain_extent(sim.particles(), sim.comm(), 0, centre_lo, centre_hi);
  global_grain_extent(sim.particles(), sim.comm(), 1, sphere_lo, sphere_hi);
  const MembraneStage* membrane = sim.find_stage<MembraneStage>();
  const WallStageBase* walls = sim.find_stage<WallStageBase>();
  for (int d = 0; d < 3; ++d) {
    c.periodic[d] = box.periodic[d];
    if (box.periodic[d]) {
      c.lo[d] = box.lo[d];
      c.hi[d] = box.hi[d];
      continue;
    }
    const bool membrane_axis = membrane && membrane->enabled() &&
                               membrane->settings().pressure[d].kind != MembranePressure::Kind::none;
    if (membrane_axis) {
      // MembraneStage::update's container: the scene's box grown to enclose every grain sphere.
      real a = sphere_lo[d], b = sphere_hi[d];
      if (!membrane->settings().container_auto) {
        a = std::min(a, membrane->settings().lo[d]);
        b = std::max(b, membrane->settings().hi[d]);
      }
      c.lo[d] = a;
      c.hi[d] = b;
      continue;
    }
    real a = box.lo[d], b = box.hi[d];
    bool wall_lo = false, wall_hi = false;
    if (walls)
      for (int k = 0; k < walls->wall_count(); ++k) {
        if (walls->spec(k).axis != d) continue;
        if (walls->spec(k).side == WallSide::lo) {
          a = wall_lo ? std::max(a, walls->position(k)) : walls->position(k);
          wall_lo = true;
        } else {
          b = wall_hi ? std::min(b, walls->position(k)) : walls->position(k);
          wall_hi = true;
        }
      }
    c.lo[d] = std::min(a, centre_lo[d]);
    c.hi[d] = std::max(b, centre_hi[d]);
  }
  return c;
}

const std::vector<double>& CellVolumes::at_step(const Simulation& sim) {
  const bool stale = step_ != sim.current_step() ||
                     volumes_.size() != static_cast<std::size_t>(sim.particles().n_local);
  // Every rank decides the same, so the collectives of compute() match.
  if (sim.comm().max(static_cast<std::int64_t>(stale ? 1 : 0)) == 0) return volumes_;
  return compute(sim);
}

const std::vector<double>& CellVolumes::compute(const Simulation& sim) {
  step_ = sim.current_step();
  const Particles& p = sim.particles();
  const Comm& comm = sim.comm();
  const int nl = p.n_local;
  container_ = cell_volume_container(sim);
  const CellVolumeContainer& c = container_;
  // The tessellator's box: on periodic axes one period beyond the domain on each side, which no
  // periodic cell reaches (each cell lies within half a period of its grain, where its own
  // images cut it), so the periodic images alone close those cells.
  std::array<real, 3> lo = c.lo, hi = c.hi;
  for (int d = 0; d < 3; ++d)
    if (c.periodic[d]) {
      const real L = c.hi[d] - c.lo[d];
      lo[d] -= L;
      hi[d] += L;
    }
  volumes_.assign(static_cast<std::size_t>(nl), 0.0);

  // 1. Owned cells, every owned and ghost grain a neighbour.
  std::vector<int> uncertified;
  if (nl > 0) {
    TessellationInput in;
    in.x = p.x;
    in.radius = p.radius;
    in.n_points = p.n_total();
    in.n_cells = nl;
    in.lo = lo;
    in.hi = hi;
    const auto& dec = sim.domain().decomposition();
    const real width = sim.interaction_width();
    for (int d = 0; d < 3; ++d) {
      // Beyond the ghost layer of an inner sub-domain face or a periodic seam the set is incomplete.
      if (!dec.at_global_lo(d) || c.periodic[d]) in.known_lo[d] = dec.sub_lo[d] - width;
      if (!dec.at_global_hi(d) || c.periodic[d]) in.known_hi[d] = dec.sub_hi[d] + width;
    }
    local_.compute(in, TessellationOptions{}, cells_);
    auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), cells_.volume);
    auto status = Kokkos::create_mirror_view_and_copy(HostSpace(), cells_.status);
    for (int i = 0; i < nl; ++i) {
      volumes_[static_cast<std::size_t>(i)] = vol(i);
      if (status(i) & cell_uncertified) uncertified.push_back(i);
    }
  }
  recomputed_ = static_cast<long>(comm.sum(static_cast<std::int64_t>(uncertified.size())));
  if (recomputed_ == 0) return volumes_;

  // 2. Some cell may reach beyond the known grains: gather every grain (x, y, z, r), add the
  // periodic images, and recompute exactly the uncertified cells with the complete set.
  std::vector<double> mine(static_cast<std::size_t>(nl) * 4);
  {
    const auto sub = std::make_pair(0, nl);
    auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, sub, Kokkos::ALL));
    auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.radius, sub));
    for (int i = 0; i < nl; ++i) {
      for (int d = 0; d < 3; ++d) mine[static_cast<std::size_t>(i) * 4 + d] = hx(i, d);
      mine[static_cast<std::size_t>(i) * 4 + 3] = hr(i);
    }
  }
  std::vector<double> all;
  std::int64_t my_offset = 0;
  if (comm.parallel()) {
#if KDEM_HAVE_MPI
    const int nranks = comm.size();
    std::vector<int> counts(nranks), displs(nranks, 0);
    int mine_count = nl * 4;
    MPI_Allgather(&mine_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm.handle());
    long total = 0;
    for (int r = 0; r < nranks; ++r) {
      displs[r] = static_cast<int>(total);
      total += counts[r];
    }
    if (total > std::numeric_limits<int>::max())
      throw NumericalError("cell_volume: too many grains to gather for the uncertified cells");
    all.resize(static_cast<std::size_t>(total));
    MPI_Allgatherv(mine.data(), mine_count, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                   comm.handle());
    my_offset = displs[comm.rank()] / 4;
#endif
  } else {
    all = std::move(mine);
  }
  const std::int64_t n_all = static_cast<std::int64_t>(all.size() / 4);
  int shifts = 1;
  for (int d = 0; d < 3; ++d)
    if (c.periodic[d]) shifts *= 3;
  const std::int64_t n_points = n_all * shifts;
  if (n_points > std::numeric_limits<int>::max())
    throw NumericalError("cell_volume: too many grain images for the uncertified cells");
  const int np = static_cast<int>(n_points);
  const int nu = static_cast<int>(uncertified.size());
  if (nu > 0) {
    TessellationInput in;
    in.x = VecView("kdem::io::cell_volume_x", np);
    in.radius = RealView("kdem::io::cell_volume_r", np);
    in.cells = IntView("kdem::io::cell_volume_cells", nu);
    {
      auto hx = Kokkos::create_mirror_view(in.x);
      auto hr = Kokkos::create_mirror_view(in.radius);
      auto hc = Kokkos::create_mirror_view(in.cells);
      // Copy 0 is the unshifted set (so this rank's grain i is point my_offset + i).
      int q = 0;
      for (int s = 0; s < shifts; ++s) {
        int code = s;
        real shift[3] = {0, 0, 0};
        for (int d = 0; d < 3; ++d) {
          if (!c.periodic[d]) continue;
          const int k = code % 3;  // 0, 1, 2 -> 0, +L, -L
          code /= 3;
          const real L = c.hi[d] - c.lo[d];
          shift[d] = k == 0 ? real(0) : (k == 1 ? L : -L);
        }
        for (std::int64_t j = 0; j < n_all; ++j, ++q) {
          for (int d = 0; d < 3; ++d) hx(q, d) = all[static_cast<std::size_t>(j) * 4 + d] + shift[d];
          hr(q) = all[static_cast<std::size_t>(j) * 4 + 3];
        }
      }
      for (int k = 0; k < nu; ++k) hc(k) = static_cast<int>(my_offset) + uncertified[static_cast<std::size_t>(k)];
      Kokkos::deep_copy(in.x, hx);
      Kokkos::deep_copy(in.radius, hr);
      Kokkos::deep_copy(in.cells, hc);
    }
    in.n_points = np;
    in.n_cells = nu;
    in.lo = lo;
    in.hi = hi;
    global_.compute(in, TessellationOptions{}, cells_global_);
    auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), cells_global_.volume);
    for (int k = 0; k < nu; ++k) volumes_[static_cast<std::size_t>(uncertified[static_cast<std::size_t>(k)])] = vol(k);
  }
  return volumes_;
}

}  // namespace kdem
