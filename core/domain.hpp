#pragma once
// The simulation box, periodicity, and the ghost layer. On one rank the ghosts are periodic
// images; the MPI decomposition reuses the same entry points (build_ghosts at rebuilds,
// update_ghosts every other step), so the rest of the code never asks how ghosts came to be.
#include <array>

#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace kdem {

struct DomainSettings {
  std::array<real, 3> lo{0, 0, 0};
  std::array<real, 3> hi{1, 1, 1};
  std::array<bool, 3> periodic{false, false, false};
  Vec3 gravity{0, 0, 0};
};

class Domain {
 public:
  explicit Domain(const DomainSettings& s) : settings_(s) {}

  const DomainSettings& settings() const { return settings_; }
  real length(int d) const { return settings_.hi[d] - settings_.lo[d]; }

  // Wrap owned grains into the box along periodic axes; a grain outside a non-periodic axis is
  // a NumericalError naming its tag, the face and the step.
  void wrap_and_check(Particles& p, long step) const;
  // Rebuild the ghost layer: every owned grain within `width` of a periodic face gets an image
  // (edges and corners through the per-axis sequence, as in LAMMPS' exchange).
  void build_ghosts(Particles& p, real width) const;
  // Refresh ghost positions and velocities from their owned source grains.
  void update_ghosts(Particles& p) const;
  // Throws InputError when a periodic axis is shorter than 2 x width (a grain would meet two
  // images of the same partner).
  void check_width(real width) const;

 private:
  DomainSettings settings_;
};

}  // namespace kdem
