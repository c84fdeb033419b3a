#pragma once
// Deleting grains mid-run (a [[phase]]'s remove_grains: the seed flattened a rained sample by
// removing the grains above a height).
#include <array>

#include "core/particles.hpp"

namespace kdem {

class Simulation;

// Remove the owned grains whose centre lies in the box lo <= x <= hi (all three axes); the
// others keep their order (core's compact_owned: every per-grain field, aux columns included;
// x_at_build is left for the rebuild to reset).
// Ghosts are dropped (n_ghost = 0): the caller must rebuild before the next force evaluation.
// Returns the number of grains removed on this rank.
int remove_grains_in_box(Particles& p, const std::array<real, 3>& lo, const std::array<real, 3>& hi);

// The same on a Simulation, followed by Simulation::request_rebuild(): the next step rebuilds
// ghosts and the neighbour list (pair history is carried over by tags, so the remaining
// contacts keep theirs). Returns the number removed on this rank.
int remove_grains_in_box(Simulation& sim, const std::array<real, 3>& lo, const std::array<real, 3>& hi);

}  // namespace kdem
