#pragma once
// The contact network at a thermo row, in one pass over the listed pairs: the contact moment
// behind the average stress (contact/contact_moment.hpp) and the contact-network sums behind
// the packing measures (contact/contact_fabric.hpp), each pair's law evaluated once on a copy
// of its history with no time increment (contact/listed_pairs.hpp), so the measurement changes
// nothing; the same pass finds the largest overlaps for the overlap check. The pair stage
// measures at the start of a row (Stage::begin_thermo_row) and keeps the result for the row
// (Simulation::thermo_row), so the overlap check, the contact count, the stress and the packing
// measures share the one pass; outside a row every call measures.
// Values are this rank's shares, not reduced over ranks.
#include <array>

#include "contact/contact_fabric.hpp"
#include "contact/contact_moment.hpp"
#include "contact/contact_records.hpp"
#include "contact/listed_pairs.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"

namespace kdem {

struct ContactNetwork {
  std::array<double, 9> moment{};  // M_ab (row-major), as contact_moment
  ContactFabric fabric;
  // Per owned grain (n_local entries): its grain-grain contacts.
  Kokkos::View<int*, MemSpace> grain_contacts;
  // This rank's largest overlap and overlap ratio over its listed pairs (0 when none overlaps).
  OverlapExtremes overlaps;
};

// Implemented by the pair stage; found with Simulation::find_stage<ContactMomentSource>().
class ContactMomentSource {
 public:
  virtual ~ContactMomentSource() = default;
  // This rank's share of M (row-major: M[3 a + b]), measured now; not reduced over ranks.
  virtual std::array<double, 9> contact_moment(const Simulation& sim) const = 0;
  // This rank's contact network (moment, sums, grain contact counts, overlaps); measured once
  // per thermo row and kept for the row (its overlap extremes, over all ranks, then serve
  // Simulation::overlap_extremes: a collective call within a row), measured at every call
  // outside a row. The counts view is the source's own, overwritten by the next measurement.
  virtual ContactNetwork contact_network(const Simulation& sim) const = 0;
  // One record per pair of the current list (contact/contact_records.hpp), for output frames.
  virtual PairRecordView pair_records(const Simulation& sim) const = 0;
};

// The network reduction's value: the sums (the moment's 9 entries, then ContactFabricSum) and
// the largest overlap R_i + R_j - r (m) and overlap ratio (overlap / smaller radius) over the
// listed pairs that overlap (0 when none does), as Simulation::overlap_extremes.
struct NetworkValue {
  double sum[9 + fabric_sum_count];
  double max_overlap;
  double max_overlap_ratio;
};

// Kokkos reducer: sums and two maxima in one reduction.
struct NetworkReducer {
  using reducer = NetworkReducer;
  using value_type = NetworkValue;
  using result_view_type = Kokkos::View<value_type, HostSpace, Kokkos::MemoryUnmanaged>;
  result_view_type value;

