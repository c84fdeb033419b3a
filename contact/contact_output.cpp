#include "contact/contact_output.hpp"

#include <algorithm>
#include <numeric>

namespace kdem {

ContactRecords owned_contacts(const Simulation& sim, const PairRecordView& rec) {
  const Particles& p = sim.particles();
  const NeighborList& list = sim.neighbors();
  ContactRecords out;
  const int np = static_cast<int>(rec.extent(0));
  if (np == 0 || p.n_local == 0) return out;
  const auto pairs = std::make_pair(0, np);
  const auto all = std::make_pair(0, p.n_total());
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), rec);
  auto rows = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.pair_row, pairs));
  auto nbrs = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.neighbors, pairs));
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.tag, all));
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(p.x, all, Kokkos::ALL));
  std::vector<int> keep;
  for (int k = 0; k < np; ++k) {
    if (h(k, record_valid) == real(0)) continue;
    const int i = rows(k), j = nbrs(k);
    if (j >= p.n_local && !(tag(i) < tag(j))) continue;  // the other owner (or image) writes it
    keep.push_back(k);
  }
  auto key = [&](int k) {
    const std::int64_t a = tag(rows(k)), b = tag(nbrs(k));
    return std::make_pair(std::min(a, b), std::max(a, b));
  };
  std::sort(keep.begin(), keep.end(), [&](int u, int v) { return key(u) < key(v); });
  auto put3 = [&](std::vector<double>& dst, int k, int col) {
    for (int d = 0; d < 3; ++d) dst.push_back(h(k, col + d));
  };
  for (const int k : keep) {
    const auto [a, b] = key(k);
    out.tag_i.push_back(a);
    out.tag_j.push_back(b);
    put3(out.point, k, record_point);
    put3(out.normal, k, record_normal);
    put3(out.force, k, record_force);
    put3(out.tangential, k, record_tangential);
    put3(out.branch, k, record_branch);
    const int ia = tag(rows(k)) == a ? rows(k) : nbrs(k);
    for (int d = 0; d < 3; ++d) out.centre_i.push_back(x(ia, d));
    out.normal_force.push_back(h(k, record_normal_force));
    out.overlap.push_back(h(k, record_overlap));
    out.sliding.push_back(h(k, record_sliding) != real(0) ? 1 : 0);
    out.bonded.push_back(h(k, record_bonded) != real(0) ? 1 : 0);
  }
  return out;
}

namespace {

struct GrainStressKernel {
  VecView x;
  RealView radius;
  TagView tag;
  IntView offsets, neighbors, col_offsets, col_pairs, pair_row;
  PairRecordView rec;
  Kokkos::View<double* [9], MemSpace> out;

  // Adds -f (x) (point - x_g) of record k to s, f the record's force on grain g (sign +1: g is a).
  KOKKOS_INLINE_FUNCTION void add(double s[9], const int k, const real sign, const Vec3& xg) const {
    if (rec(k, record_valid) == real(0)) return;
    const real f[3] = {sign * rec(k, record_force), sign * rec(k, record_force + 1), sign * rec(k, record_force + 2)};
    const real l[3] = {rec(k, record_point) - xg.x, rec(k, record_point + 1) - xg.y, rec(k, record_point + 2) - xg.z};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s[3 * a + b] -= f[a] * l[b];
  }

  KOKKOS_INLINE_FUNCTION void operator()(const int g) const {
    double s[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const Vec3 xg = load(x, g);
    const tag_t tg = tag(g);
    for (int k = offsets(g); k < offsets(g + 1); ++k) add(s, k, tg < tag(neighbors(k)) ? real(1) : real(-1), xg);
    for (int c = col_offsets(g); c < col_offsets(g + 1); ++c) {
      const int k = col_pairs(c);
      add(s, k, tg < tag(pair_row(k)) ? real(1) : real(-1), xg);
    }
    const real r = radius(g);
    const double vol = 4.0 / 3.0 * math::pi * r * r * r;
    for (int e = 0; e < 9; ++e) out(g, e) = vol > 0 ? s[e] / vol : 0.0;
  }
};

}  // namespace

std::vector<double> grain_stress(const Simulation& sim, const PairRecordView& rec) {
  const Particles& p = sim.particles();
  const NeighborList& list = sim.neighbors();
  std::vector<double> out(static_cast<std::size_t>(p.n_local) * 9, 0.0);
  if (p.n_local == 0 || static_cast<int>(rec.extent(0)) != list.n_pairs || list.n_pairs == 0) return out;
  GrainStressKernel k;
  k.x = p.x;
  k.radius = p.radius;
  k.tag = p.tag;
  k.offsets = list.offsets;
  k.neighbors = list.neighbors;
  k.col_offsets = list.col_offsets;
  k.col_pairs = list.col_pairs;
  k.pair_row = list.pair_row;
  k.rec = rec;
  k.out = Kokkos::View<double* [9], MemSpace>("kdem::contact::grain_stress", p.n_local);
  Kokkos::parallel_for("kdem::contact::grain_stress", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), k);
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), k.out);
  for (int g = 0; g < p.n_local; ++g)
    for (int e = 0; e < 9; ++e) out[static_cast<std::size_t>(g) * 9 + e] = h(g, e);
  return out;
}

}  // namespace kdem
