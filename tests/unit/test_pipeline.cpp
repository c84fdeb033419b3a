// The step pipeline: conservation laws, rebuild-invariance (bitwise), history carried over
// rebuilds. Uses the Hooke law directly so these tests depend on core + the pair kernel only.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "core/simulation.hpp"
#include "tests/support/hooke_stage.hpp"

using namespace kdem;

namespace {

using test::hooke_stage;

// A jittered cubic lattice with overlaps and random velocities/spins: many contacts at once.
GrainSet jittered_lattice(int per_side, real spacing, real radius, unsigned seed, real offset) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(per_side * per_side * per_side));
  int n = 0;
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b)
      for (int c = 0; c < per_side; ++c, ++n) {
        g.x[n] = offset + (a + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.y[n] = offset + (b + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.z[n] = offset + (c + 0.5) * spacing + 0.05 * spacing * u(rng);
        g.radius[n] = radius * (1 + 0.05 * u(rng));
        g.vx[n] = 0.1 * u(rng);
        g.vy[n] = 0.1 * u(rng);
        g.vz[n] = 0.1 * u(rng);
        g.wx[n] = 10 * u(rng);
        g.wy[n] = 10 * u(rng);
        g.wz[n] = 10 * u(rng);
        g.tag[n] = n;
      }
  return g;
}

struct Totals {
  Vec3 momentum;
  double ke = 0;
};

Totals totals(const Simulation& sim) {
  const auto& p = sim.particles();
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), p.v);
  auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), p.mass);
  Totals t;
  for (int i = 0; i < p.n_local; ++i) {
    t.momentum += m(i) * Vec3{v(i, 0), v(i, 1), v(i, 2)};
  }
  t.ke = sim.kinetic_energy();
  return t;
}

std::unique_ptr<Simulation> lattice_sim(bool periodic, bool damped, real skin, int tag_stride = 1) {
  DomainSettings ds;
  const int per_side = 8;
  const real spacing = 1.9e-3, radius = 1e-3;
  const real L = per_side * spacing;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {periodic, periodic, periodic};
  if (!periodic) {
    // A closed box larger than the sample, so no grain leaves it during the test.
    ds.lo = {-L, -L, -L};
    ds.hi = {2 * L, 2 * L, 2 * L};
  }
  RunSettings rs;
  rs.dt = 1e-6;
  rs.skin = skin;
  auto sim = std::make_unique<Simulation>(ds, rs);
  GrainSet g = jittered_lattice(per_side, spacing, radius, 7, 0.0);
  for (auto& t : g.tag) t = t * tag_stride + (tag_stride > 1 ? 3 : 0);
  load_grains(sim->particles(), g, {2500.0});
  // Undamped and frictionless: the only forces are the conservative normal springs.
  sim->add_stage(damped ? hooke_stage(2e5, 1e5, 5e3, 2e3, 0.5) : hooke_stage(2e5, 1e5, 0, 0, 0.0));
  return sim;
}

