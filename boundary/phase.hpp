#pragma once
// Multi-phase runs ([[phase]] in a scene): each phase may change wall and group motions, gravity, damping,
// dt, the membrane and the periodic cell's controls, delete the grains in a box, install bonds,
// grow the radii (radius expansion, `grow`), and ends after `steps` steps or, earlier, when its
// `until` expression holds; it may also change the materials' friction and rolling resistance
// and the pairs' friction (PhaseSpec::tables). The driver calls before_step() / after_step()
// around Simulation::step().
//
// With phases the thermo rows get a column `phase` (a measure, Simulation::add_measure): the
// index k of phase[k] whose steps led to the row's state, 0-based; the row written at the step
// a phase ends carries that phase's index (the next phase begins before the next step), and the
// row at the run's first step that of the first phase.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "boundary/expression.hpp"
#include "boundary/group_drive.hpp"
#include "boundary/membrane_settings.hpp"
#include "boundary/periodic_cell_settings.hpp"
#include "boundary/wall.hpp"
#include "contact/contact_settings.hpp"
#include "contact/material_tables.hpp"
#include "core/state_io.hpp"
#include "core/vec3.hpp"

namespace kdem {

class Simulation;
class WallStageBase;

struct WallChange {
  std::string wall;        // a wall name
  bool set_motion = true;  // false: only the position changes
  WallMotion motion;
  std::optional<real> position;  // move the wall here at the start of the phase
  std::string where;             // "file:line:col: phase[k].wall[j]" for messages
};

// A phase's group change ([[phase.group]]: name and the motion keys of [[group]]): the group's
// motion from this phase on (boundary/group_drive.hpp); a driven displacement moves the group
// from where it is at the phase start.
struct GroupChange : GroupMotionSpec {
  std::string group;  // a [[group]] name
  std::string where;  // "file:line:col: phase[k].group[j]" for messages
};

// A phase's membrane change ([[phase]] membrane = { pressure = [...], enabled = ... }).
struct MembraneChange {
  std::optional<std::array<MembranePressure, 3>> pressure;  // all three axes, as [membrane]
  std::optional<bool> enabled;
  std::string where;  // "file:line:col: phase[k].membrane"
};

struct PhaseSpec {
  std::string name;
  long steps = 0;        // the phase ends after this many steps (> 0)
  std::string until;     // optional: ends earlier when this expression is true (non-zero)
  long check_every = 0;  // steps between evaluations of `until` (0: the run's thermo_every)
  std::vector<WallChange> walls;
  std::vector<GroupChange> groups;
  std::optional<MembraneChange> membrane;           // needs [membrane] in the scene
  std::optional<PeriodicCellChange> periodic_cell;  // needs [periodic_cell] in the scene
  std::optional<Vec3> gravity;
  std::optional<real> dt;
  std::optional<DampingSettings> damping;
  bool remove_grains = false;  // remove the grains whose centre lies in [remove_lo, remove_hi]
  std::array<real, 3> remove_lo{0, 0, 0}, remove_hi{0, 0, 0};
  bool reset_strain = false;  // volumetric_strain counts from the volume at the phase start
  // install_bonds = true: install parallel bonds at the phase start, between the grains then
  // present, with [bond] install_gap and install_group (the seed's pair_modify use); needs [bond].
  bool install_bonds = false;
  real bond_gap = 0;
  std::string bond_group;  // "" = every grain
  // [[phase.material]] / [[phase.friction]] given: the materials and contact settings in force
  // from this phase on (the scene's, changed by this and every earlier phase), which refill the
  // per-pair tables of the grain pairs and the walls at the phase start (MaterialTables).
  std::optional<PairTableSettings> tables;
  // grow = { rate = ... }: radius expansion, relative growth per second (1/s; 0 = none). Before
  // each step of the phase every radius is multiplied by 1 + rate x dt (Simulation::grow_radii).
  real grow_rate = 0;
  std::string grow_where;  // "file:line:col: phase[k].grow.rate" for messages
  std::string where;       // "file:line:col: phase[k]" for messages
};

// What happened in one phase (logs, summary, tests).
struct PhaseRecord {
  std::string name;
  long start_step = 0, end_step = 0;
  double start_time = 0, end_time = 0;
  int grains_removed = 0;
  std::int64_t bonds_installed = 0;  // by install_bonds at the phase start (all ranks)
  std::string reason;                // "steps" or "until"
};

class PhaseRunner : public Checkpointable {
 public:
  // grow: rate x dt may not exceed this (each step grows a radius by at most 0.1 % of itself),
  // and at the phase start a step's growth of the largest radius may not exceed this share of
  // the neighbour skin (else every few steps would rebuild for the growth alone).
  static constexpr double max_growth_per_step = 1e-3;
  static constexpr double max_growth_of_skin = 0.1;
  // walls may be null when the scene has no walls (a phase that names a wall is then an error).
  // Validates every phase now (wall names, until expressions against the thermo columns).
  PhaseRunner(Simulation& sim, WallStageBase* walls, std::vector<PhaseSpec> phases);
  ~PhaseRunner();

  bool empty() const { return phases_.empty(); }
  // Start the next phase if none is running; false when every phase has ended. In a phase
  // with grow, also grows the radii for the coming step: call it once before every step.
  bool before_step();
  // After Simulation::step(): true when the current phase ended with this step.
  bool after_step();
  bool finished() const { return next_ >= phases_.size() && !running_; }
  const std::vector<PhaseRecord>& records() const { return records_; }
  // Name of the running phase ("" when none).
  std::string current_name() const;

  // Checkpoints: which phase runs since which step, and the records so far. load_state
  // re-applies the wall motions, gravity, dt, damping, contact tables and cell controls of every
  // phase begun so far, in order (not the grain removals or wall positions: the checkpoint holds
  // the grains and the walls); call it after Simulation::setup and before the wall stage's
  // load_state.
  void save_state(StateWriter& w) const override;
  void load_state(StateReader& r) override;

 private:
  void begin(std::size_t k);
  void apply_settings(const PhaseSpec& p);
  bool condition_holds();
  void grow();  // before a step of a growth phase: Simulation::grow_radii
  void begin_growth(const PhaseSpec& p);
  void check_growth() const;

  Simulation& sim_;
  WallStageBase* walls_;
  std::vector<PhaseSpec> phases_;
  std::vector<Expression> until_;
  std::vector<std::uint32_t> bond_masks_;  // per phase: install_group's bit (0 = every grain)
  ExpressionVariables vars_;
  std::size_t next_ = 0;
  bool running_ = false;
  std::size_t current_ = 0;
  long phase_start_step_ = 0;
  std::vector<PhaseRecord> records_;
  std::shared_ptr<double> phase_column_;  // the thermo column `phase` (shared with its measure)
};

}  // namespace kdem
