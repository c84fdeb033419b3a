#pragma once
// The simulation box, its decomposition over ranks, and the ghost layer.
// One code path serves one rank and many: periodic images are ghosts "received from oneself",
// so a single-rank periodic run exercises the same exchange plan as an MPI run.
//  - migrate():       at rebuilds, owned grains that left the sub-domain move to the face
//                     neighbour (per axis, x then y then z), with their aux columns and the
//                     pair-state entries of their rows; periodic positions are wrapped.
//  - build_ghosts():  at rebuilds, per axis and side, grains within `width` of a sub-domain
//                     face are sent to that neighbour (earlier axes' ghosts included, so edges
//                     and corners are covered); the swaps are recorded as a plan.
//  - update_ghosts(): every other step, the plan is replayed for positions and velocities.
// Buffers are packed and unpacked on the device (Kokkos views); MPI sees host copies today,
// device pointers once a CUDA-aware MPI is used.
#include <array>
#include <vector>

#include "core/comm.hpp"
#include "core/decomposition.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace kdem {

class PairState;

struct DomainSettings {
  std::array<real, 3> lo{0, 0, 0};
  std::array<real, 3> hi{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};
  Vec3 gravity{0, 0, 0};
  std::array<int, 3> grid{0, 0, 0};  // ranks per axis; 0 = chosen automatically
};

class Domain {
 public:
  explicit Domain(const DomainSettings& s, Comm comm = Comm::world());

  const DomainSettings& settings() const { return settings_; }
  DomainSettings& settings() { return settings_; }
  const Decomposition& decomposition() const { return dec_; }
  const Comm& comm() const { return comm_; }
  real length(int d) const { return settings_.hi[d] - settings_.lo[d]; }

  // Keep only the owned grains of this rank's sub-domain (each rank loaded the full set).
  void keep_owned(Particles& p) const;
  // Wrap periodic positions and move grains that left the sub-domain to their new ranks, with
  // the given pair states' entries of their rows. A grain outside a non-periodic axis or with
  // a non-finite position is a NumericalError naming its tag and the step, on every rank.
  void migrate(Particles& p, const std::vector<PairState*>& pair_states, long step) const;
  void build_ghosts(Particles& p, real width);
  void update_ghosts(Particles& p) const;
  // After update_ghosts, one rank only (every swap a periodic image of this rank's grains):
  // each image takes its source's velocity plus s length_rate[axis] for its shift s L along
  // that axis (s = +1 or -1), swap by swap in build order, so an image shifted along several
  // axes gets every axis' term. For a box whose lengths change at length_rate (m/s): the
  // images then move as the box does (boundary/periodic_cell.hpp).
  void shift_image_velocities(Particles& p, const Kokkos::Array<real, 3>& length_rate) const;
  // InputError when the box or a sub-domain is too small for the interaction width.
  void check_width(real width) const;

  // Total bytes sent per step by update_ghosts (communication volume, performance model).
  std::size_t ghost_update_bytes() const;

  // Counters of this rank's exchanges with OTHER ranks since construction or the last reset
  // (a periodic image copied to oneself costs no message and is not counted): the time
  // shares of Simulation::step_times() and the communication model of docs/performance.md.
  // A message is one MPI_Sendrecv pair leg; a migration or ghost-build exchange sends its count
  // first, then the data (two messages), and grain buffers go as two arrays (reals, ints); a
  // ghost update sends the data only (both sides know the counts from the build: one message).
  struct CommStats {
    double seconds = 0;      // wall clock in migrate/build_ghosts/update_ghosts, packing
                             // included, collectives excluded (Comm::collective_seconds)
    long ghost_updates = 0;  // update_ghosts calls
    long update_messages = 0;
    double update_bytes = 0;
    long ghost_builds = 0;  // build_ghosts calls
    long build_messages = 0;
    double build_bytes = 0;
    long ghosts_received = 0;   // at the last build, from other ranks
    long migrations = 0;        // migrate calls
    long migrated_grains = 0;   // sent to other ranks
    long migrate_messages = 0;  // grain buffers only (pair-state entries: PairState::move_rows)
    double migrate_bytes = 0;
  };
  const CommStats& comm_stats() const { return stats_; }
  void reset_comm_stats() const {  // keeps ghosts_received (a state, not a counter)
    const long g = stats_.ghosts_received;
    stats_ = CommStats{};
    stats_.ghosts_received = g;
  }

 private:
  using GhostRows = Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>;
  struct Swap {
    int axis = 0, side = 0;  // side 0: sent to the lo neighbour, received from the hi one
    int send_to = -1, recv_from = -1;
    real shift = 0;  // added to the sent positions along `axis`
    IntView send_index{"kdem::domain::send_index", 0};
    int send_count = 0;
    int recv_first = 0, recv_count = 0;  // received ghosts: [recv_first, recv_first + count)
    // update_ghosts() buffers, (count, 9): x v w per grain. Allocated by build_ghosts() for the
    // plan's counts, so a step between rebuilds allocates nothing. The host copies stage MPI
    // messages (on a host backend they are the device buffers themselves); a swap to oneself
    // (a periodic image) needs none: its images are copied from their sources in one kernel.
    GhostRows send_rows, recv_rows;
    HostCopy<GhostRows> send_host, recv_host;
  };

  // Sizes the swap's update buffers for its counts (called by build_ghosts()).
  static void allocate_update_rows(Swap& sw, int rank);

  DomainSettings settings_;
  Comm comm_;
  Decomposition dec_;
  std::vector<Swap> swaps_;
  mutable CommStats stats_;
};

}  // namespace kdem
