#pragma once
// The wall stage: planar walls as contact partners of infinite radius and mass (PHYSICS.md), their
// motion (fixed, translate, servo) and their thermo columns.
//
//  - WallStageBase (wall_stage.cpp): host side. Wall state, motion in the drift (p += u dt, hook
//    Stage::post_drift), the servo update at the end of each step (Stage::end_step), target
//    expressions, per-wall reductions, face areas, stresses and strains, thermo columns.
//  - WallStage<Law>: the labelled kernel "kdem::boundary::walls_<law>" over owned grains x walls,
//    one compiled instantiation per law (the same laws as the pair stage, chosen once in
//    make_wall_stage, boundary/wall_factory.hpp).
//
// Contact geometry of grain i and wall w (ContactGeometry with j = the wall):
//   n = the wall's inward normal (from the wall to the grain), r = distance of the centre from the
//   plane on the inner side, delta = R_i - r, R* = R_i, m* = m_i,
//   v_rel = v_i - u_wall - R_i w_i x n   (full radius to the contact point, as the pair kernel).
// The law's force acts on the grain; torque tau_i = -R_i n x F_t.
// History: Law::history_size values per grain per wall in Particles::aux columns named
// "wall:<name>" (so it travels with the grain through rebuilds, ghosts, migration, checkpoints),
// zeroed when the grain is out of contact.
//
// Per wall the kernel reduces (deterministically: a parallel_reduce over a static range):
//   force on the grains (3 components), the sum K of the normal contact stiffnesses, contacts.
// Energy audit (WallStage<Law, true>, [run] energy_audit = true): three more sums after the
// per-wall ones (stored elastic energy, dashpot and friction dissipation of this step, from
// contact/energy_audit.hpp), and the work the moving walls do on the grains,
// sum over steps of dt (F_k,old + F_k,new)/2 . u_k; columns energy_elastic_wall,
// energy_dissipated_wall_dashpot, energy_dissipated_wall_friction, work_walls.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "boundary/wall.hpp"
#include "contact/contact_geometry.hpp"
#include "contact/energy_audit.hpp"
#include "core/simulation.hpp"
#include "core/stage.hpp"
#include "core/state_io.hpp"

namespace kdem {

// Values reduced per wall per step (the layout of the kernel's reduction array).
// wall_moment: sum over the wall's contacts of r F_n (centre-to-contact distance x normal force),
// the wall's share of the sample's average stress (boundary/sample_stress.hpp).
enum WallSum : int { wall_fx = 0, wall_fy, wall_fz, wall_k, wall_contacts, wall_moment, wall_sum_count };

// Sum the per-wall partial sums over all ranks: the ONE collective of the wall stage
// (Comm::sum_in_place = MPI_Allreduce(MPI_IN_PLACE, ..., MPI_SUM) under MPI, nothing on one rank).
// Every rank then holds the same wall forces and stiffnesses, so every rank's servo computes the
// same wall velocity and all copies of a wall move identically.
void reduce_wall_sums_over_ranks(const Simulation& sim, std::vector<double>& sums);

class WallStageBase : public Stage {
 public:
  // Validates the walls (unique names of letters/digits/_, at most max_walls, motions) and
  // compiles their expressions; InputError naming the wall and key otherwise.
  explicit WallStageBase(std::vector<WallSpec> walls, bool energy_audit = false);
  ~WallStageBase() override;

  int wall_count() const { return static_cast<int>(walls_.size()); }
  int find(const std::string& name) const;  // -1 when absent
  const WallSpec& spec(int k) const { return walls_[k].spec; }

  real position(int k) const { return walls_[k].position; }
  Vec3 velocity(int k) const { return walls_[k].velocity; }
  // The force the wall exerts on the grains, and its normal component (compression positive).
  Vec3 force(int k) const { return walls_[k].force; }
  real normal_force(int k) const;
  real stiffness(int k) const { return walls_[k].stiffness; }  // sum of normal contact stiffnesses
  // Sum over the wall's contacts of r F_n (distance of the grain centre from the wall x the
  // normal force): its contribution to the sample's average-stress moment along its axis.
  real contact_moment(int k) const { return walls_[k].moment; }
  int contacts(int k) const { return walls_[k].contacts; }
  real target(int k) const { return walls_[k].target; }        // servo target force (0 otherwise)
  // Current contact area: the product of the sample's current lengths along the two other axes:
  // on an axis a membrane holds, the grains' current extent (set_membrane_extent); else the
  // distance between the walls there (they may move), else the box.
  real face_area(int k) const;
  // The membrane stage's grains' extent along `axis` at its last update (length <= 0: the
  // membrane does not hold that axis). Saved in checkpoints.
  void set_membrane_extent(int axis, real length) { membrane_extent_[axis] = length; }
  real stress(int k) const { return normal_force(k) / face_area(k); }
  bool any_axis_walls() const { return !walls_.empty(); }
  // Mean over the axes that have walls of that axis' mean wall stress: (s_x + s_y + s_z)/3 for six.
  real mean_stress() const;
  // Volume enclosed (extent per axis: hi wall - lo wall where both exist, else the box length).
  real volume() const;
  // (V0 - V) / V0, compression positive; V0 = the volume at the first setup.
  real volumetric_strain() const;

