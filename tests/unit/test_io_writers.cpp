// Output writers: round-trip number formatting, the JSON writer, thermo.csv (header, rows,
// temporary name until finished) and summary.json.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "io/json_writer.hpp"
#include "io/number_format.hpp"
#include "io/output_file.hpp"
#include "io/progress.hpp"
#include "io/progress_columns.hpp"
#include "io/summary.hpp"
#include "io/thermo_log.hpp"
#include "io/until_display.hpp"
#include "tests/support/scratch.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;
using Catch::Matchers::StartsWith;

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("number format: doubles round-trip exactly, integers print as integers", "[io][format]") {
  std::mt19937_64 eng(3);
  for (int i = 0; i < 20000; ++i) {
    double v;
    const std::uint64_t bits = eng();
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    const std::string s = format_double(v);
    CHECK(std::strtod(s.c_str(), nullptr) == v);
    CHECK(s.size() <= 24);
  }
  CHECK(format_double(0.1) == "0.1");
  CHECK(format_double(1e-5) == "1e-05");
  CHECK(format_double(std::numeric_limits<double>::quiet_NaN()) == "nan");
  CHECK(format_double(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(ThermoLog::format_value(1000.0) == "1000");
  CHECK(ThermoLog::format_value(-3.0) == "-3");
  CHECK(ThermoLog::format_value(0.0) == "0");
  CHECK(ThermoLog::format_value(1.0 / 3.0) == "0.3333333333333333");
  CHECK(ThermoLog::format_value(9007199254740993.0 * 4) == format_double(9007199254740993.0 * 4));
  CHECK(format_bytes(512) == "512 B");
  CHECK(format_bytes(1536) == "1.5 KiB");
}

TEST_CASE("json writer: nesting, escaping, numbers", "[io][json]") {
  JsonWriter w(0);
  w.begin_object();
  w.key("s").value("a\"b\\c\n\t\x01");
  w.key("d").value(0.1);
  w.key("i").value(42);
  w.key("big").value(static_cast<long long>(1) << 40);
  w.key("nan").value(std::nan(""));
  w.key("t").value(true);
  w.key("n").null();
  w.key("a").begin_array().value(1).value(2.5).begin_object().end_object().end_array();
  w.key("e").begin_array().end_array();
  w.end_object();
  CHECK(
      w.str() ==
      R"({"s":"a\"b\\c\n\t\u0001","d":0.1,"i":42,"big":1099511627776,"nan":null,"t":true,"n":null,"a":[1,2.5,{}],"e":[]})");
  JsonWriter bad;
  bad.begin_object();
  CHECK_THROWS(bad.value(1));  // value without a key
  CHECK_THROWS(bad.str());     // unbalanced
  JsonWriter pretty;
  pretty.begin_object().key("x").value(1).end_object();
  CHECK(pretty.str() == "{\n  \"x\": 1\n}\n");
}

TEST_CASE("thermo log: header, rows, temporary name until finished", "[io][thermo]") {
  const auto dir = test::fresh_dir("kdem_test_thermo");
  {
    ThermoLog log(dir.string(), {"step", "time", "kinetic_energy"});
    log.write({{"step", 0}, {"time", 0.0}, {"kinetic_energy", 0.1}});
    log.write({{"step", 10}, {"time", 1e-5}, {"kinetic_energy", 1.0 / 3.0}});
    CHECK(std::filesystem::exists(dir / "thermo.csv.tmp"));
    CHECK_FALSE(std::filesystem::exists(dir / "thermo.csv"));
    // Rows are flushed as they are written (tail -f works).
    CHECK(slurp(dir / "thermo.csv.tmp") == "step,time,kinetic_energy\n0,0,0.1\n10,1e-05,0.3333333333333333\n");
    CHECK_THROWS(log.write({{"step", 0}, {"kinetic_energy", 0.1}}));              // wrong size
    CHECK_THROWS(log.write({{"step", 0}, {"t", 0.0}, {"kinetic_energy", 0.1}}));  // wrong name
    CHECK(log.rows() == 2);
    CHECK(log.last_row()[2].second == 1.0 / 3.0);
    log.finish();
  }
  CHECK_FALSE(std::filesystem::exists(dir / "thermo.csv.tmp"));
  CHECK(slurp(dir / "thermo.csv") == "step,time,kinetic_energy\n0,0,0.1\n10,1e-05,0.3333333333333333\n");
  // An unfinished log (a crash) leaves only the temporary file; abandon() removes it.
  {
    ThermoLog log(dir.string(), {"step"});
    log.write({{"step", 1}});
  }
  CHECK(std::filesystem::exists(dir / "thermo.csv.tmp"));
  {
    ThermoLog log(dir.string(), {"step"});
    log.abandon();
  }
  CHECK_FALSE(std::filesystem::exists(dir / "thermo.csv.tmp"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("summary: keys and an atomic write", "[io][summary]") {
  const auto dir = test::fresh_dir("kdem_test_summary");
  RunSummary s;
  s.kdem_version = "0.1.0";
  s.backend = "OpenMP";
  s.threads = 2;
  s.grains = 100;
  s.steps = 10;
  s.wall_seconds = 0.5;
  s.particle_steps_per_second = 2000;
  s.peak_memory_bytes = peak_rss_bytes();
  s.stages = {"pair:hooke", "damping"};
  s.final_thermo = {{"step", 10}, {"kinetic_energy", 0.25}};
  s.scene = "a \"quoted\" path";
  write_summary((dir / "summary.json").string(), s);
  CHECK_FALSE(std::filesystem::exists(dir / "summary.json.tmp"));
  const std::string j = slurp(dir / "summary.json");
  for (const char* key :
       {"\"kdem_version\": \"0.1.0\"", "\"backend\": \"OpenMP\"", "\"threads\": 2", "\"ranks\": 1", "\"grains\": 100",
        "\"steps\": 10", "\"wall_seconds\": 0.5", "\"particle_steps_per_second\": 2000",
        "\"peak_memory_bytes\": ", "\"stages\": [", "\"pair:hooke\"", "\"final\": {", "\"kinetic_energy\": 0.25",
        "\"status\": \"completed\"", "\"critical_dt\": ", "\"dt\": ", "\"rebuilds\": ", "a \\\"quoted\\\" path"})
    CHECK_THAT(j, ContainsSubstring(key));
  CHECK(s.peak_memory_bytes > 0);
  CHECK_THAT(j, !ContainsSubstring("\"phases\""));  // only for multi-phase runs
  s.phases.push_back({"rain", 0, 300, 0.0, 0.5, "until", 0});
  s.phases.push_back({"flatten", 300, 400, 0.5, 0.75, "steps", 12});
  const std::string jp = summary_json(s);
  CHECK_THAT(jp, ContainsSubstring("\"phases\": ["));
  CHECK_THAT(jp, ContainsSubstring("\"name\": \"flatten\""));
  CHECK_THAT(jp, ContainsSubstring("\"ended_by\": \"until\""));
  CHECK_THAT(jp, ContainsSubstring("\"grains_removed\": 12"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("progress: line text and durations", "[io][progress]") {
  CHECK(Progress::format_duration(7) == "0:07");
  CHECK(Progress::format_duration(245) == "4:05");
  CHECK(Progress::format_duration(3723) == "1:02:03");
  Progress::LineInput in;
  in.step = 250;
  in.last = 1000;
  in.grains = 100;
  in.elapsed = 5.0;
  const std::string l = Progress::line(in);
  CHECK_THAT(l, StartsWith("kdem: step 250/1000 (25.0%), ETA 0:15"));
  CHECK_THAT(l, ContainsSubstring("5000 grain-steps/s"));
  // A phase that ends after its steps: its own progress and ETA (its rate since it was seen,
  // not the run's), the run's step and elapsed time, then the physics.
  in.step = 1300;
  in.elapsed = 20.0;
  in.phase = 1;
  in.phase_count = 2;
  in.phase_name = "press";
  in.phase_taken = 300;
  in.phase_steps = 1200;
  in.phase_done = 300;
  in.phase_elapsed = 3.0;
  in.physics = "contacts 12";
  CHECK(
      Progress::line(in) ==
      "kdem: phase 2/2 press: 300/1200 steps (25.0%), ETA 0:09 | step 1300, elapsed 0:20, 10000 grain-steps/s | contacts 12");
  // A phase that ends by `until`: no ETA (its step count is only a cap), the condition's values.
  in.phase_until = true;
  in.until_text = "time 0.5 / 1";
  CHECK_THAT(Progress::line(in),
             StartsWith("kdem: phase 2/2 press: 300 steps (<= 1200), until time 0.5 / 1 | step 1300"));
  CHECK_THAT(Progress::line(in), !ContainsSubstring("ETA"));
  // Disabled or short runs print nothing.
  std::FILE* f = std::tmpfile();
  {
    Progress p(0, 100, 10, true, 100.0, f);
    p.update(50);
    p.finish(100);
  }
  CHECK(std::ftell(f) == 0);
  {
    Progress p(0, 100, 10, true, 0.0, f);
    p.update(50);
    p.finish(100);
  }
  CHECK(std::ftell(f) > 0);
  std::fclose(f);
}

TEST_CASE("progress: until conditions shown as value / threshold", "[io][progress]") {
  using P = std::vector<std::pair<std::string, std::string>>;
  CHECK(UntilDisplay::split_comparisons("axial_strain >= 0.10") == P{{"axial_strain", "0.10"}});
  CHECK(UntilDisplay::split_comparisons("time > 1.5 && (kinetic_energy < 2.0)") ==
        P{{"time", "1.5"}, {"kinetic_energy", "2.0"}});
  CHECK(UntilDisplay::split_comparisons("(a - b) * 2 <= max(c, 1) || d != 0") ==
        P{{"(a - b) * 2", "max(c, 1)"}, {"d", "0"}});
  CHECK(UntilDisplay::split_comparisons("a > 1 ? b : c").empty());  // not a chain of comparisons
  CHECK(UntilDisplay::split_comparisons("a").empty());
  CHECK(UntilDisplay::split_comparisons("a < b < c").empty());
  const std::vector<std::string> cols = {"step", "time", "kinetic_energy", "mean_wall_stress"};
  const ThermoValues row = {{"step", 300}, {"time", 0.75}, {"kinetic_energy", 5.25}, {"mean_wall_stress", 2e5}};
  CHECK(UntilDisplay("time > 1.5 && kinetic_energy < 2.0", cols).format(row, 0.25, 100) ==
        "time 0.75 / 1.5, kinetic_energy 5.25 / 2");
  CHECK(UntilDisplay("mean_wall_stress >= 2 * 5e5", cols).format(row, 0.25, 100) == "mean_wall_stress 2e+05 / 1e+06");
  CHECK(UntilDisplay("phase_step >= 1000", cols).format(row, 0.25, 100) == "phase_step 100 / 1000");
  // Not a chain of comparisons: no values (the progress line shows the text).
  const UntilDisplay ternary("time > 1 ? 1 : 0", cols);
  CHECK_FALSE(ternary.has_values());
  CHECK(ternary.format(row, 0, 0).empty());
}

TEST_CASE("progress: physics columns, default and chosen", "[io][progress]") {
  std::vector<std::string> cols = {"step",
                                   "time",
                                   "kinetic_energy",
                                   "contacts",
                                   "coordination_number",
                                   "max_overlap",
                                   "max_overlap_ratio",
                                   "membrane_faces",
                                   "mean_stress"};
  ThermoValues row;
  for (std::size_t k = 0; k < cols.size(); ++k) row.emplace_back(cols[k], k == 2 ? 0.0125 : double(k));
  OutputSettings out;
  ProgressColumns membrane(out, cols, nullptr);
  membrane.capture(row);
  CHECK(membrane.text() == "kinetic_energy 0.0125  contacts 3  max_overlap_ratio 6  mean_stress 8");
  // With the sample's q: p and q.
  cols.push_back("deviator_stress");
  row.emplace_back("deviator_stress", -0.0);
  ProgressColumns pq(out, cols, nullptr);
  pq.capture(row);
  CHECK(pq.text() == "kinetic_energy 0.0125  contacts 3  max_overlap_ratio 6  mean_stress 8  deviator_stress 0");
  // Chosen by the scene, in its order; [] shows none; a name that is no column is bad input.
  out.progress_columns_given = true;
  out.progress_columns = {"time", "max_overlap"};
  ProgressColumns chosen(out, cols, nullptr);
  chosen.capture(row);
  CHECK(chosen.text() == "time 1  max_overlap 5");
  out.progress_columns.clear();
  ProgressColumns none(out, cols, nullptr);
  none.capture(row);
  CHECK(none.text().empty());
  out.progress_columns = {"contacts", "kinetic"};
  out.progress_columns_where = {"s.toml:3:21", "s.toml:3:33"};
  CHECK_THROWS_WITH(
      ProgressColumns(out, cols, nullptr),
      StartsWith("s.toml:3:33: output.progress_columns[1]: unknown thermo column \"kinetic\"; columns: step, time,"));
}

TEST_CASE("output files: atomic write and directory creation", "[io][files]") {
  const auto dir = test::scratch_path("kdem_test_out") / "a" / "b";
  std::filesystem::remove_all(dir.parent_path().parent_path());
  make_output_dir(dir.string());
  CHECK(std::filesystem::is_directory(dir));
  write_file_atomic((dir / "x.txt").string(), "hello");
  CHECK(slurp(dir / "x.txt") == "hello");
  CHECK_THROWS_AS(write_file_atomic("/nonexistent-dir/x.txt", "a"), InputError);
  std::filesystem::remove_all(dir.parent_path().parent_path());
}
