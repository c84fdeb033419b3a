#pragma once
// The energy balance of an audited run ([run] energy_audit = true; docs/output.md "Energy
// audit"). Added last, after every force stage: it integrates the work of gravity and sums the
// energy_* / work_* columns the audited stages put in the same thermo row:
//   work_gravity        sum over steps of dt sum_i m_i g . v_i (the drift velocities, so exactly
//                       sum_i m_i g . (x_i - x_i,0) for grains that stay in the run)
//   energy_elastic      sum of the energy_elastic_* columns (contacts, walls, bonds)
//   energy_dissipated   sum of the energy_dissipated_* columns (dashpots, friction slip, bond
//                       breakage, damping stages)
//   work_external       sum of the work_* columns (gravity, moving walls)
//   energy_balance      kinetic_energy + energy_elastic + energy_dissipated - work_external:
//                       constant up to the time discretisation when every force is audited
//   energy_balance_error  (energy_balance - its value at the first row) / the largest of
//                       kinetic_energy + energy_elastic + |work_external| seen so far
// Not audited (the balance does not close with them): membranes, grains whose motion a
// [[group]] prescribes (the constraint's work), grains removed by a phase.
#include <string>
#include <vector>

#include "core/stage.hpp"

namespace kdem {

class EnergyAuditStage final : public Stage {
 public:
  std::string name() const override { return "energy-audit"; }
  void apply(Simulation&) override {}
  void post_drift(Simulation& sim) override;
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

  double work_gravity() const { return work_gravity_; }

 private:
  double work_gravity_ = 0;
  bool have_first_ = false;
  double first_balance_ = 0;
  double scale_ = 0;
};

}  // namespace kdem
