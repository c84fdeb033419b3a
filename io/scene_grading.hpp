#pragma once
// The grain size distributions of [grains.generate] radius (docs/scenes.md "Grain size
// distributions"; io/size_distribution.hpp):
//
//   [grains.generate.radius]
//   distribution = "sieve"
//   diameters = [0.1e-3, 0.2e-3, 0.5e-3, 1.0e-3, 2.0e-3]   # m, increasing
//   passing = [0, 10, 40, 75, 100]                          # cumulative % passing by mass
//
//   radius = { distribution = "lognormal", median = 1e-3, sigma = 0.3, weighting = "mass",
//              min_diameter = 0.5e-3, max_diameter = 2e-3 }  (on one line in TOML)
//
// Included by io/scene_reader.cpp only, a template over the reader as io/scene_bonds.hpp is
// (the reader's typed accessors and file:line:col messages without exposing toml++).
#include <string>

#include "io/grain_sources.hpp"
#include "io/size_distribution.hpp"

namespace kdem {

template <class Reader, class Section>
void read_grading(const Reader& rd, const Section& rs, const std::string& dist, RadiusSpec& out) {
  const std::string p = rs.path;
  // A problem found by the checks of io/size_distribution.hpp, at the element or key it names.
  auto report = [&](const GradingProblem& pr) {
    const auto* n = rd.get(rs, pr.key.c_str());
    std::string key = p + "." + pr.key;
    if (n && pr.index >= 0 && n->as_array() && static_cast<std::size_t>(pr.index) < n->as_array()->size()) {
      key += "[" + std::to_string(pr.index) + "]";
      n = n->as_array()->get(static_cast<std::size_t>(pr.index));
    }
    rd.fail(n ? n : rs.tbl, key, pr.message);
  };
  auto numbers = [&](const char* k, const char* what) {
    const auto* n = rd.get(rs, k);
    if (!n) rd.fail_missing(rs, k, std::string("required for distribution \"") + dist + "\" (" + what + ")");
    const auto& a = rd.array(*n, p + "." + k, std::string("an array of numbers (") + what + ")");
    std::vector<real> v;
    for (std::size_t i = 0; i < a.size(); ++i)
      v.push_back(rd.number(*a.get(i), p + "." + k + "[" + std::to_string(i) + "]"));
    return v;
  };
  if (dist == "sieve") {
    rd.check_keys(rs, {"distribution", "diameters", "passing"});
    out.kind = RadiusSpec::Kind::sieve;
    out.sieve.diameters = numbers("diameters", "sieve sizes, m");
    out.sieve.passing = numbers("passing", "cumulative percent passing by mass");
    if (auto pr = sieve_problem(out.sieve)) report(*pr);
    out.min = out.sieve.diameters.front() / 2;
    out.max = out.sieve.diameters.back() / 2;
    return;
  }
  rd.check_keys(rs, {"distribution", "median", "sigma", "weighting", "min_diameter", "max_diameter"});
  out.kind = RadiusSpec::Kind::lognormal;
  LogNormalSpec& s = out.lognormal;
  auto required = [&](const char* k, const char* what) {
    const auto* n = rd.get(rs, k);
    if (!n) rd.fail_missing(rs, k, std::string("required for distribution \"lognormal\" (") + what + ")");
    return n;
  };
  s.median = rd.positive(*required("median", "the median diameter, m"), p + ".median");
  s.sigma = rd.positive(*required("sigma", "the standard deviation of ln d"), p + ".sigma");
  const auto* w = required("weighting", "\"number\" or \"mass\": which distribution is log-normal");
  s.by_mass = rd.choice(*w, p + ".weighting", {"number", "mass"}) == "mass";
  if (const auto* n = rd.get(rs, "min_diameter")) s.min_diameter = rd.positive(*n, p + ".min_diameter");
  if (const auto* n = rd.get(rs, "max_diameter")) s.max_diameter = rd.positive(*n, p + ".max_diameter");
  if (auto pr = lognormal_problem(s)) report(*pr);
  out.min = s.min_diameter / 2;
  out.max = s.max_diameter / 2;  // 0: untruncated, the generator takes the drawn radii's range
}

}  // namespace kdem