  // Change a wall's motion (phases); `where` names the key in error messages. The new motion acts
  // from the next drift on (a servo computes its velocity from the current forces first).
  void set_motion(int k, const WallMotion& m, const std::string& where);
  // Move wall k to a new position now (phases: e.g. lower the lid onto a flattened sample).
  void set_position(int k, real position);
  // The reference volume of volumetric_strain becomes the current volume.
  void reset_strain_reference() { volume0_ = volume(); }
  // Start of a phase: phase_time / phase_step count from here; feed-forward restarts.
  void start_phase(const Simulation& sim);

  // Stage interface.
  void on_rebuild(Simulation& sim) override;
  void apply(Simulation& sim) override;
  void post_drift(Simulation& sim) override;
  void end_step(Simulation& sim) override;
  std::vector<std::string> thermo_columns() const override;
  void thermo_values(Simulation& sim, ThermoValues& row) override;
  // Checkpoints: positions, velocities, last reduced forces/stiffnesses, servo targets and the
  // feed-forward memory, warning flags, V0 and the phase clock (replicated state). The walls'
  // motions are the scene's, changed by phases: PhaseRunner::load_state re-applies them, and
  // must run BEFORE this load_state (which then restores the exact velocities).
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

  // The variables servo expressions see (docs/walls.md), refreshed at the end of every step: time, step, dt, phase_time,
  // phase_step, mean_wall_stress, volumetric_strain and per wall W: W_position (W_pos),
  // W_velocity (W_vel), W_force, W_force_x/_y/_z, W_stress, W_area, W_stiffness, W_contacts.
  const ExpressionVariables& variables() const { return vars_; }
  // Warnings printed so far (tests).
  const std::vector<std::string>& warnings() const { return warnings_; }

 protected:
  // Run the law's kernel: add forces/torques to the grains, fill sums (wall_sum_count per wall).
  virtual void compute_contacts(Simulation& sim, const WallGeom* geoms, std::vector<double>& sums) = 0;
  // Aux column of wall k's history (valid after the first on_rebuild).
  int history_column(int k) const { return walls_[k].hist_col; }
  virtual int history_size() const = 0;

 private:
  struct State {
    WallSpec spec;
    real position = 0;
    Vec3 velocity{0, 0, 0};
    Vec3 force{0, 0, 0};
    real stiffness = 0;
    real moment = 0;  // sum of r F_n over its contacts (last step)
    int contacts = 0;
    real target = 0;
    real target_prev = 0;
    bool has_target_prev = false;
    bool warned_overshoot = false, warned_unstable = false;
    Expression force_expr, stress_expr, area_expr;
    int hist_col = 0;
  };
  void attach(Simulation& sim);
  void compile_motion(State& w, const std::string& where);
  void update_variables(const Simulation& sim);
  void update_servo(const Simulation& sim);
  // Servo wall k's target force now (N) from its expressions; update_variables first.
  real servo_target(int k);
  real extent(int axis) const;
  void warn(const std::string& msg);

  std::vector<State> walls_;
  // Energy audit (totals over ranks, replicated): stored now, dissipated and work so far.
  bool audit_ = false;
  double audit_elastic_ = 0, audit_dashpot_ = 0, audit_dashpot_now_ = 0, audit_friction_ = 0, work_walls_ = 0;
  ExpressionVariables vars_;
  std::array<real, 3> box_lo_{0, 0, 0}, box_hi_{0, 0, 0};
  std::array<real, 3> membrane_extent_{0, 0, 0};
  real volume0_ = 0;
  bool attached_ = false;
  bool motion_ready_ = false;
  double phase_time0_ = 0;
  long phase_step0_ = 0;
  std::vector<std::string> warnings_;
  // Storage of the expression variables (stable addresses in vars_): globals, then per wall.
  std::vector<double*> global_vars_;
  std::vector<std::vector<double*>> wall_vars_;
};

// -----------------------------------------------------------------------------------------------

template <class Law, bool Audit = false>
struct WallKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  // Array reduction: wall_sum_count values per wall (Kokkos zero-initialises and sums them).
  using value_type = double[];
  unsigned value_count;

