// Grain size distributions of the generator (io/size_distribution.hpp): the sampled sieve
// curve by mass (at the sieve sizes and as a Kolmogorov-Smirnov distance over every size) and by
// number against the curve itself and an independent numerical integration, log-normal moments by number, by mass and truncated against closed forms,
// determinism, the inverse normal, the checks, and the generator's use of them.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "io/grain_sources.hpp"
#include "io/size_distribution.hpp"
#include "tests/support/grain_sets.hpp"

using namespace kdem;
using Catch::Matchers::ContainsSubstring;

namespace {

const double pi = 3.14159265358979323846;

SieveCurve test_curve() {  // a sand-like grading, 0.1 mm to 2 mm
  SieveCurve c;
  c.diameters = {0.1e-3, 0.2e-3, 0.5e-3, 1.0e-3, 2.0e-3};
  c.passing = {0, 10, 40, 75, 100};
  return c;
}

// Fraction of the sample's mass (equal density: sum d^3) in grains of diameter <= s.
double mass_passing(const std::vector<real>& d, double s) {
  double below = 0, all = 0;
  for (real x : d) {
    all += x * x * x;
    if (x <= s) below += x * x * x;
  }
  return below / all;
}

double number_passing(const std::vector<real>& d, double s) {
  return static_cast<double>(std::count_if(d.begin(), d.end(), [&](real x) { return x <= s; })) / d.size();
}

// Number fraction below each sieve size from the curve alone: the mass density per unit
// u = ln d is constant in each interval (linear interpolation in ln d); number density = mass
// density / d^3 = mass density exp(-3u), integrated with the midpoint rule.
std::vector<double> number_curve(const SieveCurve& c) {
  std::vector<double> cum(c.diameters.size(), 0.0);
  const int m = 200000;
  for (std::size_t k = 0; k + 1 < c.diameters.size(); ++k) {
    const double u0 = std::log(c.diameters[k]), u1 = std::log(c.diameters[k + 1]);
    const double density = (c.passing[k + 1] - c.passing[k]) / (u1 - u0);
    double s = 0;
    for (int i = 0; i < m; ++i)
      s += density * std::exp(-3 * (u0 + (i + 0.5) * (u1 - u0) / m - std::log(c.diameters[0])));
    cum[k + 1] = cum[k] + s * (u1 - u0) / m;
  }
  for (double& v : cum) v /= cum.back();
  return cum;
}

// The curve's cumulative mass fraction at size s: linear in ln d between the sieve sizes.
double curve_passing(const SieveCurve& c, double s) {
  const auto& d = c.diameters;
  if (s <= d.front()) return 0;
  if (s >= d.back()) return 1;
  std::size_t k = 0;
  while (s > d[k + 1]) ++k;
  const double t = std::log(s / d[k]) / std::log(d[k + 1] / d[k]);
  return (c.passing[k] + t * (c.passing[k + 1] - c.passing[k])) / 100;
}

// sup over sizes of |sample mass fraction passing - curve|: the sample's step function is
// compared with the curve just below and at each grain's size.
double mass_ks_distance(std::vector<real> d, const SieveCurve& c) {
  std::sort(d.begin(), d.end());
  double all = 0;
  for (real x : d) all += x * x * x;
  double below = 0, worst = 0;
  for (real x : d) {
    const double f = curve_passing(c, x);
    worst = std::max(worst, std::abs(below / all - f));
    below += x * x * x;
    worst = std::max(worst, std::abs(below / all - f));
  }
  return worst;
}

double phi(double x) { return std::exp(-0.5 * x * x) / std::sqrt(2 * pi); }
double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

struct Moments {
  double mean = 0, sd = 0;
};
Moments ln_moments(const std::vector<real>& d) {
  Moments m;
  for (real x : d) m.mean += std::log(x);
  m.mean /= d.size();
  for (real x : d) m.sd += (std::log(x) - m.mean) * (std::log(x) - m.mean);
  m.sd = std::sqrt(m.sd / (d.size() - 1));
  return m;
}

}  // namespace

