// The membrane over MPI: the same membrane-confined sample on this run's ranks and on
// one rank (every rank also runs the serial reference with Comm::self()) gives the same thermo
// row to round-off: membrane force per side, faces, boundary grains, and the average stress
// (stress_xx .. mean_stress, sample_volume). ctest runs this program on 1, 2 and 4 ranks; the
// block straddles every sub-domain face, so membrane cells are cut by sub-domain faces and the
// reach limit (the seed's distx/y/z) keeps inner faces out.
//
// The second case is a sparse sample (grain spacing ~5 diameters, so a cell is ~2.5 ghost widths
// across): boundary cells at inner sub-domain faces have certificate balls far beyond the ghost
// layer, and the cells computed from the known grains alone are wrong. The stage completes them
// from the grains gathered inside their balls (boundary/grain_gather.hpp); per-grain membrane
// area vectors, the boundary set and the side forces must equal the one-rank run's.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "boundary/grain_gather.hpp"
#include "boundary/membrane_stage.hpp"
#include "boundary/sample_stress.hpp"
#include "core/simulation.hpp"
#include "tests/support/hooke_stage.hpp"

using namespace kdem;

namespace {

// n^3 grains on a jittered cubic lattice of spacing a (jitter +-jitter a, radii r0 (1 +- spread),
// velocities +-v per component), in a box `margin` beyond the lattice, Hooke pairs, the membrane m.
struct Sample {
  int n;
  real a, jitter, r0, spread, v, margin;
  unsigned seed;
  MembraneSettings m;
  bool stress;        // also the average-stress stage
  real extend_x = 0;  // the box reaches this much farther in +x (ranks without grains)
};

std::unique_ptr<Simulation> make_sample(const Sample& c, const Comm& comm) {
  const int n = c.n;
  const real a = c.a;
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(n * n * n));
  int k = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) {
        g.x[k] = (i + 0.5) * a + c.jitter * a * u(rng);
        g.y[k] = (j + 0.5) * a + c.jitter * a * u(rng);
        g.z[k] = (l + 0.5) * a + c.jitter * a * u(rng);
        g.radius[k] = c.r0 * (1.0 + c.spread * u(rng));
        g.vx[k] = c.v * u(rng);
        g.vy[k] = c.v * u(rng);
        g.vz[k] = c.v * u(rng);
        g.tag[k] = k;
      }
  DomainSettings ds;
  ds.lo = {-c.margin, -c.margin, -c.margin};
  ds.hi = {n * a + c.margin + c.extend_x, n * a + c.margin, n * a + c.margin};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 2e-7;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(5e4, 2e4, 2e3, 1e3, 0.5));
  MembraneSettings m = c.m;
  m.container_auto = true;
  m.where = "test";
  sim->add_stage(make_membrane_stage(m));
  if (c.stress) sim->add_stage(make_sample_stress_stage());
  return sim;
}

// 9^3 grains, lattice spacing 1 mm, radii 0.49..0.52 mm: overlapping neighbours.
std::unique_ptr<Simulation> make_block(const Comm& comm) {
  Sample c{9, 1.0e-3, 0.05, 0.5e-3, 0.03, 0.05, 3e-3, 7, MembraneSettings{}, true};
  c.m.pressure[0] = {MembranePressure::Kind::value, 2.0e4, ""};
  c.m.pressure[1] = {MembranePressure::Kind::expression, 0, "1.5e4 + 1e9 * time"};
  c.m.pressure[2] = {MembranePressure::Kind::value, 1.0e4, ""};
  c.m.reach = {2.2e-3, 2.2e-3, 2.2e-3};
  c.m.update_every = 3;
  return make_sample(c, comm);
}

void require_close(double a, double b, double rel, const std::string& what, long step) {
  INFO(what << " at step " << step << ": " << a << " vs " << b);
  REQUIRE(std::abs(a - b) <= rel * std::max(std::abs(a), std::abs(b)) + 1e-300);
}

}  // namespace

