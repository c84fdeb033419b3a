#pragma once
// The deforming periodic cell (docs/scenes.md "Deforming periodic cell"): an orthogonal periodic
// box whose lengths follow per-axis controls (boundary/periodic_cell_settings.hpp).
//
// Kinematics: streaming velocities. Grain velocities are lab-frame (total) velocities that hold
// the affine field u_aff,a(x) = eps_dot_a (x_a - c_a) (c: the box centre, fixed; eps_dot_a =
// Ldot_a / L_a, Ldot the box's length rate) plus each grain's peculiar velocity. The grains drift
// with their total velocity, so a grain at reduced coordinate (x - c)/L keeps it; the box drifts
// with Ldot in the same step (lo -= Ldot dt/2, hi += Ldot dt/2). Each step (post_drift) the
// stage adds to every owned grain
//   dv = u_aff'(x) - u_aff(x - dt v)   (the new field at the new position less the old field at
// the old one), so the peculiar velocity v - u_aff(x) changes only by forces: a contact-free
// gas keeps its peculiar velocities to round-off whatever the rates do (no energy from the box).
// Across a face: a periodic image one length L_a further along +a moves Ldot_a faster; apply()
// (this stage runs before the pair stage) gives every periodic image the velocity of its source
// plus s Ldot_a for its shift s L_a (s = +1 or -1; by the shift, not the position: a grain may lie
// beyond a face until the next rebuild wraps it), after each ghost update, and on_rebuild gives a
// grain wrapped across a face at a migration the velocity of its image (the position before
// the wrap is the aux column "cell:x_pre", written by the post_drift kernel). So a pair
// straddling a face sees the same relative velocity, and its contact history the same
// increments, as inside the box.
// Why not an affine remap of positions with peculiar velocities: the contact laws would then
// need the affine term eps_dot (x) (x_j - x_i) in every relative velocity (a change of every
// law kernel); with streaming velocities only the images and the wraps know about the box.
//
// Stress servo: sigma_aa (compression positive) is measured at the end of every step from the
// contact law (contact/contact_moment.hpp) and the bonds, over the box volume; the next step's
// rate is eps_dot_a = G (sigma_aa - target_a), clamped to +-max_strain_rate. gain = "auto":
// G = alpha / (C_a dt + eta_a) with C_a the cell's affine stiffness (Pa) and eta_a its affine
// viscosity (Pa s): the changes of sigma_aa under a small affine strain e = 1e-9 of axis a
// (positions of grains and images scaled about the centre; the contact law evaluated without a
// time increment, less the branch-vector term sigma_aa e) and under the affine strain rate
// e / dt (velocities of grains and images), measured every stiffness_every steps and at the
// first step. A rate eps_dot held for one step changes sigma_aa by (C_a dt + eta_a) eps_dot, so
// one step removes the fraction alpha of the error (the walls' rule with the cell's response;
// the dashpots' part keeps the loop stable where eta_a > C_a dt); the grains' non-affine
// relaxation only lowers the response. Several servo axes couple through the off-diagonal
// response C_ab <= sqrt(C_aa C_bb): the isotropic mode of three axes then sees up to 3 alpha,
// stable for alpha < 2/3 (the default 0.5). No contacts:
// eps_dot_a = +-max_strain_rate toward the target. Bond stiffness is not in C_a (a bonded
// sample under "auto" is controlled more aggressively than alpha says; give a numeric gain).
//
// Rebuilds: the post_drift kernel also reduces the grains' largest displacement since the last
// build; when it plus half the change of the box lengths since then exceeds half the skin
// (a pair across a face moves apart by at most both displacements plus the change of L), the
// stage requests a rebuild. One rank only: on more ranks the stage refuses (InputError).
// Thermo columns: cell_length_x/y/z (m), cell_strain_x/y/z = (L0 - L)/L0 (compression positive,
// L0 at the first set-up), cell_strain_rate_x/y/z = Ldot/L (1/s, extension positive),
// cell_target_stress_x/y/z (Pa; 0 on an axis that is not stress-controlled).
// Expression variables: time, step, dt, and cell_length_a, cell_strain_a (a = x, y, z).
// Checkpoints: the length rates, L0, the last measured stresses, stiffnesses, viscosities, the sample
// strains' references (the box itself is the checkpoint's domain/box, io/checkpoint.cpp).
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "boundary/periodic_cell_settings.hpp"
#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

