// Per-contact output (series field "contacts") and per-grain stress ("stress") against closed
// forms (docs/output.md "Contacts"):
//  - two grains at rest at a known overlap delta under a Hooke law (k_n, no dashpot): one
//    contact, i = the smaller tag, normal (x_i - x_j) / r, normal force k_n delta, force k_n
//    delta n, no tangential force, point x_i - (R_i - delta / 2) n, not sliding, not bonded; the
//    same read back from the series' contacts group; the grains' Love-Weber stresses
//    k_n delta (R - delta / 2) / V n (x) n;
//  - two grains of two materials at rest at a known overlap under hertz-mindlin: normal force
//    (4/3) E* sqrt(R*) delta^(3/2) with E*, R* mixed by hand; a frictionless pair (mu = 0)
//    counts as sliding;
//  - a bonded periodic lattice, agitated until some bonds broke: bonded records (also of pairs
//    not in contact, overlap < 0), and sum V_i sigma_i over the grains equals the sample stress
//    (contact and bond terms: no walls) times the box volume to round-off.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>

#include "boundary/sample_stress.hpp"
#include "contact/bond_stage.hpp"
#include "contact/contact_factory.hpp"
#include "contact/contact_network.hpp"
#include "contact/contact_output.hpp"
#include "core/kdem_config.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/contact_frame.hpp"
#include "io/scene_reader.hpp"
#include "io/series.hpp"
#include "io/series_frames.hpp"
#if KDEM_HAVE_HDF5
#include "io/hdf5_io.hpp"
#endif
#include "tests/support/hooke_stage.hpp"
#include "tests/support/scene_texts.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;

namespace {

constexpr double kn = 1.0e5, R_lo = 0.8e-3, R_hi = 1.0e-3, gap_r = 1.79e-3;
constexpr double delta = R_lo + R_hi - gap_r;  // 1e-5 m
const double n_dir[3] = {1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};

// Grain tag 5 (R 1 mm) at the origin, grain tag 3 (R 0.8 mm) at r n: i = 3, j = 5.
std::unique_ptr<Simulation> two_grains() {
  DomainSettings ds;
  ds.lo = {-0.01, -0.01, -0.01};
  ds.hi = {0.01, 0.01, 0.01};
  ds.gravity = {0, 0, 0};
  RunSettings rs;
  rs.dt = 1e-7;
  auto sim = std::make_unique<Simulation>(ds, rs);
  GrainSet g;
  g.resize(2);
  g.x = {0.0, gap_r * n_dir[0]};
  g.y = {0.0, gap_r * n_dir[1]};
  g.z = {0.0, gap_r * n_dir[2]};
  g.radius = {R_hi, R_lo};
  g.tag = {5, 3};
  load_grains(sim->particles(), g, {2500.0});
  sim->add_stage(test::hooke_stage(kn, 2e4, 0.0, 0.0, 0.5));
  sim->setup();
  return sim;
}

}  // namespace

TEST_CASE("two grains at a known overlap: the contact record and stresses in closed form", "[contacts]") {
  auto sim = two_grains();
  ContactFrame frame;
  const ContactRecords& c = frame.contacts(*sim);
  REQUIRE(c.size() == 1);
  CHECK(c.tag_i[0] == 3);
  CHECK(c.tag_j[0] == 5);
  const double fn = kn * delta, tol = 1e-9;
  CHECK(c.normal_force[0] == Catch::Approx(fn).epsilon(tol));
  CHECK(c.overlap[0] == Catch::Approx(delta).epsilon(tol));
  for (int d = 0; d < 3; ++d) {
    CHECK(c.normal[d] == Catch::Approx(n_dir[d]).epsilon(1e-14));
    CHECK(c.force[d] == Catch::Approx(fn * n_dir[d]).epsilon(tol));
    CHECK(std::abs(c.tangential[d]) < 1e-12 * fn);
    CHECK(c.point[d] == Catch::Approx((gap_r - (R_lo - 0.5 * delta)) * n_dir[d]).epsilon(1e-12));
    CHECK(c.branch[d] == Catch::Approx(gap_r * n_dir[d]).epsilon(1e-14));
    CHECK(c.centre_i[d] == Catch::Approx(gap_r * n_dir[d]).epsilon(1e-14));
  }
  CHECK(c.sliding[0] == 0);
  CHECK(c.bonded[0] == 0);
  // Love-Weber: sigma = k_n delta (R - delta / 2) / V n (x) n (compression positive) on each grain.
  const std::vector<double>& s = frame.grain_stress(*sim);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().tag);
  for (int g = 0; g < 2; ++g) {
    const double R = tag(g) == 3 ? R_lo : R_hi;
    const double scale = fn * (R - 0.5 * delta) / (4.0 / 3.0 * M_PI * R * R * R);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        INFO("grain " << tag(g) << " entry " << a << b);
        CHECK(s[9 * g + 3 * a + b] == Catch::Approx(scale * n_dir[a] * n_dir[b]).epsilon(tol));
      }
  }
  CHECK(frame.computed() == 1);  // contacts and stress of one frame: one record kernel

