// Scene reader: round trips of every section, --set overrides, and the error paths (each
// message must name file:line:column and the dotted key).
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "io/scene_reader.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
using Catch::Matchers::StartsWith;

namespace {

// A small valid scene; the tests edit it by replacing one line or appending sections.
const std::string base_scene = R"([run]
dt = 1.0e-6
steps = 100
thermo_every = 10
seed = 7

[domain]
box = [[0.0, 0.1], [0.0, 0.1], [0.0, 0.1]]
periodic = [false, false, false]
gravity = [0.0, 0.0, -9.81]

[[material]]
name = "glass"
density = 2500.0
shear_modulus = 2.9e10
poisson_ratio = 0.2
friction = 0.5

[contact]
law = "hooke"
kn = 1.0e6
kt = 2.0e5
gamma_n = 10.0

[grains]
material = "glass"
positions = [[0.02, 0.05, 0.05], [0.0401, 0.05, 0.05]]
radii = [0.01, 0.01]
velocities = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  REQUIRE(pos != std::string::npos);
  return s.replace(pos, from.size(), to);
}

// The InputError message of reading `text` (test.toml), or "" when it reads fine.
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    read_scene_text(text, "test.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("scene reader: a full scene round-trips into the Scene struct", "[io][scene]") {
  const std::string text = base_scene + R"(
[damping]
viscous = 2.0
local = 0.1

[[contact.friction]]
materials = ["glass", "glass"]
value = 0.3

[[group]]
name = "left"
ids = [0]
velocity = [0.5, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 1.0]

[[group]]
name = "right"
ids = [1]
velocity = "fixed"

[output]
dir = "results"
)";
  const Scene s = read_scene_text(text, "dir/test.toml");
  CHECK(s.source_path == "dir/test.toml");
  CHECK(s.source_text == text);
  CHECK(s.run.dt == 1.0e-6);
  CHECK_FALSE(s.dt_auto);
  CHECK(s.run.steps == 100);
  CHECK(s.run.thermo_every == 10);
  CHECK(s.seed == 7);
  CHECK(s.domain.hi[0] == 0.1);
  CHECK(s.domain.gravity.z == -9.81);
  CHECK_FALSE(s.domain.periodic[2]);
  REQUIRE(s.materials.size() == 1);
  CHECK(s.materials[0].name == "glass");
  CHECK(s.materials[0].density == 2500.0);
  CHECK(s.materials[0].shear_modulus == 2.9e10);
  CHECK(s.materials[0].youngs_modulus == 2 * 2.9e10 * 1.2);
  CHECK(s.materials[0].friction == 0.5);
  CHECK(s.materials[0].restitution < 0);
  CHECK(s.contact.law == ContactLawKind::hooke);
  CHECK(s.contact.kn == 1.0e6);
  CHECK(s.contact.kt == 2.0e5);
  CHECK(s.contact.gamma_n == 10.0);
  CHECK(s.contact.gamma_t == 0.0);
  REQUIRE(s.contact.friction_overrides.size() == 1);
  CHECK(s.contact.friction_overrides[0].friction == 0.3);
  REQUIRE(s.damping.has_value());
  CHECK(s.damping->viscous == 2.0);
  CHECK(s.damping->viscous_rotational < 0);
  CHECK(s.damping->local == 0.1);
  REQUIRE(s.grains.size() == 2);
  CHECK(s.grains.x[1] == 0.0401);
  CHECK(s.grains.radius[0] == 0.01);
  CHECK(s.grains.vx[1] == -1.0);
  CHECK(s.grains.tag[1] == 1);
  CHECK(s.grains.material[0] == 0);
  REQUIRE(s.groups.size() == 2);
  CHECK(s.groups[0].name == "left");
  CHECK(s.groups[0].ids == std::vector<tag_t>{0});
  CHECK(s.groups[0].velocity->x == 0.5);
  CHECK(s.groups[0].angular_velocity->z == 1.0);
  CHECK_FALSE(s.groups[0].fixed);
  CHECK(s.groups[1].fixed);
  CHECK(s.output.dir == "dir/results");  // relative to the scene file
  CHECK(s.grains_source == "explicit lists");
}

