#pragma once
// The grain-grain pair stage: one templated half-list kernel drives every contact law.
//
// Force accumulation is deterministic and independent of when the list was rebuilt:
//  1. "pair" kernel, one work item per owned row i: the forces on i from its row (sorted by
//     partner tag) are summed in registers and added to f(i); the force on the partner j is
//     written to a per-pair buffer (no atomics, no races, on every backend);
//  2. "gather" kernel, one work item per owned grain j: adds the buffered forces of the pairs
//     where j is the column, in row-tag order.
// Pairs with a ghost partner only act on the owned grain (the ghost's owner holds the mirror
// entry). Laws see canonical orientation: i = smaller tag, n from j to i.
#include <memory>
#include <string>

#include "contact/contact_geometry.hpp"
#include "core/pair_state.hpp"
#include "core/simulation.hpp"
#include "core/stage.hpp"

namespace kdem {

// Figures of the current contacts, reduced at thermo rows.
struct ContactStats {
  double contacts = 0;  // pairs in contact (a pair with a ghost counts 1/2 on each owner)
  real max_overlap = 0;
  real max_overlap_ratio = 0;  // overlap / smaller radius
};

template <class Law>
class PairStage final : public Stage {
 public:
  using Params = typename Law::PairParams;
  using ParamTable = Kokkos::View<Params**, MemSpace>;
  static constexpr int H = Law::history_size;

  explicit PairStage(ParamTable params) : params_(params), history_(H) {}

  std::string name() const override { return std::string("pair:") + Law::name; }

  void on_rebuild(Simulation& sim) override {
    const auto& list = sim.neighbors();
    if constexpr (H > 0) history_.remap(list, sim.particles());
    if (static_cast<int>(buffer_force_.extent(0)) < list.n_pairs) {
      const std::size_t n = list.n_pairs + list.n_pairs / 8 + 16;
      buffer_force_ = VecView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair::buffer_force"), n);
      buffer_torque_ = VecView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair::buffer_torque"), n);
    }
  }

  void apply(Simulation& sim) override;

  std::size_t memory_bytes() const override {
    return history_.memory_bytes() + (buffer_force_.span() + buffer_torque_.span()) * sizeof(real);
  }

  std::vector<PairState*> pair_states() override {
    if constexpr (H > 0) return {&history_};
    return {};
  }

  std::vector<std::string> thermo_columns() const override {
    return {"contacts", "coordination_number", "max_overlap", "max_overlap_ratio"};
  }
  void thermo_values(Simulation& sim, ThermoValues& row) override {
    const ContactStats s = stats(sim);
    const double n = static_cast<double>(sim.grain_count());
    row.emplace_back("contacts", s.contacts);
    row.emplace_back("coordination_number", n > 0 ? 2.0 * s.contacts / n : 0.0);
    row.emplace_back("max_overlap", s.max_overlap);
    row.emplace_back("max_overlap_ratio", s.max_overlap_ratio);
  }

  ContactStats stats(const Simulation& sim) const;
  const PairState& history() const { return history_; }
  long coincident_pairs() const { return coincident_total_; }

 private:
  ParamTable params_;
  PairState history_;
  VecView buffer_force_{"kdem::pair::buffer_force", 0};
  VecView buffer_torque_{"kdem::pair::buffer_torque", 0};
  Kokkos::View<int, MemSpace> coincident_{"kdem::pair::coincident"};
  long coincident_total_ = 0;
};

// The kernel body for one row; a functor (not a lambda capturing `this`) holding views only.
template <class Law>
struct PairKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  VecView x, v, w, f, torque, buf_f, buf_t;
  RealView radius, mass;
  IntView material;
  TagView tag;
  IntView offsets, neighbors;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> hist;
  Kokkos::View<Params**, MemSpace> params;
  Kokkos::View<int, MemSpace> coincident;
  int n_local;
  real dt;

  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    const Vec3 xi = load(x, i), vi = load(v, i), wi = load(w, i);
    const real ri = radius(i), mi = mass(i);
    const int mat_i = material(i);
    const tag_t ti = tag(i);
    Vec3 fi, ti_acc;
    for (int k = offsets(i); k < offsets(i + 1); ++k) {
      const int j = neighbors(k);
      const real rj = radius(j);
      Vec3 d = xi - load(x, j);
      const real r2 = norm2(d);
      const real rsum = ri + rj;
      if (r2 >= rsum * rsum) {
        // Not touching: the pair keeps no history and exerts nothing.
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) hist(k, e) = 0;
        store(buf_f, k, Vec3{0, 0, 0});
        store(buf_t, k, Vec3{0, 0, 0});
        continue;
      }
      // Canonical orientation: a = smaller tag.
      const bool row_is_a = ti < tag(j);
      real r = math::sqrt(r2);
      if (!row_is_a) d = -d;  // d = x_a - x_b
      if (r == real(0)) {
        // Coincident centres: a deterministic normal (+z from b to a) instead of NaN.
        d = Vec3{0, 0, 1};
        r = 0;
        Kokkos::atomic_add(&coincident(), 1);
      }
      const real ra = row_is_a ? ri : rj, rb = row_is_a ? rj : ri;
      const ContactGeometry g = [&] {
        const real rr = r > real(0) ? r : real(1);
        ContactGeometry geo = make_pair_geometry(d, rr, ra, rb, row_is_a ? mi : mass(j), row_is_a ? mass(j) : mi,
                                                 row_is_a ? vi : load(v, j), row_is_a ? load(v, j) : vi,
                                                 row_is_a ? wi : load(w, j), row_is_a ? load(w, j) : wi);
        geo.r = r;
        geo.delta = ra + rb - r;
        return geo;
      }();
      History<H> h;
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h[e] = hist(k, e);
      const Params& pp = params(mat_i, material(j));
      const ContactForce cf = Law::compute(pp, g, dt, h.v);
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) hist(k, e) = h[e];
      const Vec3 nxft = cross(g.n, cf.tangential);
      const Vec3 tau_a = -ra * nxft, tau_b = -rb * nxft;
      if (row_is_a) {
        fi += cf.force;
        ti_acc += tau_a;
        store(buf_f, k, -cf.force);
        store(buf_t, k, tau_b);
      } else {
        fi -= cf.force;
        ti_acc += tau_b;
        store(buf_f, k, cf.force);
        store(buf_t, k, tau_a);
      }
    }
    add_to(f, i, fi);
    add_to(torque, i, ti_acc);
  }
};

