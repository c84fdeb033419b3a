#include "contact/energy_audit_stage.hpp"

#include <algorithm>
#include <cmath>

#include "core/simulation.hpp"

namespace kdem {

void EnergyAuditStage::post_drift(Simulation& sim) {
  const Vec3 g = sim.domain().settings().gravity;
  if (g.x == 0 && g.y == 0 && g.z == 0) return;
  const Particles& p = sim.particles();
  const auto v = p.v;
  const auto mass = p.mass;
  const real gx = g.x, gy = g.y, gz = g.z;
  double power = 0;  // sum m g . v with the velocities of this step's drift
  Kokkos::parallel_reduce(
      "kdem::contact::energy_audit_gravity", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
      KOKKOS_LAMBDA(const int i, double& s) { s += mass(i) * (gx * v(i, 0) + gy * v(i, 1) + gz * v(i, 2)); }, power);
  // This rank's grains only; summed over ranks at thermo rows.
  work_gravity_ += sim.dt() * power;
}

std::vector<std::string> EnergyAuditStage::thermo_columns() const {
  return {"work_gravity",  "energy_elastic", "energy_dissipated",
          "work_external", "energy_balance", "energy_balance_error"};
}

void EnergyAuditStage::thermo_values(Simulation& sim, ThermoValues& row) {
  const double wg = sim.comm().sum(work_gravity_);
  double kinetic = 0, elastic = 0, dissipated = 0, work = wg;
  auto starts = [](const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; };
  for (const auto& [name, value] : row) {
    if (name == "kinetic_energy")
      kinetic = value;
    else if (starts(name, "energy_elastic_"))
      elastic += value;
    else if (starts(name, "energy_dissipated_"))
      dissipated += value;
    else if (starts(name, "work_"))
      work += value;
  }
  const double balance = kinetic + elastic + dissipated - work;
  if (!have_first_) {
    first_balance_ = balance;
    have_first_ = true;
  }
  scale_ = std::max(scale_, kinetic + elastic + std::abs(work));
  row.emplace_back("work_gravity", wg);
  row.emplace_back("energy_elastic", elastic);
  row.emplace_back("energy_dissipated", dissipated);
  row.emplace_back("work_external", work);
  row.emplace_back("energy_balance", balance);
  row.emplace_back("energy_balance_error", scale_ > 0 ? (balance - first_balance_) / scale_ : 0.0);
}

void EnergyAuditStage::save_state(StateWriter& w) const {
  // Collective (every rank writes the checkpoint): the total over ranks, restored on rank 0.
  w.attribute("work_gravity", Comm::world().sum(work_gravity_));
}

void EnergyAuditStage::load_state(StateReader& r) {
  if (r.has("work_gravity")) work_gravity_ = Comm::world().rank() == 0 ? r.attribute_double("work_gravity") : 0.0;
}

}  // namespace kdem
