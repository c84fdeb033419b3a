#pragma once
// The wall stage: planar walls as contact partners of infinite radius and mass (PHYSICS.md), their
// motion (fixed, translate, servo) and their thermo columns.
//
//  - WallStageBase (wall_stage.cpp): host side. Wall state, motion in the drift (p += u dt, hook
//    Stage::post_drift), the servo update at the end of each step (Stage::end_step), target
//    expressions, per-wall reductions, face areas, stresses and strains, thermo columns.
//  - WallStage<Law>: the labelled kernel "kdem::boundary::walls_<law>" over the grains near the
//    walls, one compiled instantiation per law (the same laws as the pair stage, chosen once in
//    make_wall_stage, boundary/wall_factory.hpp).
//
// Candidates: the kernel visits only the grains listed in a WallCandidates (r - R < 1.5 skin from
// a wall, with those walls), rebuilt after every neighbour rebuild, when the owned grain count
// changes, and when a wall has moved more than skin/4 since (WallStageBase::refresh_candidates);
// no other grain can touch a wall before then. Their other wall histories are zeroed when the list
// is built, as the kernel zeroes those of pairs out of contact. The list is not saved: it holds
// more than the contacts, and which extra grains it holds changes no result.
//
// Contact geometry of grain i and wall w (ContactGeometry with j = the wall):
//   n = the wall's inward normal (from the wall to the grain), r = distance of the centre from the
//   plane on the inner side, delta = R_i - r, R* = R_i, m* = m_i,
//   v_rel = v_i - u_wall - R_i w_i x n   (full radius to the contact point, as the pair kernel).
// The law's force acts on the grain; torque tau_i = -R_i n x F_t (plus the rolling and twisting
// torque of a law with a rolling part, the wall as a partner of infinite inertia).
// History: Law::history_size values per grain per wall in Particles::aux columns named
// "wall:<name>" (so it travels with the grain through rebuilds, ghosts, migration, checkpoints),
// zeroed when the grain is out of contact.
//
// Per wall the stage sums force on the grains (3 components), the sum K of the normal contact
// stiffnesses, contacts and the moment: the kernel writes each candidate slot's contribution,
// WallSlotSum adds them in slot order within fixed blocks and the host adds the blocks in order
// (the same bits on any thread count and backend).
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
#include "contact/material_table.hpp"
#include "contact/material_tables.hpp"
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

// The grains that may touch a wall before the list is next rebuilt (WallStageBase::apply keeps it
// current): grain(c), c < n_grains, ascending grain index; the walls grain(c) may touch are
// slot_wall(s) for first_slot(c) <= s < first_slot(c + 1), ascending wall index.
struct WallCandidates {
  IntView grain{"kdem::boundary::wall_candidates", 0};
  IntView first_slot{"kdem::boundary::wall_candidate_slots", 0};
  IntView slot_wall{"kdem::boundary::wall_candidate_walls", 0};
  IntView mask{"kdem::boundary::wall_candidate_mask", 0};  // per owned grain: bit k = wall k (scratch)
  int n_grains = 0, n_slots = 0;
  long generation = 0;  // counts the builds
};

class WallStageBase : public Stage {
 public:
  // Validates the walls (unique names of letters/digits/_, at most max_walls, motions) and
  // compiles their expressions; InputError naming the wall and key otherwise. The scene's
  // [variables] are constants of every target expression (a name that is a built-in variable of
  // the walls is an InputError).
  explicit WallStageBase(std::vector<WallSpec> walls, bool energy_audit = false, const SceneVariables& scene_vars = {});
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
  real target(int k) const { return walls_[k].target; }  // servo target force (0 otherwise)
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
  // A grain overlapping a wall by more than `limit` x its radius (a centre on or beyond the
  // wall included): InputError at set-up, NumericalError during a run, naming the grain's tag
  // and the wall (boundary/wall_overlap.cpp). Run with run.overlap_limit at the set-up's
  // neighbour build and, as the grain pairs' check, every run.overlap_check_every steps.
  void check_overlap(const Simulation& sim, double limit, bool at_setup) const;
  // Checkpoints: positions, velocities, last reduced forces/stiffnesses, servo targets and the
  // feed-forward memory, warning flags, V0 and the phase clock (replicated state). The walls'
  // motions are the scene's, changed by phases: PhaseRunner::load_state re-applies them, and
  // must run BEFORE this load_state (which then restores the exact velocities).
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

