#pragma once
// The contact data of one output frame (docs/output.md "Contacts and grain stress"): the pair
// records of the pair stage (contact/contact_records.hpp) reduced to this rank's contacts and
// the per-grain Love-Weber stress (contact/contact_output.hpp). Computed only when an output
// frame asks (series fields "contacts" and "stress", the VTK layer "contacts", the VTK grains'
// "stress") and shared by the series and the VTK writer of that frame: the products the frame
// wants come from one record kernel, kept while the step and the neighbour list (its rebuild
// count) are the same. The per-pair records themselves are freed once those products are made
// (they are the large part: record_width reals per listed pair).
// Contract: before a frame's first product, every rank calls prepare(sim) (collective): a pair
// with a ghost partner (another rank's grain, a periodic image) is evaluated on its owner from
// the ghost's velocities, and after a step those are the ones before its second half kick until
// the ghosts are updated, as Simulation::thermo_values does for the thermo rows.
#include <vector>

#include "contact/contact_output.hpp"
#include "core/simulation.hpp"

namespace kdem {

class ContactFrame {
 public:
  // The products each frame makes from its records; asking for another one costs a kernel.
  ContactFrame(bool contacts = true, bool stress = true) : want_contacts_(contacts), want_stress_(stress) {}
  // Ghosts take their owners' current positions and velocities (collective; positions are
  // unchanged by it, so the trajectory is not affected). Nothing before setup.
  static void prepare(Simulation& sim);
  // This rank's contacts (each contact once over all ranks) at the simulation's current state.
  const ContactRecords& contacts(const Simulation& sim);
  // 9 values per owned grain, in owned order.
  const std::vector<double>& grain_stress(const Simulation& sim);
  // Record kernels run so far (tests: one per frame).
  long computed() const { return computed_; }

 private:
  bool current(const Simulation& sim) const { return sim.current_step() == step_ && sim.rebuild_count() == rebuilds_; }
  void update(const Simulation& sim, bool contacts, bool stress);
  bool want_contacts_, want_stress_;
  long step_ = -1, rebuilds_ = -1;
  bool have_contacts_ = false, have_stress_ = false;
  ContactRecords contacts_;
  std::vector<double> stress_;
  long computed_ = 0;
};

}  // namespace kdem
