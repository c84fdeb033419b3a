#include "contact/bond_book.hpp"

#include <Kokkos_UnorderedMap.hpp>

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"
#include "core/simulation.hpp"

namespace kdem {

namespace {

// The kernels of the private members below live in free functions: nvcc rejects an extended
// __host__ __device__ lambda whose enclosing function is a private or protected member.
using BondValues = Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>;
using BondKeys = Kokkos::View<pair_key_t*, MemSpace>;
using IntactMap = Kokkos::UnorderedMap<pair_key_t, void, MemSpace>;

int count_recordable(const BondValues& s, const BondKeys& keys, int n_entries) {
  int n = 0;
  Kokkos::parallel_reduce(
      "kdem::contact::bond_count_recordable", Kokkos::RangePolicy<ExecSpace>(0, n_entries),
      KOKKOS_LAMBDA(const int k, int& c) {
        const auto row = static_cast<std::uint32_t>(keys(k) >> 32), partner = static_cast<std::uint32_t>(keys(k));
        if (s(k, ParallelBond::intact) != real(0) && row < partner) ++c;
      },
      n);
  return n;
}

int count_intact(const BondValues& nv, int n_new) {
  int n_active = 0;
  Kokkos::parallel_reduce(
      "kdem::contact::bond_count_intact", Kokkos::RangePolicy<ExecSpace>(0, n_new),
      KOKKOS_LAMBDA(const int k, int& c) { c += nv(k, ParallelBond::intact) != real(0) ? 1 : 0; }, n_active);
  return n_active;
}

void index_intact(const IntactMap& map, const BondValues& nv, const BondKeys& nk, int n_new) {
  Kokkos::parallel_for(
      "kdem::contact::bond_index_intact", Kokkos::RangePolicy<ExecSpace>(0, n_new), KOKKOS_LAMBDA(const int k) {
        if (nv(k, ParallelBond::intact) != real(0)) map.insert(nk(k));
      });
}

// Intact old entries whose bond is in neither key order in `map`: counts each bond once and
// leaves the index of one such entry in first_lost (-1: none).
int find_lost(const IntactMap& map, const BondValues& old_values, const BondKeys& old_keys, int n_old,
              const Kokkos::View<int, MemSpace>& first_lost) {
  int lost = 0;
  Kokkos::parallel_reduce(
      "kdem::contact::bond_find_lost", Kokkos::RangePolicy<ExecSpace>(0, n_old),
      KOKKOS_LAMBDA(const int k, int& c) {
        if (old_values(k, ParallelBond::intact) == real(0)) return;
        const pair_key_t key = old_keys(k);
        if (map.exists(key) || map.exists(reverse_pair_key(key))) return;
        // Count each bond once (its entry keyed with the smaller tag first, or its only entry).
        const auto row = static_cast<std::uint32_t>(key >> 32), partner = static_cast<std::uint32_t>(key);
        if (row < partner) ++c;
        Kokkos::atomic_compare_exchange(&first_lost(), -1, k);
      },
      lost);
  return lost;
}

}  // namespace

BondBook::BondBook(const BondParams& params, real reach)
    : params_(params), reach_(reach), bonds_(ParallelBond::state_size) {}

BondKernelData BondBook::kernel_data(const Simulation& sim) const {
  BondKernelData d;
  d.params = params_;
  d.state = bonds_.values;
  d.events = events_;
  d.n_events = n_events_;
  // Inside a step the forces are those at the end of the step being taken.
  d.step = sim.current_step() + (in_step_ ? 1 : 0);
  d.time = sim.time() + (in_step_ ? sim.dt() : 0.0);
  return d;
}

int BondBook::local_recordable() const {
  // Entries this rank records when they break: intact, and the row has the smaller tag (every
  // bond has exactly one such entry over all ranks; see contact/bond_stage.hpp).
  return count_recordable(bonds_.values, bonds_.keys, bonds_.entries());
}

void BondBook::drain_device() {
  int n = 0;
  Kokkos::deep_copy(n, n_events_);
  if (n == 0) return;
  if (n > static_cast<int>(events_.extent(0)))
    throw std::logic_error("kdem::BondBook: more bond events than intact bonds (a bug, please report it)");
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(events_, std::make_pair(0, n)));
  for (int k = 0; k < n; ++k) pending_.push_back(h(k));
  Kokkos::deep_copy(n_events_, 0);
}

