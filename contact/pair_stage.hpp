#pragma once
// The grain-grain pair stage: one templated half-list kernel drives every contact law.
//
// Force accumulation is deterministic and independent of when the list was rebuilt:
//  1. "pair" kernel, one work item per owned row i: the forces on i from its row (sorted by
//     partner tag) are summed in registers and added to f(i); the force and torque on the
//     partner j are written to a per-pair buffer (no atomics, no races, on every backend), one
//     48-byte record per pair (force x, y, z, torque x, y, z), so the gather reads one record,
//     not two arrays, per column entry;
//  2. "gather" kernel, one work item per owned grain j: adds the buffered forces of the pairs
//     where j is the column, in row-tag order.
// Pairs with a ghost partner only act on the owned grain (the ghost's owner holds the mirror
// entry). Laws see canonical orientation: i = smaller tag, n from j to i.
//
// Bonds (PairStage<Law, true>, only when the scene has [bond]): a second per-pair state holds
// the parallel bonds (contact/parallel_bond.hpp, contact/bond_book.hpp). A bonded pair is
// evaluated even when the grains do not touch; the bond force and moments add to the contact
// law's. With Bonded = false the bond branch is compiled out and no bond state exists.
//
// Energy audit (PairStage<Law, Bonded, true>, only with [run] energy_audit = true): the kernel
// is a reduction that also sums each contact's stored and dissipated energy
// (contact/energy_audit.hpp) into a small device view (no atomics, no host synchronisation),
// and the stage adds the energy_* thermo columns. With Audit = false none of it is
// compiled and no audit view exists.
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>

#include "contact/bond_book.hpp"
#include "contact/contact_geometry.hpp"
#include "contact/contact_network.hpp"
#include "contact/energy_audit.hpp"
#include "contact/material_table.hpp"
#include "contact/material_tables.hpp"
#include "contact/pair_bond_policy.hpp"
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

