// Bad grain-wall states: a grain overlapping a wall beyond run.overlap_limit at set-up is an
// InputError (exit 2) naming the grain tag and the wall; a grain driven that deep during a run
// stops it with a NumericalError (exit 3); a wall normal to a periodic axis is refused.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <filesystem>
#include <string>

#include "core/error.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;

namespace {

std::string scene_file() {
  const auto dir = test::scratch_path("wall-limits");
  std::filesystem::create_directories(dir / "out");
  return (dir / "s.toml").string();
}

// One grain of radius 0.05 m at height z over a floor at z = 0 (box z in [-1, 1]).
std::string floor_scene(const std::string& z, const std::string& vz, const std::string& extra = "") {
  return R"(
[run]
dt = 1.0e-5
steps = 10
)" + extra +
         R"(
[domain]
box = [[-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0]]
gravity = [0.0, 0.0, 0.0]

[[material]]
name = "m"
density = 2500.0
youngs_modulus = 7.0e10
poisson_ratio = 0.25
friction = 0.3

[contact]
law = "hooke"
kn = 1.0e4
kt = 2000.0

[grains]
material = "m"
positions = [[0.0, 0.0, 0.5], [0.0, 0.3, )" +
         z + R"(]]
radii = [0.05, 0.05]
velocities = [[0.0, 0.0, 0.0], [0.0, 0.0, )" +
         vz + R"(]]

[[wall]]
name = "floor"
axis = "z"
side = "lo"
position = 0.0
)";
}

std::string error_of(const std::string& text) {
  try {
    const Scene s = read_scene_text(text, scene_file());
    auto sim = build_simulation(s);
    sim->setup();
    for (int n = 0; n < 2000; ++n) sim->step();
  } catch (const InputError& e) {
    return std::string("input: ") + e.what();
  } catch (const NumericalError& e) {
    return std::string("numerical: ") + e.what();
  }
  return "none";
}

}  // namespace

TEST_CASE("a grain starting beyond a wall is refused at set-up, naming the tag and the wall") {
  // Centre 0.3 m past the floor: overlap 0.35 m = 7 x the radius.
  const std::string e = error_of(floor_scene("-0.3", "0.0"));
  INFO(e);
  CHECK_THAT(e, ContainsSubstring("input: "));
  CHECK_THAT(e, ContainsSubstring("wall[0] 'floor': grain tag 1 overlaps the wall by 0.35 = 7 x its radius"));
  CHECK_THAT(e, ContainsSubstring("above the overlap limit 0.5"));
  // Within the limit (0.4 x the radius) it starts; with the limit off it starts too.
  CHECK(error_of(floor_scene("0.03", "0.0")) == "none");
  CHECK(error_of(floor_scene("-0.3", "0.0", "overlap_limit = 0\n")) == "none");
}

TEST_CASE("a grain driven through a wall during a run stops it, naming the step, tag and wall") {
  // 50 m/s into a soft floor: the overlap passes 0.5 x the radius within the run.
  const std::string e = error_of(floor_scene("0.06", "-50.0", "overlap_check_every = 1\n"));
  INFO(e);
  CHECK_THAT(e, ContainsSubstring("numerical: step "));
  CHECK_THAT(e, ContainsSubstring("grain tag 1 overlaps wall 'floor' by"));
  CHECK_THAT(e, ContainsSubstring("above the overlap limit 0.5"));
}

TEST_CASE("a wall normal to a periodic axis is refused, naming the wall and the axis") {
  std::string text = floor_scene("0.5", "0.0");
  const std::string box = "gravity = [0.0, 0.0, 0.0]\n";
  text.replace(text.find(box), box.size(), box + "periodic = [false, false, true]\n");
  const std::string e = error_of(text);
  INFO(e);
  CHECK_THAT(e, ContainsSubstring("input: "));
  CHECK_THAT(e, ContainsSubstring("wall[0] 'floor': axis = \"z\", but domain.periodic makes that axis periodic"));
  // Along a non-periodic axis the same wall is fine.
  std::string ok = floor_scene("0.5", "0.0");
  ok.replace(ok.find(box), box.size(), box + "periodic = [true, false, false]\n");
  CHECK(error_of(ok) == "none");
}