#if KDEM_HAVE_HDF5
  const auto dir = test::fresh_dir("contact_output_two");
  {
    SeriesWriter w(dir.string(), {"tag", "contacts", "stress"}, sim->comm());
    w.write(*sim);
    w.finish();
  }
  const h5::File f = h5::File::open_read((dir / "series.h5").string());
  const std::string g = "frames/" + series_frame_name(0) + "/contacts/";
  std::vector<std::int64_t> dims;
  CHECK(h5::read_all<std::int64_t>(f, f.id(), g + "tag_i") == std::vector<std::int64_t>{3});
  CHECK(h5::read_all<std::int64_t>(f, f.id(), g + "tag_j") == std::vector<std::int64_t>{5});
  CHECK(h5::read_all<double>(f, f.id(), g + "normal_force")[0] == Catch::Approx(fn).epsilon(tol));
  CHECK(h5::read_all<double>(f, f.id(), g + "overlap")[0] == Catch::Approx(delta).epsilon(tol));
  const auto point = h5::read_all<double>(f, f.id(), g + "point", &dims);
  REQUIRE(dims == std::vector<std::int64_t>{1, 3});
  const auto normal = h5::read_all<double>(f, f.id(), g + "normal");
  const auto force = h5::read_all<double>(f, f.id(), g + "force");
  const auto ft = h5::read_all<double>(f, f.id(), g + "tangential_force");
  for (int d = 0; d < 3; ++d) {
    CHECK(point[d] == Catch::Approx((gap_r - (R_lo - 0.5 * delta)) * n_dir[d]).epsilon(1e-12));
    CHECK(normal[d] == Catch::Approx(n_dir[d]).epsilon(1e-14));
    CHECK(force[d] == Catch::Approx(fn * n_dir[d]).epsilon(tol));
    CHECK(std::abs(ft[d]) < 1e-12 * fn);
  }
  CHECK(h5::read_all<std::uint8_t>(f, f.id(), g + "sliding") == std::vector<std::uint8_t>{0});
  CHECK(h5::read_all<std::uint8_t>(f, f.id(), g + "bonded") == std::vector<std::uint8_t>{0});
  const auto stress = h5::read_all<double>(f, f.id(), "frames/" + series_frame_name(0) + "/stress", &dims);
  REQUIRE(dims == std::vector<std::int64_t>{2, 9});
  for (int e = 0; e < 18; ++e) CHECK(stress[e] == s[e]);
#endif
}

