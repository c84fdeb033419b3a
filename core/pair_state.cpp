#include "core/pair_state.hpp"

#include "core/grain_buffer.hpp"

namespace kdem {

namespace {

// Carry-over through the grains (remap's fast path): every active old entry (a, b) is filed
// under each of its two grains that is owned here, found through a dense tag -> owned index
// table; a new pair (i, j) of row i then looks only at the entries filed under i (all the old
// entries involving tag(i): ~2x the pairs per grain), for its key and, failing that, for its
// reversed key, exactly as the hash map is searched (forward first). Among identical copies of
// one key (a migration's bag may hold several) the one with the smallest old index is taken,
// so the result does not depend on the threads. Returns the entries carried.
template <class Values, class Keys, class NewValues>
int remap_by_grain(const Values& old_values, const Keys& old_keys, const int n_old, const int w,
                   const NeighborList& list, const Particles& p, const tag_t tmin, const std::int64_t range,
                   const NewValues& new_values, const Keys& new_keys) {
  const int n_local = p.n_local;
  const auto tag = p.tag;
  IntView slot_of(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::owned_slot"),
                  static_cast<std::size_t>(range));
  Kokkos::deep_copy(slot_of, -1);
  Kokkos::parallel_for(
      "kdem::core::pair_state_owned_slots", Kokkos::RangePolicy<ExecSpace>(0, n_local),
      KOKKOS_LAMBDA(const int i) { slot_of(static_cast<std::size_t>(tag(i) - tmin)) = i; });
  // Owned index of the grain with (key-truncated, as make_pair_key) tag t, or -1.
  const std::int64_t r = range;
  auto owned_index = KOKKOS_LAMBDA(const std::uint32_t t)->int {
    const std::int64_t s = static_cast<std::int64_t>(t) - tmin;
    return s >= 0 && s < r ? slot_of(static_cast<std::size_t>(s)) : -1;
  };
  // The owned grains old entry k is filed under (end[1] = -1 when both ends are one grain);
  // false for an entry with no non-zero value (nothing to carry).
  auto filed_under = KOKKOS_LAMBDA(const int k, int end[2])->bool {
    bool active = false;
    for (int e = 0; e < w; ++e) active = active || old_values(k, e) != real(0);
    if (!active) return false;
    const pair_key_t key = old_keys(k);
    end[0] = owned_index(static_cast<std::uint32_t>(key >> 32));
    end[1] = owned_index(static_cast<std::uint32_t>(key & 0xffffffffu));
    if (end[1] == end[0]) end[1] = -1;
    return true;
  };
  IntView counts("kdem::pair_state::grain_counts", n_local + 1);
  Kokkos::parallel_for(
      "kdem::core::pair_state_grain_count", Kokkos::RangePolicy<ExecSpace>(0, n_old), KOKKOS_LAMBDA(const int k) {
        int end[2];
        if (!filed_under(k, end)) return;
        for (const int g : end)
          if (g >= 0) Kokkos::atomic_add(&counts(g), 1);
      });
  IntView offs(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::grain_offsets"), n_local + 1);
  int filed = 0;
  Kokkos::parallel_scan(
      "kdem::core::pair_state_grain_scan", Kokkos::RangePolicy<ExecSpace>(0, n_local + 1),
      KOKKOS_LAMBDA(const int i, int& sum, const bool final) {
        const int c = i < n_local ? counts(i) : 0;
        if (final) offs(i) = sum;
        sum += c;
      },
      filed);
  Kokkos::deep_copy(counts, 0);
  Kokkos::View<pair_key_t*, MemSpace> fkeys(
      Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::filed_keys"), static_cast<std::size_t>(filed));
  IntView fidx(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::filed_index"),
               static_cast<std::size_t>(filed));
  Kokkos::parallel_for(
      "kdem::core::pair_state_grain_fill", Kokkos::RangePolicy<ExecSpace>(0, n_old), KOKKOS_LAMBDA(const int k) {
        int end[2];
        if (!filed_under(k, end)) return;
        for (const int g : end) {
          if (g < 0) continue;
          const int s = offs(g) + Kokkos::atomic_fetch_add(&counts(g), 1);
          fkeys(s) = old_keys(k);
          fidx(s) = k;
        }
      });
  const int n_new = list.n_pairs;
  const auto rows = list.pair_row;
  const auto nbrs = list.neighbors;
  int carried = 0;
  Kokkos::parallel_reduce(
      "kdem::core::pair_state_remap", Kokkos::RangePolicy<ExecSpace>(0, n_new),
      KOKKOS_LAMBDA(const int k, int& c) {
        const int i = rows(k);
        const pair_key_t key = make_pair_key(tag(i), tag(nbrs(k)));
        const pair_key_t rkey = reverse_pair_key(key);
        new_keys(k) = key;
        int fwd = -1, rev = -1;
        for (int s = offs(i); s < offs(i + 1); ++s) {
          const pair_key_t fk = fkeys(s);
          const int e = fidx(s);
          if (fk == key && (fwd < 0 || e < fwd)) fwd = e;
          if (fk == rkey && (rev < 0 || e < rev)) rev = e;
        }
        const int old = fwd >= 0 ? fwd : rev;
        if (old < 0) return;
        for (int e = 0; e < w; ++e) new_values(k, e) = old_values(old, e);
        ++c;
      },
      carried);
  return carried;
}

}  // namespace

void PairState::remap(const NeighborList& list, const Particles& p) {
  const int w = width_;
  const int n_old = n_entries_;
  const auto old_values = values;
  const auto old_keys = keys;

  // Old entries with any non-zero value.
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

  const int n_new = list.n_pairs;
  decltype(values) new_values("kdem::pair_state::values", n_new, w);
  decltype(keys) new_keys(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::keys"), n_new);
  const auto rows = list.pair_row;
  const auto nbrs = list.neighbors;
  const auto tag = p.tag;
  int carried = 0;

  // The owned tags' range: compact (the usual case, tags 0 .. N-1 spread over the ranks) ->
  // carry-over through the grains (remap_by_grain); otherwise through a hash map of the keys.
  tag_t tmin = 0, tmax = -1;
  if (n_active > 0 && p.n_local > 0) {
    Kokkos::MinMaxScalar<tag_t> mm;
    Kokkos::parallel_reduce(
        "kdem::core::pair_state_tag_range", Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
        KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<tag_t>& acc) {
          if (tag(i) < acc.min_val) acc.min_val = tag(i);
          if (tag(i) > acc.max_val) acc.max_val = tag(i);
        },
        Kokkos::MinMax<tag_t>(mm));
    tmin = mm.min_val;
    tmax = mm.max_val;
  }
  const std::int64_t range = tmax - tmin + 1;
  const bool by_grain = n_active > 0 && p.n_local > 0 && tmin >= 0 && tmax <= std::int64_t(0xffffffff) &&
                        range <= 4 * static_cast<std::int64_t>(p.n_local) + 4096;
  if (by_grain) {
    carried = remap_by_grain(old_values, old_keys, n_old, w, list, p, tmin, range, new_values, new_keys);
  } else {
    // Hash map key -> old index of the active old entries.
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
  }
  values = new_values;
  keys = new_keys;
  n_entries_ = n_new;
  carried_ = carried;
}

void PairState::assign(const std::vector<pair_key_t>& new_keys, const std::vector<real>& new_values) {
  const int n = static_cast<int>(new_keys.size());
  if (new_values.size() != new_keys.size() * static_cast<std::size_t>(width_))
    Kokkos::abort("kdem::PairState::assign: values are not keys x width");
  decltype(values) v(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::values"), n, width_);
  decltype(keys) k(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::keys"), n);
  auto hv = Kokkos::create_mirror_view(v);
  auto hk = Kokkos::create_mirror_view(k);
  for (int e = 0; e < n; ++e) {
    hk(e) = new_keys[e];
    for (int c = 0; c < width_; ++c) hv(e, c) = new_values[static_cast<std::size_t>(e) * width_ + c];
  }
  Kokkos::deep_copy(v, hv);
  Kokkos::deep_copy(k, hk);
  values = v;
  keys = k;
  n_entries_ = n;
  carried_ = 0;
}

void PairState::move_rows(const Comm& comm, const std::vector<tag_t>& departing, int to, int from, int message_tag) {
  if (to < 0 && from < 0) return;
  const int w = width_;
  const int n = n_entries_;
  // Device copy of the departing tags, searched by bisection.
  Kokkos::View<tag_t*, MemSpace> tags("kdem::pair_state::departing", departing.size());
  {
    auto h = Kokkos::create_mirror_view(tags);
    for (std::size_t k = 0; k < departing.size(); ++k) h(k) = departing[k];
    Kokkos::deep_copy(tags, h);
  }
  const int n_tags = static_cast<int>(departing.size());
  const auto vals = values;
  const auto ks = keys;
  // 0: stays; 1: inactive and departing (dropped); 2: sent and kept; 3: sent only.
  // A pair whose row OR partner departs is sent: an owned pair is stored once, in its
  // smaller-tag row, yet after the move it straddles the two ranks and each owner needs it under
  // its own row. It is also kept unless both grains depart; copies left with no owned grain
  // here are pruned once the migration is complete (drop_unowned).
  IntView leaving("kdem::pair_state::leaving", n);
  Kokkos::parallel_for(
      "kdem::core::pair_state_flag", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int k) {
        auto departs = [&](const tag_t t) {
          int lo = 0, hi = n_tags;
          while (lo < hi) {
            const int mid = (lo + hi) / 2;
            if (tags(mid) < t)
              lo = mid + 1;
            else
              hi = mid;
          }
          return lo < n_tags && tags(lo) == t;
        };
        const bool row_departs = departs(static_cast<tag_t>(ks(k) >> 32));
        const bool partner_departs = departs(static_cast<tag_t>(ks(k) & 0xffffffffu));
        bool active = false;
        for (int e = 0; e < w; ++e) active = active || vals(k, e) != real(0);
        if (!row_departs && !partner_departs)
          leaving(k) = 0;
        else if (!active)
          leaving(k) = row_departs ? 1 : 0;
        else
          leaving(k) = row_departs && partner_departs ? 3 : 2;
      });
  // Split on the device: slots of the staying entries (flags 0 and 2) and of the ones to send
  // (2 and 3), in list order. Only the send buffer goes through the host, for MPI (as the grain
  // buffers).
  Kokkos::View<int* [2], MemSpace> slot("kdem::pair_state::split_slot", n);
  int n_keep = 0, n_send = 0;
  Kokkos::parallel_scan(
      "kdem::core::pair_state_keep_slots", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int k, int& c, const bool final) {
        const bool keep = leaving(k) == 0 || leaving(k) == 2;
        if (final) slot(k, 0) = keep ? c : -1;
        if (keep) ++c;
      },
      n_keep);
  Kokkos::parallel_scan(
      "kdem::core::pair_state_send_slots", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int k, int& c, const bool final) {
        const bool send = leaving(k) == 2 || leaving(k) == 3;
        if (final) slot(k, 1) = send ? c : -1;
        if (send) ++c;
      },
      n_send);
  if (to < 0) n_send = 0;
  Kokkos::View<std::int64_t*, MemSpace> send_keys("kdem::pair_state::send_keys", n_send);
  Kokkos::View<double*, MemSpace> send_vals("kdem::pair_state::send_values", static_cast<std::size_t>(n_send) * w);
  Kokkos::parallel_for(
      "kdem::core::pair_state_pack_sent", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int k) {
        const int ss = slot(k, 1);
        if (ss < 0 || ss >= n_send) return;
        send_keys(ss) = static_cast<std::int64_t>(ks(k));
        for (int e = 0; e < w; ++e) send_vals(static_cast<std::size_t>(ss) * w + e) = vals(k, e);
      });
  auto to_vector = [](const auto& v) {
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), v);
    return std::vector<typename decltype(h)::value_type>(h.data(), h.data() + h.span());
  };
  const auto in_keys = sendrecv_values(comm, to_vector(send_keys), to, from, message_tag);
  const auto in_vals = sendrecv_values(comm, to_vector(send_vals), to, from, message_tag + 4);
  const int n_in = static_cast<int>(in_keys.size());
  Kokkos::View<std::int64_t*, MemSpace> recv_keys("kdem::pair_state::recv_keys", n_in);
  Kokkos::View<double*, MemSpace> recv_vals("kdem::pair_state::recv_values", in_vals.size());
  Kokkos::deep_copy(
      recv_keys, Kokkos::View<const std::int64_t*, HostSpace, Kokkos::MemoryUnmanaged>(in_keys.data(), in_keys.size()));
  Kokkos::deep_copy(recv_vals,
                    Kokkos::View<const double*, HostSpace, Kokkos::MemoryUnmanaged>(in_vals.data(), in_vals.size()));

  // The new bag: the staying entries in list order, then the received ones.
  const int n_new = n_keep + n_in;
  decltype(values) new_values(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::values"), n_new, w);
  decltype(keys) new_keys(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::keys"), n_new);
  Kokkos::parallel_for(
      "kdem::core::pair_state_keep", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int k) {
        const int kk = slot(k, 0);
        if (kk < 0) return;
        new_keys(kk) = ks(k);
        for (int e = 0; e < w; ++e) new_values(kk, e) = vals(k, e);
      });
  Kokkos::parallel_for(
      "kdem::core::pair_state_unpack_received", Kokkos::RangePolicy<ExecSpace>(0, n_in), KOKKOS_LAMBDA(const int r) {
        new_keys(n_keep + r) = static_cast<pair_key_t>(recv_keys(r));
        for (int e = 0; e < w; ++e) new_values(n_keep + r, e) = recv_vals(static_cast<std::size_t>(r) * w + e);
      });
  values = new_values;
  keys = new_keys;
  n_entries_ = n_new;
}

