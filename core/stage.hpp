#pragma once
// The stage interface: one step's force contributions are an ordered list of stages, built
// only for what the scene asks for. Stages are host objects (a virtual call per step is free);
// each launches its own labelled, templated kernels, so no virtual call reaches the device.
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/state_io.hpp"

namespace kdem {

class Simulation;
class PairState;

// Named values for one thermo row (column name, value); order is the column order.
using ThermoValues = std::vector<std::pair<std::string, double>>;

// Checkpointable: save_state / load_state (core/state_io.hpp) hold the stage's own replicated
// state (walls: position, velocity, servo integrator); pair states and aux columns are saved
// by the checkpoint code itself. The defaults save nothing.
class Stage : public Checkpointable {
 public:
  ~Stage() override = default;
  virtual std::string name() const = 0;
  // Extra interaction distance this stage needs beyond R_i + R_j (for bin and ghost width).
  virtual double interaction_reach() const { return 0.0; }
  // Called after every neighbour-list rebuild (history remap, per-pair buffers).
  virtual void on_rebuild(Simulation&) {}
  // Add this stage's forces and torques to the grains.
  virtual void apply(Simulation&) = 0;
  // Whether thermo_values reads the contact network (ContactMomentSource::contact_network):
  // the pair stage then measures it in one pass per thermo row for every reader.
  virtual bool uses_contact_network() const { return false; }
  // Called at the start of every thermo row, before the overlap check and every thermo_values:
  // a stage may measure the row's state here once for several readers (Simulation::thermo_row).
  virtual void begin_thermo_row(const Simulation&) {}
  // Called every step right after the grains' drift, before the rebuild check: boundaries
  // move here (walls: p += u dt, PHYSICS.md "Integration").
  virtual void post_drift(Simulation&) {}
  // Called at the end of every step, after the second half kick and the step/time increment:
  // controllers update here (the wall servo sets the velocity for the next drift).
  virtual void end_step(Simulation&) {}
  // Per-pair state this stage keeps (migrated with grains between ranks at rebuilds).
  virtual std::vector<PairState*> pair_states() { return {}; }
  // Device bytes this stage holds (contact history, buffers).
  virtual std::size_t memory_bytes() const { return 0; }
  // Thermo columns: names are fixed over a run; values computed only when a row is due.
  virtual std::vector<std::string> thermo_columns() const { return {}; }
  virtual void thermo_values(Simulation&, ThermoValues&) {}
};

}  // namespace kdem