template <class Law, bool Bonded = false, bool Audit = false>
class PairStage final : public Stage,
                        public ContactMomentSource,
                        public MaterialTables,
                        public std::conditional_t<Bonded, BondBook, NoBonds> {
 public:
  using Params = typename Law::PairParams;
  using ParamTable = Kokkos::View<Params**, MemSpace>;
  static constexpr int H = Law::history_size;
  static constexpr bool bonded = Bonded;
  static constexpr bool audited = Audit;
  // Per-pair force (0-2) and torque (3-5) on the column grain, written by the pair kernel.
  using BufferView = Kokkos::View<real* [6], MemSpace>;

  explicit PairStage(ParamTable params) : params_(params), history_(H) {
    static_assert(!Bonded, "a bonded pair stage needs its BondParams and reach");
  }
  PairStage(ParamTable params, const BondParams& bond, real reach)
      : std::conditional_t<Bonded, BondBook, NoBonds>(bond, reach), params_(params), history_(H) {
    static_assert(Bonded, "BondParams given to a pair stage without bonds");
  }

  std::string name() const override { return std::string("pair:") + Law::name + (Bonded ? "+parallel-bond" : ""); }

  // A [[phase]]'s contact changes: the table mixed again into the same device table.
  void refill_tables(const PairTableSettings& s) override { fill_pair_table<Law>(params_, s.contact, s.materials); }

  double interaction_reach() const override {
    if constexpr (Bonded) return this->bond_list_reach();
    return 0.0;
  }

  void on_rebuild(Simulation& sim) override {
    const auto& list = sim.neighbors();
    if constexpr (H > 0) history_.remap(list, sim.particles());
    if constexpr (Bonded) this->bonds_on_rebuild(sim);
    if (static_cast<int>(buffer_.extent(0)) < list.n_pairs) {
      const std::size_t n = list.n_pairs + list.n_pairs / 8 + 16;
      buffer_ = BufferView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "kdem::pair::buffer"), n);
    }
  }

  void apply(Simulation& sim) override;

  // Events are stamped with the step being taken (post_drift .. end_step) or, outside a step
  // (setup's initial forces), the current step.
  void post_drift(Simulation&) override {
    if constexpr (Bonded) this->mark_in_step(true);
  }
  void end_step(Simulation&) override {
    if constexpr (Bonded) this->mark_in_step(false);
  }

  void save_state(StateWriter& w) const override {
    if constexpr (Bonded) this->bond_save_state(w);
    if constexpr (Audit) {  // collective (every rank writes the checkpoint): the totals
      std::vector<double> e = audit_host();
      Comm::world().sum_in_place(e);
      w.write("energy_audit", e);
    }
  }
  void load_state(StateReader& r) override {
    if constexpr (Bonded) this->bond_load_state(r);
    if constexpr (Audit)
      if (r.has("energy_audit")) audit_load(r.read_doubles("energy_audit"));
  }

  std::size_t memory_bytes() const override {
    std::size_t b = history_.memory_bytes() + buffer_.span() * sizeof(real) + network_counts_.span() * sizeof(int);
    if constexpr (Bonded) b += this->bond_memory_bytes();
    return b;
  }

  std::vector<PairState*> pair_states() override {
    std::vector<PairState*> states;
    if constexpr (H > 0) states.push_back(&history_);
    if constexpr (Bonded) states.push_back(&this->bond_state());
    return states;
  }

  std::vector<std::string> thermo_columns() const override {
    std::vector<std::string> cols = {"contacts", "coordination_number", "max_overlap", "max_overlap_ratio"};
    if constexpr (Bonded)
      for (auto& c : BondBook::bond_thermo_columns()) cols.push_back(c);
    if constexpr (Audit) {
      for (const char* c : {"energy_elastic_contact", "energy_dissipated_dashpot", "energy_dissipated_friction"})
        cols.push_back(c);
      if constexpr (Bonded)
        for (const char* c : {"energy_elastic_bond", "energy_dissipated_bond_break"}) cols.push_back(c);
    }
    return cols;
  }
  void thermo_values(Simulation& sim, ThermoValues& row) override {
    const ContactStats s = stats(sim);
    const double n = static_cast<double>(sim.grain_count());
    row.emplace_back("contacts", s.contacts);
    row.emplace_back("coordination_number", n > 0 ? 2.0 * s.contacts / n : 0.0);
    row.emplace_back("max_overlap", s.max_overlap);
    row.emplace_back("max_overlap_ratio", s.max_overlap_ratio);
    if constexpr (Bonded) this->bond_thermo_values(sim, row);
    if constexpr (Audit) {
      std::vector<double> e = audit_host();
      sim.comm().sum_in_place(e);
      row.emplace_back("energy_elastic_contact", e[audit_elastic]);
      row.emplace_back("energy_dissipated_dashpot", reported_dissipation(e[audit_dashpot], e[audit_dashpot_now]));
      row.emplace_back("energy_dissipated_friction", e[audit_friction]);
      if constexpr (Bonded) {
        row.emplace_back("energy_elastic_bond", e[audit_bond_elastic]);
        row.emplace_back("energy_dissipated_bond_break", e[audit_bond_break]);
      }
    }
  }

  ContactStats stats(const Simulation& sim) const;
  // Average-stress moment of the contact forces (contact/contact_moment.hpp), measured now.
  std::array<double, 9> contact_moment(const Simulation& sim) const override {
    return compute_contact_moment<Law>(params_, history_, sim);
  }
  // Moment and network sums in one pass, kept for the thermo row (contact/contact_network.hpp).
  ContactNetwork contact_network(const Simulation& sim) const override {
    const std::uint64_t row = sim.thermo_row();
    if (row != 0 && network_row_ == row) return network_;
    const int n_local = sim.particles().n_local;
    if (static_cast<int>(network_counts_.extent(0)) < n_local)
      network_counts_ = Kokkos::View<int*, MemSpace>("kdem::pair::grain_contact_counts", n_local + n_local / 8 + 16);
    network_ = compute_contact_network<Law>(params_, history_, sim, network_counts_);
    network_row_ = row;
    if (row != 0) {
      OverlapExtremes e;
      e.max_overlap = sim.comm().max(network_.overlaps.max_overlap);
      e.max_overlap_ratio = sim.comm().max(network_.overlaps.max_overlap_ratio);
      sim.keep_row_overlap_extremes(e);
    }
    return network_;
  }
  // A row that reads the network measures it first, so the overlap check shares the pass.
  void begin_thermo_row(const Simulation& sim) override {
    if (sim.wants_contact_network()) contact_network(sim);
  }
  // Per-pair records for output frames (contact/contact_records.hpp; never in a step).
  PairRecordView pair_records(const Simulation& sim) const override {
    RecordBonds bonds;
    if constexpr (Bonded) {
      const PairState& s = this->bond_state();
      if (s.entries() == sim.neighbors().n_pairs) {
        bonds.state = s.values;
        bonds.params = this->bond_params();
        bonds.keyed = true;
      }
    }
    return compute_pair_records<Law>(params_, history_, bonds, sim);
  }
  const PairState& history() const { return history_; }

 private:
  ParamTable params_;
  PairState history_;
  BufferView buffer_{"kdem::pair::buffer", 0};
  // The last contact_network measurement and the thermo row it belongs to (0: none).
  mutable Kokkos::View<int*, MemSpace> network_counts_;
  mutable ContactNetwork network_;
  mutable std::uint64_t network_row_ = 0;
  // Energy audit sums (AuditSlot), this rank's share; empty unless Audit.
  Kokkos::View<double*, MemSpace> audit_{"kdem::pair::energy_audit", Audit ? audit_slot_count : 0};
  Kokkos::View<double*, MemSpace> audit_step_{"kdem::pair::energy_audit_step", Audit ? audit_slot_count : 0};
  std::vector<double> audit_host() const {
    std::vector<double> e(audit_slot_count, 0.0);
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), audit_);
    for (int k = 0; k < static_cast<int>(h.extent(0)); ++k) e[k] = h(k);
    return e;
  }
  void audit_load(const std::vector<double>& e) {
    // Checkpoints are replicated stage state: rank 0 keeps the totals, the others start at 0.
    auto h = Kokkos::create_mirror_view(audit_);
    for (int k = 0; k < static_cast<int>(h.extent(0)); ++k) h(k) = 0;
    if (Comm::world().rank() == 0)
      for (int k = audit_stored_slots; k < static_cast<int>(h.extent(0)) && k < static_cast<int>(e.size()); ++k)
        h(k) = e[k];
    Kokkos::deep_copy(audit_, h);
  }
};

