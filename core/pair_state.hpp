#pragma once
// Per-pair state (contact history, later bonds) keyed by the two global tags of the pair.
// Values are stored in canonical orientation (the smaller tag is "i"), so an entry found under
// either key order needs no sign flip. Keys are directed (row tag, partner tag): with ghosts,
// both owners of a straddling pair hold the pair, each under its own row's key.
// After every rebuild, remap() carries values over by key on the device (found: keep; new:
// zero; gone: drop). An entry whose values are all zero is not carried (nothing to keep).
// The search goes through the grains (each new pair looks at the old entries of its row grain,
// filed through a dense tag table) when the owned tags span a compact range, else through a
// hash map of the keys; both give the same result.
#include <Kokkos_UnorderedMap.hpp>

#include <cstddef>
#include <cstdint>

#include <vector>

#include "core/comm.hpp"
#include "core/neighbor_list.hpp"
#include "core/particles.hpp"

namespace kdem {

using pair_key_t = std::uint64_t;

KOKKOS_INLINE_FUNCTION pair_key_t make_pair_key(tag_t row, tag_t partner) {
  return (static_cast<pair_key_t>(static_cast<std::uint32_t>(row)) << 32) |
         static_cast<pair_key_t>(static_cast<std::uint32_t>(partner));
}
KOKKOS_INLINE_FUNCTION pair_key_t reverse_pair_key(pair_key_t k) { return (k << 32) | (k >> 32); }

class PairState {
 public:
  explicit PairState(int width) : width_(width) {}

  int width() const { return width_; }
  // values(k, c): component c of pair k of the current neighbour list.
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> values{"kdem::pair_state::values", 0, 0};
  Kokkos::View<pair_key_t*, MemSpace> keys{"kdem::pair_state::keys", 0};

  // Re-key to the new list, carrying values of pairs present before and after.
  void remap(const NeighborList& list, const Particles& p);
  // Migration: send the non-zero entries whose row or partner is one of `departing` (sorted
  // tags) to rank `to`, keep them too unless both grains depart, and append the entries rank
  // `from` sends (-1 = nobody). Between this and the next remap the state is a bag of
  // (key, values) not tied to list positions, possibly with identical copies of one pair.
  void move_rows(const Comm& comm, const std::vector<tag_t>& departing, int to, int from, int message_tag);
  // After the last move of a migration: drop the entries with no owned grain on this rank
  // (copies kept for a partner that left later), so every remaining entry must reappear in
  // the next list (the bond book's loss check relies on it).
  void drop_unowned(const Particles& p);
  int entries() const { return n_entries_; }
  // Restart: replace the state by a bag of entries (key k, values v[k * width() + c]) that the
  // next remap carries over by key (keys in either orientation; all-zero entries are dropped).
  void assign(const std::vector<pair_key_t>& keys, const std::vector<real>& values);

  // Number of entries carried over by the last remap (statistics and tests).
  int carried() const { return carried_; }
  std::size_t memory_bytes() const { return values.span() * sizeof(real) + keys.span() * sizeof(pair_key_t); }

 private:
  int width_;
  int n_entries_ = 0;
  int carried_ = 0;
};

}  // namespace kdem
