// Membrane stage (PHYSICS.md "Membrane boundary") on box-shaped samples at uniform pressure:
//  - the membrane force summed over the +x side equals p x the sample's projected y-z area
//    (the extent of the grain spheres) within 2 %, the same for every side;
//  - the membrane of a sample confined on all six sides is closed: the net force is ~0
//    (sum of a n_f over a closed surface vanishes), and the forces on the grains add up to it;
//  - an axis with pressure "none" gets no force; forces scale with p; update_every reuses the
//    face areas (the same forces while the grains do not move);
//  - the fast second pass (each boundary cell = its first cell's real planes clipped by the
//    imaginary grains) gives the full second tessellation's per-grain areas to 1e-12.
#include <catch2/catch_test_macros.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "boundary/membrane_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

using namespace kdem;

namespace {

// FCC lattice of m x m x m unit cells (spacing a), radii a/(2 sqrt 2) x (1 +- jitter), centres
// displaced randomly by up to `shake` x a.
// Lattice (unshaken) positions of the last sample, to find its outer layers.
std::vector<std::array<real, 3>> lattice_sites;

GrainSet fcc_sample(int mx, int my, int mz, real a, real jitter, real shake, std::uint64_t seed) {
  lattice_sites.clear();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(-1, 1);
  const real base[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const real r0 = a / (2 * std::sqrt(2.0));
  GrainSet g;
  for (int i = 0; i < mx; ++i)
    for (int j = 0; j < my; ++j)
      for (int k = 0; k < mz; ++k)
        for (auto& b : base) {
          lattice_sites.push_back({(i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a, (k + b[2] + 0.25) * a});
          g.x.push_back((i + b[0] + 0.25) * a + shake * a * u(rng));
          g.y.push_back((j + b[1] + 0.25) * a + shake * a * u(rng));
          g.z.push_back((k + b[2] + 0.25) * a + shake * a * u(rng));
          g.radius.push_back(r0 * (1 - jitter * 0.5 * (1 + u(rng))));
        }
  const std::size_t n = g.x.size();
  g.vx.assign(n, 0);
  g.vy.assign(n, 0);
  g.vz.assign(n, 0);
  g.wx.assign(n, 0);
  g.wy.assign(n, 0);
  g.wz.assign(n, 0);
  g.material.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) g.tag.push_back(static_cast<tag_t>(i));
  return g;
}

struct Extent {
  real lo[3], hi[3];
};
Extent sphere_extent(const GrainSet& g) {
  Extent e;
  for (int d = 0; d < 3; ++d) {
    e.lo[d] = 1e300;
    e.hi[d] = -1e300;
  }
  for (std::size_t i = 0; i < g.size(); ++i) {
    const real c[3] = {g.x[i], g.y[i], g.z[i]};
    for (int d = 0; d < 3; ++d) {
      e.lo[d] = std::min(e.lo[d], c[d] - g.radius[i]);
      e.hi[d] = std::max(e.hi[d], c[d] + g.radius[i]);
    }
  }
  return e;
}

// The sample's surfaces: per side, the mean tangent plane (x_i + R_i e_s) of its outer layer
// (the grains on the outermost lattice plane), where the membrane lies.
Extent surface_extent(const GrainSet& g) {
  Extent e;
  for (int d = 0; d < 3; ++d) {
    real smin = 1e300, smax = -1e300;
    for (auto& s : lattice_sites) {
      smin = std::min(smin, s[d]);
      smax = std::max(smax, s[d]);
    }
    double lo = 0, hi = 0;
    int nlo = 0, nhi = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const real c = d == 0 ? g.x[i] : (d == 1 ? g.y[i] : g.z[i]);
      if (lattice_sites[i][d] < smin + 1e-9) {
        lo += c - g.radius[i];
        ++nlo;
      }
      if (lattice_sites[i][d] > smax - 1e-9) {
        hi += c + g.radius[i];
        ++nhi;
      }
    }
    e.lo[d] = lo / nlo;
    e.hi[d] = hi / nhi;
  }
  return e;
}

struct MembraneRun {
  std::unique_ptr<Simulation> sim;
  MembraneStage* membrane = nullptr;
};

MembraneRun make_run(const GrainSet& g, const MembraneSettings& s) {
  DomainSettings dom;
  dom.lo = {-1, -1, -1};
  dom.hi = {2, 2, 2};
  RunSettings run;
  run.dt = 1e-6;
  MembraneRun r;
  r.sim = std::make_unique<Simulation>(dom, run);
  load_grains(r.sim->particles(), g, {2500.0});
  auto st = make_membrane_stage(s);
  r.membrane = st.get();
  r.sim->add_stage(std::move(st));
  r.sim->setup();
  return r;
}

MembraneSettings uniform(real p) {
  MembraneSettings s;
  s.container_auto = true;
  for (auto& q : s.pressure) {
    q.kind = MembranePressure::Kind::value;
    q.value = p;
  }
  s.where = "test";
  return s;
}

Vec3 total_grain_force(Simulation& sim) {
  auto f = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().f);
  Vec3 t;
  for (int i = 0; i < sim.particles().n_local; ++i) t += Vec3{f(i, 0), f(i, 1), f(i, 2)};
  return t;
}