template <class Law>
void PairStage<Law>::apply(Simulation& sim) {
  auto& p = sim.particles();
  const auto& list = sim.neighbors();
  PairKernel<Law> kernel{p.x, p.v, p.w, p.f, p.torque, buffer_force_, buffer_torque_, p.radius, p.mass,
                         p.material, p.tag, list.offsets, list.neighbors, history_.values, params_, coincident_,
                         p.n_local, sim.dt()};
  const std::string label = std::string("kdem::contact::pair_") + Law::name;
  Kokkos::parallel_for(label, Kokkos::RangePolicy<ExecSpace>(0, p.n_local), kernel);

  const auto f = p.f, t = p.torque, bf = buffer_force_, bt = buffer_torque_;
  const auto coffs = list.col_offsets, cpairs = list.col_pairs;
  Kokkos::parallel_for(
      "kdem::contact::pair_gather", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int j) {
        Vec3 fj, tj;
        for (int c = coffs(j); c < coffs(j + 1); ++c) {
          const int k = cpairs(c);
          fj += load(bf, k);
          tj += load(bt, k);
        }
        add_to(f, j, fj);
        add_to(t, j, tj);
      });
}

template <class Law>
ContactStats PairStage<Law>::stats(const Simulation& sim) const {
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  const auto x = p.x;
  const auto radius = p.radius;
  const auto offs = list.offsets, nbrs = list.neighbors;
  const int n_local = p.n_local;
  // Three plain reductions (thermo rows only): portable to every Kokkos without a custom reducer.
  double contacts = 0;
  real max_ov = 0, max_ratio = 0;
  const auto policy = Kokkos::RangePolicy<ExecSpace>(0, n_local);
  Kokkos::parallel_reduce(
      "kdem::contact::pair_stats_count", policy,
      KOKKOS_LAMBDA(const int i, double& c) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          if (radius(i) + radius(j) - norm(load(x, i) - load(x, j)) > real(0)) c += j < n_local ? 1.0 : 0.5;
        }
      },
      contacts);
  Kokkos::parallel_reduce(
      "kdem::contact::pair_stats_overlap", policy,
      KOKKOS_LAMBDA(const int i, real& m) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          const real ov = radius(i) + radius(j) - norm(load(x, i) - load(x, j));
          if (ov > m) m = ov;
        }
      },
      Kokkos::Max<real>(max_ov));
  Kokkos::parallel_reduce(
      "kdem::contact::pair_stats_ratio", policy,
      KOKKOS_LAMBDA(const int i, real& m) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          const real ratio = (radius(i) + radius(j) - norm(load(x, i) - load(x, j))) / math::min(radius(i), radius(j));
          if (ratio > m) m = ratio;
        }
      },
      Kokkos::Max<real>(max_ratio));
  // With no contact the Max reductions return their identity (lowest real): report 0.
  // Totals over ranks: a straddling pair counted 1/2 by each of its two owners.
  const Comm& comm = sim.comm();
  return ContactStats{comm.sum(contacts), comm.max(math::max(max_ov, real(0))),
                      comm.max(math::max(max_ratio, real(0)))};
}

}  // namespace kdem