TEST_CASE("scene reader: defaults", "[io][scene]") {
  std::string text = replace(base_scene, "dt = 1.0e-6\n", "");
  text = replace(text, "thermo_every = 10\n", "");
  const Scene s = read_scene_text(text, "test.toml");
  CHECK(s.dt_auto);
  CHECK(s.dt_safety == 0.2);
  CHECK(s.run.thermo_every == 1);  // max(1, steps / 100)
  CHECK_FALSE(s.force_dt);
  CHECK_FALSE(s.damping.has_value());
  CHECK(s.output.dir == "out");
  CHECK(s.run.skin == 0);
}

TEST_CASE("scene reader: dt = \"auto\", floats as integers, periodic as one bool", "[io][scene]") {
  std::string text = replace(base_scene, "dt = 1.0e-6", "dt = \"auto\"\ndt_safety = 0.1\nforce_dt = true\nskin = 1e-4");
  text = replace(text, "steps = 100", "steps = 2e4");
  text = replace(text, "periodic = [false, false, false]", "periodic = true");
  const Scene s = read_scene_text(text, "test.toml");
  CHECK(s.dt_auto);
  CHECK(s.dt_safety == 0.1);
  CHECK(s.force_dt);
  CHECK(s.run.skin == 1e-4);
  CHECK(s.run.steps == 20000);
  CHECK(s.domain.periodic[0]);
  CHECK(s.domain.periodic[2]);
}

TEST_CASE("scene reader: --set overrides by dotted path", "[io][scene][set]") {
  const Scene s = read_scene_text(
      base_scene, "test.toml",
      {"run.steps=250", "contact.kn=2e6", "material[0].density=2600", "material.0.friction = 0.25", "damping.local=0.2",
       "domain.gravity=[0,0,0]", "output.dir=run1", "contact.law=\"hertz\"", "run.dt=\"auto\""});
  CHECK(s.run.steps == 250);
  CHECK(s.contact.kn == 2e6);
  CHECK(s.materials[0].density == 2600);
  CHECK(s.materials[0].friction == 0.25);
  REQUIRE(s.damping.has_value());  // created by the override
  CHECK(s.damping->local == 0.2);
  CHECK(s.domain.gravity.z == 0.0);
  CHECK(s.output.dir == "run1");  // a bare word is a string
  CHECK(s.contact.law == ContactLawKind::hertz);
  CHECK(s.dt_auto);
  // Later overrides win.
  CHECK(read_scene_text(base_scene, "t.toml", {"run.steps=5", "run.steps=6"}).run.steps == 6);
}

TEST_CASE("scene reader: --set errors name the override", "[io][scene][set]") {
  CHECK_THAT(error_of(base_scene, {"run.steps=-1"}),
             StartsWith("--set run.steps=-1: run.steps: expected an integer >= 0"));
  CHECK_THAT(error_of(base_scene, {"run.stepz=1"}), StartsWith("--set run.stepz=1: run.stepz: unknown key; allowed:"));
  CHECK_THAT(error_of(base_scene, {"steps"}), ContainsSubstring("expected key=value"));
  CHECK_THAT(error_of(base_scene, {"material[3].density=1"}), ContainsSubstring("index out of range"));
  CHECK_THAT(error_of(base_scene, {"run.steps.x=1"}), ContainsSubstring("cannot set a key inside"));
}

