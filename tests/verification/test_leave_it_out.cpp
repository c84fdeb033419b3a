// "Leave it out": a scene with a history-free law and no damping allocates no per-pair
// history, builds no damping stage and launches no history-remap or damping kernel; asking for
// history or damping adds exactly those. Kernels are observed with the Kokkos Tools callbacks
// (every kdem kernel is labelled), allocations through the stages' memory_bytes().
#include <catch2/catch_test_macros.hpp>

#include <set>
#include <string>

#include "contact/contact_factory.hpp"
#include "contact/hooke.hpp"
#include "contact/pair_stage.hpp"
#include "core/simulation.hpp"

using namespace kdem;

namespace {

std::set<std::string>* g_kernels = nullptr;
void record_kernel(const char* name, const uint32_t, uint64_t* id) {
  if (g_kernels) g_kernels->insert(name);
  *id = 0;
}

// Records the labels of every parallel_for / parallel_reduce launched while alive.
struct KernelRecorder {
  std::set<std::string> names;
  KernelRecorder() {
    g_kernels = &names;
    Kokkos::Tools::Experimental::set_begin_parallel_for_callback(record_kernel);
    Kokkos::Tools::Experimental::set_begin_parallel_reduce_callback(record_kernel);
  }
  ~KernelRecorder() {
    Kokkos::Tools::Experimental::set_begin_parallel_for_callback(nullptr);
    Kokkos::Tools::Experimental::set_begin_parallel_reduce_callback(nullptr);
    g_kernels = nullptr;
  }
  bool any_containing(const std::string& s) const {
    for (const auto& n : names)
      if (n.find(s) != std::string::npos) return true;
    return false;
  }
};

// A short chain of 4 overlapping grains, sliding past each other (so a history law would store
// non-zero shear history).
void load_chain(Simulation& sim) {
  GrainSet g;
  g.resize(4);
  for (int i = 0; i < 4; ++i) {
    g.x[i] = 0.0199 * i;
    g.radius[i] = 0.01;
    g.vy[i] = (i % 2 ? 0.01 : -0.01);
    g.tag[i] = i;
  }
  load_grains(sim.particles(), g, {2500});
}

DomainSettings box() {
  DomainSettings d;
  d.lo = {-0.1, -0.1, -0.1};
  d.hi = {0.2, 0.1, 0.1};
  return d;
}

ContactSettings hooke(ContactLawKind law) {
  ContactSettings c;
  c.law = law;
  c.kn = 1e5;
  c.kt = 2e4;
  c.gamma_n = 10;
  c.gamma_t = 5;
  return c;
}

MaterialList one_material() {
  Material m;
  m.name = "grain";
  m.density = 2500;
  m.friction = 0.5;
  return {m};
}

}  // namespace

TEST_CASE("leave it out: history-free law, no damping -> no history, no damping kernel",
          "[verification][leave-it-out]") {
  RunSettings run;
  run.dt = 1e-6;
  Simulation sim(box(), run);
  load_chain(sim);
  sim.add_stage(make_pair_stage(hooke(ContactLawKind::hooke_no_history), one_material()));
  REQUIRE(make_damping_stage(DampingSettings{}) == nullptr);  // all-zero [damping] = no stage

  KernelRecorder rec;
  sim.run(20);
  REQUIRE(sim.stages().size() == 1);
  CHECK(sim.stages()[0]->name() == "pair:hooke-no-history");
  auto* pair = sim.find_stage<PairStage<HookeNoHistoryLaw>>();
  REQUIRE(pair != nullptr);
  CHECK(pair->history().memory_bytes() == 0);
  CHECK_FALSE(rec.any_containing("damping"));
  CHECK_FALSE(rec.any_containing("pair_state"));
  CHECK(rec.any_containing("kdem::contact::pair_hooke-no-history"));
}

TEST_CASE("leave it out: a history law and damping add exactly history and the damping kernels",
          "[verification][leave-it-out]") {
  RunSettings run;
  run.dt = 1e-6;
  Simulation sim(box(), run);
  load_chain(sim);
  sim.add_stage(make_pair_stage(hooke(ContactLawKind::hooke), one_material()));
  DampingSettings d;
  d.local = 0.1;
  d.viscous = 1.0;
  auto damping = make_damping_stage(d);
  REQUIRE(damping != nullptr);
  sim.add_stage(std::move(damping));

  KernelRecorder rec;
  sim.run(20);
  REQUIRE(sim.stages().size() == 2);
  CHECK(sim.stages()[0]->name() == "pair:hooke");
  CHECK(sim.stages()[1]->name() == "damping");  // after the pair stage: it reads the force sum
  auto* pair = sim.find_stage<PairStage<HookeLaw>>();
  REQUIRE(pair != nullptr);
  // 3 contacts x 3 history values at least.
  CHECK(pair->history().memory_bytes() >= 3 * 3 * sizeof(real));
  CHECK(rec.any_containing("kdem::contact::damping_local"));
  CHECK(rec.any_containing("kdem::contact::damping_viscous"));
}
