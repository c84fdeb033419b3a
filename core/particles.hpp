#pragma once
// Grain state as a structure of arrays in the default memory space.
// Layout: owned grains [0, n_local), then ghost grains [n_local, n_local + n_ghost).
// Ghosts are images of owned grains (periodic images now, other ranks' grains under MPI);
// the forces on ghosts are never used: a pair with a ghost is computed by the rank/row that
// owns the real grain (see docs/architecture.md, "newton off across ghosts").
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace kdem {

struct Particles {
  // Per-grain fields (size = capacity >= n_local + n_ghost).
  VecView x{"kdem::x", 0};  // position
  VecView v{"kdem::v", 0};  // velocity
  VecView w{"kdem::w", 0};  // angular velocity
  VecView f{"kdem::f", 0};  // force
  VecView torque{"kdem::torque", 0};
  RealView radius{"kdem::radius", 0};
  RealView mass{"kdem::mass", 0};
  RealView inertia{"kdem::inertia", 0};  // moment of inertia (solid sphere: 2/5 m R^2)
  IntView material{"kdem::material", 0};
  TagView tag{"kdem::tag", 0};                                               // global id, unique over ranks
  Kokkos::View<std::uint32_t*, MemSpace> group_mask{"kdem::group_mask", 0};  // bit g = in group g

  // Extra per-grain state that stages register (wall contact history, later membrane or bond
  // counters): aux(i, c). It travels with its grain wherever grains are copied (ghosts,
  // migration, sorting, checkpoints), so a stage never has to follow grains itself.
  Kokkos::View<real**, Kokkos::LayoutRight, MemSpace> aux{"kdem::aux", 0, 0};
  // Register `count` aux columns under `name`; returns the first column. Existing values kept.
  int add_aux(const std::string& name, int count);
  int aux_columns() const { return static_cast<int>(aux.extent(1)); }
  const std::vector<std::pair<std::string, int>>& aux_fields() const { return aux_fields_; }

  // Owned grains only: position at the last neighbour build (rebuild trigger).
  VecView x_at_build{"kdem::x_at_build", 0};

  // Ghost bookkeeping (index relative to n_local): owned grain it images, and its shift.
  IntView ghost_source{"kdem::ghost_source", 0};
  VecView ghost_shift{"kdem::ghost_shift", 0};

  int n_local = 0;
  int n_ghost = 0;

  int n_total() const { return n_local + n_ghost; }
  int capacity() const { return static_cast<int>(x.extent(0)); }

  // Grow the per-grain arrays to hold at least n grains, keeping the first n_total() entries.
  void reserve(int n);
  // Grow the ghost bookkeeping arrays to hold at least n ghosts.
  void reserve_ghosts(int n);

  // Bytes of device memory held by the per-grain arrays.
  std::size_t memory_bytes() const;

 private:
  std::vector<std::pair<std::string, int>> aux_fields_;  // (name, first column), in order
};

// Host-side description of grains, as read from a scene (explicit lists, a file, a generator).
struct GrainSet {
  std::vector<real> x, y, z, radius;
  std::vector<real> vx, vy, vz, wx, wy, wz;
  std::vector<int> material;
  std::vector<tag_t> tag;
  std::size_t size() const { return radius.size(); }
  void resize(std::size_t n);
};

// Copy a GrainSet into Particles as owned grains; mass and inertia from the material densities
// (solid spheres). densities[m] is material m's density.
void load_grains(Particles& p, const GrainSet& g, const std::vector<real>& densities);

}  // namespace kdem
