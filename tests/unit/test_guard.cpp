// The NaN/Inf guard: a non-finite force is caught within check_every steps, naming the step,
// the grain tag and the stage that produced it.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <limits>

#include "core/error.hpp"
#include "core/simulation.hpp"

using namespace kdem;

namespace {

// A stage that poisons the force on one grain from a given step on.
class PoisonStage final : public Stage {
 public:
  PoisonStage(long from_step, int index) : from_(from_step), index_(index) {}
  std::string name() const override { return "poison"; }
  void apply(Simulation& sim) override {
    if (sim.current_step() < from_) return;
    const auto f = sim.particles().f;
    const int i = index_;
    const real nan = std::numeric_limits<real>::quiet_NaN();  // host-side (constexpr host function)
    Kokkos::parallel_for(
        "kdem::test::poison", Kokkos::RangePolicy<ExecSpace>(0, 1), KOKKOS_LAMBDA(const int) { f(i, 1) = nan; });
  }

 private:
  long from_;
  int index_;
};

std::unique_ptr<Simulation> three_grains(int check_every) {
  DomainSettings ds;
  ds.lo = {-1, -1, -1};
  ds.hi = {1, 1, 1};
  RunSettings rs;
  rs.dt = 1e-4;
  rs.check_every = check_every;
  auto sim = std::make_unique<Simulation>(ds, rs, Comm::self());
  GrainSet g;
  g.resize(3);
  g.radius = {0.01, 0.01, 0.01};
  g.x = {-0.5, 0.0, 0.5};
  g.tag = {10, 20, 30};
  load_grains(sim->particles(), g, {1000.0});
  return sim;
}

}  // namespace

TEST_CASE("a non-finite force is caught, naming step, grain and stage", "[guard]") {
  auto sim = three_grains(50);
  sim->add_stage(std::make_unique<PoisonStage>(120, 1));
  try {
    sim->run(1000);
    FAIL("the guard did not stop the run");
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    INFO(msg);
    // Poisoned from step 120 on (current_step() counts completed steps): caught in that step
    // when checking every step, at the next checked step otherwise.
    REQUIRE(sim->current_step() == 149);
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("grain tag 20"));
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("stage 'poison'"));
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("step 149"));
  }
}

TEST_CASE("checking every step catches the poison in the step it appears", "[guard]") {
  auto sim = three_grains(1);
  sim->add_stage(std::make_unique<PoisonStage>(120, 0));
  try {
    sim->run(1000);
    FAIL("the guard did not stop the run");
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    INFO(msg);
    REQUIRE(sim->current_step() == 120);
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("grain tag 10"));
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("stage 'poison'"));
  }
}

TEST_CASE("with the guard off the poisoned run goes on (the guard is what stops it)", "[guard]") {
  auto sim = three_grains(0);
  sim->add_stage(std::make_unique<PoisonStage>(120, 1));
  REQUIRE_NOTHROW(sim->run(140));
}

TEST_CASE("a non-finite velocity is caught at the next step", "[guard]") {
  auto sim = three_grains(10);
  sim->setup();
  // Poison a velocity directly: the next checked step reports the velocity (the integrator).
  const auto v = sim->particles().v;
  const real inf = std::numeric_limits<real>::infinity();  // host-side (constexpr host function)
  Kokkos::parallel_for(
      "kdem::test::poison_v", Kokkos::RangePolicy<ExecSpace>(0, 1), KOKKOS_LAMBDA(const int) { v(2, 0) = inf; });
  try {
    sim->run(100);
    FAIL("the guard did not stop the run");
  } catch (const NumericalError& e) {
    const std::string msg = e.what();
    INFO(msg);
    // The infinite velocity moves the grain to infinity in the first drift; the rebuild check
    // sees it at once.
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("grain tag 30"));
    REQUIRE_THAT(msg, Catch::Matchers::ContainsSubstring("non-finite position"));
    REQUIRE(sim->current_step() == 0);
  }
}