const char* side_names[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};

}  // namespace

TEST_CASE("uniform pressure on a perfect FCC block: side forces = p x the block's faces") {
  const real a = 0.1, p = 100e3;
  const GrainSet g = fcc_sample(8, 7, 6, a, 0.0, 0.0, 1);
  const Extent e = sphere_extent(g);
  MembraneRun r = make_run(g, uniform(p));
  for (int s = 0; s < 6; ++s) {
    const int d = s / 2, d1 = (d + 1) % 3, d2 = (d + 2) % 3;
    const real area = (e.hi[d1] - e.lo[d1]) * (e.hi[d2] - e.lo[d2]);
    const real err = r.membrane->side_force(s) / (p * area) - 1;
    std::printf("perfect FCC, side %s: rel err %+.2e\n", side_names[s], err);
    CHECK(std::abs(err) < 0.02);
  }
  CHECK(norm(r.membrane->net_force()) < 1e-9 * p * a * a);
}

TEST_CASE("uniform pressure on a box-shaped sample: side forces = p x projected area, net ~0") {
  const real a = 0.1;  // the sample is about 1 x 0.8 x 0.6
  const real p = 100e3;
  const GrainSet g = fcc_sample(10, 8, 6, a, 0.2, 0.03, 5);
  const Extent e = surface_extent(g);
  const Extent eb = sphere_extent(g);
  MembraneRun r = make_run(g, uniform(p));
  const MembraneStage& m = *r.membrane;
  REQUIRE(m.faces() > 0);
  double worst = 0;
  for (int s = 0; s < 6; ++s) {
    const int d = s / 2, d1 = (d + 1) % 3, d2 = (d + 2) % 3;
    const real area = (e.hi[d1] - e.lo[d1]) * (e.hi[d2] - e.lo[d2]);
    const real err = m.side_force(s) / (p * area) - 1;
    const real box_area = (eb.hi[d1] - eb.lo[d1]) * (eb.hi[d2] - eb.lo[d2]);
    std::printf(
        "side %s: membrane force %.6g N, p x projected area %.6g N, rel err %+.4f "
        "(vs the spheres' bounding box %+.4f)\n",
        side_names[s], m.side_force(s), p * area, err, m.side_force(s) / (p * box_area) - 1);
    worst = std::max(worst, std::abs(err));
    CHECK(std::abs(err) < 0.02);
    CHECK(std::abs(m.side_force(s) / (p * box_area) - 1) < 0.06);
  }
  const Vec3 net = m.net_force();
  const real scale = p * (e.hi[1] - e.lo[1]) * (e.hi[2] - e.lo[2]);
  std::printf("grains %zu, boundary grains %ld, faces %ld, worst side error %.4f, |net|/(p A_x) = %.3e\n", g.size(),
              m.boundary_grains(), m.faces(), worst, norm(net) / scale);
  CHECK(norm(net) / scale < 1e-3);
  // The grains received exactly these forces (no other stage).
  const Vec3 fsum = total_grain_force(*r.sim);
  CHECK(norm(fsum - net) <= 1e-9 * scale);
  CHECK(m.uncertified_cells() == 0);
}