TEST_CASE("sieve curve: the sample's mass curve follows the curve at every sieve size", "[io][generate][grading]") {
  // 200,000 grains: the 37 per 20,000 grains of the 1-2 mm class carry a quarter of the mass, so
  // the bound below needs many grains to be sharp.
  const SieveCurve c = test_curve();
  const std::size_t n = 200000;
  PortableRng rng(7);
  const std::vector<real> d = draw_sieve_diameters(c, n, rng);
  REQUIRE(d.size() == n);
  double sum3 = 0;
  for (real x : d) {
    REQUIRE(x >= c.diameters.front());
    REQUIRE(x <= c.diameters.back());
    sum3 += x * x * x;
  }
  // Stratified sampling puts one grain in each of the n number-quantile strata: the sample's
  // mass below a size differs from n times its expectation by at most a grain of that size plus
  // the straddling grain, and the total by one grain, so the mass fraction is off by at most
  // 3 d_max^3 / sum d^3 (io/size_distribution.hpp).
  const double dmax = c.diameters.back();
  const double tol = 3 * dmax * dmax * dmax / sum3;
  INFO("mass-curve bound " << tol);
  CHECK(tol < 0.01);  // the check below is sharp
  double worst = 0;
  const std::vector<double> fn = number_curve(c);
  for (std::size_t k = 0; k < c.diameters.size(); ++k) {
    const double s = c.diameters[k];
    INFO("sieve " << s << ": mass " << mass_passing(d, s) << " vs " << c.passing[k] / 100 << ", number "
                  << number_passing(d, s) << " vs " << fn[k]);
    CHECK(std::abs(mass_passing(d, s) - c.passing[k] / 100) <= tol);
    worst = std::max(worst, std::abs(mass_passing(d, s) - c.passing[k] / 100));
    // Number fraction: within one stratum (1/n) of the independent integration.
    CHECK(std::abs(number_passing(d, s) - fn[k]) <= 1.0 / n + 1e-7);
  }
  // Number and mass curves differ by far more than the tolerance: weighting by number where the
  // curve is by mass (or the reverse) would fail the mass check above.
  CHECK(std::abs(fn[1] - 0.10) > 20 * tol);
  WARN("sieve curve, " << n << " grains: largest mass-curve error " << worst << " (bound " << tol << ")");
  // Between sieve sizes: linear in ln d (the middle of the 0.5-1 mm interval in ln d passes
  // 57.5 %).
  CHECK(std::abs(mass_passing(d, std::sqrt(0.5e-3 * 1.0e-3)) - 0.575) <= tol);
  // Kolmogorov-Smirnov distance by mass: the largest difference between the sample's cumulative
  // mass fraction and the curve over every size (just below and at each grain), within the same
  // bound.
  const double ks = mass_ks_distance(d, c);
  INFO("mass-weighted KS distance " << ks);
  CHECK(ks <= tol);
  CHECK(ks > 0);
  WARN("sieve curve, " << n << " grains: mass-weighted KS distance " << ks);
}

TEST_CASE("sieve curve: flat parts hold no grains, a one-interval curve works, small samples keep the bound",
          "[io][generate][grading]") {
  SieveCurve c;
  c.diameters = {1e-3, 2e-3, 3e-3, 4e-3};
  c.passing = {0, 50, 50, 100};  // gap-graded: nothing between 2 and 3 mm
  PortableRng rng(3);
  const auto d = draw_sieve_diameters(c, 5000, rng);
  CHECK(std::none_of(d.begin(), d.end(), [](real x) { return x > 2e-3 * (1 + 1e-12) && x < 3e-3 * (1 - 1e-12); }));
  double sum3 = 0;
  for (real x : d) sum3 += x * x * x;
  CHECK(std::abs(mass_passing(d, 2e-3) - 0.5) <= 3 * 64e-9 / sum3);

  SieveCurve one;
  one.diameters = {1e-3, 1.5e-3};
  one.passing = {0, 100};
  PortableRng r2(5);
  for (std::size_t n : {1, 2, 17}) {
    const auto e = draw_sieve_diameters(one, n, r2);
    REQUIRE(e.size() == n);
    for (real x : e) CHECK((x >= 1e-3 && x <= 1.5e-3));
  }
}