// The [[wall]], [[phase]] and [membrane] readers name the --set override in their errors, not
// the override's own source position (line 1 column 5 of the "v = VALUE" document, which would
// blame line 1 of the scene file: "test.toml:1:5: wall[0].position: ...").
TEST_CASE("scene reader: --set errors in walls, phases and the membrane name the override", "[io][scene][set]") {
  const std::string walls = base_scene + R"(
[[wall]]
name = "zlo"
axis = "z"
side = "lo"
position = 0.0

[[phase]]
name = "one"
steps = 10

[membrane]
container = "auto"
pressure = [1.0e3, 1.0e3, "none"]
)";
  REQUIRE(error_of(walls).empty());
  CHECK_THAT(error_of(walls, {"wall[0].position=0.5"}),
             StartsWith("--set wall[0].position=0.5: wall[0].position: must lie inside domain.box"));
  CHECK_THAT(error_of(walls, {"wall[0].axis=q"}), StartsWith("--set wall[0].axis=q: wall[0].axis: expected"));
  CHECK_THAT(error_of(walls, {"phase[0].steps=-1"}),
             StartsWith("--set phase[0].steps=-1: phase[0].steps: expected a positive integer"));
  CHECK_THAT(error_of(walls, {"membrane.update_every=0"}),
             StartsWith("--set membrane.update_every=0: membrane.update_every: expected an integer >= 1"));
  // A bare word taken as a string keeps the override as its origin too; file values keep FILE:LINE:COL.
  CHECK_THAT(error_of(walls, {"wall[0].side=top"}), StartsWith("--set wall[0].side=top: wall[0].side: expected"));
  CHECK_THAT(error_of(replace(walls, "side = \"lo\"", "side = \"top\"")), StartsWith("test.toml:"));
  // Values as written in the file (docs/scenes.md), not toml++'s 17 digits ("-0.050000000000000003").
  CHECK_THAT(error_of(replace(walls, "position = 0.0\n", "position = 0.0\ntranslate = [0.0, -0.05]\n")),
             ContainsSubstring("wall[0].translate: expected an array of 3 numbers, got [0.0, -0.05]"));
  CHECK_THAT(error_of(replace(walls, "steps = 10\n", "steps = 10\ndt = -1.0e-5\n")),
             ContainsSubstring("phase[0].dt: expected a positive number, got -1.0e-5"));
  CHECK_THAT(error_of(walls, {"phase[0].dt=-1e-5"}), ContainsSubstring("got -1e-05"));
  // A phase's damping refuses a negative viscous_rotational, as [damping] does (it was taken as "= viscous").
  CHECK_THAT(error_of(replace(walls, "steps = 10\n", "steps = 10\ndamping = { viscous_rotational = -1.0 }\n")),
             ContainsSubstring("phase[0].damping.viscous_rotational: expected a number >= 0"));
}