TEST_CASE("membrane force scales with p; pressure none removes an axis") {
  const GrainSet g = fcc_sample(6, 6, 8, 0.1, 0.3, 0.02, 9);
  // Lateral extent: the membrane's surfaces; along z the membrane runs to the container (the
  // spheres' bounding box), where rigid walls would be.
  Extent e = surface_extent(g);
  const Extent eb = sphere_extent(g);
  e.lo[2] = eb.lo[2];
  e.hi[2] = eb.hi[2];
  MembraneSettings s = uniform(50e3);
  s.pressure[2].kind = MembranePressure::Kind::none;  // rigid top and bottom (no membrane there)
  MembraneRun r = make_run(g, s);
  const MembraneStage& m = *r.membrane;
  CHECK(m.side_force(4) == 0);
  CHECK(m.side_force(5) == 0);
  for (int side = 0; side < 4; ++side) {
    const int d = side / 2, d1 = (d + 1) % 3, d2 = (d + 2) % 3;
    const real area = (e.hi[d1] - e.lo[d1]) * (e.hi[d2] - e.lo[d2]);
    const real err = m.side_force(side) / (50e3 * area) - 1;
    std::printf("open tube, side %s: rel err %+.4f\n", side_names[side], err);
    CHECK(std::abs(err) < 0.02);
  }
  // Lateral net force vanishes; no z force from the (absent) z membrane beyond the side faces'
  // own tilt, which is small.
  const Vec3 net = m.net_force();
  const real scale = 50e3 * (e.hi[1] - e.lo[1]) * (e.hi[2] - e.lo[2]);
  CHECK(std::abs(net.x) / scale < 2e-2);
  CHECK(std::abs(net.y) / scale < 2e-2);
  // Doubling p doubles every force (same faces).
  const real f0 = m.side_force(1);
  MembranePressure q;
  q.kind = MembranePressure::Kind::value;
  q.value = 100e3;
  r.membrane->set_pressure(0, q, "test");
  r.membrane->set_pressure(1, q, "test");
  r.sim->step();
  CHECK(std::abs(r.membrane->side_force(1) / f0 - 2.0) < 1e-2);
}

TEST_CASE("update_every reuses the face areas; reach limits the participants") {
  const GrainSet g = fcc_sample(6, 6, 6, 0.1, 0.2, 0.02, 3);
  MembraneSettings s = uniform(10e3);
  s.update_every = 5;
  MembraneRun r = make_run(g, s);
  const long u0 = r.membrane->updates();
  r.sim->run(4);
  // Step 0 updates (setup's forces were before the first drift); steps 1..3 reuse it.
  CHECK(r.membrane->updates() == u0 + 1);
  r.sim->run(2);  // steps 4 and 5: the next update at step 5
  CHECK(r.membrane->updates() == u0 + 2);

  // A reach of about two grain layers gives the same boundary as every grain taking part.
  MembraneSettings s2 = uniform(10e3);
  s2.reach = {0.15, 0.15, 0.15};
  MembraneRun r2 = make_run(g, s2);
  MembraneRun r3 = make_run(g, uniform(10e3));
  CHECK(r2.membrane->faces() == r3.membrane->faces());
  for (int side = 0; side < 6; ++side)
    CHECK(std::abs(r2.membrane->side_force(side) - r3.membrane->side_force(side)) <=
          1e-9 * std::abs(r3.membrane->side_force(side)));
}

