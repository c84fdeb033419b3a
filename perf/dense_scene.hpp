#pragma once
// The grains of the "dense" peer benchmark, shared by perf/bench_dense and perf/strong_scaling:
// the peer packing from a LAMMPS data file, or the built-in jittered lattice of the smoke tests.
#include <string>

#include "core/domain.hpp"
#include "core/particles.hpp"

namespace kdem::perf {

struct DenseScene {
  std::string scene, source;
  DomainSettings domain;
  GrainSet grains;
  real density = 2500;  // kg/m^3
};

// Scene "dense": fully periodic, no gravity; "settle": closed box, gravity 9.81 m/s^2 along -z
// (the walls at the box faces are the caller's). The file must hold one atom type of one density.
DenseScene dense_from_lammps(const std::string& path, const std::string& scene);

// n^3 grains of 1 mm on a simple cubic lattice of spacing 0.98 d, jittered by +-0.005 d, random
// velocities U(-0.1, 0.1) m/s (fixed seed): about 6 contacts per grain, periodic.
DenseScene dense_lattice(int n);

}  // namespace kdem::perf
