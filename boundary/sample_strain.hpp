#pragma once
// Strain of the sample extent (docs/scenes.md "Strain of the sample"): a measure
// (Simulation::add_measure) of scenes with walls, a membrane or a periodic axis.
//
// Extent L_a per axis: while a membrane holds axis a (MembraneStage::holds_axis), the grains'
// extent at its last update; else, where the axis has a lo and a hi wall, the distance between
// the first of each (scene order); else the domain box length (a periodic box).
// References: L0 = the extents at the run's first thermo row, taken again at the start of a
// [[phase]] with reset_strain = true; Lp = the extents at the start of the current phase (L0
// before the first phase). Compression positive, like stress:
//   strain_a = (L0_a - L_a) / L0_a            log_strain_a = ln(L0_a / L_a)
//   strain_volumetric = 1 - V / V0            log_strain_volumetric = ln(V0 / V)   (V = Lx Ly Lz)
// and the phase_ forms with Lp; axial_strain (axial_log_strain, phase_axial_strain,
// phase_axial_log_strain) is strain_a of the axial axis: [sample] axial_axis, else the axis of
// the first wall (scene order) that translates in the scene or in any [[phase]], else z.
// The references are saved in checkpoints by the phase runner (/extras/phases), so a restart
// continues the same strains.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

class SampleStrain final : public Stage {
 public:
  explicit SampleStrain(int axial_axis) : axial_(axial_axis) {}
  std::string name() const override { return "sample_strain"; }
  void apply(Simulation&) override {}
  std::vector<std::string> thermo_columns() const override { return column_names(); }
  void thermo_values(Simulation& sim, ThermoValues& row) override { values(sim, row); }
  // The columns' values now (the first call takes the references when none are set).
  void values(const Simulation& sim, ThermoValues& row);
  static std::vector<std::string> column_names();

  // Current extents (replicated: every rank computes the same).
  static std::array<double, 3> extents(const Simulation& sim);
  int axial_axis() const { return axial_; }
  // Start of a phase: Lp = the current extents; L0 too when reset_reference.
  void start_phase(const Simulation& sim, bool reset_reference);
  // The references (phase runner checkpoints). load_references with has = false (an older
  // checkpoint without them) takes them at the next row.
  void save_references(StateWriter& w) const;
  void load_references(StateReader& r);

 private:
  void take_references(const Simulation& sim);
  int axial_;
  bool have_ = false;
  std::array<double, 3> l0_{}, lp_{};
};

// [sample] axial_axis (>= 0), else the first translating wall's axis, else z (2).
int choose_axial_axis(int given, const std::vector<int>& translating_wall_axes);

}  // namespace kdem