TEST_CASE("membrane forces and the average stress agree with the one-rank run", "[mpi][membrane]") {
  auto par = make_block(Comm::world());
  auto ref = make_block(Comm::self());
  bool some_force = false;
  long uncertified = 0, recomputed = 0, gathered = 0;
  for (int block = 0; block <= 8; ++block) {
    if (block > 0) {
      par->run(10);
      ref->run(10);
    }
    const ThermoValues a = par->thermo_values();
    const ThermoValues b = ref->thermo_values();
    REQUIRE(a.size() == b.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      REQUIRE(a[k].first == b[k].first);
      require_close(a[k].second, b[k].second, 1e-10, a[k].first, par->current_step());
      if (a[k].first == "membrane_xhi_force" && a[k].second > 0) some_force = true;
    }
    const auto* mp = par->find_stage<MembraneStage>();
    const auto* mr = ref->find_stage<MembraneStage>();
    REQUIRE(mp->faces() == mr->faces());
    REQUIRE(mp->boundary_grains() == mr->boundary_grains());
    // (Cells whose certificate ball leaves the ghost layer are recomputed from gathered grains.)
    uncertified = std::max(uncertified, mp->uncertified_cells());
    recomputed = std::max(recomputed, mp->recomputed_cells());
    gathered = std::max(gathered, mp->gathered_grains());
    require_close(mp->sample_volume(), mr->sample_volume(), 1e-10, "sample_volume", par->current_step());
    for (int c = 0; c < 3; ++c) {
      require_close(mp->net_force()[c] + 1.0, mr->net_force()[c] + 1.0, 1e-10, "net force", par->current_step());
    }
  }
  REQUIRE(some_force);
  if (Comm::world().rank() == 0)
    std::printf(
        "membrane on %d ranks: thermo = one-rank run to 1e-10 over 80 steps; first cells recomputed (max) %ld, "
        "second cells %ld, grains gathered %ld (of 729)\n",
        Comm::world().size(), uncertified, recomputed, gathered);
}

namespace {

// 7^3 grains, spacing 1 mm, jitter +-0.25 mm, radii 0.1 .. 0.2 mm: no contacts at first.
std::unique_ptr<Simulation> make_sparse(const Comm& comm) {
  Sample c{7, 1.0e-3, 0.25, 0.15e-3, 0.33, 0.2, 1e-3, 11, MembraneSettings{}, false};
  c.m.pressure[0] = {MembranePressure::Kind::value, 2.0e4, ""};
  c.m.pressure[1] = {MembranePressure::Kind::value, 1.5e4, ""};
  c.m.pressure[2] = {MembranePressure::Kind::value, 1.0e4, ""};
  c.m.reach = {1.6e-3, 1.6e-3, 1.6e-3};
  c.m.update_every = 4;
  return make_sample(c, comm);
}

// Membrane area vectors (9 per grain, aux "membrane:area") of all ranks, by tag.
std::vector<double> area_by_tag(Simulation& sim, std::size_t n_all) {
  auto& p = sim.particles();
  int col = -1;
  for (const auto& f : p.aux_fields())
    if (f.first == "membrane:area") col = f.second;
  REQUIRE(col >= 0);
  std::vector<double> out(n_all * 9, 0.0);
  auto aux = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.aux);
  auto tag = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), p.tag);
  for (int i = 0; i < p.n_local; ++i)
    for (int c = 0; c < 9; ++c) out[static_cast<std::size_t>(tag(i)) * 9 + c] = aux(i, col + c);
  sim.comm().sum_in_place(out);
  return out;
}

}  // namespace