void BondBook::ensure_event_capacity() {
  const int need = local_recordable();
  if (need <= static_cast<int>(events_.extent(0))) return;
  drain_device();  // the buffer is replaced: keep what it holds
  const std::size_t n = static_cast<std::size_t>(need) + static_cast<std::size_t>(need) / 8 + 16;
  events_ =
      Kokkos::View<BondEvent*, MemSpace>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::bond::events"), n);
}

void BondBook::check_lost(Simulation& sim, const Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>& old_values,
                          const Kokkos::View<pair_key_t*, MemSpace>& old_keys, int n_old) {
  // Every intact bond of the old state must be found again (under either key order): a bond
  // only ends by breaking. Missing = its pair left the neighbour list while intact.
  const auto nv = bonds_.values;
  const auto nk = bonds_.keys;
  const int n_new = bonds_.entries();
  const int n_active = count_intact(nv, n_new);
  IntactMap map(static_cast<std::uint32_t>(2 * n_active + 16));
  index_intact(map, nv, nk, n_new);
  if (map.failed_insert()) Kokkos::abort("kdem::BondBook: hash map overflow");
  Kokkos::View<int, MemSpace> first_lost("kdem::bond::first_lost");
  Kokkos::deep_copy(first_lost, -1);
  const int lost = find_lost(map, old_values, old_keys, n_old, first_lost);
  // Collective (every rank must take the same branch below): bonds lost on any rank.
  const std::int64_t grains = sim.grain_count();
  const std::int64_t lost_all = sim.comm().sum(static_cast<std::int64_t>(lost));
  int any_entry = 0;
  Kokkos::deep_copy(any_entry, first_lost);
  const std::int64_t entries_all = sim.comm().sum(static_cast<std::int64_t>(any_entry >= 0 ? 1 : 0));
  const bool grains_removed = grains_at_last_rebuild_ >= 0 && grains < grains_at_last_rebuild_;
  grains_at_last_rebuild_ = grains;
  if (entries_all == 0) return;
  if (grains_removed) {
    // Grains were deleted (a phase's remove_grains): their bonds go with them.
    counts_.removed += lost_all;
    return;
  }
  std::ostringstream msg;
  msg << "step " << sim.current_step() << ": ";
  if (any_entry >= 0) {
    pair_key_t key = 0;
    Kokkos::deep_copy(key, Kokkos::subview(old_keys, any_entry));
    msg << "the intact bond between grains " << (key >> 32) << " and " << (key & 0xffffffffu);
  } else {
    msg << "an intact bond (on another rank)";
  }
  msg << " left the neighbour list (" << lost_all << " bond(s) in all): the pair separated by more than R_i + R_j + "
      << reach_ << " (the bond reach |install_gap| + tensile_strength / normal_stiffness) without breaking; "
      << "a grain moved more than half the skin in one step, or the bond is unbreakable in tension by bending "
         "alone — check dt and the bond strengths";
  throw NumericalError(msg.str());
}

void BondBook::bonds_on_rebuild(Simulation& sim) {
  drain_device();
  const auto old_values = bonds_.values;
  const auto old_keys = bonds_.keys;
  const int n_old = bonds_.entries();
  bonds_.remap(sim.neighbors(), sim.particles());
  check_lost(sim, old_values, old_keys, n_old);
  if (pending_install_) {
    pending_install_ = false;
    if (!pending_at_start_ || sim.current_step() == 0) install_bonds(sim, pending_gap_, pending_mask_);
  }
  ensure_event_capacity();
}

void BondBook::install_at_start(real gap, std::uint32_t group_mask) {
  install_at_next_rebuild(gap, group_mask);
  pending_at_start_ = true;
}

void BondBook::bond_save_state(StateWriter& w) const {
  w.attribute("bonds_installed", counts_.installed);
  w.attribute("bonds_removed", counts_.removed);
  for (int m = 1; m < bond_mode_count; ++m)
    w.attribute(std::string("bonds_broken_") + bond_mode_name(m), counts_.broken[m]);
}

void BondBook::bond_load_state(StateReader& r) {
  pending_install_ = false;
  if (r.has("bonds_installed")) counts_.installed = r.attribute_int("bonds_installed");
  if (r.has("bonds_removed")) counts_.removed = r.attribute_int("bonds_removed");
  for (int m = 1; m < bond_mode_count; ++m) {
    const std::string name = std::string("bonds_broken_") + bond_mode_name(m);
    if (r.has(name)) counts_.broken[m] = r.attribute_int(name);
  }
}

