// WallStageBase::check_overlap: the grain-wall counterpart of Simulation::check_overlap.
// One reduction over the owned grains and the walls: ratio = (R_i - r) / R_i, r the distance of
// the centre from the plane on the inner side (negative beyond the wall). Only when the limit is
// exceeded are the grains copied to the host to name the worst one.
#include <cstdint>
#include <sstream>

#include "boundary/wall_stage.hpp"
#include "core/error.hpp"

namespace kdem {

namespace {

struct WallPlanes {
  int axis[max_walls];
  real sign[max_walls];
  real position[max_walls];
};

}  // namespace

void WallStageBase::check_overlap(const Simulation& sim, double limit, bool at_setup) const {
  if (!(limit > 0) || walls_.empty()) return;
  const int n_walls = wall_count();
  WallPlanes planes;
  for (int k = 0; k < n_walls; ++k) {
    planes.axis[k] = walls_[k].spec.axis;
    planes.sign[k] = walls_[k].spec.side == WallSide::lo ? real(1) : real(-1);
    planes.position[k] = walls_[k].position;
  }
  const Particles& p = sim.particles();
  const auto x = p.x;
  const auto radius = p.radius;
  double worst = 0;
  Kokkos::parallel_reduce(
      "kdem::boundary::wall_overlap_ratio", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, double& m) {
        for (int k = 0; k < n_walls; ++k) {
          const real r = planes.sign[k] * (x(i, planes.axis[k]) - planes.position[k]);
          const double ratio = (radius(i) - r) / radius(i);
          if (ratio > m) m = ratio;
        }
      },
      Kokkos::Max<double>(worst));
  const double global = sim.comm().max(worst);
  if (!(global > limit)) return;
  // Exceeded (the run stops): the rank holding the worst grain names it and the wall.
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), x);
  auto hr = Kokkos::create_mirror_view_and_copy(HostSpace(), radius);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  double best = -1, depth = 0;
  std::int64_t tag = -1, wall = -1;
  for (int i = 0; i < p.n_local; ++i)
    for (int k = 0; k < n_walls; ++k) {
      const real r = planes.sign[k] * (hx(i, planes.axis[k]) - planes.position[k]);
      const double ratio = (hr(i) - r) / hr(i);
      if (ratio > best) {
        best = ratio;
        depth = hr(i) - r;
        tag = static_cast<std::int64_t>(ht(i));
        wall = k;
      }
    }
  const bool mine = best >= global - 1e-12 * std::abs(global);
  tag = sim.comm().max(mine ? tag : std::int64_t(-1));
  wall = sim.comm().max(mine ? wall : std::int64_t(-1));
  depth = sim.comm().max(mine ? depth : -1.0);
  const WallSpec& s = walls_[static_cast<std::size_t>(wall < 0 ? 0 : wall)].spec;
  std::ostringstream msg;
  msg.precision(6);
  if (at_setup)
    msg << s.where << " '" << s.name << "': grain tag " << tag << " overlaps the wall by " << depth << " = " << global
        << " x its radius at the start, above the overlap limit " << limit
        << " (run.overlap_limit; a centre on or beyond the wall: check the positions, the wall's position and side; "
           "0 = off)";
  else
    msg << "step " << sim.current_step() << ": grain tag " << tag << " overlaps wall '" << s.name << "' by " << depth
        << " = " << global << " x its radius, above the overlap limit " << limit
        << " (run.overlap_limit; too large a time step, too soft a contact, too fast an impact or wall; 0 = off)";
  if (at_setup) throw InputError(msg.str());
  throw NumericalError(msg.str());
}

}  // namespace kdem