TEST_CASE("sparse sample: membrane cells beyond the ghost layer agree with the one-rank run", "[mpi][membrane]") {
  auto par = make_sparse(Comm::world());
  auto ref = make_sparse(Comm::self());
  const std::size_t n_all = 7 * 7 * 7;
  long uncertified = 0, recomputed = 0, gathered = 0;
  for (int block = 0; block <= 3; ++block) {
    if (block > 0) {
      par->run(6);
      ref->run(6);
    } else {
      par->setup();
      ref->setup();
    }
    const auto* mp = par->find_stage<MembraneStage>();
    const auto* mr = ref->find_stage<MembraneStage>();
    const auto a = area_by_tag(*par, n_all), b = area_by_tag(*ref, n_all);
    double scale = 0;
    for (const double v : b) scale = std::max(scale, std::abs(v));
    REQUIRE(scale > 0);
    long boundary_a = 0, boundary_b = 0, worst_tag = -1;
    double worst = 0;
    for (std::size_t t = 0; t < n_all; ++t) {
      bool on_a = false, on_b = false;
      for (int c = 0; c < 9; ++c) {
        const double x = a[t * 9 + c], y = b[t * 9 + c];
        on_a = on_a || x != 0;
        on_b = on_b || y != 0;
        if (std::abs(x - y) > worst) {
          worst = std::abs(x - y);
          worst_tag = static_cast<long>(t);
        }
      }
      INFO("grain " << t << " on the membrane: " << on_a << " here, " << on_b << " on one rank");
      REQUIRE(on_a == on_b);  // the same boundary set
      boundary_a += on_a;
      boundary_b += on_b;
    }
    INFO("step " << par->current_step() << ": largest per-grain area difference " << worst / scale
                 << " of the largest entry (grain " << worst_tag << ")");
    REQUIRE(worst <= 1e-10 * scale);
    REQUIRE(boundary_a == boundary_b);
    REQUIRE(mp->faces() == mr->faces());
    REQUIRE(mp->boundary_grains() == mr->boundary_grains());
    for (int s = 0; s < 6; ++s)
      require_close(mp->side_force(s), mr->side_force(s), 1e-10, "side force", par->current_step());
    require_close(mp->sample_volume(), mr->sample_volume(), 1e-10, "sample_volume", par->current_step());
    // The VTK membrane layer (recomputed cells included): per side, sum of a (n . e_s) over all
    // ranks' polygons = the projected area of the force path.
    {
      std::vector<double> pts;
      std::vector<std::vector<std::int64_t>> polys;
      std::vector<std::pair<std::string, std::vector<double>>> fields;
      REQUIRE(mp->vtk_polygons(*par, pts, polys, fields));
      std::vector<double> proj(6, 0.0);
      const auto& normal = fields[0].second;
      const auto& area = fields[1].second;
      const auto& side = fields[2].second;
      for (std::size_t q = 0; q < area.size(); ++q) {
        const int s = static_cast<int>(side[q]);
        proj[static_cast<std::size_t>(s)] += ((s % 2) ? 1.0 : -1.0) * area[q] * normal[3 * q + s / 2];
      }
      par->comm().sum_in_place(proj);
      for (int s = 0; s < 6; ++s)
        require_close(proj[static_cast<std::size_t>(s)], mp->projected_area(s), 1e-10, "VTK projected area",
                      par->current_step());
    }
    uncertified = std::max(uncertified, mp->uncertified_cells());
    recomputed = std::max(recomputed, mp->recomputed_cells());
    gathered = std::max(gathered, mp->gathered_grains());
  }
  // On several ranks the case must exercise the completion (else it tests nothing).
  if (Comm::world().size() > 1) REQUIRE(recomputed > 0);
  if (Comm::world().rank() == 0)
    std::printf(
        "sparse membrane on %d ranks: per-grain areas = one-rank run to 1e-10; first cells recomputed (max) "
        "%ld, second cells %ld, grains gathered %ld (of %zu)\n",
        Comm::world().size(), uncertified, recomputed, gathered, n_all);
}

TEST_CASE("ranks without any membrane grain take part in the membrane's collectives", "[mpi][membrane]") {
  // The sample fills the low end of a box 4x longer in x: on 2 and 4 ranks (sub-domains split in
  // x) some ranks hold no grain at all and must still join every update's exchanges.
  auto make = [](const Comm& comm) {
    Sample c{7, 1.0e-3, 0.25, 0.15e-3, 0.33, 0.2, 1e-3, 11, MembraneSettings{}, false, 27e-3};
    for (int d = 0; d < 3; ++d) c.m.pressure[d] = {MembranePressure::Kind::value, 2.0e4, ""};
    c.m.reach = {1.6e-3, 1.6e-3, 1.6e-3};
    c.m.update_every = 2;
    return make_sample(c, comm);
  };
  auto par = make(Comm::world());
  auto ref = make(Comm::self());
  par->run(8);
  ref->run(8);
  const auto* mp = par->find_stage<MembraneStage>();
  const auto* mr = ref->find_stage<MembraneStage>();
  REQUIRE(mp->updates() == mr->updates());
  REQUIRE(mp->faces() == mr->faces());
  REQUIRE(mp->boundary_grains() == mr->boundary_grains());
  for (int s = 0; s < 6; ++s)
    require_close(mp->side_force(s), mr->side_force(s), 1e-10, "side force", par->current_step());
  // (Some rank has no grain here when the box is split in x.)
  const std::int64_t fewest = par->comm().min(static_cast<std::int64_t>(par->particles().n_local));
  if (par->comm().rank() == 0)
    std::printf("membrane on %d ranks with a box 4x the sample: fewest grains on a rank %lld, faces %ld\n",
                par->comm().size(), static_cast<long long>(fewest), mp->faces());
}

