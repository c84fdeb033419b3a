#pragma once
// Average stress of the sample (PHYSICS.md "Stresses and strains"): thermo columns
//   stress_xx, stress_yy, stress_zz  = M_aa / V,   stress_xy, stress_xz, stress_yz = the
//   symmetric part (M_ab + M_ba) / (2 V),   mean_stress = (M_xx + M_yy + M_zz) / (3 V),
//   the invariants of boundary/stress_invariants.hpp (deviator_stress q, stress_ratio q/p,
//   b_value, principal_stress_1..3, principal_direction_1_x..z), sample_volume = V,
// M = sum over contacts of f (x) l, compression positive, every contact counted once over all
// ranks: grain-grain contacts with f the force on grain j from i and l = x_j - x_i (the branch
// vector; contact/contact_moment.hpp, evaluated from the state at the thermo row), the intact
// parallel bonds alike (contact/bond_moment.hpp), and the
// boundary contacts, l from the grain centre to the contact point: a wall contact adds r F_n to
// its axis' diagonal entry (r the centre's distance from the wall; the step's forces,
// WallStageBase::contact_moment), a membrane face p a t n_a^2 to entry a (t the distance of the face
// plane from the centre, R_i for the grain's own imaginary grain; MembraneStage::contact_moment). The boundary terms make the tensor the
// sample's full average (Love-Weber) stress: at rest it equals the mean boundary traction
// (sigma V = sum over boundary forces x (x) f), so between walls at rest mean_stress equals the
// walls' stress, and under a membrane its pressure. Off-diagonal entries hold grain-grain terms
// only (tests and the API; the thermo columns are the diagonal). V: the volume inside the membrane (MembraneStage::sample_volume, its last
// update) while a membrane holds the sample, else the walls' box (WallStageBase::volume: wall
// to wall on axes with two walls, the domain box elsewhere), else the domain box.
// A stage when the scene has walls or a membrane; a measure (Simulation::add_measure) in a scene
// with a periodic axis and neither, V then the domain box (io/build_simulation).
#include <array>
#include <memory>

#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

class SampleStressStage final : public Stage {
 public:
  std::string name() const override { return "sample_stress"; }
  void apply(Simulation&) override {}
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  bool uses_contact_network() const override { return true; }

  // The full tensor sigma (row-major, compression positive; collective over ranks) and the
  // volume it used.
  std::array<double, 9> stress(const Simulation& sim, double* volume = nullptr) const;
  static double sample_volume(const Simulation& sim);
};

std::unique_ptr<SampleStressStage> make_sample_stress_stage();

}  // namespace kdem