  explicit NetworkReducer(value_type& v) : value(&v) {}
  KOKKOS_INLINE_FUNCTION void join(value_type& d, const value_type& s) const {
    for (int c = 0; c < 9 + fabric_sum_count; ++c) d.sum[c] += s.sum[c];
    if (s.max_overlap > d.max_overlap) d.max_overlap = s.max_overlap;
    if (s.max_overlap_ratio > d.max_overlap_ratio) d.max_overlap_ratio = s.max_overlap_ratio;
  }
#if KOKKOS_VERSION < 40000
  KOKKOS_INLINE_FUNCTION void join(volatile value_type& d, const volatile value_type& s) const {
    for (int c = 0; c < 9 + fabric_sum_count; ++c) d.sum[c] += s.sum[c];
    if (s.max_overlap > d.max_overlap) d.max_overlap = s.max_overlap;
    if (s.max_overlap_ratio > d.max_overlap_ratio) d.max_overlap_ratio = s.max_overlap_ratio;
  }
#endif
  KOKKOS_INLINE_FUNCTION void init(value_type& v) const {
    for (int c = 0; c < 9 + fabric_sum_count; ++c) v.sum[c] = 0;
    v.max_overlap = 0;
    v.max_overlap_ratio = 0;
  }
  KOKKOS_INLINE_FUNCTION value_type& reference() const { return *value.data(); }
  KOKKOS_INLINE_FUNCTION result_view_type view() const { return value; }
  KOKKOS_INLINE_FUNCTION bool references_scalar() const { return true; }
};

template <class Law>
struct ContactNetworkKernel {
  ListedPairs<Law> pairs;
  Kokkos::View<int*, MemSpace> grain_contacts;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, NetworkValue& m) const {
    const Vec3 xi = load(pairs.x, i);
    const real ri = pairs.radius(i);
    const int mi = pairs.material(i);
    int own = 0;
    for (int k = pairs.offsets(i); k < pairs.offsets(i + 1); ++k) {
      const int j = pairs.neighbors(k);
      const Vec3 d = xi - load(pairs.x, j);
      const real r2 = norm2(d);
      const real rj = pairs.radius(j);
      const real rsum = ri + rj;
      // The overlap extremes over the pairs that may overlap (the margin keeps the pairs whose
      // rounded overlap is +-0 at exact touch), coincident centres included.
      if (!(r2 <= rsum * rsum * real(1 + 1e-12))) continue;
      const real ov = rsum - math::sqrt(r2);
      const real ratio = ov / math::min(ri, rj);
      if (ov > m.max_overlap) m.max_overlap = ov;
      if (ratio > m.max_overlap_ratio) m.max_overlap_ratio = ratio;
      if (!(r2 < rsum * rsum) || r2 == real(0)) continue;
      // A contact: the law on a copy of its history.
      ++own;
      if (j < pairs.n_local) Kokkos::atomic_add(&grain_contacts(j), 1);
      const auto q = pairs.orient(i, j, d, r2);
      const ContactForce cf = pairs.force(i, j, k, q.g);
      const double wgt = pairs.weight(j);
      add_contact_moment(m.sum, wgt, cf.force, q.d);
      add_contact_fabric(m.sum + 9, wgt, cf, q.g.n, pairs.params(mi, pairs.material(j)).mu);
    }
    if (own > 0) Kokkos::atomic_add(&grain_contacts(i), own);
  }
};

// The pair stage's measurement (this rank's shares; overlaps: this rank's maxima).
// grain_contacts: at least n_local entries, zeroed here.
template <class Law>
ContactNetwork compute_contact_network(const Kokkos::View<typename Law::PairParams**, MemSpace>& params,
                                       const PairState& history, const Simulation& sim,
                                       const Kokkos::View<int*, MemSpace>& grain_contacts) {
  const auto& p = sim.particles();
  ContactNetwork out;
  out.grain_contacts = grain_contacts;
  if (p.n_local == 0) return out;
  Kokkos::deep_copy(Kokkos::subview(grain_contacts, std::make_pair(0, p.n_local)), 0);
  ContactNetworkKernel<Law> k;
  k.pairs = ListedPairs<Law>::of(params, history, sim);
  k.grain_contacts = grain_contacts;
  NetworkValue result;
  Kokkos::parallel_reduce("kdem::contact::contact_network", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k,
                          NetworkReducer(result));
  Kokkos::fence();
  for (int c = 0; c < 9; ++c) out.moment[c] = result.sum[c];
  out.fabric.contacts = result.sum[9 + fabric_contacts];
  out.fabric.sliding = result.sum[9 + fabric_sliding];
  out.fabric.force_sum = result.sum[9 + fabric_force];
  for (int c = 0; c < 6; ++c) out.fabric.fabric[c] = result.sum[9 + fabric_nn + c];
  out.overlaps.max_overlap = result.max_overlap;
  out.overlaps.max_overlap_ratio = result.max_overlap_ratio;
  return out;
}

}  // namespace kdem
