#pragma once
// Packing and contact-network measures of the sample (docs/scenes.md "Packing and contact
// network"): a measure (Simulation::add_measure) of scenes with walls, a membrane or a periodic
// axis, computed at thermo rows (and `until` checks) only. Columns:
//   grain_volume         V_s = sum over grains of (4/3) pi R^3 (m^3; overlaps are not
//                        subtracted: a lens shared by two grains counts twice)
//   porosity             n = 1 - V_s / V,   void_ratio  e = V / V_s - 1
//                        (V: the sample volume of boundary/sample_stress.hpp: membrane, walls'
//                        box, else the domain box)
//   mechanical_coordination_number  Thornton (2000), one pass: Z_m = (2 C - N_1) / (N - N_0 - N_1),
//                        C grain-grain contacts, N grains, N_0 / N_1 the grains with 0 / 1
//                        grain-grain contact (0 where N - N_0 - N_1 = 0)
//   rattlers             N_0 + N_1
//   sliding_fraction     contacts at the Coulomb limit / C (contact/contact_fabric.hpp; 0 without contacts)
//   fabric_xx .. fabric_yz  phi = (1/C) sum over contacts n (x) n (trace 1; 0 without contacts)
//   fabric_deviator      sqrt(3/2 phi':phi'), phi' = phi - (tr phi / 3) I (0 when isotropic;
//                        phi_1 - phi_3 when axisymmetric)
//   unbalanced_force_ratio  mean over free grains of |f_i| (the step's total force: contacts,
//                        bonds, walls, membrane, gravity, damping; free: in no [[group]] with a
//                        prescribed velocity) / mean over grain-grain contacts of |F| (0 where
//                        there is no contact force)
// Walls and the membrane are not counted as contacts. Every figure is a total over ranks.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

struct PackingFigures {
  double grain_volume = 0, sample_volume = 0, porosity = 0, void_ratio = 0;
};

class PackingMeasures final : public Stage {
 public:
  std::string name() const override { return "packing"; }
  void apply(Simulation&) override {}
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  bool uses_contact_network() const override { return true; }
  std::size_t memory_bytes() const override { return counts_.span() * sizeof(int); }

  // Grain and sample volumes, porosity and void ratio only (one reduction over the grains;
  // collective): what wall target expressions may read.
  static PackingFigures volume_figures(const Simulation& sim);

 private:
  // Zero contact counts for a scene without a contact law (with one, the law's pair stage owns
  // the counts: ContactNetwork::grain_contacts).
  Kokkos::View<int*, MemSpace> counts_{"kdem::boundary::grain_contact_counts", 0};
};

}  // namespace kdem
