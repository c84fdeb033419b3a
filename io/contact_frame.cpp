#include "io/contact_frame.hpp"

#include "contact/contact_network.hpp"

namespace kdem {

void ContactFrame::prepare(Simulation& sim) {
  if (sim.is_set_up()) sim.domain().update_ghosts(sim.particles());
}

void ContactFrame::update(const Simulation& sim, bool contacts, bool stress) {
  if (!current(sim)) {
    step_ = sim.current_step();
    rebuilds_ = sim.rebuild_count();
    have_contacts_ = have_stress_ = false;
  }
  contacts = contacts && !have_contacts_;
  stress = stress && !have_stress_;
  if (!contacts && !stress) return;
  PairRecordView rec("kdem::io::contact_frame", 0, 0);
  if (const auto* src = sim.find_stage<ContactMomentSource>()) {
    rec = src->pair_records(sim);
    ++computed_;
  }
  if (contacts) {
    contacts_ = owned_contacts(sim, rec);
    have_contacts_ = true;
  }
  if (stress) {
    stress_ = kdem::grain_stress(sim, rec);
    have_stress_ = true;
  }
}

const ContactRecords& ContactFrame::contacts(const Simulation& sim) {
  update(sim, true, want_stress_);
  return contacts_;
}

const std::vector<double>& ContactFrame::grain_stress(const Simulation& sim) {
  update(sim, want_contacts_, true);
  return stress_;
}

}  // namespace kdem