TEST_CASE("scene reader: errors name file:line:column and the dotted key", "[io][scene][errors]") {
  struct Case {
    std::string from, to, expected;
  };
  const std::vector<Case> cases = {
      {"kn = 1.0e6", "kn = -3", "test.toml:21:6: contact.kn: expected a positive number, got -3"},
      {"kn = 1.0e6", "kn = \"stiff\"", "test.toml:21:6: contact.kn: expected a number, got \"stiff\""},
      {"kn = 1.0e6", "kn = 1.0e6\nkm = 3", "test.toml:22:1: contact.km: unknown key; allowed: law, kn, kt"},
      {"kn = 1.0e6\n", "", "test.toml:19:1: contact.kn: required key missing for law \"hooke\""},
      {"law = \"hooke\"", "law = \"spring\"",
       "test.toml:20:7: contact.law: expected one of hooke, hooke-no-history, hertz, hertz-mindlin"},
      {"density = 2500.0", "density = 0", "test.toml:14:11: material[0].density: expected a positive number, got 0"},
      {"density = 2500.0\n", "", "test.toml:12:1: material[0].density: required key missing"},
      {"poisson_ratio = 0.2", "poisson_ratio = 0.7",
       "test.toml:16:17: material[0].poisson_ratio: expected a number in (-1, 0.5)"},
      {"friction = 0.5", "friction = -0.1", "test.toml:17:12: material[0].friction: expected a number >= 0"},
      {"friction = 0.5", "friction = 0.5\nrolling_friction = -0.1",
       "test.toml:18:20: material[0].rolling_friction: expected a number >= 0"},
      {"friction = 0.5", "friction = 0.5\ntwisting_friction = -1",
       "test.toml:18:21: material[0].twisting_friction: expected a number >= 0"},
      {"friction = 0.5", "friction = 0.5\nrolling_damping = 1.5",
       "test.toml:18:19: material[0].rolling_damping: expected a number in [0, 1], got 1.5"},
      {"friction = 0.5", "friction = 0.5\ntwisting_damping = -0.5",
       "test.toml:18:20: material[0].twisting_damping: expected a number in [0, 1], got -0.5"},
      {"kn = 1.0e6", "kn = 1.0e6\nrolling_stiffness_factor = 0",
       "test.toml:22:28: contact.rolling_stiffness_factor: expected a positive number, got 0"},
      {"kn = 1.0e6", "kn = 1.0e6\ntwisting_stiffness_factor = -2",
       "test.toml:22:29: contact.twisting_stiffness_factor: expected a positive number, got -2"},
      {"shear_modulus = 2.9e10", "shear_modulus = 2.9e10\nyoungs_modulus = 7e10",
       "test.toml:16:18: material[0].youngs_modulus: give shear_modulus or youngs_modulus, not both"},
      {"steps = 100", "steps = 1.5", "test.toml:3:9: run.steps: expected an integer, got 1.5"},
      {"steps = 100\n", "", "test.toml:1:1: run.steps: required key missing"},
      {"dt = 1.0e-6", "dt = \"fast\"", "test.toml:2:6: run.dt: expected a positive number or \"auto\""},
      {"dt = 1.0e-6", "dt = -1.0", "test.toml:2:6: run.dt: expected a positive number or \"auto\", got -1.0"},
      {"thermo_every = 10", "thermo_every = 0", "test.toml:4:16: run.thermo_every: expected a positive integer, got 0"},
      {"seed = 7", "seed = -7", "test.toml:5:8: run.seed: expected an integer >= 0"},
      {"box = [[0.0, 0.1], [0.0, 0.1], [0.0, 0.1]]", "box = [[0.0, 0.1], [0.2, 0.1], [0.0, 0.1]]",
       "test.toml:8:20: domain.box[1]: the upper bound must be above the lower bound"},
      {"box = [[0.0, 0.1], [0.0, 0.1], [0.0, 0.1]]", "box = [[0.0, 0.1], [0.0, 0.1]]",
       "test.toml:8:7: domain.box: expected [[x0, x1], [y0, y1], [z0, z1]]"},
      {"gravity = [0.0, 0.0, -9.81]", "gravity = [0.0, -9.81]",
       "test.toml:10:11: domain.gravity: expected an array of 3 numbers"},
      {"periodic = [false, false, false]", "periodic = [false, 1, false]",
       "test.toml:9:20: domain.periodic[1]: expected true or false, got 1"},
      {"radii = [0.01, 0.01]", "radii = [0.01, -0.01]",
       "test.toml:28:16: grains.radii[1]: grain 1: radius must be positive, got -0.01"},
      {"radii = [0.01, 0.01]", "radii = [0.01, 0.0]",
       "test.toml:28:16: grains.radii[1]: grain 1: radius must be positive, got 0.0"},
      {"radii = [0.01, 0.01]", "radii = [0.01]", "test.toml:28:9: grains.radii: has 1 entries, positions has 2"},
      {"radii = [0.01, 0.01]\n", "", "test.toml:25:1: grains.radii: required with positions"},
      {"material = \"glass\"\npositions", "material = \"sand\"\npositions",
       "test.toml:26:12: grains.material: no material named \"sand\" (defined: \"glass\")"},
      {"[0.0401, 0.05, 0.05]", "[0.2, 0.05, 0.05]",
       "test.toml:27:34: grains.positions[1]: grain 1 (tag 1): centre x = 0.2 is outside the box [0, 0.1] (axis not periodic)"},
      {"[0.0401, 0.05, 0.05]", "[0.021, 0.05, 0.05]",
       "test.toml:27:34: grains.positions[1]: grains 0 (tag 0) and 1 (tag 1) overlap by 0.019 = 1.9 x the smaller radius (limit 0.5)"},
      {"velocities = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]", "velocities = [[1.0, 0.0, 0.0]]",
       "test.toml:29:14: grains.velocities: has 1 entries, positions has 2"},
      {"[run]", "[runn]\nx = 1\n[run]", "test.toml:1:2: runn: unknown section; allowed: run, domain, material"},
  };
  for (const auto& c : cases) {
    INFO("edit: " << c.from << "  ->  " << c.to);
    CHECK_THAT(error_of(replace(base_scene, c.from, c.to)), StartsWith(c.expected));
  }
}

