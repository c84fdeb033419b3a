#include "io/cell_volume.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>

#include "boundary/grain_gather.hpp"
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
    const bool membrane_axis =
        membrane && membrane->enabled() && membrane->settings().pressure[d].kind != MembranePressure::Kind::none;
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
  const bool stale =
      step_ != sim.current_step() || volumes_.size() != static_cast<std::size_t>(sim.particles().n_local);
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
  std::vector<UncertifiedCell> uncertified;
  if (nl > 0) {
    TessellationInput in;
    in.x = p.x;
    in.radius = p.radius;
    in.n_points = p.n_total();
    in.n_cells = nl;
    in.lo = lo;
    in.hi = hi;
    local_.compute(in, TessellationOptions{}, cells_);
    auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), cells_.volume);
    for (int i = 0; i < nl; ++i) volumes_[static_cast<std::size_t>(i)] = vol(i);
    // Cells whose certificate ball (with every rank's largest radius) leaves the region where
    // this rank knows every grain: inner sub-domain faces, periodic seams.
    const KnownRegion known = known_region(sim);
    real r_max = 0;
    const auto radius = p.radius;
    Kokkos::parallel_reduce(
        "kdem::io::cell_volume_max_radius", Kokkos::RangePolicy<ExecSpace>(0, p.n_total()),
        KOKKOS_LAMBDA(const int i, real& m) {
          if (radius(i) > m) m = radius(i);
        },
        Kokkos::Max<real>(r_max));
    r_max = std::max<real>(r_max, sim.max_radius());  // (every rank's largest, once set up)
    uncertified = find_uncertified(cells_, IntView(), nl, p.x, p.radius, known.lo, known.hi, r_max);
  }
  // 2. Those cells again from the grains (and periodic images) gathered inside their balls.
  std::vector<GatherBall> balls;
  std::vector<int> rows;
  for (const auto& u : uncertified) {
    balls.push_back(u.ball);
    rows.push_back(u.i);
  }
  const GatheredGrains g = gather_grains_near(sim, balls);  // collective
  recomputed_ = static_cast<long>(comm.sum(static_cast<std::int64_t>(uncertified.size())));
  gathered_ = static_cast<long>(comm.sum(static_cast<std::int64_t>(g.n)));
  const int nu = static_cast<int>(rows.size());
  if (nu > 0) {
    const std::vector<int> own = g.find_own(comm.rank(), rows);
    TessellationInput in;
    in.x = VecView("kdem::io::cell_volume_x", static_cast<std::size_t>(g.n));
    in.radius = RealView("kdem::io::cell_volume_r", static_cast<std::size_t>(g.n));
    in.cells = IntView("kdem::io::cell_volume_cells", static_cast<std::size_t>(nu));
    {
      auto hx = Kokkos::create_mirror_view(in.x);
      auto hr = Kokkos::create_mirror_view(in.radius);
      auto hc = Kokkos::create_mirror_view(in.cells);
      for (int q = 0; q < g.n; ++q) {
        for (int d = 0; d < 3; ++d) hx(q, d) = g.x[static_cast<std::size_t>(q) * 3 + d];
        hr(q) = g.r[static_cast<std::size_t>(q)];
      }
      for (int k = 0; k < nu; ++k) {
        if (own[static_cast<std::size_t>(k)] < 0)
          throw NumericalError("cell_volume: an owned grain is missing from the grains gathered around it");
        hc(k) = own[static_cast<std::size_t>(k)];
      }
      Kokkos::deep_copy(in.x, hx);
      Kokkos::deep_copy(in.radius, hr);
      Kokkos::deep_copy(in.cells, hc);
    }
    in.n_points = g.n;
    in.n_cells = nu;
    in.lo = lo;
    in.hi = hi;
    global_.compute(in, TessellationOptions{}, cells_global_);
    auto vol = Kokkos::create_mirror_view_and_copy(HostSpace(), cells_global_.volume);
    for (int k = 0; k < nu; ++k) volumes_[static_cast<std::size_t>(rows[static_cast<std::size_t>(k)])] = vol(k);
  }
  return volumes_;
}

}  // namespace kdem