void BondBook::install_at_next_rebuild(real gap, std::uint32_t group_mask) {
  pending_install_ = true;
  pending_at_start_ = false;
  pending_gap_ = gap;
  pending_mask_ = group_mask;
}

std::int64_t BondBook::install_bonds(Simulation& sim, real gap, std::uint32_t group_mask) {
  if (-gap > reach_ * (1 + 1e-12))
    throw InputError("bond installation: install gap " + std::to_string(gap) +
                     " reaches farther than the neighbour list's bond reach " + std::to_string(reach_) +
                     " (set by [bond] install_gap and the strengths)");
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  if (bonds_.entries() != list.n_pairs)
    throw std::logic_error("kdem::BondBook::install_bonds: the simulation is not set up");
  const auto x = p.x;
  const auto radius = p.radius;
  const auto tag = p.tag;
  const auto mask = p.group_mask;
  const auto rows = list.pair_row;
  const auto nbrs = list.neighbors;
  const auto s = bonds_.values;
  const std::uint32_t gm = group_mask;
  int installed = 0;
  Kokkos::parallel_reduce(
      "kdem::contact::bond_install", Kokkos::RangePolicy<ExecSpace>(0, list.n_pairs),
      KOKKOS_LAMBDA(const int k, int& c) {
        if (s(k, ParallelBond::intact) != real(0)) return;
        const int i = rows(k), j = nbrs(k);
        if (gm != 0 && (!(mask(i) & gm) || !(mask(j) & gm))) return;
        // The distance exactly as the pair kernel computes it (canonical d = x_a - x_b).
        Vec3 d = load(x, i) - load(x, j);
        const bool row_is_a = tag(i) < tag(j);
        if (!row_is_a) d = -d;
        const real r = math::sqrt(norm2(d));
        if (!(r > real(0)) || radius(i) + radius(j) - r <= gap) return;
        real st[ParallelBond::state_size];
        ParallelBond::install(r, st);
        for (int e = 0; e < ParallelBond::state_size; ++e) s(k, e) = st[e];
        if (row_is_a) ++c;
      },
      installed);
  ensure_event_capacity();
  // Collective: bonds installed on all ranks (each counted by one rank).
  const std::int64_t all = sim.comm().sum(static_cast<std::int64_t>(installed));
  counts_.installed += all;
  return all;
}

void BondBook::publish_events(Simulation& sim) {
  drain_device();
  std::vector<BondEvent> all;
  const Comm& comm = sim.comm();
  if (comm.parallel()) {
    // Collective: every rank's events to every rank, through sums of zero-padded vectors
    // (events are few; tags and steps are exact in doubles up to 2^53).
    std::vector<double> counts(static_cast<std::size_t>(comm.size()), 0.0);
    counts[static_cast<std::size_t>(comm.rank())] = static_cast<double>(pending_.size());
    comm.sum_in_place(counts);
    std::size_t offset = 0, total = 0;
    for (int r = 0; r < comm.size(); ++r) {
      if (r < comm.rank()) offset += static_cast<std::size_t>(counts[static_cast<std::size_t>(r)]);
      total += static_cast<std::size_t>(counts[static_cast<std::size_t>(r)]);
    }
    constexpr std::size_t w = 7;
    std::vector<double> buf(total * w, 0.0);
    for (std::size_t k = 0; k < pending_.size(); ++k) {
      const BondEvent& e = pending_[k];
      double* b = &buf[(offset + k) * w];
      b[0] = static_cast<double>(e.step);
      b[1] = e.time;
      b[2] = static_cast<double>(e.tag_i);
      b[3] = static_cast<double>(e.tag_j);
      b[4] = e.mode;
      b[5] = e.sigma_max;
      b[6] = e.tau_max;
    }
    if (total > 0) comm.sum_in_place(buf);
    for (std::size_t k = 0; k < total; ++k) {
      const double* b = &buf[k * w];
      BondEvent e;
      e.step = static_cast<std::int64_t>(b[0]);
      e.time = b[1];
      e.tag_i = static_cast<std::int64_t>(b[2]);
      e.tag_j = static_cast<std::int64_t>(b[3]);
      e.mode = static_cast<int>(b[4]);
      e.sigma_max = b[5];
      e.tau_max = b[6];
      all.push_back(e);
    }
  } else {
    all = pending_;
  }
  pending_.clear();
  std::sort(all.begin(), all.end(), [](const BondEvent& a, const BondEvent& b) {
    if (a.step != b.step) return a.step < b.step;
    if (a.tag_i != b.tag_i) return a.tag_i < b.tag_i;
    return a.tag_j < b.tag_j;
  });
  for (const BondEvent& e : all)
    if (e.mode > 0 && e.mode < bond_mode_count) ++counts_.broken[e.mode];
  published_.insert(published_.end(), all.begin(), all.end());
  if (sink_ && comm.is_root()) sink_(all);
}