TEST_CASE("the second cells' gather sends every grain whose centre or imaginary grain lies in a ball",
          "[mpi][membrane]") {
  // gather_grains_near(..., payload_imaginary = true) against a brute-force oracle: random grains
  // (x periodic, so images count too), a side mask per grain from its tag, random balls on every
  // rank; each rank must receive exactly the grain images whose centre or one of whose imaginary
  // grains x + 2 R e_s (s in the mask) lies inside one of its balls, each once, with its mask.
  // Many grains come in through their imaginary grains only (a gather that tests the centres
  // alone fails: checked).
  const Comm world = Comm::world();
  const int n = 600;
  const real L = 10e-3;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<real> u(0, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    g.x[k] = L * u(rng);
    g.y[k] = L * u(rng);
    g.z[k] = L * u(rng);
    g.radius[k] = 0.2e-3 + 0.6e-3 * u(rng);
    g.vx[k] = g.vy[k] = g.vz[k] = 0;
    g.tag[k] = k;
  }
  auto mask_of = [](long tag) { return static_cast<int>((tag * 37) % 64); };
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {true, false, false};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 1e-7;
  Simulation sim(ds, rs, world);
  load_grains(sim.particles(), g, {2500.0});
  sim.setup();
  const int nl = sim.particles().n_local;
  IntView payload("payload", static_cast<std::size_t>(std::max(nl, 1)));
  {
    const auto tag = sim.particles().tag;
    Kokkos::parallel_for(
        "test::gather_payload", Kokkos::RangePolicy<ExecSpace>(0, nl),
        KOKKOS_LAMBDA(const int i) { payload(i) = static_cast<int>((static_cast<long>(tag(i)) * 37) % 64); });
  }
  std::mt19937_64 brng(100 + static_cast<unsigned>(world.rank()));
  std::vector<GatherBall> balls(12);
  for (auto& b : balls) {
    for (int c = 0; c < 3; ++c) b.x[c] = L * (-0.1 + 1.2 * u(brng));
    b.r = 0.3e-3 + 0.9e-3 * u(brng);
  }
  const GatheredGrains got = gather_grains_near(sim, balls, payload, true);
  // Oracle.
  using Rec = std::array<double, 4>;  // x, y, z, mask
  std::vector<Rec> want, have;
  auto inside = [&](const double* q) {
    for (const auto& b : balls) {
      const double dx = q[0] - b.x[0], dy = q[1] - b.x[1], dz = q[2] - b.x[2];
      if (dx * dx + dy * dy + dz * dz <= b.r * b.r) return true;
    }
    return false;
  };
  long through_imaginary = 0;
  for (int k = 0; k < n; ++k)
    for (const real shift : {real(0), L, -L}) {
      const double pos[3] = {g.x[k] + shift, g.y[k], g.z[k]};
      const int m = mask_of(k);
      bool take = inside(pos);
      const bool by_centre = take;
      for (int s = 0; s < 6 && !take; ++s) {
        if (!((m >> s) & 1)) continue;
        const int d = s / 2;
        const real sign = (s % 2) ? real(1) : real(-1);
        double q[3];
        for (int c = 0; c < 3; ++c) q[c] = pos[c] + (c == d ? 2 * sign * g.radius[k] : real(0));
        take = inside(q);
      }
      if (take) want.push_back({pos[0], pos[1], pos[2], static_cast<double>(m)});
      if (take && !by_centre) ++through_imaginary;
    }
  for (int q = 0; q < got.n; ++q)
    have.push_back({got.x[3 * q], got.x[3 * q + 1], got.x[3 * q + 2], static_cast<double>(got.payload[q])});
  std::sort(want.begin(), want.end());
  std::sort(have.begin(), have.end());
  INFO("rank " << world.rank() << ": expected " << want.size() << " grain images (" << through_imaginary
               << " through their imaginary grains only), received " << have.size());
  REQUIRE(have == want);
  REQUIRE(through_imaginary > 0);
  const long total = world.sum(static_cast<std::int64_t>(through_imaginary));
  if (world.rank() == 0)
    std::printf(
        "gather with imaginary grains on %d ranks: = brute force; %ld grain images through their imaginary "
        "grains only\n",
        world.size(), total);
}