TEST_CASE("scene reader: driven groups and receivers", "[io][scene][waves]") {
  const std::string text = base_scene + R"toml(
[[group]]
name = "source"
ids = [0]
displacement = ["1e-6 * sin(time)", 0.0, "free"]

[[group]]
name = "shaker"
ids = [1]
velocity = [0.5, "free", 0.0]

[[phase]]
steps = 10
[[phase.group]]
name = "shaker"
velocity = ["1e-3 * phase_time", 0.0, 0.0]
angular_velocity = [0.0, 0.0, 0.0]

[output]
receivers = ["shaker", "source"]
receivers_every = 5
)toml";
  const Scene s = read_scene_text(text, "test.toml");
  REQUIRE(s.groups.size() == 2);
  REQUIRE(s.groups[0].drive.has_value());
  const GroupDrive& d = *s.groups[0].drive;
  CHECK(d.displacement);
  CHECK(d.axis[0].kind == DriveComponent::Kind::expression);
  CHECK(d.axis[0].expression == "1e-6 * sin(time)");
  CHECK(d.axis[0].where == "test.toml:34:17: group[0].displacement[0]");
  CHECK(d.axis[1].kind == DriveComponent::Kind::number);
  CHECK(d.axis[2].kind == DriveComponent::Kind::free);
  CHECK_FALSE(s.groups[0].velocity.has_value());
  // A velocity with a "free" component is a drive (only all-number velocities stay constant).
  REQUIRE(s.groups[1].drive.has_value());
  CHECK_FALSE(s.groups[1].drive->displacement);
  CHECK(s.groups[1].drive->axis[0].value == 0.5);
  CHECK(s.groups[1].drive->axis[1].kind == DriveComponent::Kind::free);
  REQUIRE(s.phases.size() == 1);
  REQUIRE(s.phases[0].groups.size() == 1);
  CHECK(s.phases[0].groups[0].group == "shaker");
  REQUIRE(s.phases[0].groups[0].drive.has_value());
  CHECK(s.phases[0].groups[0].angular_velocity.has_value());
  CHECK(s.output.receivers == std::vector<std::string>{"shaker", "source"});
  CHECK(s.output.receivers_every == 5);
  // Expressions are parsed when the simulation is built (an unknown name is not the reader's).
  CHECK(error_of(replace(text, "sin(time)", "sin(tilt)")).empty());
  CHECK_THAT(error_of(replace(text, "receivers = [\"shaker\", \"source\"]\n", "")),
             StartsWith("test.toml:49:19: output.receivers_every: only with output.receivers"));
  CHECK_THAT(error_of(replace(text, "angular_velocity = [0.0, 0.0, 0.0]\n", "displacement = [0, 0, 0]\n")),
             StartsWith("test.toml:46:16: phase[0].group[0].displacement: not with velocity"));
  CHECK_THAT(
      error_of(replace(text, "velocity = [\"1e-3 * phase_time\", 0.0, 0.0]\nangular_velocity = [0.0, 0.0, 0.0]\n", "")),
      ContainsSubstring("phase[0].group[0]: give one of velocity, displacement and angular_velocity"));
  CHECK_THAT(error_of(replace(text, "name = \"shaker\"\nvelocity = [\"1e-3", "name = \"shook\"\nvelocity = [\"1e-3")),
             StartsWith("test.toml:44:8: phase[0].group[0].name: no [[group]] is named \"shook\""));
}

