#pragma once
// The Simulation owns the state and the ordered list of stages built from a scene, and runs
// the velocity-Verlet step of ARCHITECTURE.md.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/domain.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"
#include "core/scene_variables.hpp"
#include "core/stage.hpp"

namespace kdem {

struct RunSettings {
  real dt = 1e-6;
  long steps = 0;
  real skin = 0;  // neighbour skin (absolute length); 0 = 0.1 x mean diameter
  int thermo_every = 1000;
  // NaN/Inf guard: every check_every steps the second half kick counts non-finite velocities
  // (fused into the kick, so it costs no extra pass); when one is found the forces are
  // recomputed stage by stage to name the stage that produced it. 0 = never.
  int check_every = 1;
  // Reorder grains by spatial cell every sort_every-th rebuild (memory locality; results do
  // not depend on the order). 0 = never.
  int sort_every = 1;
  // Overlap limit: overlap / smaller radius of any grain pair above this stops the run
  // (NumericalError naming the step, tags and ratio). Checked at thermo rows and every
  // overlap_check_every steps (one reduction over the neighbour list). 0 = off.
  real overlap_limit = 0.5;
  int overlap_check_every = 10;
  // Energy audit ([run] energy_audit): the factories build the audited stage instantiations
  // (energy_* and work_* thermo columns, docs/output.md); off, no audit code runs.
  bool energy_audit = false;
};

// A named set of grains with prescribed motion (held every step).
// Simulation::overlap_extremes: over the listed grain-grain pairs of all ranks.
struct OverlapExtremes {
  double max_overlap = 0;        // m
  double max_overlap_ratio = 0;  // overlap / smaller radius
};

struct GroupMotion {
  std::string name;
  int bit = 0;  // bit in Particles::group_mask
  bool set_velocity = false;
  Vec3 velocity{0, 0, 0};
  bool set_angular_velocity = false;
  Vec3 angular_velocity{0, 0, 0};
  // With set_velocity: the components held (bit d = component d); the others stay free.
  int velocity_axes = 7;
};

class Simulation;

// Sets the groups' prescribed velocities (Simulation::set_group_motion) for the time they
// apply: update(sim, t0, t1) gives the velocity held over [t0, t1] (s, run time): the coming
// drift, [t, t + dt], before it; the step's end, [t + dt/2, t + 3 dt/2] (centred on t + dt),
// after the second half kick; [t - dt/2, t + dt/2] at a fresh setup. Host only, a few
// expression evaluations per call and no grain work (the integrator's kernel applies the
// values).
class GroupDriver {
 public:
  virtual ~GroupDriver() = default;
  virtual void update(Simulation& sim, double t0, double t1) = 0;
};

class Simulation {
 public:
  Simulation(const DomainSettings& domain, const RunSettings& run, Comm comm = Comm::world());
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  Particles& particles() { return particles_; }
  const Particles& particles() const { return particles_; }
  Domain& domain() { return domain_; }
  NeighborList& neighbors() { return neighbors_; }
  const NeighborList& neighbors() const { return neighbors_; }
  const Domain& domain() const { return domain_; }
  const Comm& comm() const { return domain_.comm(); }
  const RunSettings& run_settings() const { return run_; }
  RunSettings& run_settings() { return run_; }

  void add_stage(std::unique_ptr<Stage> s);
  const std::vector<std::unique_ptr<Stage>>& stages() const { return stages_; }
  template <class T>
  T* find_stage() const {
    for (auto& s : stages_)
      if (auto* t = dynamic_cast<T*>(s.get())) return t;
    return nullptr;
  }
  // Measures: thermo-only objects (their thermo_columns / thermo_values, after every stage's).
  // They take no part in a step and are not in the checkpoint's stage list (their state, if
  // any, is saved by whoever owns it); memory_bytes counts them.
  void add_measure(std::unique_ptr<Stage> m) { measures_.push_back(std::move(m)); }
  const std::vector<std::unique_ptr<Stage>>& measures() const { return measures_; }
  // Derived columns: one thermo-only object whose columns come after every measure's and whose
  // thermo_values sees the whole row before it (user columns of thermo.csv). Null: none.
  void set_derived_columns(std::unique_ptr<Stage> d) { derived_ = std::move(d); }
  const Stage* derived_columns() const { return derived_.get(); }
  // The scene's [variables] (core/scene_variables.hpp), for the expressions built after the
  // simulation (phase `until`, the membrane's pressures).
  void set_scene_variables(SceneVariables v) { scene_variables_ = std::move(v); }
  const SceneVariables& scene_variables() const { return scene_variables_; }
  template <class T>
  T* find_measure() const {
    for (auto& s : measures_)
      if (auto* t = dynamic_cast<T*>(s.get())) return t;
    return nullptr;
  }