// The kernel body for one row; a functor (not a lambda capturing `this`) holding views only.
template <class Law, bool Bonded = false, bool Audit = false>
struct PairKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  VecView x, v, w, f, torque;
  Kokkos::View<real* [6], MemSpace> buf;  // per pair: force, torque on the column grain
  RealView radius, mass;
  IntView material;
  TagView tag;
  IntView offsets, neighbors;
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> hist;
  Kokkos::View<Params**, MemSpace> params;
  int n_local;
  real dt;
  std::conditional_t<Bonded, BondKernelData, NoBondKernelData> bond;

  // Unaudited stages: the row of grain i.
  KOKKOS_INLINE_FUNCTION void operator()(const int i) const {
    static_assert(!Audit, "an audited pair stage runs PairAuditKernel");
    PairAuditSums<false> es;
    row(i, es);
  }

  // Row i's forces and torques; an audited stage also adds the row's energies to es.
  KOKKOS_INLINE_FUNCTION void row(const int i, PairAuditSums<Audit>& es) const {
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
      const bool touching = r2 < rsum * rsum;
      bool bonded = false;
      if constexpr (Bonded) bonded = bond.state(k, ParallelBond::intact) != real(0);
      if (!touching) {
        // Not touching: the pair keeps no contact history; unbonded, it exerts nothing.
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) hist(k, e) = 0;
        if (!bonded) {
          store_pair(k, Vec3{0, 0, 0}, Vec3{0, 0, 0});
          continue;
        }
      }
      // Canonical orientation: a = smaller tag.
      const bool row_is_a = ti < tag(j);
      real r = math::sqrt(r2);
      if (!row_is_a) d = -d;  // d = x_a - x_b
      if (r == real(0)) {
        // Coincident centres: a deterministic normal (+z from b to a) instead of NaN (the
        // overlap limit, Simulation::check_overlap, stops such a run unless it is off).
        d = Vec3{0, 0, 1};
        r = 0;
      }
      const real ra = row_is_a ? ri : rj, rb = row_is_a ? rj : ri;
      const Vec3 vj = load(v, j), wj = load(w, j);
      const Vec3 va = row_is_a ? vi : vj, vb = row_is_a ? vj : vi;
      const Vec3 wa = row_is_a ? wi : wj, wb = row_is_a ? wj : wi;
      const ContactGeometry g = [&] {
        const real rr = r > real(0) ? r : real(1);
        const real ma = row_is_a ? mi : mass(j), mb = row_is_a ? mass(j) : mi;
        ContactGeometry geo = make_pair_geometry(d, rr, ra, rb, ma, mb, va, vb, wa, wb);
        geo.r = r;
        geo.delta = ra + rb - r;
        if constexpr (Law::has_rolling) add_rotation_geometry(geo, wa, wb, ra, rb, ma, mb);
        return geo;
      }();
      Vec3 force_a, tau_a, tau_b;                             // on a; b gets -force_a
      const real weight = j < n_local ? real(1) : real(0.5);  // a pair with a ghost: both owners
      if (touching) contact(k, params(mat_i, material(j)), g, ra, rb, weight, es, force_a, tau_a, tau_b);
      if constexpr (Bonded)
        if (bonded)
          apply_bond<Audit>(bond, k, PairKinematics{g.n, r, ra, rb, va, vb, wa, wb}, dt, row_is_a, ti, tag(j), weight,
                            es, force_a, tau_a, tau_b);
      if (row_is_a) {
        fi += force_a;
        ti_acc += tau_a;
        store_pair(k, -force_a, tau_b);
      } else {
        fi -= force_a;
        ti_acc += tau_b;
        store_pair(k, force_a, tau_a);
      }
    }
    add_to(f, i, fi);
    add_to(torque, i, ti_acc);
  }

  // The contact law on touching entry k: its history advanced in place; the contact's force on
  // a and moments on a and b (the tangential force's, and the law's rolling and twisting
  // moment). The audit gets weight x the contact's energies.
  KOKKOS_INLINE_FUNCTION void contact(const int k, const Params& pp, const ContactGeometry& g, const real ra,
                                      const real rb, [[maybe_unused]] const real weight,
                                      [[maybe_unused]] PairAuditSums<Audit>& es, Vec3& force_a, Vec3& tau_a,
                                      Vec3& tau_b) const {
    History<H> h;
    if constexpr (H > 0)
      for (int e = 0; e < H; ++e) h[e] = hist(k, e);
    const ContactForce cf = Law::compute(pp, g, dt, h.v);
    if constexpr (Audit) {
      History<H> h0;
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h0[e] = hist(k, e);
      es.contact(weight, contact_energy<Law>(pp, g, dt, h0.v, h.v, cf));
    }
    if constexpr (H > 0)
      for (int e = 0; e < H; ++e) hist(k, e) = h[e];
    const Vec3 nxft = cross(g.n, cf.tangential);
    force_a = cf.force;
    tau_a = -ra * nxft;
    tau_b = -rb * nxft;
    if constexpr (Law::has_rolling) {
      tau_a += cf.moment;
      tau_b -= cf.moment;
    }
  }

  KOKKOS_INLINE_FUNCTION void store_pair(const int k, const Vec3& fc, const Vec3& tc) const {
    buf(k, 0) = fc.x;
    buf(k, 1) = fc.y;
    buf(k, 2) = fc.z;
    buf(k, 3) = tc.x;
    buf(k, 4) = tc.y;
    buf(k, 5) = tc.z;
  }
};