TEST_CASE("a cell that gives up at the known distance is flagged as uncertified, the others are unchanged",
          "[mpi][membrane]") {
  // TessellationInput::give_up (the membrane's ghost cells): a partial point set (the points of
  // x < 6.3 out of a polydisperse 10^3 box, known region x <= 6), every cell given up at its
  // distance to x = 6. The cells that do not give up must equal the full computation bit for bit,
  // and find_uncertified must flag every cell that gave up and every cell it flags without
  // give_up (a given-up cell reported with a small rho, e.g. 0, fails: checked). It may flag a
  // few more (a cell's rho is an upper bound while it is being clipped, so a cell can give up
  // that its final certificate would just have kept): safe, those cells are only recomputed (the
  // membrane: a ghost's imaginary grains are treated as unknown). (No communication.)
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<real> u(0, 1);
  std::vector<real> hx, hr;
  for (int k = 0; k < 4000; ++k) {
    const real px = 10 * u(rng), py = 10 * u(rng), pz = 10 * u(rng), r = 0.1 + 0.4 * u(rng);
    if (px >= 6.3) continue;
    hx.insert(hx.end(), {px, py, pz});
    hr.push_back(r);
  }
  const int n = static_cast<int>(hr.size());
  VecView x("x", static_cast<std::size_t>(n));
  RealView radius("r", static_cast<std::size_t>(n));
  RealView gu("give_up", static_cast<std::size_t>(n));
  {
    auto mx = Kokkos::create_mirror_view(x);
    auto mr = Kokkos::create_mirror_view(radius);
    auto mg = Kokkos::create_mirror_view(gu);
    for (int k = 0; k < n; ++k) {
      for (int c = 0; c < 3; ++c) mx(k, c) = hx[static_cast<std::size_t>(3 * k + c)];
      mr(k) = hr[static_cast<std::size_t>(k)];
      mg(k) = std::max(6.0 - mx(k, 0), std::numeric_limits<double>::min());
    }
    Kokkos::deep_copy(x, mx);
    Kokkos::deep_copy(radius, mr);
    Kokkos::deep_copy(gu, mg);
  }
  TessellationInput in;
  in.x = x;
  in.radius = radius;
  in.n_points = n;
  in.n_cells = n;
  in.lo = {0, 0, 0};
  in.hi = {10, 10, 10};
  TessellationOptions opt;
  LaguerreTessellator tess;
  Tessellation full, limited;
  tess.compute(in, opt, full);
  in.give_up = gu;
  tess.compute(in, opt, limited);
  const real inf = std::numeric_limits<real>::infinity();
  const std::array<real, 3> klo{-inf, -inf, -inf}, khi{6, inf, inf};
  const auto uf = find_uncertified(full, IntView(), n, x, radius, klo, khi, 0.5);
  const auto ul = find_uncertified(limited, IntView(), n, x, radius, klo, khi, 0.5);
  auto h = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v); };
  const auto sf = h(full.status), sl = h(limited.status);
  const auto vf = h(full.volume), vl = h(limited.volume), rf = h(full.rho), rl = h(limited.rho);
  const auto df = h(full.sides), dl = h(limited.sides);
  int gave_up = 0;
  for (int k = 0; k < n; ++k) {
    if (sl(k) & cell_gave_up) {
      ++gave_up;
      continue;
    }
    INFO("cell " << k);
    REQUIRE(sl(k) == sf(k));
    REQUIRE(vl(k) == vf(k));
    REQUIRE(rl(k) == rf(k));
    REQUIRE(dl(k) == df(k));
  }
  std::vector<int> flagged_l(static_cast<std::size_t>(n), 0);
  for (const auto& c : ul) flagged_l[static_cast<std::size_t>(c.k)] = 1;
  for (int k = 0; k < n; ++k)
    if (sl(k) & cell_gave_up) {
      INFO("cell " << k << " gave up");
      REQUIRE(flagged_l[static_cast<std::size_t>(k)]);
    }
  for (const auto& c : uf) {
    INFO("cell " << c.k << " is uncertified without give_up");
    REQUIRE(flagged_l[static_cast<std::size_t>(c.k)]);
  }
  const long extra = static_cast<long>(ul.size()) - static_cast<long>(uf.size());
  INFO(gave_up << " of " << n << " cells gave up; uncertified " << uf.size() << " (full) / " << ul.size()
               << " (give_up)");
  REQUIRE(gave_up > 100);
  REQUIRE(extra * 50 <= gave_up);  // (a few: 1 of 530 here)
  if (Comm::world().rank() == 0)
    std::printf("give_up: %d of %d cells stopped early; uncertified %zu (full) / %zu; the others bit-identical\n",
                gave_up, n, uf.size(), ul.size());
}