TEST_CASE("two grains of two materials under hertz-mindlin: the Hertz normal force", "[contacts][hertz]") {
  const double E1 = 48e9, nu1 = 0.2, E2 = 210e9, nu2 = 0.3;
  for (const double mu : {0.4, 0.0}) {
    INFO("friction " << mu);
    DomainSettings ds;
    ds.lo = {-0.01, -0.01, -0.01};
    ds.hi = {0.01, 0.01, 0.01};
    ds.gravity = {0, 0, 0};
    RunSettings rs;
    rs.dt = 1e-8;
    Simulation sim(ds, rs);
    GrainSet g;
    g.resize(2);
    g.x = {0.0, gap_r * n_dir[0]};
    g.y = {0.0, gap_r * n_dir[1]};
    g.z = {0.0, gap_r * n_dir[2]};
    g.radius = {R_hi, R_lo};
    g.tag = {5, 3};
    g.material = {0, 1};
    MaterialList materials(2);
    const double E[2] = {E1, E2}, nu[2] = {nu1, nu2}, rho[2] = {2800, 7800};
    for (int m = 0; m < 2; ++m) {
      materials[m].name = m == 0 ? "glass" : "steel";
      materials[m].youngs_modulus = E[m];
      materials[m].poisson_ratio = nu[m];
      materials[m].density = rho[m];
      materials[m].friction = mu;
    }
    load_grains(sim.particles(), g, {rho[0], rho[1]});
    ContactSettings cs;
    cs.law = ContactLawKind::hertz_mindlin;
    sim.add_stage(make_pair_stage(cs, materials));
    sim.setup();
    ContactFrame frame;
    const ContactRecords& c = frame.contacts(sim);
    REQUIRE(c.size() == 1);
    // Hand-mixed (independent of the material table): grain 3 (R_lo) is steel, grain 5 glass.
    const double E_star = 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
    const double R_star = R_lo * R_hi / (R_lo + R_hi);
    const double fn = 4.0 / 3.0 * E_star * std::sqrt(R_star) * std::pow(delta, 1.5);
    CHECK(c.tag_i[0] == 3);
    CHECK(c.normal_force[0] == Catch::Approx(fn).epsilon(1e-9));
    CHECK(c.overlap[0] == Catch::Approx(delta).epsilon(1e-9));
    for (int d = 0; d < 3; ++d) {
      CHECK(c.force[d] == Catch::Approx(fn * n_dir[d]).epsilon(1e-9));
      CHECK(std::abs(c.tangential[d]) < 1e-12 * fn);
    }
    CHECK(c.sliding[0] == (mu == 0.0 ? 1 : 0));
    CHECK(c.bonded[0] == 0);
  }
}

TEST_CASE("separated grains: no contact, zero stress", "[contacts]") {
  auto sim = two_grains();
  ContactFrame frame;
  // Move grain 3 out of contact (and keep it there: no velocity), then rebuild the list.
  auto& p = sim->particles();
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
  auto tag = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  for (int g = 0; g < p.n_local; ++g)
    if (tag(g) == 3) x(g, 0) += 1e-4;
  Kokkos::deep_copy(p.x, x);
  sim->request_rebuild();
  sim->run(1);
  CHECK(frame.contacts(*sim).size() == 0);
  for (double v : frame.grain_stress(*sim)) CHECK(v == 0.0);
}

TEST_CASE("bonded lattice: bonded records, sum V sigma = sample stress x volume", "[contacts][bond]") {
  const auto dir = test::fresh_dir("contact_output_bonded");
  std::filesystem::create_directories(dir / "out");
  Scene scene =
      read_scene_text(test::bonded_lattice(500, 9, "0.012", "0.012", "0.006", 108), (dir / "bonds.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  // About 230 of the 324 bonds intact after 500 steps, and a few grains touching (Hooke forces).
  sim->run(500);
  ContactFrame::prepare(*sim);  // the periodic images' velocities, as at output frames
  ContactFrame frame;
  const ContactRecords& c = frame.contacts(*sim);
  std::size_t bonded = 0, gaps = 0, touching = 0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    bonded += c.bonded[k];
    gaps += c.bonded[k] && c.overlap[k] < 0 ? 1 : 0;
    touching += c.overlap[k] > 0 ? 1 : 0;
    // Only touching or bonded pairs are records.
    CHECK((c.overlap[k] > 0 || c.bonded[k] == 1));
    CHECK(c.tag_i[k] < c.tag_j[k]);
    // normal force and tangential force are the parts of the force.
    double fn = 0, ft_n = 0;
    for (int d = 0; d < 3; ++d) {
      fn += c.force[3 * k + d] * c.normal[3 * k + d];
      ft_n += c.tangential[3 * k + d] * c.normal[3 * k + d];
    }
    CHECK(fn == Catch::Approx(c.normal_force[k]).margin(1e-12 * std::abs(fn) + 1e-300));
    CHECK(std::abs(ft_n) <= 1e-12 * (std::abs(fn) + 1e-300) + 1e-18);
  }
  BondedStage* book = sim->find_stage<BondedStage>();
  REQUIRE(book);
  CHECK(static_cast<std::int64_t>(bonded) == book->bond_counts(*sim).intact);
  CHECK(bonded < 324);  // some broke
  CHECK(gaps > 0);      // bonded pairs not in contact are records
  CHECK(touching > 0);
  // sum V_i sigma_i = M (contact and bond moments) = sigma_sample V.
  const std::vector<double>& s = frame.grain_stress(*sim);
  auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->particles().radius);
  std::vector<double> sum(9, 0.0);
  for (int g = 0; g < sim->particles().n_local; ++g)
    for (int e = 0; e < 9; ++e) sum[e] += 4.0 / 3.0 * M_PI * r(g) * r(g) * r(g) * s[9 * g + e];
  double v = 0;
  const std::array<double, 9> t = SampleStressStage().stress(*sim, &v);
  double big = 0;
  for (int e = 0; e < 9; ++e) big = std::max(big, std::abs(t[e] * v));
  REQUIRE(big > 0);
  for (int e = 0; e < 9; ++e) {
    INFO("entry " << e << ": " << sum[e] << " vs " << t[e] * v);
    CHECK(std::abs(sum[e] - t[e] * v) <= 1e-12 * big);
  }
}

