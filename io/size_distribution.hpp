#pragma once
// Grain size distributions of the generator ([grains.generate] radius, docs/scenes.md):
// a sieve curve (diameters with cumulative percent passing by mass) and a log-normal
// distribution of the diameter (by number or by mass, optionally truncated).
//
// Sampling: the n diameters are drawn from the *number* distribution that the given
// distribution implies (for equal density, number density = mass density / d^3) by jittered
// stratified sampling: diameter i is the number quantile Q((i + u_i) / n), u_i uniform in
// (0, 1), and the n diameters are then put in a random order (Fisher-Yates). Each of the n
// strata of the number distribution therefore holds exactly one grain, which bounds the error
// of the sample's mass-weighted cumulative curve at any size by 3 d_max^3 / sum d_i^3 (three
// grains of the largest size over the sample's mass; tests/unit/test_size_distribution.cpp).
// Everything is drawn from PortableRng: the same seed gives the same diameters on every
// platform and rank count.
#include <optional>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "io/portable_rng.hpp"

namespace kdem {

// Sieve curve: diameters (m) strictly increasing, `passing` the cumulative percent of the mass
// of grains smaller than each diameter, non-decreasing from 0 (first point) to 100 (last).
// Between two points the curve is linear in ln d (the straight lines of a semi-log grading
// plot): the mass per unit ln d is uniform within each interval.
struct SieveCurve {
  std::vector<real> diameters;
  std::vector<real> passing;
};

// Log-normal: ln d normal with median `median` (m) and standard deviation `sigma` of ln d,
// by number or by mass (by mass: the mass-weighted distribution of ln d is that normal; the
// number distribution is then log-normal with the same sigma and median
// median exp(-3 sigma^2), Hatch-Choate). Optional truncation to [min_diameter, max_diameter]
// (0 and +inf: none); truncating the mass or the number distribution is the same thing.
struct LogNormalSpec {
  real median = 0;
  real sigma = 0;
  bool by_mass = false;
  real min_diameter = 0;
  real max_diameter = 0;  // 0 = none
};

// What is wrong with a spec: `key` is the spec's key ("diameters", "passing", "median", ...),
// `index` the array element (-1: the key itself), `message` what is wrong.
struct GradingProblem {
  std::string key;
  int index = -1;
  std::string message;
};
std::optional<GradingProblem> sieve_problem(const SieveCurve& c);
std::optional<GradingProblem> lognormal_problem(const LogNormalSpec& s);

// n diameters (m) in random order, as described above. The spec must be free of problems
// (InputError "key: message" otherwise).
std::vector<real> draw_sieve_diameters(const SieveCurve& c, std::size_t n, PortableRng& rng);
std::vector<real> draw_lognormal_diameters(const LogNormalSpec& s, std::size_t n, PortableRng& rng);

// The standard normal distribution Phi and its inverse (|error| ~1e-15 in p after refinement).
double normal_cdf(double x);
double normal_quantile(double p);  // p in (0, 1)

}  // namespace kdem