  // Groups: mark grains by tag, prescribe motion.
  void add_group(GroupMotion g, const std::vector<tag_t>& tags);
  const std::vector<GroupMotion>& groups() const { return groups_; }
  // The index of the group named `name` in groups(); -1 when there is no such group.
  int group_index(const std::string& name) const;
  // Replaces the prescribed motion of group k (name and bit are kept); from the next
  // application on (the next step, or the group driver's update).
  void set_group_motion(std::size_t k, const GroupMotion& m);
  // The group driver (null: none), consulted before every application of the group motion.
  void set_group_driver(std::unique_ptr<GroupDriver> d);
  GroupDriver* group_driver() const { return group_driver_.get(); }
  // The bit of the group named `name` in Particles::group_mask; 0 when there is no such group.
  std::uint32_t group_bit(const std::string& name) const {
    for (const GroupMotion& g : groups_)
      if (g.name == name) return 1u << g.bit;
    return 0;
  }

  // Prepare for stepping: builds ghosts, the neighbour list, calls on_rebuild, and computes the
  // initial forces unless the state (forces, histories) was restored from a checkpoint.
  // Called by the first step() if not called before.
  void setup(bool compute_initial_forces = true);
  // Rebuild now (migration, ghosts, list, history remap) without recomputing forces: a
  // checkpoint step calls it so that a restarted run, which rebuilds at the same step, follows
  // the same sequence of operations (bit-for-bit restart, periodic wraps included).
  void rebuild_now();
  bool is_set_up() const { return set_up_; }
  void step();
  void run(long n);
  // Force a neighbour rebuild at the next step (tests, phase changes).
  void request_rebuild() { rebuild_requested_ = true; }
  // Radius expansion ([[phase]] grow): multiplies every radius by factor (> 0), every mass by
  // factor^3 and every moment of inertia by factor^5 (constant density), owned grains and
  // ghosts alike (a ghost stays a bit-for-bit copy of its owner). The largest radius follows;
  // the growth since the last neighbour build counts against the skin: the list stays valid
  // while max displacement + max radius growth <= skin / 2 (two grains approaching each other
  // and growing towards each other), and the next step rebuilds otherwise. Throws InputError
  // when the grown grains no longer fit the box or sub-domains (Domain::check_width).
  void grow_radii(real factor);

  long current_step() const { return step_; }
  double time() const { return time_; }
  void set_step_and_time(long s, double t) {
    step_ = s;
    time_ = t;
  }
  long rebuild_count() const { return rebuilds_; }
  real dt() const { return run_.dt; }
  // Time increment for incremental pair state (shear displacement or force, bond increments)
  // in the force computation under way: dt in a step, 0 for the set-up forces at t = 0, which
  // see the state as given (LAMMPS' setup does the same).
  real increment_dt() const { return in_setup_forces_ ? real(0) : run_.dt; }

  // Distances derived at setup: largest radius, skin, bin/ghost width.
  real max_radius() const { return max_radius_; }
  real skin() const { return skin_; }
  real interaction_width() const;

