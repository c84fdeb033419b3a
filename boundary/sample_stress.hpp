#pragma once
// Average stress of the sample (PHYSICS.md "Stresses and strains"): thermo columns
//   stress_xx, stress_yy, stress_zz  = M_aa / V,   mean_stress = (M_xx + M_yy + M_zz) / (3 V),
//   sample_volume = V,
// M = sum over grain-grain contacts of f (x) l (contact/contact_moment.hpp; f on grain j from i,
// l = x_j - x_i; compression positive), every contact counted once over all ranks, measured at
// thermo rows only. V: the volume inside the membrane (MembraneStage::sample_volume, its last
// update) while a membrane holds the sample, else the walls' box (WallStageBase::volume: wall
// to wall on axes with two walls, the domain box elsewhere), else the domain box.
// Built when the scene has walls or a membrane (io/build_simulation).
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

  // The full tensor sigma (row-major, compression positive; collective over ranks) and the
  // volume it used.
  std::array<double, 9> stress(const Simulation& sim, double* volume = nullptr) const;
  static double sample_volume(const Simulation& sim);
};

std::unique_ptr<SampleStressStage> make_sample_stress_stage();

}  // namespace kdem