// The audited pair stage's kernel: PairKernel's rows, with each row's energies summed by a
// reduction over audit_slot_count doubles (AuditSlot).
template <class Law, bool Bonded>
struct PairAuditKernel {
  using value_type = double[];
  unsigned value_count = audit_slot_count;
  PairKernel<Law, Bonded, true> rows;

  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type e) const {
    PairAuditSums<true> es{e};
    rows.row(i, es);
  }
};

// Host backends (OpenMP, Serial), no bonds, no audit: PairKernel's arithmetic in three passes
// over a block of rows, so that the compiler vectorises the contact law across contacts
// (GCC needs -fno-trapping-math to if-convert the law's branches, core/CMakeLists.txt):
//  1. select: for each row of the block, each listed pair: the touching test (not touching: zero
//     history and buffer, as PairKernel); a touching pair's inputs (both grains' rows, the pair
//     parameters, the history) are copied into structure-of-arrays scratch (C contacts);
//  2. force: one plain loop over the scratch: the canonical orientation (selects), geometry,
//     Law::compute; no cross-iteration dependence, every branch a select;
//  3. accumulate: per row, its contacts in list order: the same sums, buffer records and history
//     as PairKernel.
// Every contact sees the same IEEE operations as in PairKernel (no fused multiply-add is
// enabled, GCC does not reassociate), so the results are bit-identical (test_pair_block_kernel
// compares the two kernels). With GCC on x86-64 the block is compiled twice, for SSE2 (the
// build's baseline, two contacts per instruction) and for AVX2 (four, three-operand forms),
// chosen once at run time (__builtin_cpu_supports); AVX2 without FMA gives the same results.
// A row with more than C listed pairs is computed by PairKernel itself. Device backends use
// PairKernel (one row per thread): this functor is host-only and never instantiated for them.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__CUDACC__)
#define KDEM_PAIR_BLOCK_AVX2 1
#else
#define KDEM_PAIR_BLOCK_AVX2 0
#endif
template <class Law>
struct PairBlockKernel {
  using Params = typename Law::PairParams;
  static constexpr int H = Law::history_size;
  static constexpr int HS = H > 0 ? H : 1;
  static constexpr int NP = static_cast<int>(sizeof(Params) / sizeof(real));
  static_assert(sizeof(Params) == NP * sizeof(real), "PairParams must hold reals only");
  static constexpr int C = 64;  // contacts per force pass
  static constexpr int MC = Law::has_rolling ? C : 1;
  static constexpr int rows_per_block = 64;  // work item

