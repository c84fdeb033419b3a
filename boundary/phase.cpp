#include "boundary/phase.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "boundary/grain_removal.hpp"
#include "boundary/membrane_stage.hpp"
#include "boundary/periodic_cell.hpp"
#include "boundary/sample_strain.hpp"
#include "boundary/scene_variables.hpp"
#include "boundary/wall_stage.hpp"
#include "contact/bond_stage.hpp"
#include "contact/contact_factory.hpp"
#include "contact/damping_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"

namespace kdem {

namespace {
// The thermo column `phase` (boundary/phase.hpp): the runner sets the shared value.
class PhaseColumn final : public Stage {
 public:
  PhaseColumn() : index(std::make_shared<double>(0.0)) {}
  std::string name() const override { return "phase"; }
  void apply(Simulation&) override {}
  std::vector<std::string> thermo_columns() const override { return {"phase"}; }
  void thermo_values(Simulation&, ThermoValues& row) override { row.emplace_back("phase", *index); }
  std::shared_ptr<double> index;
};

std::string format_double(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}
}  // namespace

PhaseRunner::PhaseRunner(Simulation& sim, WallStageBase* walls, std::vector<PhaseSpec> phases)
    : sim_(sim), walls_(walls), phases_(std::move(phases)) {
  if (!phases_.empty()) {
    PhaseColumn* col = sim_.find_measure<PhaseColumn>();
    if (!col) {
      auto c = std::make_unique<PhaseColumn>();
      col = c.get();
      sim_.add_measure(std::move(c));
    }
    phase_column_ = col->index;
    *phase_column_ = 0;
  }
  // `until` may read every thermo column (docs/scenes.md).
  for (const auto& c : sim_.thermo_columns()) vars_.define(c);
  // ... and the phase clock (time and steps since the phase began).
  for (const char* v : {"phase_time", "phase_step"}) vars_.define(v);
  // ... and the scene's [variables] (constants).
  define_scene_variables(vars_, sim_.scene_variables(), "`until` (a thermo column or the phase clock)");
  for (const auto& p : phases_) {
    if (p.steps <= 0) throw InputError(p.where + ".steps: must be a positive integer");
    for (const auto& wc : p.walls) {
      if (!walls_ || walls_->find(wc.wall) < 0)
        throw InputError(wc.where + ".name: no [[wall]] is named \"" + wc.wall + "\"");
    }
    for (const auto& gc : p.groups) {
      if (sim_.group_index(gc.group) < 0)
        throw InputError(gc.where + ".name: no [[group]] is named \"" + gc.group + "\"");
      if (gc.drive) GroupDrives::check(*gc.drive, sim_.scene_variables());
    }
    if (p.membrane && !sim_.find_stage<MembraneStage>())
      throw InputError(p.membrane->where + ": the scene has no [membrane] section");
    if (p.periodic_cell && !sim_.find_stage<PeriodicCellStage>())
      throw InputError(p.periodic_cell->where + ": the scene has no [periodic_cell] section");
    if (p.damping && sim_.find_stage<PeriodicCellStage>())
      throw InputError(p.where +
                       ".damping: not with [periodic_cell] (global damping would act on the streaming "
                       "velocity of the deforming cell); damp through the contact law");
    until_.emplace_back(p.until.empty() ? Expression() : Expression(p.until, p.where + ".until", vars_));
    std::uint32_t mask = 0;
    if (p.install_bonds) {
      if (!sim_.find_stage<BondedStage>())
        throw InputError(p.where + ".install_bonds: the scene has no [bond] section");
      if (!p.bond_group.empty()) {
        mask = sim_.group_bit(p.bond_group);
        if (mask == 0)
          throw InputError(p.where + ".install_bonds: bond.install_group: no [[group]] named \"" + p.bond_group + "\"");
      }
    }
    bond_masks_.push_back(mask);
  }
  check_growth();
}

void PhaseRunner::check_growth() const {
  // A phase's dt is its own, else the last earlier phase's, else the run's.
  real dt = sim_.run_settings().dt;
  for (const auto& p : phases_) {
    if (p.dt) dt = *p.dt;
    if (p.grow_rate == 0) continue;
    if (!(p.grow_rate > 0) || !std::isfinite(p.grow_rate))
      throw InputError(p.grow_where + ": expected a positive number (1/s)");
    if (p.grow_rate * dt > max_growth_per_step)
      throw InputError(p.grow_where + ": rate x dt = " + format_double(p.grow_rate * dt) +
                       " grows every radius by more than " + format_double(max_growth_per_step) +
                       " of itself a step (dt " + format_double(dt) + " s); lower the rate or dt");
  }
}

void PhaseRunner::grow() {
  const PhaseSpec& p = phases_[current_];
  if (p.grow_rate > 0) sim_.grow_radii(real(1) + p.grow_rate * sim_.run_settings().dt);
}

PhaseRunner::~PhaseRunner() = default;

std::string PhaseRunner::current_name() const { return running_ ? phases_[current_].name : std::string(); }

void PhaseRunner::apply_settings(const PhaseSpec& p) {
  if (p.gravity) sim_.domain().settings().gravity = *p.gravity;
  if (p.dt) {
    if (!(*p.dt > 0)) throw InputError(p.where + ".dt: must be positive");
    sim_.run_settings().dt = *p.dt;
  }
  if (p.damping) {
    DampingStage* d = sim_.find_stage<DampingStage>();
    if (d) {
      d->set(*p.damping);  // same stage slot, new coefficients (an energy audit sum is kept)
    } else if (auto s = make_damping_stage(*p.damping, sim_.run_settings().energy_audit)) {
      // No damping stage yet: add one (the next step re-runs Simulation::setup, which
      // recomputes the forces at the current positions).
      sim_.add_stage(std::move(s));
    }
  }
  for (const auto& wc : p.walls)
    if (wc.set_motion) walls_->set_motion(walls_->find(wc.wall), wc.motion, wc.where);
  for (const auto& gc : p.groups) {
    const auto k = static_cast<std::size_t>(sim_.group_index(gc.group));
    const GroupMotion base = constant_group_motion(gc);
    if (gc.drive) {
      group_drives(sim_).set(sim_, k, *gc.drive, base);
    } else {
      if (auto* d = dynamic_cast<GroupDrives*>(sim_.group_driver())) d->clear(k);
      sim_.set_group_motion(k, base);
    }
  }
  if (p.tables)  // host mixing and one copy per table, into the stages' device tables
    for (const auto& st : sim_.stages())
      if (auto* t = dynamic_cast<MaterialTables*>(st.get())) t->refill_tables(*p.tables);
  if (p.membrane) {
    MembraneStage* m = sim_.find_stage<MembraneStage>();
    if (p.membrane->pressure)
      for (int d = 0; d < 3; ++d)
        m->set_pressure(d, (*p.membrane->pressure)[d], p.membrane->where + ".pressure[" + std::to_string(d) + "]");
    if (p.membrane->enabled) m->set_enabled(*p.membrane->enabled);
  }
  if (p.periodic_cell) {
    PeriodicCellStage* c = sim_.find_stage<PeriodicCellStage>();
    for (int d = 0; d < 3; ++d)
      if (p.periodic_cell->axis[d]) c->set_control(d, *p.periodic_cell->axis[d]);
  }
}

void PhaseRunner::begin(std::size_t k) {
  const PhaseSpec& p = phases_[k];
  PhaseRecord rec;
  rec.name = p.name;
  rec.start_step = sim_.current_step();
  rec.start_time = sim_.time();
  // Grains first, then walls: a lid lowered onto a flattened sample must not meet removed grains.
  if (p.remove_grains) rec.grains_removed = remove_grains_in_box(sim_, p.remove_lo, p.remove_hi);
  for (const auto& wc : p.walls)
    if (wc.position) walls_->set_position(walls_->find(wc.wall), *wc.position);
  // Bonds between the grains present now (after the removal), at their current distances
  // (collective under MPI). Not repeated on a restart: the checkpoint holds the bonds.
  if (p.install_bonds)
    rec.bonds_installed = sim_.find_stage<BondedStage>()->install_bonds(sim_, p.bond_gap, bond_masks_[k]);
  apply_settings(p);
  if (p.grow_rate > 0) begin_growth(p);
  if (walls_) {
    if (p.reset_strain) walls_->reset_strain_reference();
    walls_->start_phase(sim_);
  }
  if (MembraneStage* m = sim_.find_stage<MembraneStage>()) m->start_phase(sim_);
  if (auto* d = dynamic_cast<GroupDrives*>(sim_.group_driver())) d->start_phase(sim_.time());
  if (SampleStrain* s = sim_.find_measure<SampleStrain>()) s->start_phase(sim_, p.reset_strain);
  records_.push_back(rec);
  current_ = k;
  if (phase_column_) *phase_column_ = static_cast<double>(k);
  running_ = true;
  phase_start_step_ = sim_.current_step();
}

void PhaseRunner::begin_growth(const PhaseSpec& p) {
  if (!sim_.is_set_up()) sim_.setup();
  // The skin stays the one at the start of the growth (a default skin would follow the mean
  // radius on a later setup or a restart); the checkpoint keeps it (save_state).
  RunSettings& run = sim_.run_settings();
  if (!(run.skin > 0)) run.skin = sim_.skin();
  const real step_growth = p.grow_rate * run.dt * sim_.max_radius();
  if (step_growth > max_growth_of_skin * sim_.skin())
    throw InputError(p.grow_where + ": a step grows the largest radius by " + format_double(step_growth) +
                     " m, more than " + format_double(max_growth_of_skin) + " x the neighbour skin " +
                     format_double(sim_.skin()) + " m; lower the rate or dt, or raise run.skin");
}

bool PhaseRunner::before_step() {
  if (!running_) {
    if (next_ >= phases_.size()) return false;
    begin(next_++);
  }
  grow();
  return true;
}

bool PhaseRunner::condition_holds() {
  const Expression& e = until_[current_];
  if (e.empty()) return false;
  for (const auto& kv : sim_.thermo_values()) vars_.set(kv.first, kv.second);
  vars_.set("phase_time", sim_.time() - records_.back().start_time);
  vars_.set("phase_step", static_cast<double>(sim_.current_step() - phase_start_step_));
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

void PhaseRunner::save_state(StateWriter& w) const {
  w.attribute("next", static_cast<std::int64_t>(next_));
  w.attribute("running", static_cast<std::int64_t>(running_));
  w.attribute("current", static_cast<std::int64_t>(current_));
  w.attribute("phase_start_step", static_cast<std::int64_t>(phase_start_step_));
  std::vector<std::int64_t> ints;
  std::vector<double> reals;
  for (const auto& r : records_) {
    ints.insert(ints.end(),
                {r.start_step, r.end_step, r.grains_removed, r.reason == "until" ? 2 : (r.reason.empty() ? 0 : 1)});
    reals.insert(reals.end(), {r.start_time, r.end_time});
  }
  // The skin held since a growth phase began (begin_growth).
  for (std::size_t k = 0; k < next_; ++k)
    if (phases_[k].grow_rate > 0) {
      w.attribute("skin", static_cast<double>(sim_.run_settings().skin));
      break;
    }
  w.write("records_int", ints);
  w.write("records_real", reals);
  if (const SampleStrain* s = sim_.find_measure<SampleStrain>()) s->save_references(w);
}

void PhaseRunner::load_state(StateReader& r) {
  next_ = static_cast<std::size_t>(r.attribute_int("next"));
  running_ = r.attribute_int("running") != 0;
  current_ = static_cast<std::size_t>(r.attribute_int("current"));
  phase_start_step_ = static_cast<long>(r.attribute_int("phase_start_step"));
  if (next_ > phases_.size() || (running_ && current_ >= phases_.size()))
    throw InputError("checkpoint: it was written in phase " + std::to_string(current_) + ", the scene has " +
                     std::to_string(phases_.size()) + " phases");
  const auto ints = r.read_ints("records_int");
  const auto reals = r.read_doubles("records_real");
  records_.clear();
  for (std::size_t k = 0; 4 * k + 3 < ints.size() && k < phases_.size(); ++k) {
    PhaseRecord rec;
    rec.name = phases_[k].name;
    rec.start_step = ints[4 * k];
    rec.end_step = ints[4 * k + 1];
    rec.grains_removed = static_cast<int>(ints[4 * k + 2]);
    rec.reason = ints[4 * k + 3] == 2 ? "until" : (ints[4 * k + 3] == 1 ? "steps" : "");
    rec.start_time = reals.at(2 * k);
    rec.end_time = reals.at(2 * k + 1);
    records_.push_back(rec);
  }
  for (std::size_t k = 0; k < next_; ++k) apply_settings(phases_[k]);
  // The group drives' phase_time counts from the start of the phase in force.
  if (auto* d = dynamic_cast<GroupDrives*>(sim_.group_driver()))
    if (!records_.empty()) d->start_phase(records_.back().start_time);
  if (r.has("skin")) sim_.run_settings().skin = static_cast<real>(r.attribute_double("skin"));
  if (SampleStrain* s = sim_.find_measure<SampleStrain>()) s->load_references(r);
  if (phase_column_) *phase_column_ = static_cast<double>(current_);
}

}  // namespace kdem
