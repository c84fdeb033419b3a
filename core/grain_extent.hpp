#pragma once
// The extent of all ranks' owned grains along each axis: of their centres (grow = 0) or of
// their spheres (grow = 1). Collective: every rank must call it and gets the same answer;
// with no grains anywhere lo = +inf and hi = -inf.
#include <array>

#include "core/comm.hpp"
#include "core/particles.hpp"

namespace kdem {

void global_grain_extent(const Particles& p, const Comm& comm, real grow, std::array<real, 3>& lo,
                         std::array<real, 3>& hi);

}  // namespace kdem
