#pragma once
// Receivers ([output] receivers, docs/output.md "signals.csv"): named [[group]]s whose mean
// velocity, mean displacement and summed force are recorded as signals. Per receiver R, nine
// columns in this order:
//   R_vx, R_vy, R_vz   mean velocity of the group's grains (m/s)
//   R_ux, R_uy, R_uz   mean displacement of the group's grains from their positions at the
//                      run's step 0 (m; per grain, the nearest periodic image on periodic axes)
//   R_fx, R_fy, R_fz   sum over the group's grains of the force less their weight (N): contacts
//                      with grains and walls, and damping or membrane forces where the scene has
//                      them, as at the end of the step
// The reference positions are a per-grain aux field ("receivers:x_ref", 3 columns), which
// travels with the grains and is in checkpoints. One labelled reduction over the owned grains
// for all receivers, then one sum over ranks: the values do not depend on the rank count (up
// to the order of the sums). A group with no grain left gives zeros.
#include <cstdint>
#include <string>
#include <vector>

#include "core/stage.hpp"
#include "core/types.hpp"

namespace kdem {

class Simulation;

class Receivers {
 public:
  // names: [[group]] names; where[k]: "file:line:col: output.receivers[k]" for messages.
  // Throws InputError for a name that is no group or is given twice. Registers the aux field:
  // call it before the simulation is set up or restarted.
  Receivers(Simulation& sim, std::vector<std::string> names, const std::vector<std::string>& where);

  // step, time, then the nine columns of every receiver.
  std::vector<std::string> columns() const;
  // The reference positions: every owned grain's position now (a fresh run's step 0).
  void take_reference(Simulation& sim) const;
  // The row at the simulation's current state. Collective.
  ThermoValues row(const Simulation& sim) const;

 private:
  // Per receiver: grain count, sums of v (3), x - x_ref (3) and f - m g (3), over all ranks.
  std::vector<double> sums(const Simulation& sim) const;

  std::vector<std::string> names_;
  std::vector<std::uint32_t> bits_;
  int ref_col_ = 0;                                     // first aux column of x_ref
  Kokkos::View<std::uint32_t*, MemSpace> bits_device_;  // the groups' bits, for the kernel
  Kokkos::View<double*, HostSpace> result_;             // the reduction's result, per row
};

}  // namespace kdem