TEST_CASE("scene reader: more error paths", "[io][scene][errors]") {
  CHECK_THAT(error_of("[run\nsteps = 1"), StartsWith("test.toml:1:5: TOML syntax error:"));
  CHECK_THAT(error_of(base_scene + "[output]\ndir = 3\n"),
             StartsWith("test.toml:31:7: output.dir: expected a string, got 3"));
  CHECK_THAT(error_of(base_scene + "[[group]]\nname = \"g\"\nids = [5]\n"),
             StartsWith("test.toml:32:8: group[0].ids[0]: no grain has tag 5"));
  CHECK_THAT(error_of(base_scene + "[[group]]\nname = \"g\"\nids = [0]\nvelocity = \"stopped\"\n"),
             StartsWith("test.toml:33:12: group[0].velocity: expected [vx, vy, vz] (numbers, expressions of time or "
                        "\"free\") or \"fixed\", got \"stopped\""));
  CHECK_THAT(error_of(base_scene + "[[group]]\nname = \"g\"\nids = []\n"),
             ContainsSubstring("group[0].ids: the group has no grains"));
  CHECK_THAT(error_of(base_scene + "[damping]\nlocal = 1.0\n"),
             StartsWith("test.toml:31:9: damping.local: expected a number in [0, 1)"));
  CHECK_THAT(
      error_of(base_scene + "[[contact.friction]]\nmaterials = [\"glass\", \"ice\"]\nvalue = 0.1\n"),
      StartsWith("test.toml:31:23: contact.friction[0].materials[1]: no material named \"ice\" (defined: \"glass\")"));
  CHECK_THAT(
      error_of(base_scene + "[[contact.friction]]\nmaterials = [\"glass\"]\nvalue = 0.1\n"),
      StartsWith("test.toml:31:13: contact.friction[0].materials: expected two material names, got [\"glass\"]"));
  // Two grain sources.
  CHECK_THAT(error_of(replace(base_scene, "material = \"glass\"\npositions",
                              "material = \"glass\"\nfile = \"g.csv\"\npositions")),
             ContainsSubstring("grains: give exactly one grain source"));
  // No grain source.
  const std::string no_source = base_scene.substr(0, base_scene.find("positions"));
  CHECK_THAT(error_of(no_source), StartsWith("test.toml:25:1: grains.generate: give exactly one grain source"));
  // Missing sections.
  CHECK_THAT(error_of(replace(base_scene, "[contact]\nlaw = \"hooke\"\nkn = 1.0e6\nkt = 2.0e5\ngamma_n = 10.0\n", "")),
             StartsWith("test.toml: contact: required section missing"));
  // [material] instead of [[material]].
  CHECK_THAT(error_of(replace(base_scene, "[[material]]", "[material]")),
             ContainsSubstring("write each material as a [[material]] section"));
  // Duplicate material names.
  CHECK_THAT(error_of(replace(base_scene, "[contact]",
                              "[[material]]\nname = \"glass\"\ndensity = 1.0\nfriction = 0.1\n\n[contact]")),
             ContainsSubstring("material[1].name: material \"glass\" is defined twice"));
  // Several materials: grains.material is required.
  CHECK_THAT(error_of(replace(replace(base_scene, "[contact]",
                                      "[[material]]\nname = \"ice\"\ndensity = 900.0\nfriction = 0.1\n\n[contact]"),
                              "material = \"glass\"\n", "")),
             ContainsSubstring("grains.material: required key missing: the scene defines several materials"));
  // Law-specific keys.
  CHECK_THAT(error_of(replace(base_scene, "law = \"hooke\"", "law = \"hertz-mindlin\"")),
             StartsWith("test.toml:21:6: contact.kn: not used by law \"hertz-mindlin\""));
  CHECK_THAT(
      error_of(replace(replace(base_scene, "shear_modulus = 2.9e10\npoisson_ratio = 0.2\n", ""),
                       "law = \"hooke\"\nkn = 1.0e6\nkt = 2.0e5\ngamma_n = 10.0", "law = \"hertz-mindlin\"")),
      ContainsSubstring("contact.law: law \"hertz-mindlin\" needs material[0] (\"glass\") to give shear_modulus"));
}

