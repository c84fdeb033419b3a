#pragma once
// Helpers for the wall tests: build a Simulation in code (no scene file) with the pair stage,
// the wall stage and optional damping, and read grains back on the host.
#include <memory>
#include <random>
#include <vector>

#include "boundary/wall_factory.hpp"
#include "contact/contact_factory.hpp"
#include "core/simulation.hpp"

namespace kdem::walltest {

inline Material material(const char* name, real E, real nu, real rho, real mu) {
  Material m;
  m.name = name;
  m.youngs_modulus = E;
  m.poisson_ratio = nu;
  m.density = rho;
  m.friction = mu;
  return m;
}

inline WallSpec wall(const std::string& name, int axis, WallSide side, real position, int material = 0) {
  WallSpec w;
  w.name = name;
  w.axis = axis;
  w.side = side;
  w.position = position;
  w.material = material;
  w.where = "test: wall " + name;
  return w;
}

// Six walls enclosing [lo, hi]^3 (names xlo xhi ylo yhi zlo zhi).
inline std::vector<WallSpec> box_walls(const std::array<real, 3>& lo, const std::array<real, 3>& hi) {
  std::vector<WallSpec> w;
  const char* names[3][2] = {{"xlo", "xhi"}, {"ylo", "yhi"}, {"zlo", "zhi"}};
  for (int a = 0; a < 3; ++a) {
    w.push_back(wall(names[a][0], a, WallSide::lo, lo[a]));
    w.push_back(wall(names[a][1], a, WallSide::hi, hi[a]));
  }
  return w;
}

struct WallSim {
  std::unique_ptr<Simulation> sim;
  WallStageBase* walls = nullptr;
};

inline WallSim make_wall_sim(const DomainSettings& dom, real dt, const GrainSet& g, const ContactSettings& contact,
                             const MaterialList& materials, std::vector<WallSpec> walls,
                             const std::optional<DampingSettings>& damping = std::nullopt, real skin = 0) {
  RunSettings run;
  run.dt = dt;
  run.skin = skin;
  WallSim ws;
  ws.sim = std::make_unique<Simulation>(dom, run);
  std::vector<real> dens;
  for (const auto& m : materials) dens.push_back(m.density);
  load_grains(ws.sim->particles(), g, dens);
  ws.sim->add_stage(make_pair_stage(contact, materials));
  auto st = make_wall_stage(contact, materials, std::move(walls));
  ws.walls = st.get();
  ws.sim->add_stage(std::move(st));
  if (damping)
    if (auto d = make_damping_stage(*damping)) ws.sim->add_stage(std::move(d));
  return ws;
}

inline GrainSet single_grain(Vec3 x, real R, Vec3 v = {0, 0, 0}, Vec3 w = {0, 0, 0}) {
  GrainSet g;
  g.resize(1);
  g.x[0] = x.x;
  g.y[0] = x.y;
  g.z[0] = x.z;
  g.radius[0] = R;
  g.vx[0] = v.x;
  g.vy[0] = v.y;
  g.vz[0] = v.z;
  g.wx[0] = w.x;
  g.wy[0] = w.y;
  g.wz[0] = w.z;
  g.tag[0] = 0;
  return g;
}

// A jittered simple-cubic arrangement of n^3 grains filling [lo, lo + n spacing]^3.
inline GrainSet lattice(int n, real spacing, real R, real jitter, unsigned seed, real lo = 0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<real> u(-1, 1);
  GrainSet g;
  g.resize(static_cast<std::size_t>(n * n * n));
  int k = 0;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c, ++k) {
        g.x[k] = lo + (a + 0.5) * spacing + jitter * u(rng);
        g.y[k] = lo + (b + 0.5) * spacing + jitter * u(rng);
        g.z[k] = lo + (c + 0.5) * spacing + jitter * u(rng);
        g.radius[k] = R * (1 + 0.1 * u(rng));
        g.tag[k] = k;
      }
  return g;
}

struct Host {
  HostCopy<VecView> x, v, w;
  HostCopy<Kokkos::View<real**, Kokkos::LayoutRight, MemSpace>> aux;
  explicit Host(const Particles& p)
      : x(Kokkos::create_mirror_view_and_copy(HostSpace(), p.x)),
        v(Kokkos::create_mirror_view_and_copy(HostSpace(), p.v)),
        w(Kokkos::create_mirror_view_and_copy(HostSpace(), p.w)),
        aux(Kokkos::create_mirror_view_and_copy(HostSpace(), p.aux)) {}
};

inline double column(const ThermoValues& row, const std::string& name) {
  for (const auto& kv : row)
    if (kv.first == name) return kv.second;
  throw std::runtime_error("no thermo column " + name);
}

}  // namespace kdem::walltest
