#pragma once
// Packing grains into flat device buffers (for migration, ghosts and periodic images) and
// exchanging them with a neighbour rank.
#include <cstdint>
#include <vector>

#include "core/comm.hpp"
#include "core/particles.hpp"

namespace kdem {

struct GrainBuffer {
  // Per grain: x(3) v(3) w(3) radius mass inertia f(3) torque(3) aux(...)  |  tag material group_mask
  // (forces travel too: a rebuild between steps, as at checkpoints, must keep them)
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> reals{"kdem::buffer::reals", 0, 0};
  Kokkos::View<std::int64_t**, Kokkos::LayoutRight, MemSpace> ints{"kdem::buffer::ints", 0, 0};
  int count = 0;
  static constexpr int base_reals = 18;
  static constexpr int n_ints = 3;
};

// Pack grains `index[0..n)` of p, adding `shift` to coordinate `axis` of their positions.
GrainBuffer pack_grains(const Particles& p, const IntView& index, int n, int axis, real shift);
// Write the buffer's grains into p at [first, first + count) (p must have the capacity).
void unpack_grains(Particles& p, const GrainBuffer& buf, int first);
// Send `out` to rank `to` and receive from rank `from` (-1 = nobody); to == from == self is
// a local copy. Returns what was received.
GrainBuffer exchange(const Comm& comm, const GrainBuffer& out, int to, int from, int n_reals, int tag);

// Send the rows of `send` to rank `to` while receiving `recv` from rank `from` (-1 = nobody),
// through the host views `send_host` / `recv_host` (mirrors of the two; on a host backend the
// same memory, then nothing is copied). Both sides know the row counts (a ghost update replays
// the plan of the last build): one message, no allocation. Not for a swap to oneself.
using RealRows = Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>;
void exchange_rows(const Comm& comm, const RealRows& send, const HostCopy<RealRows>& send_host, const RealRows& recv,
                   const HostCopy<RealRows>& recv_host, int to, int from, int tag);

// Send a flat host array to `to` while receiving one from `from` (-1 = nobody; counts are
// exchanged first). Without MPI, or to == from == self, the array comes back unchanged.
// Instantiated for double and std::int64_t.
template <class T>
std::vector<T> sendrecv_values(const Comm& comm, const std::vector<T>& out, int to, int from, int tag);

// Remove the owned grains with keep(i) == 0, keeping the others in order. Ghosts are dropped.
void compact_owned(Particles& p, const IntView& keep);

// Reorder the owned grains by spatial cell (cells of about `cell` per side, in z-y-x order;
// within a cell by tag), so that neighbours are near each other in memory. The order is a
// pure function of positions and tags; forces are summed in tag order everywhere, so
// trajectories do not depend on it. Ghosts are dropped.
void sort_owned_by_cell(Particles& p, real cell);

}  // namespace kdem
