#include "perf/dense_scene.hpp"

#include <random>

#include "core/error.hpp"
#include "perf/lammps_data.hpp"

namespace kdem::perf {

DenseScene dense_from_lammps(const std::string& path, const std::string& scene) {
  LammpsData d = read_lammps_data(path);
  DenseScene g;
  g.scene = scene;
  g.source = path;
  g.domain.lo = d.lo;
  g.domain.hi = d.hi;
  const bool periodic = scene != "settle";
  g.domain.periodic = {periodic, periodic, periodic};
  if (!periodic) g.domain.gravity = Vec3{0, 0, -9.81};
  if (d.atom_types > 1) throw InputError(path + ": the dense benchmark expects one atom type");
  for (std::size_t i = 0; i < d.density.size(); ++i)
    if (d.density[i] != d.density[0]) throw InputError(path + ": grains of different densities");
  if (!d.density.empty()) g.density = d.density[0];
  g.grains = std::move(d.grains);
  return g;
}

DenseScene dense_lattice(int n) {
  DenseScene g;
  g.scene = "dense-lattice";
  g.source = "built-in lattice " + std::to_string(n) + "^3";
  const real d = 1e-3, a = 0.98 * d, jit = 0.005 * d;
  const real L = n * a;
  g.domain.lo = {0, 0, 0};
  g.domain.hi = {L, L, L};
  g.domain.periodic = {true, true, true};
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  g.grains.resize(static_cast<std::size_t>(n) * n * n);
  std::size_t i = 0;
  for (int iz = 0; iz < n; ++iz)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix, ++i) {
        g.grains.x[i] = (ix + 0.5) * a + jit * u(rng);
        g.grains.y[i] = (iy + 0.5) * a + jit * u(rng);
        g.grains.z[i] = (iz + 0.5) * a + jit * u(rng);
        g.grains.radius[i] = 0.5 * d;
        g.grains.vx[i] = 0.1 * u(rng);
        g.grains.vy[i] = 0.1 * u(rng);
        g.grains.vz[i] = 0.1 * u(rng);
        g.grains.tag[i] = static_cast<tag_t>(i + 1);
      }
  return g;
}

}  // namespace kdem::perf