BondCounts BondBook::bond_counts(Simulation& sim) {
  publish_events(sim);
  BondCounts c = counts_;
  // Collective: intact bonds over all ranks, each counted by one entry.
  c.intact = sim.comm().sum(static_cast<std::int64_t>(local_recordable()));
  return c;
}

std::size_t BondBook::bond_memory_bytes() const { return bonds_.memory_bytes() + events_.span() * sizeof(BondEvent); }

std::vector<std::string> BondBook::bond_thermo_columns() {
  return {"bonds_intact",       "bonds_broken",         "bonds_broken_tension", "bonds_broken_compression",
          "bonds_broken_shear", "bonds_broken_torsion", "bond_sigma_max",       "bond_tau_max"};
}

std::pair<real, real> BondBook::max_stresses(Simulation& sim) const {
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  const auto x = p.x;
  const auto radius = p.radius;
  const auto rows = list.pair_row;
  const auto nbrs = list.neighbors;
  const auto s = bonds_.values;
  const BondParams bp = params_;
  // Two plain Max reductions over the intact bonds (thermo rows only).
  real smax = 0, tmax = 0;
  const int n = bonds_.entries() == list.n_pairs ? list.n_pairs : 0;
  Kokkos::parallel_reduce(
      "kdem::contact::bond_sigma_max", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int k, real& m) {
        if (s(k, ParallelBond::intact) == real(0)) return;
        const int i = rows(k), j = nbrs(k);
        real st[ParallelBond::state_size];
        for (int e = 0; e < ParallelBond::state_size; ++e) st[e] = s(k, e);
        const BondResult r = ParallelBond::stresses(bp, norm(load(x, i) - load(x, j)), radius(i), radius(j), st);
        if (r.sigma_max > m) m = r.sigma_max;
      },
      Kokkos::Max<real>(smax));
  Kokkos::parallel_reduce(
      "kdem::contact::bond_tau_max", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int k, real& m) {
        if (s(k, ParallelBond::intact) == real(0)) return;
        const int i = rows(k), j = nbrs(k);
        real st[ParallelBond::state_size];
        for (int e = 0; e < ParallelBond::state_size; ++e) st[e] = s(k, e);
        const BondResult r = ParallelBond::stresses(bp, norm(load(x, i) - load(x, j)), radius(i), radius(j), st);
        if (r.tau_max > m) m = r.tau_max;
      },
      Kokkos::Max<real>(tmax));
  // Collective: maxima over ranks; with no intact bond the figures are 0.
  return {sim.comm().max(math::max(smax, real(0))), sim.comm().max(math::max(tmax, real(0)))};
}

void BondBook::bond_thermo_values(Simulation& sim, ThermoValues& row) {
  const BondCounts c = bond_counts(sim);
  row.emplace_back("bonds_intact", static_cast<double>(c.intact));
  row.emplace_back("bonds_broken", static_cast<double>(c.broken_total()));
  row.emplace_back("bonds_broken_tension", static_cast<double>(c.broken[bond_tension]));
  row.emplace_back("bonds_broken_compression", static_cast<double>(c.broken[bond_compression]));
  row.emplace_back("bonds_broken_shear", static_cast<double>(c.broken[bond_shear]));
  row.emplace_back("bonds_broken_torsion", static_cast<double>(c.broken[bond_torsion]));
  const auto m = max_stresses(sim);
  row.emplace_back("bond_sigma_max", m.first);
  row.emplace_back("bond_tau_max", m.second);
}

}  // namespace kdem