  PairKernel<Law, false, false> row;  // the views; also computes rows longer than C
  bool avx2 = false;

  struct Scratch {
    real dx[C], dy[C], dz[C], r2[C];  // x_row - x_partner, |.|^2
    real a[C];                        // 1: the row grain is a (smaller tag), 0: the partner is
    real ri[C], rj[C], mi[C], mj[C];
    real vix[C], viy[C], viz[C], vjx[C], vjy[C], vjz[C];
    real wix[C], wiy[C], wiz[C], wjx[C], wjy[C], wjz[C];
    real pp[NP][C];
    real h[HS][C];
    real ra[C], rb[C];
    real fx[C], fy[C], fz[C], nx[C], ny[C], nz[C];  // force on a; n x F_t
    real mx[MC], my[MC], mz[MC];                    // rolling and twisting torque on a (rolling laws)
    int pair[C];
    int rows[rows_per_block], row_end[rows_per_block];
  };

  static int blocks(int n_local) { return (n_local + rows_per_block - 1) / rows_per_block; }

  static bool cpu_has_avx2() {
#if KDEM_PAIR_BLOCK_AVX2
    return __builtin_cpu_supports("avx2");
#else
    return false;
#endif
  }

  void operator()(const int b) const {
#if KDEM_PAIR_BLOCK_AVX2
    if (avx2) {
      block_avx2(b);
      return;
    }
#endif
    block(b);
  }

#if KDEM_PAIR_BLOCK_AVX2
  __attribute__((target("avx2"), noinline)) void block_avx2(const int b) const { block(b); }
  __attribute__((always_inline))
#endif
  inline void
  block(const int b) const {
    Scratch s;
    const int i0 = b * rows_per_block;
    const int i1 = i0 + rows_per_block < row.n_local ? i0 + rows_per_block : row.n_local;
    int nc = 0, nr = 0;
    for (int i = i0; i < i1; ++i) {
      const int len = row.offsets(i + 1) - row.offsets(i);
      if (len > C) {
        row(i);
        continue;
      }
      if (nc + len > C) {
        flush(s, nc, nr);
        nc = nr = 0;
      }
      nc = select(s, i, nc);
      s.rows[nr] = i;
      s.row_end[nr] = nc;
      ++nr;
    }
    flush(s, nc, nr);
  }