  // The variables servo expressions see (docs/walls.md), refreshed at the end of every step: time, step, dt, phase_time,
  // phase_step, mean_wall_stress, volumetric_strain, the sample's strain and volume figures
  // (boundary/sample_variables.hpp) and per wall W: W_position (W_pos), W_velocity (W_vel),
  // W_force, W_force_x/_y/_z, W_stress, W_area, W_stiffness, W_contacts.
  const ExpressionVariables& variables() const { return vars_; }
  // The sample measures' variables (boundary/sample_variables.hpp) are defined from the start;
  // `fill` sets them at each update while some target expression reads one of them.
  void read_sample_variables(void (*fill)(const Simulation&, ExpressionVariables&)) { sample_fill_ = fill; }
  // Warnings printed so far (tests).
  const std::vector<std::string>& warnings() const { return warnings_; }

 protected:
  // Run the law's kernel: add forces/torques to the grains, fill sums (wall_sum_count per wall).
  virtual void compute_contacts(Simulation& sim, const WallGeom* geoms, std::vector<double>& sums) = 0;
  // Aux column of wall k's history (valid after the first on_rebuild).
  int history_column(int k) const { return walls_[k].hist_col; }
  virtual int history_size() const = 0;
  // The grains near the walls, current when compute_contacts runs (apply refreshes it).
  const WallCandidates& candidates() const { return cand_; }
  std::size_t candidate_bytes() const;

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
  // Rebuild cand_ when it may miss a contact: after a neighbour rebuild (on_rebuild), when the
  // owned grain count changed, before setup has finished, or when a wall moved more than
  // skin/4 since the list was built.
  void refresh_candidates(Simulation& sim, const WallGeom* geoms);
  void compile_motion(State& w, const std::string& where);
  void update_variables(const Simulation& sim);
  void update_servo(const Simulation& sim);
  // Servo wall k's target force now (N) from its expressions; update_variables first.
  real servo_target(int k);
  real extent(int axis) const;
  void warn(const std::string& msg);

  std::vector<State> walls_;
  WallCandidates cand_;
  bool cand_valid_ = false;
  int cand_n_local_ = -1;
  std::vector<real> cand_position_;  // the walls' positions when cand_ was built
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
  void (*sample_fill_)(const Simulation&, ExpressionVariables&) = nullptr;
  bool reads_sample_ = false;  // some compiled expression reads a sample variable
  void refresh_reads_sample();
};

// -----------------------------------------------------------------------------------------------

