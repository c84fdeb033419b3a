#pragma once
// What the rest of kdem sees of a pair stage with bonds (PairStage<Law, true>, whatever the
// contact law): installation, counts by breakage mode, and the breakage events.
// Find it with sim.find_stage<BondedStage>().
//
// Events are recorded on the device during the pair kernel (a buffer sized by the number of
// intact bonds, so it cannot overflow; an atomic counter) and brought to the host at thermo
// rows, at rebuilds and on publish_events(). Under MPI a bond between grains of two ranks is
// held and computed identically by both (newton off); it is recorded and counted only by the
// rank whose row has the smaller tag, so every event appears once.
#include <cstdint>
#include <functional>
#include <vector>

#include "contact/bond_settings.hpp"
#include "contact/parallel_bond.hpp"

namespace kdem {

class Simulation;

struct BondEvent {
  std::int64_t step = 0;  // the step at whose end the bond broke (Simulation::current_step() after it)
  double time = 0;
  std::int64_t tag_i = 0, tag_j = 0;  // tag_i < tag_j
  int mode = bond_intact;             // BondMode
  double sigma_max = 0, tau_max = 0;
};

struct BondCounts {
  std::int64_t intact = 0;  // over all ranks
  std::int64_t installed = 0;
  std::int64_t broken[bond_mode_count] = {0, 0, 0, 0, 0};  // by BondMode (index 0 unused)
  std::int64_t removed = 0;                                // dropped with a removed grain
  std::int64_t broken_total() const { return broken[1] + broken[2] + broken[3] + broken[4]; }
};

class BondedStage {
 public:
  virtual ~BondedStage() = default;
  virtual const BondParams& bond_params() const = 0;
  // Bond every listed pair with overlap R_i + R_j - r > gap whose two grains are both in the
  // groups of group_mask (0: any grains), now (the simulation must be set up); pairs already
  // bonded keep their bond. Collective; returns the number of new bonds over all ranks.
  // gap must be >= -reach (the neighbour list holds pairs up to the reach only).
  virtual std::int64_t install_bonds(Simulation& sim, real gap, std::uint32_t group_mask) = 0;
  // The same at the next neighbour rebuild (a [[phase]]: call Simulation::request_rebuild() too,
  // so that the list is current, e.g. after grains were removed).
  virtual void install_at_next_rebuild(real gap, std::uint32_t group_mask) = 0;
  // install = "start": at setup's first neighbour build, but only when the run starts at step 0
  // (a restart from a checkpoint gets its bonds, broken ones included, from the checkpoint).
  virtual void install_at_start(real gap, std::uint32_t group_mask) = 0;
  // Forget a pending installation (restart from a checkpoint that holds the bonds).
  virtual void cancel_pending_install() = 0;
  // Collective: counts over all ranks (intact counted now; broken from the published events).
  virtual BondCounts bond_counts(Simulation& sim) = 0;
  // Collective: bring new events to the host; on rank 0 the sink receives all ranks' events
  // (sorted by step, then tags). Thermo rows call this.
  virtual void publish_events(Simulation& sim) = 0;
  using EventSink = std::function<void(const std::vector<BondEvent>&)>;
  virtual void set_event_sink(EventSink sink) = 0;
  // Every event published so far (rank 0: all ranks'; kept for tests and summaries).
  virtual const std::vector<BondEvent>& events() const = 0;
  // The extra neighbour-list reach this stage asks for (bond_reach of the settings).
  virtual real bond_list_reach() const = 0;
};

}  // namespace kdem