// Compare a per-grain field of two runs grain by grain (by tag: grains are reordered
// spatially at rebuilds, so local indices differ between runs that rebuilt at other steps).
template <class V>
bool bitwise_equal(const Simulation& a, const Simulation& b, V Particles::*field) {
  auto ha = Kokkos::create_mirror_view_and_copy(HostSpace(), a.particles().*field);
  auto hb = Kokkos::create_mirror_view_and_copy(HostSpace(), b.particles().*field);
  auto ta = Kokkos::create_mirror_view_and_copy(HostSpace(), a.particles().tag);
  auto tb = Kokkos::create_mirror_view_and_copy(HostSpace(), b.particles().tag);
  const int n = a.particles().n_local;
  if (n != b.particles().n_local) return false;
  std::vector<int> ia(n), ib(n);
  for (int i = 0; i < n; ++i) ia[i] = ib[i] = i;
  std::sort(ia.begin(), ia.end(), [&](int p, int q) { return ta(p) < ta(q); });
  std::sort(ib.begin(), ib.end(), [&](int p, int q) { return tb(p) < tb(q); });
  for (int k = 0; k < n; ++k) {
    if (ta(ia[k]) != tb(ib[k])) return false;
    for (int d = 0; d < 3; ++d)
      if (std::memcmp(&ha(ia[k], d), &hb(ib[k], d), sizeof(real)) != 0) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("linear and angular momentum are conserved to round-off", "[pipeline]") {
  auto sim = lattice_sim(true, true, 0.0);
  sim->setup();
  const Totals before = totals(*sim);
  sim->run(400);
  const Totals after = totals(*sim);
  const real scale = std::sqrt(2 * before.ke * 0.01);  // |p| scale ~ sqrt(2 m KE)
  for (int d = 0; d < 3; ++d) REQUIRE(std::abs(after.momentum[d] - before.momentum[d]) < 1e-12 * scale);
  // Things happened: the released overlaps set the grains moving.
  REQUIRE(after.ke > 10 * before.ke);
  REQUIRE(sim->rebuild_count() > 1);
}

TEST_CASE("rebuild frequency does not change the trajectory (bitwise)", "[pipeline]") {
  for (bool periodic : {false, true}) {
    INFO("periodic " << periodic);
    auto a = lattice_sim(periodic, true, 2e-4);
    auto b = lattice_sim(periodic, true, 2e-4);
    const int steps = 300;
    a->run(steps);
    for (int s = 0; s < steps; ++s) {
      b->request_rebuild();
      b->step();
    }
    REQUIRE(b->rebuild_count() > a->rebuild_count());
    if (!periodic) {
      // Closed box: no grain wraps, so the sequence of floating-point operations is identical.
      REQUIRE(bitwise_equal(*a, *b, &Particles::x));
      REQUIRE(bitwise_equal(*a, *b, &Particles::v));
      REQUIRE(bitwise_equal(*a, *b, &Particles::w));
    } else {
      // A periodic wrap happens at a rebuild, and x - L rounds: agreement to round-off (the
      // total kinetic energy, which does not depend on the grains' order).
      const double ka = a->kinetic_energy(), kb = b->kinetic_energy();
      REQUIRE(std::abs(ka - kb) <= 1e-9 * ka);
    }
  }
}

TEST_CASE("history carried through the grains or through the hash map: the same run (bitwise)", "[pipeline]") {
  // PairState::remap searches the old entries through the grains when the owned tags are
  // compact (tags 0 .. 511 here) and through a hash map of the keys otherwise (tags 16 n + 3:
  // range 8,177 > 4 x 512 + 4,096). Same grains, same tag order, a rebuild at every step, with
  // friction (tangential history) and, periodic, ghost pairs held under both keys. And remap
  // itself, on both paths: a bag of the current entries under reversed keys is found
  // (the reversed-key search), and where the bag also holds an entry under its own key with
  // other (negated) values, that one wins (the forward search first).
  auto check_remap = [](Simulation* sim) {
    const PairState& cur = sim->find_stage<PairStage<HookeLaw>>()->history();
    auto hk = Kokkos::create_mirror_view_and_copy(HostSpace(), cur.keys);
    auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), cur.values);
    const int n = cur.entries(), w = cur.width();
    int nonzero = 0;
    std::vector<pair_key_t> rev_keys, both_keys;
    std::vector<real> rev_vals, both_vals;
    std::vector<pair_key_t> own(hk.data(), hk.data() + n);
    std::sort(own.begin(), own.end());
    for (int k = 0; k < n; ++k) {
      bool nz = false;
      for (int e = 0; e < w; ++e) nz = nz || hv(k, e) != 0;
      nonzero += nz;
      // A pair held under both keys (a ghost pair of the periodic box: each owner's entry, equal
      // to round-off) keeps its own key: reversed, the two entries would trade places.
      const bool held_twice = std::binary_search(own.begin(), own.end(), reverse_pair_key(hk(k)));
      rev_keys.push_back(held_twice ? hk(k) : reverse_pair_key(hk(k)));
      for (int e = 0; e < w; ++e) rev_vals.push_back(hv(k, e));
      if (held_twice) continue;
      both_keys.push_back(reverse_pair_key(hk(k)));
      for (int e = 0; e < w; ++e) both_vals.push_back(-hv(k, e));
    }
    for (int k = 0; k < n; ++k) {
      both_keys.push_back(hk(k));
      for (int e = 0; e < w; ++e) both_vals.push_back(hv(k, e));
    }
    REQUIRE(nonzero > 100);
    for (int variant = 0; variant < 2; ++variant) {
      PairState ps(w);
      if (variant == 0)
        ps.assign(rev_keys, rev_vals);
      else
        ps.assign(both_keys, both_vals);
      ps.remap(sim->neighbors(), sim->particles());
      REQUIRE(ps.carried() == nonzero);
      auto pv = Kokkos::create_mirror_view_and_copy(HostSpace(), ps.values);
      int differing = 0;
      for (int k = 0; k < n; ++k)
        for (int e = 0; e < w; ++e)
          if (std::memcmp(&pv(k, e), &hv(k, e), sizeof(real)) != 0) ++differing;
      REQUIRE(differing == 0);
    }
  };
  for (bool periodic : {false, true}) {
    INFO("periodic " << periodic);
    auto a = lattice_sim(periodic, true, 2e-4, 1);
    auto b = lattice_sim(periodic, true, 2e-4, 16);
    long carried_a = 0, carried_b = 0;
    for (int s = 0; s < 200; ++s) {
      a->request_rebuild();
      b->request_rebuild();
      a->step();
      b->step();
      carried_a += a->find_stage<PairStage<HookeLaw>>()->history().carried();
      carried_b += b->find_stage<PairStage<HookeLaw>>()->history().carried();
      if (s == 5) {
        check_remap(a.get());
        check_remap(b.get());
      }
    }
    REQUIRE(carried_a > 1000);
    REQUIRE(carried_a == carried_b);
    for (auto field : {&Particles::x, &Particles::v, &Particles::w}) {
      auto ha = Kokkos::create_mirror_view_and_copy(HostSpace(), a->particles().*field);
      auto hb = Kokkos::create_mirror_view_and_copy(HostSpace(), b->particles().*field);
      auto ta = Kokkos::create_mirror_view_and_copy(HostSpace(), a->particles().tag);
      auto tb = Kokkos::create_mirror_view_and_copy(HostSpace(), b->particles().tag);
      const int n = a->particles().n_local;
      REQUIRE(n == b->particles().n_local);
      std::vector<int> ia(n), ib(n);
      for (int i = 0; i < n; ++i) ia[i] = ib[i] = i;
      std::sort(ia.begin(), ia.end(), [&](int p, int q) { return ta(p) < ta(q); });
      std::sort(ib.begin(), ib.end(), [&](int p, int q) { return tb(p) < tb(q); });
      int differing = 0;
      for (int k = 0; k < n; ++k) {
        REQUIRE(tb(ib[k]) == 16 * ta(ia[k]) + 3);
        for (int d = 0; d < 3; ++d)
          if (std::memcmp(&ha(ia[k], d), &hb(ib[k], d), sizeof(real)) != 0) ++differing;
      }
      REQUIRE(differing == 0);
    }
  }
}