  // Pass 1 for row i: returns the new contact count.
#if KDEM_PAIR_BLOCK_AVX2
  __attribute__((always_inline))
#endif
  inline int
  select(Scratch& s, const int i, int nc) const {
    const Vec3 xi = load(row.x, i), vi = load(row.v, i), wi = load(row.w, i);
    const real ri = row.radius(i), mi = row.mass(i);
    const int mat_i = row.material(i);
    const tag_t ti = row.tag(i);
    for (int k = row.offsets(i); k < row.offsets(i + 1); ++k) {
      const int j = row.neighbors(k);
      const real rj = row.radius(j);
      const Vec3 d = xi - load(row.x, j);
      const real r2 = norm2(d);
      const real rsum = ri + rj;
      if (!(r2 < rsum * rsum)) {
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) row.hist(k, e) = 0;
        row.store_pair(k, Vec3{0, 0, 0}, Vec3{0, 0, 0});
        continue;
      }
      // sqrt(r2) == 0: PairKernel's coincident centres (pass 2 takes its +z normal)
      const int c = nc++;
      s.dx[c] = d.x;
      s.dy[c] = d.y;
      s.dz[c] = d.z;
      s.r2[c] = r2;
      s.a[c] = ti < row.tag(j) ? real(1) : real(0);
      s.ri[c] = ri;
      s.rj[c] = rj;
      s.mi[c] = mi;
      s.mj[c] = row.mass(j);
      s.vix[c] = vi.x;
      s.viy[c] = vi.y;
      s.viz[c] = vi.z;
      s.vjx[c] = row.v(j, 0);
      s.vjy[c] = row.v(j, 1);
      s.vjz[c] = row.v(j, 2);
      s.wix[c] = wi.x;
      s.wiy[c] = wi.y;
      s.wiz[c] = wi.z;
      s.wjx[c] = row.w(j, 0);
      s.wjy[c] = row.w(j, 1);
      s.wjz[c] = row.w(j, 2);
      real pv[NP];
      std::memcpy(static_cast<void*>(pv), static_cast<const void*>(&row.params(mat_i, row.material(j))), sizeof pv);
      for (int e = 0; e < NP; ++e) s.pp[e][c] = pv[e];
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) s.h[e][c] = row.hist(k, e);
      s.pair[c] = k;
    }
    return nc;
  }

  // Pass 2 (the loop the compiler vectorises) and pass 3.
#if KDEM_PAIR_BLOCK_AVX2
  __attribute__((always_inline))