TEST_CASE("[membrane] scene section: parsed, built as a stage, errors name file:line and key") {
  const std::string base = R"(
[run]
dt = 1e-5
steps = 2
[domain]
box = [[-1.0, 2.0], [-1.0, 2.0], [-1.0, 2.0]]
[[material]]
name = "m"
density = 2500.0
youngs_modulus = 1e9
poisson_ratio = 0.25
friction = 0.5
[contact]
law = "hooke"
kn = 1e5
kt = 2e4
[grains]
material = "m"
[grains.generate]
count = 27
radius = 0.05
region = [[0.0, 0.6], [0.0, 0.6], [0.0, 0.6]]
method = "lattice"
spacing = 0.2
)";
  const Scene s = read_scene_text(base + R"TOML(
[membrane]
container = [[0.0, 0.6], [0.0, 0.6], [0.0, 0.6]]
pressure = [1e3, "2e3 * (1 + time)", "none"]
reach = 0.25
update_every = 3
)TOML",
                                  "mem.toml");
  REQUIRE(s.membrane.has_value());
  const MembraneSettings& m = *s.membrane;
  CHECK(!m.container_auto);
  CHECK(m.hi[2] == 0.6);
  CHECK(m.pressure[0].kind == MembranePressure::Kind::value);
  CHECK(m.pressure[0].value == 1e3);
  CHECK(m.pressure[1].kind == MembranePressure::Kind::expression);
  CHECK(m.pressure[2].kind == MembranePressure::Kind::none);
  CHECK(m.reach[1] == 0.25);
  CHECK(m.update_every == 3);
  auto sim = build_simulation(s);
  auto* stage = sim->find_stage<MembraneStage>();
  REQUIRE(stage != nullptr);
  sim->run(2);
  CHECK(stage->pressure(1) > 2e3);  // the expression of time
  CHECK(stage->side_force(1) > 0);
  CHECK(stage->side_force(4) == 0);

  // No [membrane]: no stage.
  CHECK(build_simulation(read_scene_text(base, "plain.toml"))->find_stage<MembraneStage>() == nullptr);

  // Errors name the file, line and key.
  auto error_of = [&](const std::string& extra) {
    try {
      read_scene_text(base + extra, "bad.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string e1 = error_of("[membrane]\ncontainer = \"auto\"\npressure = [1.0, 2.0]\n");
  CHECK(e1.find("bad.toml:") == 0);
  CHECK(e1.find("membrane.pressure") != std::string::npos);
  const std::string e2 = error_of("[membrane]\ncontainer = \"auto\"\npressure = [1.0, 2.0, 3.0]\nupdate = 2\n");
  CHECK(e2.find("membrane.update") != std::string::npos);
  const std::string e3 = error_of("[membrane]\npressure = [1.0, 2.0, 3.0]\n");
  CHECK(e3.find("membrane.container") != std::string::npos);
}

namespace {

// Per-grain membrane area vectors (the 9 aux columns) of the last update.
std::vector<real> membrane_areas(Simulation& sim) {
  int col = -1;
  for (const auto& f : sim.particles().aux_fields())
    if (f.first == "membrane:area") col = f.second;
  REQUIRE(col >= 0);
  auto aux = Kokkos::create_mirror_view_and_copy(HostSpace(), sim.particles().aux);
  std::vector<real> v;
  for (int i = 0; i < sim.particles().n_local; ++i)
    for (int c = 0; c < 9; ++c) v.push_back(aux(i, col + c));
  return v;
}

}  // namespace

TEST_CASE("fast second pass (first cell's planes + imaginary grains) = full second tessellation") {
  struct Case {
    const char* what;
    real jitter, shake;
    bool z_none;
    real reach;
  };
  const Case cases[] = {{"shaken FCC, all six sides", 0.2, 0.02, false, 1e300},
                        {"polydisperse, loose, reach 2 layers", 0.6, 0.08, false, 0.15},
                        {"triaxial-like: z held by walls (none)", 0.4, 0.05, true, 0.2}};
  for (const Case& c : cases) {
    INFO(c.what);
    const GrainSet g = fcc_sample(6, 5, 7, 0.1, c.jitter, c.shake, 11);
    MembraneSettings s = uniform(30e3);
    if (c.reach < 1e300) s.reach = {c.reach, c.reach, c.reach};
    if (c.z_none) s.pressure[2].kind = MembranePressure::Kind::none;
    MembraneRun r = make_run(g, s);
    r.membrane->set_fast_second(false);
    r.membrane->refresh(*r.sim);
    const std::vector<real> full = membrane_areas(*r.sim);
    const long faces_full = r.membrane->faces();
    std::array<real, 6> f_full;
    for (int side = 0; side < 6; ++side) f_full[side] = r.membrane->side_force(side);
    r.membrane->set_fast_second(true);
    r.membrane->refresh(*r.sim);
    const std::vector<real> fast = membrane_areas(*r.sim);
    CHECK(r.membrane->fast_fallbacks() == 0);
    CHECK(r.membrane->faces() == faces_full);
    REQUIRE(fast.size() == full.size());
    real scale = 0, worst = 0;
    for (real v : full) scale = std::max(scale, std::abs(v));
    REQUIRE(scale > 0);
    for (std::size_t q = 0; q < full.size(); ++q) worst = std::max(worst, std::abs(fast[q] - full[q]));
    CHECK(worst <= 1e-12 * scale);
    for (int side = 0; side < 6; ++side)
      CHECK(std::abs(r.membrane->side_force(side) - f_full[side]) <= 1e-12 * std::abs(f_full[side]) + 1e-300);
  }
}
