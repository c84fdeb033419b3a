#include "core/pair_state.hpp"

namespace kdem {

void PairState::remap(const NeighborList& list, const Particles& p) {
  const int w = width_;
  const int n_old = n_entries_;
  const auto old_values = values;
  const auto old_keys = keys;

  // Old entries with any non-zero value, in a device hash map key -> old index.
  int n_active = 0;
  Kokkos::parallel_reduce(
      "kdem::core::pair_state_count", Kokkos::RangePolicy<ExecSpace>(0, n_old),
      KOKKOS_LAMBDA(const int k, int& c) {
        for (int e = 0; e < w; ++e)
          if (old_values(k, e) != real(0)) {
            ++c;
            return;
          }
      },
      n_active);
  using Map = Kokkos::UnorderedMap<pair_key_t, int, MemSpace>;
  Map map(static_cast<std::uint32_t>(2 * n_active + 16));
  if (n_active > 0) {
    Kokkos::parallel_for(
        "kdem::core::pair_state_index", Kokkos::RangePolicy<ExecSpace>(0, n_old), KOKKOS_LAMBDA(const int k) {
          bool active = false;
          for (int e = 0; e < w; ++e) active = active || old_values(k, e) != real(0);
          if (active) map.insert(old_keys(k), k);
        });
    // Capacity is twice the entries inserted, so a failed insert is a bug, never input.
    if (map.failed_insert()) Kokkos::abort("kdem::PairState::remap: hash map overflow");
  }

  const int n_new = list.n_pairs;
  decltype(values) new_values("kdem::pair_state::values", n_new, w);
  decltype(keys) new_keys(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::keys"), n_new);
  const auto rows = list.pair_row;
  const auto nbrs = list.neighbors;
  const auto tag = p.tag;
  int carried = 0;
  Kokkos::parallel_reduce(
      "kdem::core::pair_state_remap", Kokkos::RangePolicy<ExecSpace>(0, n_new),
      KOKKOS_LAMBDA(const int k, int& c) {
        const pair_key_t key = make_pair_key(tag(rows(k)), tag(nbrs(k)));
        new_keys(k) = key;
        if (n_active == 0) return;
        std::uint32_t slot = map.find(key);
        if (!map.valid_at(slot)) slot = map.find(reverse_pair_key(key));
        if (!map.valid_at(slot)) return;
        const int old = map.value_at(slot);
        for (int e = 0; e < w; ++e) new_values(k, e) = old_values(old, e);
        ++c;
      },
      carried);
  values = new_values;
  keys = new_keys;
  n_entries_ = n_new;
  carried_ = carried;
}

}  // namespace kdem