class PeriodicCellStage final : public Stage {
 public:
  // Validates the controls against the domain (a controlled axis must be periodic) and the rank
  // count, compiles the expressions; InputError naming the key otherwise.
  PeriodicCellStage(const PeriodicCellSettings& s, Simulation& sim);

  std::string name() const override { return "periodic_cell"; }
  void on_rebuild(Simulation& sim) override;
  void apply(Simulation& sim) override;  // the ghosts' image velocities
  void post_drift(Simulation& sim) override;
  void end_step(Simulation& sim) override;
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

  real length_rate(int a) const { return ldot_[a]; }     // dL_a/dt, m/s
  real strain_rate(int a) const;                         // Ldot_a / L_a, 1/s
  real reference_length(int a) const { return l0_[a]; }  // L0_a
  real measured_stress(int a) const { return sigma_[a]; }
  real stiffness(int a) const { return stiff_[a]; }  // C_a, Pa
  real viscosity(int a) const { return visc_[a]; }   // eta_a, Pa s
  real target(int a) const { return target_[a]; }
  // Change an axis' control (phases, tests); `where` names the key in messages.
  void set_control(int a, const CellAxisSpec& spec);

  // The steps that launch kernels (public: CUDA forbids extended lambdas in private member
  // functions; not for use outside the stage).
  // C_a (Pa) and eta_a (Pa s) from the contact moment under a small affine strain and strain
  // rate of each servo axis.
  void measure_stiffness(Simulation& sim, const std::array<double, 9>& m0);
  // v += u_aff(new) at x - u_aff(old) at x - dt v and x_pre = x over the owned grains; returns
  // the largest squared displacement since the last build.
  real affine_kick(Simulation& sim, const std::array<real, 3>& old_rate, const std::array<real, 3>& new_rate);
  // After a migration: grains wrapped across a face take their image's velocity.
  void fix_wrapped(Simulation& sim);

 private:
  void attach(Simulation& sim);
  void update_variables(const Simulation& sim);
  // The strain rate of axis a for the next drift (its control, the last measured stress).
  real control_rate(const Simulation& sim, int a);
  void check_rate(const Simulation& sim, int a, real rate, bool at_setup) const;
  void measure(Simulation& sim);
  // Images: the source's velocity plus s Ldot per shift s L (Domain::shift_image_velocities).
  void image_velocities(Simulation& sim);

  Simulation& sim_;
  PeriodicCellSettings spec_;
  std::array<Expression, 3> rate_expr_, stress_expr_;
  ExpressionVariables vars_;
  std::vector<double*> var_slots_;            // time, step, dt, cell_length_x..z, cell_strain_x..z
  static constexpr int stiffness_every = 10;  // steps between measurements of C_a
  bool attached_ = false, measured_ = false;
  int xpre_col_ = -1;  // aux columns "cell:x_pre"
  std::array<real, 3> length_at_build_{0, 0, 0};
  Kokkos::View<real*, MemSpace> saved_{"kdem::boundary::cell_saved_x", 0};  // stiffness probe
  std::array<real, 3> ldot_{0, 0, 0}, l0_{0, 0, 0}, sigma_{0, 0, 0}, stiff_{0, 0, 0}, visc_{0, 0, 0}, target_{0, 0, 0};
};

std::unique_ptr<PeriodicCellStage> make_periodic_cell_stage(const PeriodicCellSettings& s, Simulation& sim);

}  // namespace kdem