// A thermo row measures the contact network once for its readers (the pair stage's contact
// count, the stress, the packing measures) and the overlap extremes once for the pair stage and
// the overlap check; each row measures anew. Checked against a brute-force pass on the host and
// against measurements outside a row.
TEST_CASE("thermo rows: contact counts and overlaps against brute force, each row measured anew", "[contacts]") {
  const auto dir = test::fresh_dir("contact_output_rows");
  test::GasScene g;
  g.count = 160;
  Scene scene = read_scene_text(test::periodic_gas(g), (dir / "gas.toml").string());
  auto sim = build_simulation(scene);
  sim->setup();
  REQUIRE(sim->wants_contact_network());  // a periodic scene: stress and packing measures
  const auto* src = sim->find_stage<ContactMomentSource>();
  REQUIRE(src);
  auto value = [](const ThermoValues& row, const std::string& name) {
    for (const auto& kv : row)
      if (kv.first == name) return kv.second;
    FAIL("no column " << name);
    return 0.0;
  };
  for (int row_number = 0; row_number < 3; ++row_number) {
    sim->run(60);
    CHECK(sim->thermo_row() == 0);
    const ThermoValues row = sim->thermo_values();
    CHECK(sim->thermo_row() == 0);
    // Brute force over the listed pairs (one rank: a ghost partner is a periodic image, 1/2).
    const auto& p = sim->particles();
    auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), p.x);
    auto r = Kokkos::create_mirror_view_and_copy(HostSpace(), p.radius);
    auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->neighbors().offsets);
    auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), sim->neighbors().neighbors);
    double contacts = 0, max_ov = 0, max_ratio = 0;
    for (int i = 0; i < p.n_local; ++i)
      for (int k = off(i); k < off(i + 1); ++k) {
        const int j = nb(k);
        double d2 = 0;
        for (int a = 0; a < 3; ++a) d2 += (x(i, a) - x(j, a)) * (x(i, a) - x(j, a));
        const double ov = r(i) + r(j) - std::sqrt(d2);
        if (ov > 0) contacts += j < p.n_local ? 1.0 : 0.5;
        max_ov = std::max(max_ov, ov);
        max_ratio = std::max(max_ratio, ov / std::min(r(i), r(j)));
      }
    INFO("row " << row_number << ": " << contacts << " contacts");
    REQUIRE(contacts > 5);  // a dense agitated gas: collisions at every row
    CHECK(value(row, "contacts") == contacts);
    CHECK(value(row, "max_overlap") == Catch::Approx(max_ov).epsilon(1e-12));
    CHECK(value(row, "max_overlap_ratio") == Catch::Approx(max_ratio).epsilon(1e-12));
    // Outside the row every call measures: the same state gives the row's figures.
    const ContactNetwork net = src->contact_network(*sim);
    CHECK(net.fabric.contacts == contacts);
    const OverlapExtremes e = sim->overlap_extremes();
    CHECK(e.max_overlap == Catch::Approx(max_ov).epsilon(1e-12));
    double v = 0;
    const std::array<double, 9> s = SampleStressStage().stress(*sim, &v);
    CHECK(value(row, "stress_xx") == Catch::Approx(s[0]).epsilon(1e-12));
    CHECK(value(row, "stress_zz") == Catch::Approx(s[8]).epsilon(1e-12));
    REQUIRE(std::abs(s[0]) > 0);
  }
}