TEST_CASE("scene reader: the generator section and its errors", "[io][scene][generate]") {
  const std::string pre = base_scene.substr(0, base_scene.find("positions"));
  const std::string gen =
      pre + "[grains.generate]\ncount = 50\nradius = { distribution = \"uniform\", min = 0.004, max = 0.006 }\n";
  const Scene s = read_scene_text(gen, "test.toml");
  REQUIRE(s.grains.size() == 50);
  for (std::size_t i = 0; i < 50; ++i) {
    CHECK(s.grains.radius[i] >= 0.004);
    CHECK(s.grains.radius[i] <= 0.006);
    CHECK(s.grains.tag[i] == static_cast<tag_t>(i));
  }
  CHECK_THAT(s.grains_source, ContainsSubstring("random-loose, seed 7"));
  // --set reaches into the generator table.
  CHECK(read_scene_text(gen, "test.toml", {"grains.generate.count=10"}).grains.size() == 10);
  CHECK(read_scene_text(gen, "test.toml", {"grains.generate.method=\"lattice\"", "grains.generate.lattice=\"hcp\""})
            .grains.size() == 50);
  // Errors.
  CHECK_THAT(error_of(gen, {"grains.generate.count=0"}),
             StartsWith("--set grains.generate.count=0: grains.generate.count: expected a positive integer"));
  CHECK_THAT(error_of(gen + "colour = 1\n"),
             StartsWith("test.toml:30:1: grains.generate.colour: unknown key; allowed: count, radius"));
  CHECK_THAT(error_of(replace(gen, "min = 0.004, max = 0.006", "min = 0.006, max = 0.004")),
             StartsWith("test.toml:29:57: grains.generate.radius.max: must be >= min (0.006), got 0.004"));
  CHECK_THAT(error_of(replace(gen, "distribution = \"uniform\"", "distribution = \"normal\"")),
             StartsWith("test.toml:29:27: grains.generate.radius.distribution: expected one of uniform, constant"));
  CHECK_THAT(error_of(gen + "method = \"poured\"\n"),
             StartsWith("test.toml:30:10: grains.generate.method: expected one of random-loose, lattice"));
  CHECK_THAT(
      error_of(gen + "region = [[0.0, 0.2], [0.0, 0.1], [0.0, 0.1]]\n"),
      StartsWith(
          "test.toml:30:11: grains.generate.region[0]: the region must lie inside domain.box (0, 0.1), got [0.0, 0.2]"));
  // Too many grains for the region.
  CHECK_THAT(error_of(gen, {"grains.generate.count=5000"}),
             ContainsSubstring("grains.generate: random-loose placement fitted only"));
  CHECK_THAT(error_of(gen, {"grains.generate.count=5000", "grains.generate.method=\"lattice\""}),
             ContainsSubstring("simple cubic lattice with spacing 0.012 holds only 512 of the 5000 grains"));
  // A number is a constant radius.
  CHECK(
      read_scene_text(
          replace(gen, "radius = { distribution = \"uniform\", min = 0.004, max = 0.006 }", "radius = 0.005"), "t.toml")
          .grains.radius[3] == 0.005);
}

TEST_CASE("scene reader: CSV grain files relative to the scene", "[io][scene][csv]") {
  const auto dir = test::fresh_dir("kdem_test_scene_csv");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "g.csv");
    f << "x,y,z,radius,material,tag\n0.02,0.05,0.05,0.01,glass,10\n0.05,0.05,0.05,0.01,0,11\n";
  }
  const std::string pre = base_scene.substr(0, base_scene.find("positions"));
  const std::string text = pre + "file = \"g.csv\"\n[[group]]\nname = \"a\"\nids = [11]\nvelocity = \"fixed\"\n";
  const Scene s = read_scene_text(text, (dir / "scene.toml").string());
  REQUIRE(s.grains.size() == 2);
  CHECK(s.grains.tag[0] == 10);
  CHECK(s.grains.x[1] == 0.05);
  CHECK(s.groups[0].ids[0] == 11);
  // Errors carry the CSV line and the scene location.
  {
    std::ofstream f(dir / "g.csv");
    f << "x,y,z,radius\n0.02,0.05,0.05,0.01\n0.05,0.05,0.05,-0.01\n";
  }
  const std::string e = error_of(text, {});  // path "test.toml": g.csv is looked up next to it
  CHECK_THAT(e, ContainsSubstring("g.csv: cannot open grain file"));
  try {
    read_scene_text(text, (dir / "scene.toml").string());
    FAIL("no error");
  } catch (const InputError& err) {
    CHECK_THAT(std::string(err.what()),
               StartsWith((dir / "g.csv").string() + ":3: grain 1 (tag 1): radius must be positive"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("scene reader: read_scene reads a file and reports a missing one", "[io][scene]") {
  const auto path = test::scratch_path("kdem_test_read_scene.toml");
  {
    std::ofstream f(path);
    f << base_scene;
  }
  CHECK(read_scene(path.string()).grains.size() == 2);
  std::filesystem::remove(path);
  CHECK_THROWS_AS(read_scene(path.string()), InputError);
}
