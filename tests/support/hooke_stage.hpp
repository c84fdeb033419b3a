#pragma once
// A Hooke pair stage with one material, for tests that build simulations in code.
#include <memory>

#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"

namespace kdem::test {

inline std::unique_ptr<PairStage<HookeLaw>> hooke_stage(real kn, real kt, real gn, real gt, real mu) {
  Kokkos::View<HookeLaw::PairParams**, MemSpace> table("hooke_table", 1, 1);
  auto h = Kokkos::create_mirror_view(table);
  HookeLaw::PairParams pp;
  pp.kn = kn;
  pp.kt = kt;
  pp.gamma_n = gn;
  pp.gamma_t = gt;
  pp.mu = mu;
  h(0, 0) = pp;
  Kokkos::deep_copy(table, h);
  return std::make_unique<PairStage<HookeLaw>>(table);
}

}  // namespace kdem::test