template <class Law, bool Audit = false>
struct WallKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  // Values per slot (one candidate grain x one wall): the wall_sum_count sums, then the audit's 3.
  static constexpr int S = wall_sum_count + (Audit ? 3 : 0);

  VecView x, v, w, f, torque;
  RealView radius, mass;
  IntView material;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux;
  Kokkos::View<Params**, MemSpace> params;  // (wall, grain material)
  IntView grain, first_slot, slot_wall;
  // (slot, S): this step's contribution of the slot's contact; [wall_contacts] = 0 when none.
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> slot_sums;
  WallGeom walls[max_walls];
  real dt;

  // One candidate grain: its walls in ascending order, as the full loop over walls took them,
  // so f and torque receive the same sums in the same order. Only x and the radius are read
  // before a contact is found. A slot whose pair was out of contact in the previous step
  // (slot_sums(slot, wall_contacts) == 0, written by that step; a new list starts at 1) has a
  // zero history, which the kernel zeroed then: its aux values need no reading.
  KOKKOS_INLINE_FUNCTION void operator()(const int c) const {
    const int i = grain(c);
    const real ri = radius(i);
    bool touched = false;
    Vec3 vi, wi, fi, ti;
    real mi = 0;
    int mat = 0;
    for (int slot = first_slot(c); slot < first_slot(c + 1); ++slot) {
      const int k = slot_wall(slot);
      const WallGeom& wg = walls[k];
      const real r = wg.sign * (x(i, wg.axis) - wg.position);
      const real delta = ri - r;
      if (!(delta > real(0))) {
        if constexpr (H > 0)
          if (slot_sums(slot, wall_contacts) != 0.0)
            for (int e = 0; e < H; ++e)
              if (aux(i, wg.hist_col + e) != real(0)) aux(i, wg.hist_col + e) = real(0);
        slot_sums(slot, wall_contacts) = 0.0;
        continue;
      }
      if (!touched) {
        touched = true;
        vi = load(v, i);
        wi = load(w, i);
        mi = mass(i);
        mat = material(i);
      }
      ContactGeometry g;
      g.n = Vec3{wg.axis == 0 ? wg.sign : real(0), wg.axis == 1 ? wg.sign : real(0), wg.axis == 2 ? wg.sign : real(0)};
      g.r = r;
      g.delta = delta;
      g.R_star = ri;
      g.m_star = mi;
      g.v_rel = (vi - wg.velocity) - cross(ri * wi, g.n);
      g.v_n = dot(g.v_rel, g.n);
      g.v_t = g.v_rel - g.v_n * g.n;
      g.spin_n = real(0.5) * dot(wi, g.n);  // the wall does not spin
      if constexpr (Law::has_rolling) add_rotation_geometry(g, wi, Vec3{0, 0, 0}, ri, real(0), mi, real(0));
      History<H> h;
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h[e] = aux(i, wg.hist_col + e);
      const ContactForce cf = Law::compute(params(k, mat), g, dt, h.v);
      if constexpr (Audit) {
        History<H> h0;
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) h0[e] = aux(i, wg.hist_col + e);
        const ContactEnergy ce = contact_energy<Law>(params(k, mat), g, dt, h0.v, h.v, cf);
        slot_sums(slot, wall_sum_count + 0) = ce.elastic;
        slot_sums(slot, wall_sum_count + 1) = ce.dashpot;
        slot_sums(slot, wall_sum_count + 2) = ce.friction;
      }
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) aux(i, wg.hist_col + e) = h[e];
      fi += cf.force;
      ti += -ri * cross(g.n, cf.tangential);
      if constexpr (Law::has_rolling) ti += cf.moment;
      slot_sums(slot, wall_fx) = cf.force.x;
      slot_sums(slot, wall_fy) = cf.force.y;
      slot_sums(slot, wall_fz) = cf.force.z;
      slot_sums(slot, wall_k) = cf.normal_stiffness;
      slot_sums(slot, wall_contacts) = 1.0;
      slot_sums(slot, wall_moment) = r * dot(cf.force, g.n);
    }
    // A grain touching no wall keeps f and torque unread: adding zeros would change nothing but
    // the sign of a zero (-0.0 + 0.0 = +0.0), and a force component can be -0.0 only when a
    // gravity component is given as -0.0 (the torque is reset to +0.0).
    if (touched) {
      add_to(f, i, fi);
      add_to(torque, i, ti);
    }
  }
};

// The per-wall sums of one step from the slots, in one fixed order that no thread count or
// backend changes: blocks of wall_sum_block consecutive slots (grains in ascending index, each
// grain's walls ascending) are summed in slot order, one work item per block, and the host adds
// the block sums in block order. Parallel on every backend (a one-thread sum over all slots would
// serialise a GPU), and the same bits on any number of threads.
constexpr int wall_sum_block = 512;

template <bool Audit>
struct WallSlotSum {
  IntView slot_wall;
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> slot_sums;
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> block_sums;  // (block, n_out)
  int n_slots, n_walls;

  KOKKOS_INLINE_FUNCTION void operator()(const int b) const {
    const int n_out = n_walls * wall_sum_count + (Audit ? 3 : 0);
    for (int q = 0; q < n_out; ++q) block_sums(b, q) = 0.0;
    const int end = (b + 1) * wall_sum_block < n_slots ? (b + 1) * wall_sum_block : n_slots;
    for (int slot = b * wall_sum_block; slot < end; ++slot) {
      if (!(slot_sums(slot, wall_contacts) != 0.0)) continue;
      const int k = slot_wall(slot);
      for (int q = 0; q < wall_sum_count; ++q) block_sums(b, k * wall_sum_count + q) += slot_sums(slot, q);
      if constexpr (Audit)
        for (int e = 0; e < 3; ++e) block_sums(b, n_walls * wall_sum_count + e) += slot_sums(slot, wall_sum_count + e);
    }
  }
};

template <class Law, bool Audit = false>
class WallStage final : public WallStageBase, public MaterialTables {
 public:
  using Params = typename Law::PairParams;
  using ParamTable = Kokkos::View<Params**, MemSpace>;