  VecView x, v, w, f, torque;
  RealView radius, mass;
  IntView material;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux;
  Kokkos::View<Params**, MemSpace> params;  // (wall, grain material)
  WallGeom walls[max_walls];
  int n_walls;
  real dt;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type sums) const {
    const Vec3 xi = load(x, i), vi = load(v, i), wi = load(w, i);
    const real ri = radius(i), mi = mass(i);
    const int mat = material(i);
    Vec3 fi, ti;
    for (int k = 0; k < n_walls; ++k) {
      const WallGeom& wg = walls[k];
      const real r = wg.sign * (xi[wg.axis] - wg.position);
      const real delta = ri - r;
      if (!(delta > real(0))) {
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e)
            if (aux(i, wg.hist_col + e) != real(0)) aux(i, wg.hist_col + e) = real(0);
        continue;
      }
      ContactGeometry g;
      g.n = Vec3{wg.axis == 0 ? wg.sign : real(0), wg.axis == 1 ? wg.sign : real(0),
                 wg.axis == 2 ? wg.sign : real(0)};
      g.r = r;
      g.delta = delta;
      g.R_star = ri;
      g.m_star = mi;
      g.v_rel = (vi - wg.velocity) - cross(ri * wi, g.n);
      g.v_n = dot(g.v_rel, g.n);
      g.v_t = g.v_rel - g.v_n * g.n;
      History<H> h;
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h[e] = aux(i, wg.hist_col + e);
      const ContactForce cf = Law::compute(params(k, mat), g, dt, h.v);
      if constexpr (Audit) {
        History<H> h0;
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) h0[e] = aux(i, wg.hist_col + e);
        const ContactEnergy ce = contact_energy<Law>(params(k, mat), g, dt, h0.v, h.v, cf);
        double* a = sums + n_walls * wall_sum_count;
        a[0] += ce.elastic;
        a[1] += ce.dashpot;
        a[2] += ce.friction;
      }
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) aux(i, wg.hist_col + e) = h[e];
      fi += cf.force;
      ti += -ri * cross(g.n, cf.tangential);
      double* s = sums + k * wall_sum_count;
      s[wall_fx] += cf.force.x;
      s[wall_fy] += cf.force.y;
      s[wall_fz] += cf.force.z;
      s[wall_k] += cf.normal_stiffness;
      s[wall_contacts] += 1.0;
      s[wall_moment] += r * dot(cf.force, g.n);
    }
    add_to(f, i, fi);
    add_to(torque, i, ti);
  }
};

template <class Law, bool Audit = false>
class WallStage final : public WallStageBase {
 public:
  using Params = typename Law::PairParams;
  using ParamTable = Kokkos::View<Params**, MemSpace>;

  // params(k, m): the law's parameters for wall k against grain material m.
  WallStage(std::vector<WallSpec> walls, ParamTable params)
      : WallStageBase(std::move(walls), Audit), params_(params) {}

  std::string name() const override { return std::string("walls:") + Law::name; }
  std::size_t memory_bytes() const override { return params_.span() * sizeof(Params); }

 protected:
  int history_size() const override { return Law::history_size; }

  void compute_contacts(Simulation& sim, const WallGeom* geoms, std::vector<double>& sums) override {
    auto& p = sim.particles();
    WallKernel<Law, Audit> kernel;
    kernel.value_count = static_cast<unsigned>(wall_count() * wall_sum_count + (Audit ? 3 : 0));
    kernel.x = p.x;
    kernel.v = p.v;
    kernel.w = p.w;
    kernel.f = p.f;
    kernel.torque = p.torque;
    kernel.radius = p.radius;
    kernel.mass = p.mass;
    kernel.material = p.material;
    kernel.aux = p.aux;
    kernel.params = params_;
    for (int k = 0; k < wall_count(); ++k) kernel.walls[k] = geoms[k];
    kernel.n_walls = wall_count();
    kernel.dt = sim.increment_dt();
    Kokkos::View<double*, HostSpace> result("kdem::boundary::wall_sums", kernel.value_count);
    const std::string label = std::string("kdem::boundary::walls_") + Law::name;
    Kokkos::parallel_reduce(label, Kokkos::RangePolicy<ExecSpace>(0, p.n_local), kernel, result);
    Kokkos::fence();
    sums.assign(result.data(), result.data() + kernel.value_count);
  }

 private:
  ParamTable params_;
};

}  // namespace kdem