  // Thermo row (all columns, in order): step, time, kinetic_energy, then each stage's, then
  // each measure's, then the derived columns'.
  std::vector<std::string> thermo_columns() const;
  ThermoValues thermo_values();
  // The thermo row being computed: its number (1, 2, ...) while thermo_values() runs, 0
  // otherwise. The state does not change within a row, so a measurement of it may be kept for
  // the row's other readers, keyed by this number.
  std::uint64_t thermo_row() const { return in_thermo_row_ ? thermo_rows_ : 0; }
  // Whether a stage or measure reads the contact network at thermo rows
  // (Stage::uses_contact_network).
  bool wants_contact_network() const;
  // The largest overlap R_i + R_j - r (m) and overlap ratio (overlap / smaller radius) over the
  // listed pairs, over all ranks; 0 when no pair overlaps. One pass; collective. Within a thermo
  // row it is measured once and kept for the row.
  OverlapExtremes overlap_extremes() const;
  // Within a thermo row: e (over all ranks, measured from this row's state by another pass) is
  // the row's overlap_extremes(). Outside a row: no effect.
  void keep_row_overlap_extremes(const OverlapExtremes& e) const;
  // Throws NumericalError when a pair's overlap ratio exceeds run_settings().overlap_limit
  // (no-op when the limit is 0); collective.
  void check_overlap() const;
  double kinetic_energy() const;     // translational + rotational, all grains (all ranks)
  std::int64_t grain_count() const;  // over all ranks

  std::size_t memory_bytes() const;

  // Host wall-clock seconds per part of the work, accumulated since construction or the last
  // reset_step_times() (cheap: two clock reads per part and stage; no fence, so on a device
  // backend a kernel's time falls to the part that waits for it). perf/strong_scaling reports
  // them as shares of the loop time; the rest (kicks, drift, walls' motion) is integration.
  struct StepTimes {
    double comm = 0;      // exchanges of Domain (migration, ghosts, ghost updates; packing
                          // included) + every collective of Comm (waits for slower ranks too)
    double neighbor = 0;  // rebuilds less their exchanges: spatial sort, list, on_rebuild (remap)
    std::vector<std::pair<std::string, double>> stages;  // each stage's apply(), collectives excluded
  };
  StepTimes step_times() const;
  void reset_step_times();

 private:
  void rebuild();
  void compute_forces(bool checked = false);
  // Throws NumericalError naming the step, the first grain tag with a non-finite value of
  // `what` and `where` the value came from; collective.
  void check_finite(const VecView& field, const char* what, const std::string& where) const;
  bool needs_rebuild() const;
  // The driver's update for [t0, t1] (when there is one), then the motion of every group.
  void apply_group_motion(double t0, double t1);
  void update_prescribed_motion();
  int half_kick(bool check = false);  // returns the non-finite count when checking
  void drift();

  Particles particles_;
  Domain domain_;
  RunSettings run_;
  NeighborList neighbors_;
  std::vector<std::unique_ptr<Stage>> stages_;
  std::vector<std::unique_ptr<Stage>> measures_;
  std::unique_ptr<Stage> derived_;
  SceneVariables scene_variables_;
  std::vector<GroupMotion> groups_;
  std::unique_ptr<GroupDriver> group_driver_;
  // Some group prescribes a velocity or spin: the kick, the motion and the drift are separate
  // passes. Groups that only name grains (for outputs, receivers, removal) keep the fused
  // kick_drift.
  bool prescribed_motion_ = false;
  long step_ = 0;
  double time_ = 0.0;
  long rebuilds_ = 0;
  bool set_up_ = false;
  bool in_setup_forces_ = false;
  // The kick_drift of this step already set f = m g, torque = 0 (compute_forces skips that pass).
  bool forces_reset_ = false;
  bool rebuild_requested_ = false;
  real max_radius_ = 0;
  real skin_ = 0;
  real max_displacement2_ = 0;   // since the last build, from the last drift
  real growth_since_build_ = 0;  // largest radius increase since the last build (grow_radii)
  // step_times(): neighbour seconds, per-stage apply seconds, Comm's collective clock at reset.
  double neighbor_seconds_ = 0;
  std::vector<double> stage_seconds_;
  double collective_base_ = 0;
  // Thermo-row scope (thermo_row()) and the row's overlap extremes.
  std::uint64_t thermo_rows_ = 0;
  bool in_thermo_row_ = false;
  mutable std::uint64_t overlap_row_ = 0;
  mutable OverlapExtremes overlap_kept_;
};

}  // namespace kdem