  // params(k, m): the law's parameters for wall k against grain material m.
  WallStage(std::vector<WallSpec> walls, ParamTable params, const SceneVariables& scene_vars = {})
      : WallStageBase(std::move(walls), Audit, scene_vars), params_(params) {}

  std::string name() const override { return std::string("walls:") + Law::name; }
  // A [[phase]]'s contact changes: the walls' table mixed again into the same device table.
  void refill_tables(const PairTableSettings& s) override {
    std::vector<int> wall_materials;
    std::vector<std::string> wall_where;
    for (int k = 0; k < wall_count(); ++k) {
      wall_materials.push_back(spec(k).material);
      wall_where.push_back(spec(k).where);
    }
    fill_wall_params<Law>(params_, s.contact, s.materials, wall_materials, wall_where);
  }
  std::size_t memory_bytes() const override {
    return params_.span() * sizeof(Params) + (slot_sums_.span() + block_sums_.span()) * sizeof(double) +
           candidate_bytes();
  }

 protected:
  int history_size() const override { return Law::history_size; }

  void compute_contacts(Simulation& sim, const WallGeom* geoms, std::vector<double>& sums) override {
    auto& p = sim.particles();
    const WallCandidates& cand = candidates();
    using Kernel = WallKernel<Law, Audit>;
    const int n_out = wall_count() * wall_sum_count + (Audit ? 3 : 0);
    if (static_cast<int>(slot_sums_.extent(0)) < cand.n_slots ||
        slot_sums_.extent(1) != Kernel::S)  // (never empty: subviews below)
      slot_sums_ = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>(
          Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_slot_sums"),
          cand.n_slots + cand.n_slots / 4 + 16, Kernel::S);
    if (cand.generation != slots_generation_) {
      // A new list: no slot's history is known to be zero yet.
      Kokkos::deep_copy(Kokkos::subview(slot_sums_, std::make_pair(0, cand.n_slots), int(wall_contacts)), 1.0);
      slots_generation_ = cand.generation;
    }
    Kernel kernel;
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
    kernel.grain = cand.grain;
    kernel.first_slot = cand.first_slot;
    kernel.slot_wall = cand.slot_wall;
    kernel.slot_sums = slot_sums_;
    for (int k = 0; k < wall_count(); ++k) kernel.walls[k] = geoms[k];
    kernel.dt = sim.increment_dt();
    const std::string law = Law::name;
    Kokkos::parallel_for("kdem::boundary::walls_" + law, Kokkos::RangePolicy<ExecSpace>(0, cand.n_grains), kernel);
    const int n_blocks = (cand.n_slots + wall_sum_block - 1) / wall_sum_block;
    if (static_cast<int>(block_sums_.extent(0)) < n_blocks || static_cast<int>(block_sums_.extent(1)) != n_out) {
      block_sums_ = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>(
          Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::boundary::wall_block_sums"),
          n_blocks + n_blocks / 4 + 4, n_out);
      block_sums_host_ = Kokkos::create_mirror_view(block_sums_);
    }
    WallSlotSum<Audit> sum;
    sum.slot_wall = cand.slot_wall;
    sum.slot_sums = slot_sums_;
    sum.block_sums = block_sums_;
    sum.n_slots = cand.n_slots;
    sum.n_walls = wall_count();
    Kokkos::parallel_for("kdem::boundary::wall_sums_" + law, Kokkos::RangePolicy<ExecSpace>(0, n_blocks), sum);
    if (n_blocks > 0)
      Kokkos::deep_copy(Kokkos::subview(block_sums_host_, std::make_pair(0, n_blocks), Kokkos::ALL),
                        Kokkos::subview(block_sums_, std::make_pair(0, n_blocks), Kokkos::ALL));
    Kokkos::fence();  // on host backends the mirror is the same memory: no copy, so wait here
    sums.assign(n_out, 0.0);
    for (int b = 0; b < n_blocks; ++b)
      for (int q = 0; q < n_out; ++q) sums[q] += block_sums_host_(b, q);
  }

 private:
  ParamTable params_;
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> slot_sums_;
  long slots_generation_ = -1;  // the WallCandidates::generation slot_sums_ belongs to
  Kokkos::View<double**, Kokkos::LayoutRight, MemSpace> block_sums_;
  HostCopy<Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>> block_sums_host_;
};

}  // namespace kdem
