// Per-contact output and per-grain stress on several ranks (ctest: 1 and 2 ranks). A dense,
// agitated, fully periodic packing with friction (tangential history, contacts across the
// sub-domain faces and the periodic seams), 100 steps on this run's ranks and, on every rank,
// the one-rank reference (Comm::self()):
//  - the series' "contacts" group written by all ranks (one file, each rank its rows) holds every
//    contact of the reference exactly once: the same (i, j) after sorting, every value equal to
//    the reference's to 1e-10 of the largest;
//  - each owned grain's "stress" equals the reference grain's (by tag) to 1e-10;
//  - over all ranks, sum V_i sigma_i equals the sample stress (boundary/sample_stress, here the
//    contact term alone: no walls) times the box volume, to 1e-12 of the largest entry.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>

#include "boundary/sample_stress.hpp"
#include "contact/contact_network.hpp"
#include "contact/contact_output.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/contact_frame.hpp"
#include "io/series.hpp"
#include "io/series_frames.hpp"
#if KDEM_HAVE_HDF5
#include "io/hdf5_io.hpp"
#endif
#include "tests/support/hooke_stage.hpp"

using namespace kdem;
namespace fs = std::filesystem;

#ifndef KDEM_TEST_BINARY_DIR
#error "KDEM_TEST_BINARY_DIR (the test's build folder) must be defined by tests/mpi/CMakeLists.txt"
#endif