#endif
  inline void
  flush(Scratch& s, const int nc, const int nr) const {
    const real dt = row.dt;
    for (int c = 0; c < nc; ++c) {
      const bool row_is_a = s.a[c] > real(0);
      Vec3 d{s.dx[c], s.dy[c], s.dz[c]};
      if (!row_is_a) d = -d;  // d = x_a - x_b
      const real r = math::sqrt(s.r2[c]);
      if (r == real(0)) d = Vec3{0, 0, 1};
      const real ra = row_is_a ? s.ri[c] : s.rj[c], rb = row_is_a ? s.rj[c] : s.ri[c];
      const real ma = row_is_a ? s.mi[c] : s.mj[c], mb = row_is_a ? s.mj[c] : s.mi[c];
      const Vec3 vi{s.vix[c], s.viy[c], s.viz[c]}, vj{s.vjx[c], s.vjy[c], s.vjz[c]};
      const Vec3 wi{s.wix[c], s.wiy[c], s.wiz[c]}, wj{s.wjx[c], s.wjy[c], s.wjz[c]};
      const real rr = r > real(0) ? r : real(1);
      ContactGeometry g = make_pair_geometry(d, rr, ra, rb, ma, mb, row_is_a ? vi : vj, row_is_a ? vj : vi,
                                             row_is_a ? wi : wj, row_is_a ? wj : wi);
      g.r = r;
      g.delta = ra + rb - r;
      if constexpr (Law::has_rolling) add_rotation_geometry(g, row_is_a ? wi : wj, row_is_a ? wj : wi, ra, rb, ma, mb);
      real pv[NP];
      for (int e = 0; e < NP; ++e) pv[e] = s.pp[e][c];
      Params pp;
      std::memcpy(static_cast<void*>(&pp), static_cast<const void*>(pv), sizeof pv);
      real h[HS];
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) h[e] = s.h[e][c];
      const ContactForce cf = Law::compute(pp, g, dt, h);
      if constexpr (H > 0)
        for (int e = 0; e < H; ++e) s.h[e][c] = h[e];
      const Vec3 nxft = cross(g.n, cf.tangential);
      s.ra[c] = ra;
      s.rb[c] = rb;
      s.fx[c] = cf.force.x;
      s.fy[c] = cf.force.y;
      s.fz[c] = cf.force.z;
      s.nx[c] = nxft.x;
      s.ny[c] = nxft.y;
      s.nz[c] = nxft.z;
      if constexpr (Law::has_rolling) {
        s.mx[c] = cf.moment.x;
        s.my[c] = cf.moment.y;
        s.mz[c] = cf.moment.z;
      }
    }
    int c = 0;
    for (int q = 0; q < nr; ++q) {
      const int i = s.rows[q];
      Vec3 fi, ti_acc;
      for (; c < s.row_end[q]; ++c) {
        const int k = s.pair[c];
        if constexpr (H > 0)
          for (int e = 0; e < H; ++e) row.hist(k, e) = s.h[e][c];
        const Vec3 force_a{s.fx[c], s.fy[c], s.fz[c]};
        const Vec3 nxft{s.nx[c], s.ny[c], s.nz[c]};
        Vec3 tau_a = -s.ra[c] * nxft;
        Vec3 tau_b = -s.rb[c] * nxft;
        if constexpr (Law::has_rolling) {
          const Vec3 m{s.mx[c], s.my[c], s.mz[c]};
          tau_a += m;
          tau_b -= m;
        }
        if (s.a[c] > real(0)) {
          fi += force_a;
          ti_acc += tau_a;
          row.store_pair(k, -force_a, tau_b);
        } else {
          fi -= force_a;
          ti_acc += tau_b;
          row.store_pair(k, force_a, tau_a);
        }
      }
      add_to(row.f, i, fi);
      add_to(row.torque, i, ti_acc);
    }
  }
};

// Whether PairStage<Law, Bonded, Audit> can run PairBlockKernel on this build's execution space.
template <bool Bonded, bool Audit>
constexpr bool pair_block_kernel_used() {
  return !Bonded && !Audit && Kokkos::SpaceAccessibility<ExecSpace, Kokkos::HostSpace>::accessible;
}

// Which kernel the unbonded, unaudited pair stages run on a host backend (process-wide, host
// only): automatic = PairBlockKernel, AVX2 where the CPU has it; row = PairKernel; block_sse2 =
// PairBlockKernel without the AVX2 copy. All three give bit-identical results; the choice exists
// so that tests (test_pair_block_kernel) and benchmarks can compare them.
enum class PairKernelChoice { automatic, row, block_sse2 };
inline PairKernelChoice& pair_kernel_choice() {
  static PairKernelChoice choice = PairKernelChoice::automatic;
  return choice;
}

