#include "boundary/phase.hpp"

#include <iostream>

#include "boundary/grain_removal.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/contact_factory.hpp"
#include "contact/damping_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"

namespace kdem {

PhaseRunner::PhaseRunner(Simulation& sim, WallStageBase* walls, std::vector<PhaseSpec> phases)
    : sim_(sim), walls_(walls), phases_(std::move(phases)) {
  // `until` may read every thermo column (docs/scenes.md).
  for (const auto& c : sim_.thermo_columns()) vars_.define(c);
  for (const auto& p : phases_) {
    if (p.steps <= 0) throw InputError(p.where + ".steps: must be a positive integer");
    for (const auto& wc : p.walls) {
      if (!walls_ || walls_->find(wc.wall) < 0)
        throw InputError(wc.where + ".name: no [[wall]] is named \"" + wc.wall + "\"");
    }
    until_.emplace_back(p.until.empty() ? Expression() : Expression(p.until, p.where + ".until", vars_));
  }
}

PhaseRunner::~PhaseRunner() = default;

std::string PhaseRunner::current_name() const { return running_ ? phases_[current_].name : std::string(); }

void PhaseRunner::begin(std::size_t k) {
  const PhaseSpec& p = phases_[k];
  PhaseRecord rec;
  rec.name = p.name;
  rec.start_step = sim_.current_step();
  rec.start_time = sim_.time();
  if (p.gravity) sim_.domain().settings().gravity = *p.gravity;
  if (p.dt) {
    if (!(*p.dt > 0)) throw InputError(p.where + ".dt: must be positive");
    sim_.run_settings().dt = *p.dt;
  }
  if (p.damping) {
    DampingStage* d = sim_.find_stage<DampingStage>();
    if (d) {
      *d = DampingStage(*p.damping);  // same stage slot, new coefficients
    } else if (auto s = make_damping_stage(*p.damping)) {
      // No damping stage yet: add one (the next step re-runs Simulation::setup, which
      // recomputes the forces at the current positions).
      sim_.add_stage(std::move(s));
    }
  }
  // Grains first, then walls: a lid lowered onto a flattened sample must not meet removed grains.
  if (p.remove_grains) rec.grains_removed = remove_grains_in_box(sim_, p.remove_lo, p.remove_hi);
  for (const auto& wc : p.walls) {
    const int k = walls_->find(wc.wall);
    if (wc.position) walls_->set_position(k, *wc.position);
    if (wc.set_motion) walls_->set_motion(k, wc.motion, wc.where);
  }
  if (walls_) {
    if (p.reset_strain) walls_->reset_strain_reference();
    walls_->start_phase(sim_);
  }
  records_.push_back(rec);
  current_ = k;
  running_ = true;
  phase_start_step_ = sim_.current_step();
}

bool PhaseRunner::before_step() {
  if (running_) return true;
  if (next_ >= phases_.size()) return false;
  begin(next_++);
  return true;
}

bool PhaseRunner::condition_holds() {
  const Expression& e = until_[current_];
  if (e.empty()) return false;
  for (const auto& kv : sim_.thermo_values()) vars_.set(kv.first, kv.second);
  return e.eval() != 0.0;
}

bool PhaseRunner::after_step() {
  if (!running_) return false;
  const PhaseSpec& p = phases_[current_];
  const long done = sim_.current_step() - phase_start_step_;
  std::string reason;
  if (done >= p.steps) {
    reason = "steps";
  } else if (!until_[current_].empty()) {
    const long every = p.check_every > 0 ? p.check_every : std::max(1, sim_.run_settings().thermo_every);
    if (done % every == 0 && condition_holds()) reason = "until";
  }
  if (reason.empty()) return false;
  PhaseRecord& rec = records_.back();
  rec.end_step = sim_.current_step();
  rec.end_time = sim_.time();
  rec.reason = reason;
  running_ = false;
  return true;
}

}  // namespace kdem