TEST_CASE("log-normal by number: mean and standard deviation of ln d", "[io][generate][grading]") {
  LogNormalSpec s;
  s.median = 1e-3;
  s.sigma = 0.4;
  const std::size_t n = 20000;
  PortableRng rng(11);
  const auto d = draw_lognormal_diameters(s, n, rng);
  const Moments m = ln_moments(d);
  // Three standard errors of independent draws (stratified sampling is tighter still).
  CHECK(std::abs(m.mean - std::log(s.median)) < 3 * s.sigma / std::sqrt(n));
  CHECK(std::abs(m.sd - s.sigma) < 3 * s.sigma / std::sqrt(2.0 * n));
}

TEST_CASE("log-normal by mass: the mass-weighted ln d has the given median", "[io][generate][grading]") {
  LogNormalSpec s;
  s.median = 1e-3;
  s.sigma = 0.3;
  s.by_mass = true;
  const std::size_t n = 20000;
  PortableRng rng(12);
  const auto d = draw_lognormal_diameters(s, n, rng);
  double sm = 0, smx = 0;
  for (real x : d) {
    sm += x * x * x;
    smx += x * x * x * std::log(x);
  }
  // Mass-weighted mean of ln d (a ratio estimator): with ln d ~ N(mu_n, s^2) by number and
  // m ~ exp(3 ln d), its variance is exp(9 s^2) (s^2 + 9 s^4) / n.
  const double se_mass =
      std::sqrt(std::exp(9 * s.sigma * s.sigma) * (s.sigma * s.sigma + 9 * std::pow(s.sigma, 4)) / n);
  CHECK(std::abs(smx / sm - std::log(s.median)) < 3 * se_mass);
  // By number: median exp(-3 sigma^2) smaller (Hatch-Choate), the same sigma.
  const Moments m = ln_moments(d);
  CHECK(std::abs(m.mean - (std::log(s.median) - 3 * s.sigma * s.sigma)) < 3 * s.sigma / std::sqrt(n));
  CHECK(std::abs(m.sd - s.sigma) < 3 * s.sigma / std::sqrt(2.0 * n));
  CHECK(3 * s.sigma * s.sigma > 50 * se_mass);  // by-number sampling would fail the mass check
}

TEST_CASE("log-normal truncated: bounds and the truncated-normal moments", "[io][generate][grading]") {
  LogNormalSpec s;
  s.median = 1e-3;
  s.sigma = 0.5;
  s.min_diameter = 0.6e-3;
  s.max_diameter = 2e-3;
  const std::size_t n = 20000;
  PortableRng rng(13);
  const auto d = draw_lognormal_diameters(s, n, rng);
  for (real x : d) REQUIRE((x >= s.min_diameter && x <= s.max_diameter));
  const double mu = std::log(s.median), a = (std::log(s.min_diameter) - mu) / s.sigma,
               b = (std::log(s.max_diameter) - mu) / s.sigma;
  const double z = Phi(b) - Phi(a);
  const double mean = mu + s.sigma * (phi(a) - phi(b)) / z;
  const double var = s.sigma * s.sigma * (1 + (a * phi(a) - b * phi(b)) / z - std::pow((phi(a) - phi(b)) / z, 2));
  const Moments m = ln_moments(d);
  CHECK(std::abs(m.mean - mean) < 3 * std::sqrt(var / n));
  CHECK(std::abs(m.sd - std::sqrt(var)) <
        3 * std::sqrt(var / (2.0 * n)) * 1.5);  // sd of sd: ~sd/sqrt(2n) (kurtosis < 3 here)
  // Truncation far in the upper tail still samples inside the bounds.
  LogNormalSpec t = s;
  t.min_diameter = 1e-3 * std::exp(0.5 * 6);  // 6 sigma above the median
  t.max_diameter = 0;
  PortableRng r2(14);
  for (real x : draw_lognormal_diameters(t, 1000, r2)) REQUIRE(x >= t.min_diameter * (1 - 1e-12));
}

TEST_CASE("size distributions: deterministic for a seed, in random order", "[io][generate][grading]") {
  const SieveCurve c = test_curve();
  PortableRng a(1), b(1), e(2);
  const auto da = draw_sieve_diameters(c, 1000, a), db = draw_sieve_diameters(c, 1000, b);
  CHECK(da == db);
  CHECK(draw_sieve_diameters(c, 1000, e) != da);
  CHECK(!std::is_sorted(da.begin(), da.end()));
}

