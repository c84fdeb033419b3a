#pragma once
// Per-grain damping (PHYSICS.md "Damping stages"): a Stage that runs AFTER the pair (and wall)
// stages, because the local form reads the force sum already in p.f / p.torque.
//  - viscous:  F_i += -c_v m_i v_i ;  T_i += -c_w I_i w_i       kernel "kdem::contact::damping_viscous"
//  - local:    F_ik += -alpha |F_ik| sign(v_ik) per component;   kernel "kdem::contact::damping_local"
//              T_ik += -alpha |T_ik| sign(w_ik)
// When both are given, local damping acts on the contact force sum first, then the viscous term
// is added. Only owned grains are touched. The stage is not built when [damping] is absent or
// all its coefficients are zero (make_damping_stage returns nullptr).
// Energy audit (energy_audit = true): before changing the forces, one extra reduction sums the
// power the damping terms take out, alpha |F_ik| |v_ik| + c_v m_i |v_i|^2 (and the rotational
// terms), times dt: the thermo column energy_dissipated_numerical (this rank's share, summed over
// ranks at thermo rows). Off, no such kernel runs.
#include <string>
#include <vector>

#include "contact/contact_settings.hpp"
#include "core/stage.hpp"
#include "core/types.hpp"

namespace kdem {

class DampingStage : public Stage {
 public:
  // Throws InputError unless viscous >= 0 and 0 <= local < 1; a negative viscous_rotational
  // means "same as viscous".
  explicit DampingStage(const DampingSettings& s, bool energy_audit = false);

  // New coefficients (phases), validated as by the constructor; the audit sum is kept.
  void set(const DampingSettings& s);

  std::string name() const override { return "damping"; }
  void apply(Simulation& sim) override;
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

  real viscous() const { return c_v_; }
  real viscous_rotational() const { return c_w_; }
  real local() const { return alpha_; }

 private:
  real c_v_ = 0;    // 1/s
  real c_w_ = 0;    // 1/s
  real alpha_ = 0;  // dimensionless
  bool audit_ = false;
  double dissipated_ = 0;  // this rank's share (audit)
  double latest_ = 0;      // its latest step's increment (contact/energy_audit.hpp reported_dissipation)
};

}  // namespace kdem