template <class Law, bool Bonded, bool Audit>
void PairStage<Law, Bonded, Audit>::apply(Simulation& sim) {
  auto& p = sim.particles();
  const auto& list = sim.neighbors();
  PairKernel<Law, Bonded, Audit> kernel{p.x,
                                        p.v,
                                        p.w,
                                        p.f,
                                        p.torque,
                                        buffer_,
                                        p.radius,
                                        p.mass,
                                        p.material,
                                        p.tag,
                                        list.offsets,
                                        list.neighbors,
                                        history_.values,
                                        params_,
                                        p.n_local,
                                        sim.increment_dt(),
                                        {}};
  if constexpr (Bonded) kernel.bond = this->kernel_data(sim);
  const std::string label = std::string("kdem::contact::pair_") + Law::name + (Bonded ? "_bonded" : "");
  if constexpr (Audit) {
    // This evaluation's sums land in audit_step_ (device memory: no host synchronisation); the
    // stored energies are those of this evaluation, the dissipated ones accumulate.
    if (p.n_local > 0)
      Kokkos::parallel_reduce(label, Kokkos::RangePolicy<ExecSpace>(0, p.n_local),
                              PairAuditKernel<Law, Bonded>{audit_slot_count, kernel}, audit_step_);
    else
      Kokkos::deep_copy(audit_step_, 0.0);
    const auto audit = audit_, step = audit_step_;
    Kokkos::parallel_for(
        "kdem::contact::pair_audit_accumulate", Kokkos::RangePolicy<ExecSpace>(0, audit_slot_count),
        KOKKOS_LAMBDA(const int k) { audit(k) = (k < audit_stored_slots ? 0.0 : audit(k)) + step(k); });
  } else {
    bool row_kernel = true;
    if constexpr (pair_block_kernel_used<Bonded, Audit>()) {
      const PairKernelChoice choice = pair_kernel_choice();
      if (choice != PairKernelChoice::row) {
        row_kernel = false;
        static const bool cpu_avx2 = PairBlockKernel<Law>::cpu_has_avx2();
        const PairBlockKernel<Law> block{kernel, cpu_avx2 && choice == PairKernelChoice::automatic};
        Kokkos::parallel_for(label, Kokkos::RangePolicy<ExecSpace>(0, PairBlockKernel<Law>::blocks(p.n_local)), block);
      }
    }
    if (row_kernel) Kokkos::parallel_for(label, Kokkos::RangePolicy<ExecSpace>(0, p.n_local), kernel);
  }

  const auto f = p.f, t = p.torque;
  const auto buf = buffer_;
  const auto coffs = list.col_offsets, cpairs = list.col_pairs;
  Kokkos::parallel_for(
      "kdem::contact::pair_gather", Kokkos::RangePolicy<ExecSpace>(0, p.n_local), KOKKOS_LAMBDA(const int j) {
        Vec3 fj, tj;
        for (int c = coffs(j); c < coffs(j + 1); ++c) {
          const int k = cpairs(c);
          fj += Vec3{buf(k, 0), buf(k, 1), buf(k, 2)};
          tj += Vec3{buf(k, 3), buf(k, 4), buf(k, 5)};
        }
        add_to(f, j, fj);
        add_to(t, j, tj);
      });
}

template <class Law, bool Bonded, bool Audit>
ContactStats PairStage<Law, Bonded, Audit>::stats(const Simulation& sim) const {
  ContactStats out;
  const OverlapExtremes e = sim.overlap_extremes();  // kept for the row: the overlap check's pass
  out.max_overlap = e.max_overlap;
  out.max_overlap_ratio = e.max_overlap_ratio;
  // Where the row measures the contact network anyway, its contact count; else a count pass.
  // Totals over ranks: a straddling pair counted 1/2 by each of its two owners.
  if (sim.wants_contact_network()) {
    out.contacts = sim.comm().sum(contact_network(sim).fabric.contacts);
    return out;
  }
  const auto& p = sim.particles();
  const auto& list = sim.neighbors();
  const auto x = p.x;
  const auto radius = p.radius;
  const auto offs = list.offsets, nbrs = list.neighbors;
  const int n_local = p.n_local;
  double contacts = 0;
  Kokkos::parallel_reduce(
      "kdem::contact::pair_stats_count", Kokkos::RangePolicy<ExecSpace>(0, n_local),
      KOKKOS_LAMBDA(const int i, double& c) {
        for (int k = offs(i); k < offs(i + 1); ++k) {
          const int j = nbrs(k);
          if (radius(i) + radius(j) - norm(load(x, i) - load(x, j)) > real(0)) c += j < n_local ? 1.0 : 0.5;
        }
      },
      contacts);
  out.contacts = sim.comm().sum(contacts);
  return out;
}

}  // namespace kdem