TEST_CASE("tangential history survives a forced rebuild mid-contact", "[pipeline]") {
  // Two grains pressed together and sheared: grain 1 slides along x at constant speed.
  auto make = [] {
    DomainSettings ds;
    ds.lo = {-0.1, -0.1, -0.1};
    ds.hi = {0.1, 0.1, 0.1};
    RunSettings rs;
    rs.dt = 1e-6;
    rs.skin = 1e-3;
    auto sim = std::make_unique<Simulation>(ds, rs);
    GrainSet g;
    g.resize(2);
    g.radius = {0.01, 0.01};
    g.x = {0.0, 0.0};
    g.y = {0.0, 0.0};
    g.z = {0.0, 0.0199};
    g.tag = {0, 1};
    load_grains(sim->particles(), g, {2500.0});
    GroupMotion fixed{"A", 0, true, {0, 0, 0}, true, {0, 0, 0}};
    sim->add_group(fixed, {0});
    GroupMotion slide{"B", 0, true, {0.01, 0, 0}, true, {0, 0, 0}};
    sim->add_group(slide, {1});
    sim->add_stage(hooke_stage(1e6, 5e5, 0, 0, 10.0));  // friction high: no sliding limit
    return sim;
  };
  auto a = make();
  auto b = make();
  a->run(200);
  b->run(100);
  b->request_rebuild();
  b->run(100);
  REQUIRE(b->rebuild_count() == a->rebuild_count() + 1);
  auto* stage = b->find_stage<PairStage<HookeLaw>>();
  REQUIRE(stage != nullptr);
  REQUIRE(stage->history().carried() == 1);
  auto ha = Kokkos::create_mirror_view_and_copy(HostSpace(), a->find_stage<PairStage<HookeLaw>>()->history().values);
  auto hb = Kokkos::create_mirror_view_and_copy(HostSpace(), stage->history().values);
  // Shear displacement after 200 steps of 0.01 m/s at dt 1e-6: 2e-6 m along x (canonical: grain 0 is i).
  REQUIRE(ha(0, 0) == Catch::Approx(-2e-6).epsilon(1e-6));
  REQUIRE(hb(0, 0) == ha(0, 0));
  REQUIRE(hb(0, 1) == ha(0, 1));
  REQUIRE(hb(0, 2) == ha(0, 2));
}

TEST_CASE("undamped elastic system: energy drift is bounded", "[pipeline]") {
  auto sim = lattice_sim(true, false, 0.0);
  auto energy = [](Simulation& s) {
    // Kinetic + elastic (1/2 kn delta^2 + 1/2 kt |s|^2) energy of the Hooke contacts.
    const auto& p = s.particles();
    const auto& list = s.neighbors();
    auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
    auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), list.offsets);
    auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), list.neighbors);
    auto hist = Kokkos::create_mirror_view_and_copy(HostSpace(), s.find_stage<PairStage<HookeLaw>>()->history().values);
    double e = s.kinetic_energy();
    for (int i = 0; i < p.n_local; ++i)
      for (int k = off(i); k < off(i + 1); ++k) {
        const int j = nb(k);
        const Vec3 d{x(i, 0) - x(j, 0), x(i, 1) - x(j, 1), x(i, 2) - x(j, 2)};
        const double delta = r(i) + r(j) - norm(d);
        if (delta <= 0) continue;
        const double w = j < p.n_local ? 1.0 : 0.5;
        e += w * (0.5 * 2e5 * delta * delta +
                  0.5 * 1e5 * (hist(k, 0) * hist(k, 0) + hist(k, 1) * hist(k, 1) + hist(k, 2) * hist(k, 2)));
      }
    return e;
  };
  sim->setup();
  const double e0 = energy(*sim);
  double worst = 0;
  for (int block = 0; block < 10; ++block) {
    sim->run(200);
    worst = std::max(worst, std::abs(energy(*sim) - e0) / e0);
  }
  // Velocity Verlet at dt ~ 1/40 of the contact period: fluctuations well below 1 %.
  REQUIRE(worst < 0.01);
}