namespace {

std::unique_ptr<Simulation> dense(const Comm& comm) {
  const int per_side = 10;
  const real spacing = 1.02e-3, L = per_side * spacing;
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(per_side * per_side * per_side));
  int n = 0;
  for (int a = 0; a < per_side; ++a)
    for (int b = 0; b < per_side; ++b)
      for (int c = 0; c < per_side; ++c, ++n) {
        g.x[n] = (a + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.y[n] = (b + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.z[n] = (c + 0.5) * spacing + 0.1 * spacing * u(rng);
        g.radius[n] = 0.5e-3 * (1 + 0.1 * u(rng));
        g.vx[n] = 0.5 * u(rng);
        g.vy[n] = 0.5 * u(rng);
        g.vz[n] = 0.5 * u(rng);
        g.wx[n] = 20 * u(rng);
        g.tag[n] = n;
      }
  DomainSettings ds;
  ds.lo = {0, 0, 0};
  ds.hi = {L, L, L};
  ds.periodic = {true, true, true};
  RunSettings rs;
  rs.dt = 2e-7;
  auto sim = std::make_unique<Simulation>(ds, rs, comm);
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(5e4, 2e4, 2e3, 1e3, 0.3));
  sim->setup();
  sim->run(100);
  ContactFrame::prepare(*sim);  // ghosts with the owners' end-of-step velocities, as at frames
  return sim;
}

PairRecordView records(const Simulation& sim) { return sim.find_stage<ContactMomentSource>()->pair_records(sim); }

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

TEST_CASE("contacts and grain stress on several ranks equal the one-rank run's", "[mpi][contacts]") {
  const Comm world = Comm::world();
  auto par = dense(world);
  auto ref = dense(Comm::self());
  const ContactRecords rc = owned_contacts(*ref, records(*ref));
  REQUIRE(rc.size() > 1000);
  std::int64_t sliding = 0;
  for (auto s : rc.sliding) sliding += s;
  CHECK(sliding > 0);  // some contacts at the Coulomb limit, some not
  CHECK(sliding < static_cast<std::int64_t>(rc.size()));

  SECTION("per-grain stress by tag, and its volume-weighted sum") {
    const PairRecordView rec = records(*par);
    const std::vector<double> sp = grain_stress(*par, rec), sr = grain_stress(*ref, records(*ref));
    const auto& pp = par->particles();
    auto tp = Kokkos::create_mirror_view_and_copy(HostSpace(), pp.tag);
    auto rp = Kokkos::create_mirror_view_and_copy(HostSpace(), pp.radius);
    auto tr = Kokkos::create_mirror_view_and_copy(HostSpace(), ref->particles().tag);
    std::map<tag_t, int> row_of;
    for (int g = 0; g < ref->particles().n_local; ++g) row_of[tr(g)] = g;
    const double scale = max_abs(sr);
    REQUIRE(scale > 0);
    // Every rank reaches the collectives below; the comparison is required after them.
    std::vector<double> sum(9, 0.0);
    double worst = 0;
    tag_t worst_tag = -1;
    for (int g = 0; g < pp.n_local; ++g) {
      const int r = row_of.at(tp(g));
      for (int e = 0; e < 9; ++e) {
        const double diff = std::abs(sp[9 * g + e] - sr[9 * r + e]);
        if (diff > worst) {
          worst = diff;
          worst_tag = tp(g);
        }
        sum[e] += 4.0 / 3.0 * M_PI * rp(g) * rp(g) * rp(g) * sp[9 * g + e];
      }
    }
    world.sum_in_place(sum);
    double v = 0;
    const std::array<double, 9> s = SampleStressStage().stress(*par, &v);
    {
      INFO("grain " << worst_tag << " on rank " << world.rank() << ": " << worst << " of " << scale);
      CHECK(worst <= 1e-10 * scale);
    }
    double big = 0;
    for (int e = 0; e < 9; ++e) big = std::max(big, std::abs(s[e] * v));
    REQUIRE(big > 0);
    for (int e = 0; e < 9; ++e) {
      INFO("entry " << e << ": " << sum[e] << " vs " << s[e] * v);
      CHECK(std::abs(sum[e] - s[e] * v) <= 1e-12 * big);
    }
  }

#if KDEM_HAVE_HDF5
  SECTION("the series' contacts group: every contact once, as on one rank") {
    const fs::path d = fs::path(KDEM_TEST_BINARY_DIR) / ("contact_ranks_np" + std::to_string(world.size()));
    if (world.is_root()) {
      fs::remove_all(d);
      fs::create_directories(d);
    }
    world.barrier();
    {
      SeriesWriter w(d.string(), {"tag", "stress", "contacts"}, world);
      w.write(*par);
      w.finish();
    }
    if (!world.is_root()) return;
    const h5::File f = h5::File::open_read((d / "series.h5").string());
    const std::string c = "frames/" + series_frame_name(100) + "/contacts/";
    const auto ti = h5::read_all<std::int64_t>(f, f.id(), c + "tag_i");
    const auto tj = h5::read_all<std::int64_t>(f, f.id(), c + "tag_j");
    REQUIRE(ti.size() == rc.size());
    std::vector<std::size_t> order(ti.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::make_pair(ti[a], tj[a]) < std::make_pair(ti[b], tj[b]);
    });
    for (std::size_t k = 0; k < order.size(); ++k) {
      REQUIRE(ti[order[k]] == rc.tag_i[k]);
      REQUIRE(tj[order[k]] == rc.tag_j[k]);
    }
    auto compare = [&](const char* name, const std::vector<double>& want, int cols) {
      const auto got = h5::read_all<double>(f, f.id(), c + name);
      REQUIRE(got.size() == want.size());
      const double scale = std::max(max_abs(want), 1e-300);
      for (std::size_t k = 0; k < order.size(); ++k)
        for (int e = 0; e < cols; ++e) {
          INFO(name << " of contact " << rc.tag_i[k] << "-" << rc.tag_j[k]);
          REQUIRE(std::abs(got[order[k] * cols + e] - want[k * cols + e]) <= 1e-10 * scale);
        }
    };
    compare("point", rc.point, 3);
    compare("normal", rc.normal, 3);
    compare("force", rc.force, 3);
    compare("normal_force", rc.normal_force, 1);
    compare("tangential_force", rc.tangential, 3);
    compare("branch", rc.branch, 3);
    compare("overlap", rc.overlap, 1);
    const auto sl = h5::read_all<std::uint8_t>(f, f.id(), c + "sliding");
    const auto bo = h5::read_all<std::uint8_t>(f, f.id(), c + "bonded");
    for (std::size_t k = 0; k < order.size(); ++k) {
      CHECK(sl[order[k]] == rc.sliding[k]);
      CHECK(bo[order[k]] == 0);
    }
  }
#endif
}
