#pragma once
// Helpers for the parallel-bond tests (verification, unit and MPI): bonded simulations built in
// code through the contact factory, exactly as build_simulation does for a scene with [bond].
#include <cmath>
#include <memory>
#include <vector>

#include "contact/bond_book.hpp"
#include "contact/bond_stage.hpp"
#include "contact/contact_factory.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"

namespace kdem::bondtest {

inline MaterialList one_material(real density) {
  Material m;
  m.name = "rock";
  m.density = density;
  m.friction = 0.5;
  return {m};
}

inline ContactSettings hooke(real kn, real gamma_n = 0) {
  ContactSettings c;
  c.law = ContactLawKind::hooke;
  c.kn = kn;
  c.kt = 2.0 / 7.0 * kn;
  c.gamma_n = gamma_n;
  c.gamma_t = 0.5 * gamma_n;
  return c;
}

// Add the bonded Hooke pair stage and ask for installation at setup.
inline BondBook* add_bonded_stage(Simulation& sim, const ContactSettings& c, const MaterialList& mats,
                                  const BondSettings& b) {
  sim.add_stage(make_pair_stage(c, mats, &b));
  auto* stage = sim.find_stage<BondedStage>();
  if (b.install == BondInstallAt::start) stage->install_at_next_rebuild(b.install_gap, 0);
  return dynamic_cast<BondBook*>(stage);
}

// Host copy of one grain's vector field by tag.
inline Vec3 field_of(const Simulation& sim, const VecView& f, tag_t tag) {
  const auto& p = sim.particles();
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), p.tag);
  auto hf = Kokkos::create_mirror_view_and_copy(HostSpace(), f);
  for (int i = 0; i < p.n_local; ++i)
    if (ht(i) == tag) return Vec3{hf(i, 0), hf(i, 1), hf(i, 2)};
  return Vec3{NAN, NAN, NAN};
}

// The bond state entries (all listed pairs) on the host.
inline std::vector<std::vector<real>> bond_entries(const BondBook& book) {
  const auto& st = book.bond_state();
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), st.values);
  std::vector<std::vector<real>> out;
  for (int k = 0; k < st.entries(); ++k) {
    if (h(k, ParallelBond::intact) == 0) continue;
    std::vector<real> e(ParallelBond::state_size);
    for (int c = 0; c < ParallelBond::state_size; ++c) e[c] = h(k, c);
    out.push_back(e);
  }
  return out;
}

}  // namespace kdem::bondtest