void PairState::drop_unowned(const Particles& p) {
  const int w = width_;
  const int n = n_entries_;
  const int n_owned = p.n_local;
  using TagSet = Kokkos::UnorderedMap<tag_t, void, MemSpace>;
  TagSet owned(static_cast<std::uint32_t>(2 * n_owned + 16));
  const auto tag = p.tag;
  Kokkos::parallel_for(
      "kdem::core::pair_state_owned_tags", Kokkos::RangePolicy<ExecSpace>(0, n_owned),
      KOKKOS_LAMBDA(const int i) { owned.insert(tag(i)); });
  if (owned.failed_insert()) Kokkos::abort("kdem::PairState::drop_unowned: hash set overflow");
  const auto ks = keys;
  const auto vals = values;
  IntView index("kdem::pair_state::kept_index", n);
  int n_kept = 0;
  Kokkos::parallel_scan(
      "kdem::core::pair_state_select_owned", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int k, int& c, const bool final) {
        const tag_t row = static_cast<tag_t>(ks(k) >> 32);
        const tag_t partner = static_cast<tag_t>(ks(k) & 0xffffffffu);
        if (!owned.valid_at(owned.find(row)) && !owned.valid_at(owned.find(partner))) return;
        if (final) index(c) = k;
        ++c;
      },
      n_kept);
  if (n_kept == n) return;
  decltype(values) new_values(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::values"), n_kept, w);
  decltype(keys) new_keys(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair_state::keys"), n_kept);
  Kokkos::parallel_for(
      "kdem::core::pair_state_compact_owned", Kokkos::RangePolicy<ExecSpace>(0, n_kept), KOKKOS_LAMBDA(const int k) {
        const int from = index(k);
        new_keys(k) = ks(from);
        for (int e = 0; e < w; ++e) new_values(k, e) = vals(from, e);
      });
  values = new_values;
  keys = new_keys;
  n_entries_ = n_kept;
}

}  // namespace kdem