TEST_CASE("normal_quantile inverts normal_cdf", "[io][generate][grading]") {
  for (double p : {1e-300, 1e-12, 1e-6, 0.01, 0.02425, 0.3, 0.5, 0.8, 0.975, 1 - 1e-9}) {
    const double x = normal_quantile(p);
    INFO("p " << p << " x " << x);
    CHECK(std::abs(Phi(x) - p) <= 1e-14 * std::max(p, 1e-2) + 1e-300);
  }
}

TEST_CASE("size distributions: bad specs name the key", "[io][generate][grading]") {
  auto sieve = [](std::vector<real> d, std::vector<real> p) {
    SieveCurve c{std::move(d), std::move(p)};
    const auto pr = sieve_problem(c);
    return pr ? pr->key + "[" + std::to_string(pr->index) + "]: " + pr->message : std::string();
  };
  CHECK_THAT(sieve({1, 2}, {0, 100}), Catch::Matchers::Equals(""));
  CHECK_THAT(sieve({1, 2, 3}, {0, 60, 40}), ContainsSubstring("passing[2]: the curve must not decrease"));
  CHECK_THAT(sieve({1, 3, 2}, {0, 40, 100}), ContainsSubstring("diameters[2]: sizes must increase strictly"));
  CHECK_THAT(sieve({0, 1}, {0, 100}), ContainsSubstring("diameters[0]: sizes must be positive"));
  CHECK_THAT(sieve({1, 2}, {0, 101}), ContainsSubstring("passing[1]: percent passing must lie in [0, 100]"));
  CHECK_THAT(sieve({1, 2}, {0, 90}), ContainsSubstring("passing[1]: the last point must pass 100 %"));
  CHECK_THAT(sieve({1, 2}, {5, 100}), ContainsSubstring("passing[0]: the first point must pass 0 %"));
  CHECK_THAT(sieve({1, 2}, {0}), ContainsSubstring("passing[-1]: expected one value per diameter (2), got 1"));
  CHECK_THAT(sieve({1}, {100}), ContainsSubstring("diameters[-1]: give at least two sizes"));
  LogNormalSpec s;
  s.median = 1e-3;
  s.sigma = 0.2;
  s.min_diameter = 1e-3 * std::exp(0.2 * 40);  // 40 sigma out
  REQUIRE(lognormal_problem(s));
  CHECK(lognormal_problem(s)->key == "min_diameter");
  s.min_diameter = 2e-3;
  s.max_diameter = 1e-3;
  CHECK(lognormal_problem(s)->key == "max_diameter");
}

TEST_CASE("generator: sieve radii, placed without overlap, deterministic", "[io][generate][grading]") {
  const DomainSettings dom = test::cube_box(0.03, false);
  GenerateSpec g;
  g.count = 3000;
  g.radius.kind = RadiusSpec::Kind::sieve;
  g.radius.sieve = test_curve();
  g.lo = dom.lo;
  g.hi = dom.hi;
  g.seed = 99;
  const GrainSet a = generate_grains(g, dom);
  const GrainSet b = generate_grains(g, dom);
  CHECK(a.x == b.x);
  CHECK(a.radius == b.radius);
  std::vector<real> d;
  for (real r : a.radius) d.push_back(2 * r);
  double sum3 = 0;
  for (real x : d) sum3 += x * x * x;
  const double tol = 3 * 8e-9 / sum3;
  for (std::size_t k = 0; k < g.radius.sieve.diameters.size(); ++k)
    CHECK(std::abs(mass_passing(d, g.radius.sieve.diameters[k]) - g.radius.sieve.passing[k] / 100) <= tol);
  CHECK(mass_ks_distance(d, g.radius.sieve) <= tol);
  CHECK(!largest_overlap(a, dom).any);

  g.radius.kind = RadiusSpec::Kind::lognormal;
  g.radius.lognormal.median = 0.5e-3;
  g.radius.lognormal.sigma = 0.3;
  g.radius.lognormal.max_diameter = 1.5e-3;
  const GrainSet l = generate_grains(g, dom);
  for (real r : l.radius) CHECK(r <= 0.75e-3);
  CHECK(!largest_overlap(l, dom).any);

  g.radius.sieve.passing[4] = 90;
  g.radius.kind = RadiusSpec::Kind::sieve;
  CHECK_THROWS_WITH(generate_grains(g, dom), ContainsSubstring("passing[4]: the last point must pass 100 %"));
}
