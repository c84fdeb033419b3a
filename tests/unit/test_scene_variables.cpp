// [variables] of a scene (boundary/scene_variables.hpp): resolution in dependency order, cycles,
// bad names and values, --set overrides through the scene reader, and the refusal of names that
// are built-in variables; the user columns of thermo.csv (boundary/user_columns.hpp) computed
// from a row, and their name and expression errors.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "boundary/scene_variables.hpp"
#include "boundary/user_columns.hpp"
#include "core/error.hpp"
#include "io/build_simulation.hpp"
#include "io/scene_reader.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;

namespace {

SceneVariableInput number(const std::string& name, double v) {
  SceneVariableInput in;
  in.name = name;
  in.value = v;
  in.where = "t.toml:1:1";
  return in;
}

SceneVariableInput expr(const std::string& name, const std::string& text) {
  SceneVariableInput in;
  in.name = name;
  in.is_expression = true;
  in.text = text;
  in.where = "t.toml:2:1";
  return in;
}

std::string resolve_error(const std::vector<SceneVariableInput>& in) {
  try {
    resolve_scene_variables(in);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

double value_of(const SceneVariables& v, const std::string& name) {
  for (const SceneVariable& x : v)
    if (x.name == name) return x.value;
  FAIL("no variable " << name);
  return 0;
}

// One grain in a closed box: a scene without walls or phases.
const std::string base = R"(
[run]
dt = 1e-6
steps = 10
[domain]
box = [[0.0, 0.01], [0.0, 0.01], [0.0, 0.01]]
[[material]]
name = "glass"
density = 2500.0
youngs_modulus = 7e10
poisson_ratio = 0.25
friction = 0.3
[contact]
law = "hooke"
kn = 1e4
kt = 2e3
gamma_n = 0.0
gamma_t = 0.0
[grains]
positions = [[0.005, 0.005, 0.005]]
radii = [0.001]
velocities = [[0.1, 0.0, 0.0]]
)";

std::string read_error(const std::string& extra, const std::vector<std::string>& sets = {}) {
  try {
    read_scene_text(base + extra, "test.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string build_error(const std::string& extra, const std::vector<std::string>& sets = {}) {
  try {
    build_simulation(read_scene_text(base + extra, "test.toml", sets));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("scene variables resolve in dependency order, whatever the order of definition", "[unit][variables]") {
  // c depends on b, b on a and d; listed before what they read.
  const SceneVariables v = resolve_scene_variables(
      {expr("c", "b * 2 + a"), expr("b", "a + d"), number("a", 1.5), number("d", 10), expr("e", "3")});
  REQUIRE(v.size() == 5);
  CHECK(v[0].name == "c");  // the inputs' order is kept
  CHECK(value_of(v, "a") == 1.5);
  CHECK(value_of(v, "d") == 10);
  CHECK(value_of(v, "b") == 11.5);
  CHECK(value_of(v, "c") == 11.5 * 2 + 1.5);
  CHECK(value_of(v, "e") == 3);
  CHECK(v[0].where == "t.toml:2:1");
  // muparser's functions and the ternary are available; dots inside names read as '_'.
  const SceneVariables w = resolve_scene_variables({number("p_x", 4), expr("q", "sqrt(p.x) > 1 ? max(p_x, 7) : 0")});
  CHECK(value_of(w, "q") == 7);
  CHECK(resolve_scene_variables({}).empty());
}

TEST_CASE("scene variables: cycles, unknown names and bad values name the key", "[unit][variables]") {
  CHECK_THAT(resolve_error({expr("a", "b + 1"), expr("b", "2 * a")}),
             ContainsSubstring("t.toml:2:1: variables.a: the variables refer to each other in a cycle: a -> b -> a"));
  CHECK_THAT(resolve_error({number("x", 1), expr("a", "b"), expr("b", "c"), expr("c", "a * x")}),
             ContainsSubstring("variables.a: the variables refer to each other in a cycle: a -> b -> c -> a"));
  CHECK_THAT(resolve_error({expr("a", "a + 1")}),
             ContainsSubstring("variables.a: the variables refer to each other in a cycle: a -> a"));
  // A dependency that is fine and a cycle behind it: the cycle is named from where it closes.
  CHECK_THAT(resolve_error({expr("a", "b"), expr("b", "c + 1"), expr("c", "b")}),
             ContainsSubstring("cycle: b -> c -> b"));
  const std::string unknown = resolve_error({number("a", 1), expr("b", "a + time")});
  CHECK_THAT(unknown, ContainsSubstring("t.toml:2:1: variables.b: cannot read expression \"a + time\""));
  CHECK_THAT(unknown, ContainsSubstring("time"));
  CHECK_THAT(resolve_error({expr("b", "(1 + 2")}), ContainsSubstring("variables.b: cannot read expression \"(1 + 2\""));
  CHECK_THAT(resolve_error({expr("b", "1 / 0")}),
             ContainsSubstring("variables.b: the expression \"1 / 0\" is not a finite number"));
  CHECK_THAT(resolve_error({number("a", 0), expr("b", "log(a)")}),
             ContainsSubstring("variables.b: the expression \"log(a)\" is not a finite number"));
  CHECK_THAT(resolve_error({number("a", std::nan(""))}), ContainsSubstring("variables.a: expected a finite number"));
  CHECK_THAT(resolve_error({number("2x", 1)}), ContainsSubstring("variables.2x: \"2x\" is not a valid variable name"));
  CHECK_THAT(resolve_error({number("a-b", 1)}), ContainsSubstring("is not a valid variable name"));
  CHECK_THAT(resolve_error({number("a", 1), number("a", 2)}),
             ContainsSubstring("variables.a: variable \"a\" is defined twice"));
}

TEST_CASE("scene variables: a name that is a built-in variable is refused", "[unit][variables]") {
  ExpressionVariables vars;
  vars.define("time");
  vars.define("lid_force");
  define_scene_variables(vars, {{"p", 2.0, "t.toml:1:1"}}, "the wall targets");
  CHECK(vars.get("p") == 2.0);
  try {
    define_scene_variables(vars, {{"lid_force", 1.0, "t.toml:3:1"}}, "the wall targets");
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(
        std::string(e.what()) ==
        "t.toml:3:1: variables.lid_force: \"lid_force\" is a built-in variable of the wall targets; choose another name");
  }
}

TEST_CASE("scene reader: [variables] with numbers, expressions and --set overrides", "[unit][variables][io]") {
  const std::string vars = R"(
[variables]
p_confining = 100e3
p_final = "2.5 * p_confining"
steps_per_phase = 400
)";
  const Scene s = read_scene_text(base + vars, "test.toml");
  REQUIRE(s.variables.size() == 3);
  CHECK(value_of(s.variables, "p_confining") == 100e3);
  CHECK(value_of(s.variables, "p_final") == 250e3);
  CHECK(value_of(s.variables, "steps_per_phase") == 400);
  CHECK_THAT(s.variables[0].where, ContainsSubstring("test.toml:"));
  // A number override: every variable that reads it follows.
  const Scene a = read_scene_text(base + vars, "test.toml", {"variables.p_confining=2e5"});
  CHECK(value_of(a.variables, "p_confining") == 2e5);
  CHECK(value_of(a.variables, "p_final") == 5e5);
  // An expression override (a value that is not TOML is a string, hence an expression).
  const Scene b = read_scene_text(base + vars, "test.toml", {"variables.p_final=3 * p_confining"});
  CHECK(value_of(b.variables, "p_final") == 3e5);
  const Scene c = read_scene_text(base + vars, "test.toml", {"variables.p_confining=\"1e3 * 7\""});
  CHECK(value_of(c.variables, "p_confining") == 7e3);
  CHECK(value_of(c.variables, "p_final") == 17.5e3);
  // No [variables]: none, and nothing else changes.
  CHECK(read_scene_text(base, "test.toml").variables.empty());
}

TEST_CASE("scene reader: bad [variables] and --set variables name the file or option and key",
          "[unit][variables][io]") {
  CHECK_THAT(read_error("[variables]\na = true\n"),
             ContainsSubstring("test.toml:24:5: variables.a: expected a number or an expression string, got"));
  CHECK_THAT(read_error("[variables]\na = \"  \"\n"),
             ContainsSubstring("variables.a: expected a number or an expression, got an empty string"));
  CHECK_THAT(read_error("[variables]\na = nan\n"), ContainsSubstring("variables.a: expected a finite number"));
  CHECK_THAT(
      read_error("[variables]\na = \"b\"\nb = \"a\"\n"),
      ContainsSubstring("test.toml:24:5: variables.a: the variables refer to each other in a cycle: a -> b -> a"));
  CHECK_THAT(read_error("[variables]\na = \"b * 2\"\n"),
             ContainsSubstring("test.toml:24:5: variables.a: cannot read expression \"b * 2\""));
  // --set may only change a variable the file defines.
  CHECK_THAT(read_error("[variables]\na = 1\nb = 2\n", {"variables.c=3"}),
             ContainsSubstring(
                 "--set variables.c=3: variables.c: the scene defines no variable \"c\" (its [variables]: a, b)"));
  CHECK_THAT(read_error("", {"variables.c=3"}),
             ContainsSubstring(
                 "--set variables.c=3: variables.c: the scene defines no variable \"c\" (its [variables]: none)"));
  CHECK_THAT(read_error("[variables]\na = 1\nb = \"a\"\n", {"variables.a=b + 1"}),
             ContainsSubstring("variables.a: the variables refer to each other in a cycle: a -> b -> a"));
  CHECK_THAT(read_error("[variables]\na = 1\n", {"variables.a=[1, 2]"}),
             ContainsSubstring("--set variables.a=[1, 2]: variables.a: expected a number or an expression string"));
}

TEST_CASE("scene variables may not be named as a thermo column or a clock variable", "[unit][variables][io]") {
  // A scene without any expression: the names are reserved all the same.
  CHECK_THAT(
      build_error("[variables]\ntime = 1\n"),
      ContainsSubstring("test.toml:24:8: variables.time: \"time\" is a built-in variable of the scene's expressions "
                        "(a thermo column, dt, phase_time or phase_step); choose another name"));
  CHECK_THAT(build_error("[variables]\nkinetic_energy = 1\n"),
             ContainsSubstring("variables.kinetic_energy: \"kinetic_energy\" is a built-in"));
  CHECK_THAT(build_error("[variables]\nphase_step = 1\n"),
             ContainsSubstring("variables.phase_step: \"phase_step\" is a built-in"));
  CHECK_THAT(build_error("[variables]\ndt = 1\n"), ContainsSubstring("variables.dt: \"dt\" is a built-in"));
  CHECK_THAT(build_error("[variables]\nphase = 1\n"), ContainsSubstring("variables.phase: \"phase\" is a built-in"));
  CHECK(build_error("[variables]\nspeed = 1\n").empty());
}

TEST_CASE("user columns: values from the row, earlier user columns and [variables]", "[unit][variables][io]") {
  const Scene s = read_scene_text(base + R"(
[variables]
e_ref = 1e-6
[[output.column]]
name = "e_norm"
expression = "kinetic_energy / e_ref"
[[output.column]]
name = "twice"
expression = "2 * e_norm + step"
)",
                                  "test.toml");
  auto sim = build_simulation(s);
  sim->setup();
  const std::vector<std::string> cols = sim->thermo_columns();
  REQUIRE(cols.size() >= 5);
  CHECK(cols[cols.size() - 2] == "e_norm");
  CHECK(cols.back() == "twice");
  for (int k = 0; k < 3; ++k) {
    const ThermoValues row = sim->thermo_values();
    REQUIRE(row.size() == cols.size());
    double ke = NAN, step = NAN, e_norm = NAN, twice = NAN;
    for (const auto& [name, value] : row) {
      if (name == "kinetic_energy") ke = value;
      if (name == "step") step = value;
      if (name == "e_norm") e_norm = value;
      if (name == "twice") twice = value;
    }
    // 0.5 m v^2 of one grain: a positive energy, the same closed form in the column.
    CHECK(ke > 0);
    CHECK(e_norm == ke / 1e-6);
    CHECK(twice == 2 * (ke / 1e-6) + step);
    sim->step();
  }
}

TEST_CASE("user columns: bad names and expressions name the key", "[unit][variables][io]") {
  auto col = [](const std::string& name, const std::string& expression) {
    return "[[output.column]]\nname = \"" + name + "\"\nexpression = \"" + expression + "\"\n";
  };
  CHECK_THAT(build_error(col("time", "1")),
             ContainsSubstring(
                 "test.toml:24:8: output.column[0].name: \"time\" is a built-in thermo column; choose another name"));
  CHECK_THAT(build_error(col("2a", "1")),
             ContainsSubstring("output.column[0].name: \"2a\" is not a valid column name"));
  CHECK_THAT(build_error(col("a", "1") + col("a", "2")),
             ContainsSubstring("output.column[1].name: column \"a\" is defined twice"));
  CHECK_THAT(build_error("[variables]\na = 1\n" + col("a", "2")),
             ContainsSubstring("output.column[0].name: \"a\" is a [variables] name"));
  const std::string unknown = build_error(col("a", "kinetic_energy * speed"));
  CHECK_THAT(unknown,
             ContainsSubstring(
                 "test.toml:25:14: output.column[0].expression: cannot read expression \"kinetic_energy * speed\""));
  CHECK_THAT(unknown, ContainsSubstring("kinetic_energy"));
  // A later user column is not a variable of an earlier one.
  CHECK_THAT(build_error(col("a", "b") + col("b", "1")),
             ContainsSubstring("output.column[0].expression: cannot read expression \"b\""));
  CHECK_THAT(read_error("[[output.column]]\nname = \"a\"\n"),
             ContainsSubstring("output.column[0].expression: required key missing"));
  CHECK_THAT(read_error("[[output.column]]\nexpression = \"1\"\n"),
             ContainsSubstring("output.column[0].name: required key missing"));
  CHECK_THAT(read_error(col("a", " ")), ContainsSubstring("output.column[0].expression: must not be empty"));
  CHECK_THAT(read_error(col("a", "1") + "unit = \"Pa\"\n"), ContainsSubstring("output.column[0].unit: unknown key"));
  CHECK_THAT(read_error("[output]\ncolumn = 3\n"), ContainsSubstring("output.column: expected an array of tables"));
}
