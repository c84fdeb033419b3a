#pragma once
// The bond bookkeeping of a bonded pair stage, independent of the contact law (compiled once):
// the per-pair bond state (a PairState of ParallelBond::state_size reals, keyed by the two
// tags), installation, the loss check after every rebuild, the device event buffer, counts.
// PairStage<Law, true> (contact/pair_stage.hpp) derives from it and runs the bond branch of
// its kernel with BondKernelData; PairStage<Law, false> derives from NoBonds and has none of it.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "contact/bond_stage.hpp"
#include "core/pair_state.hpp"
#include "core/stage.hpp"

namespace kdem {

// What the pair kernel needs for bonds (views only; copied into the kernel functor).
struct BondKernelData {
  BondParams params;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> state;  // (pair, slot)
  Kokkos::View<BondEvent*, MemSpace> events;
  Kokkos::View<int, MemSpace> n_events;
  std::int64_t step = 0;  // stamped on events recorded by this launch
  double time = 0;
};
struct NoBondKernelData {};
struct NoBonds {};

class BondBook : public BondedStage {
 public:
  BondBook(const BondParams& params, real reach);

  // BondedStage
  const BondParams& bond_params() const override { return params_; }
  std::int64_t install_bonds(Simulation& sim, real gap, std::uint32_t group_mask) override;
  void install_at_next_rebuild(real gap, std::uint32_t group_mask) override;
  void install_at_start(real gap, std::uint32_t group_mask) override;
  void cancel_pending_install() override { pending_install_ = false; }
  BondCounts bond_counts(Simulation& sim) override;
  void publish_events(Simulation& sim) override;
  void set_event_sink(EventSink sink) override { sink_ = std::move(sink); }
  const std::vector<BondEvent>& events() const override { return published_; }
  real bond_list_reach() const override { return reach_; }

  // For the owning pair stage.
  PairState& bond_state() { return bonds_; }
  const PairState& bond_state() const { return bonds_; }
  // After the neighbour list was rebuilt: remap the bonds, check none was lost, pending install.
  void bonds_on_rebuild(Simulation& sim);
  BondKernelData kernel_data(const Simulation& sim) const;
  void mark_in_step(bool in_step) { in_step_ = in_step; }
  // Checkpoints: the counts (installed, broken by mode, removed); the bonds themselves are the
  // PairState, saved by the checkpoint code.
  void bond_save_state(StateWriter& w) const;
  void bond_load_state(StateReader& r);
  std::size_t bond_memory_bytes() const;
  static std::vector<std::string> bond_thermo_columns();
  void bond_thermo_values(Simulation& sim, ThermoValues& row);
  // Largest tensile and shear stress over the intact bonds (all ranks; 0 without bonds).
  std::pair<real, real> max_stresses(Simulation& sim) const;

 private:
  void drain_device();           // device events -> host (this rank), counter reset
  void ensure_event_capacity();  // buffer >= intact bonds this rank may record
  int local_recordable() const;  // intact entries with row tag < partner tag
  void check_lost(Simulation& sim, const Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>& old_values,
                  const Kokkos::View<pair_key_t*, MemSpace>& old_keys, int n_old);

  BondParams params_;
  real reach_ = 0;
  PairState bonds_;
  Kokkos::View<BondEvent*, MemSpace> events_{"kdem::bond::events", 0};
  Kokkos::View<int, MemSpace> n_events_{"kdem::bond::n_events"};
  std::vector<BondEvent> pending_;    // drained, not yet published (this rank)
  std::vector<BondEvent> published_;  // all published (every rank holds all ranks' events)
  EventSink sink_;
  BondCounts counts_;
  bool pending_install_ = false;
  bool pending_at_start_ = false;
  real pending_gap_ = 0;
  std::uint32_t pending_mask_ = 0;
  bool in_step_ = false;
  std::int64_t grains_at_last_rebuild_ = -1;
};

}  // namespace kdem
