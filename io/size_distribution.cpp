#include "io/size_distribution.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "io/number_format.hpp"

namespace kdem {

namespace {

std::string num(double v) { return format_double(v); }

[[noreturn]] void throw_problem(const GradingProblem& p) {
  throw InputError(p.key + (p.index >= 0 ? "[" + std::to_string(p.index) + "]" : "") + ": " + p.message);
}

// n values Q((i + u_i) / n), u_i in (0, 1), then shuffled (Fisher-Yates).
std::vector<real> stratified(std::size_t n, PortableRng& rng, const std::function<real(double)>& quantile) {
  std::vector<real> d(n);
  const double inv_n = 1.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = quantile((static_cast<double>(i) + rng.open_uniform()) * inv_n);
  for (std::size_t i = n; i > 1; --i) std::swap(d[i - 1], d[rng.index(i)]);
  return d;
}

// Quantile of the standard normal truncated to [a, b] at xi in (0, 1). The tail the interval
// lies in is computed through the lower tail of Phi, where it is accurate.
double truncated_normal_quantile(double a, double b, double xi) {
  if (a > -b) return -truncated_normal_quantile(-b, -a, 1.0 - xi);
  const double pa = normal_cdf(a), pb = normal_cdf(b);
  double p = pa + xi * (pb - pa);
  p = std::min(std::max(p, std::numeric_limits<double>::min()), 1.0 - 0x1.0p-53);
  return std::min(std::max(normal_quantile(p), a), b);
}

// Log-normal bounds in units of sigma about the number median: [za, zb].
void lognormal_bounds(const LogNormalSpec& s, double& mu_n, double& za, double& zb) {
  mu_n = std::log(s.median) - (s.by_mass ? 3.0 * s.sigma * s.sigma : 0.0);
  za = s.min_diameter > 0 ? (std::log(s.min_diameter) - mu_n) / s.sigma : -std::numeric_limits<double>::infinity();
  zb = s.max_diameter > 0 ? (std::log(s.max_diameter) - mu_n) / s.sigma : std::numeric_limits<double>::infinity();
}

}  // namespace

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normal_quantile(double p) {
  // Acklam's rational approximation (relative error ~1e-9), then two Halley steps on
  // Phi(x) - p.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double plow = 0.02425;
  double x;
  if (p < plow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - plow) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  for (int it = 0; it < 2; ++it) {
    const double e = normal_cdf(x) - p;
    const double u = e * std::sqrt(2 * math::pi) * std::exp(0.5 * x * x);
    if (!std::isfinite(u)) break;
    x -= u / (1 + 0.5 * x * u);
  }
  return x;
}

std::optional<GradingProblem> sieve_problem(const SieveCurve& c) {
  const auto& d = c.diameters;
  const auto& p = c.passing;
  if (d.size() < 2)
    return GradingProblem{"diameters", -1, "give at least two sizes (the smallest and the largest grain)"};
  if (p.size() != d.size())
    return GradingProblem{
        "passing", -1,
        "expected one value per diameter (" + std::to_string(d.size()) + "), got " + std::to_string(p.size())};
  for (std::size_t k = 0; k < d.size(); ++k) {
    const int i = static_cast<int>(k);
    if (!(d[k] > 0) || !std::isfinite(d[k]))
      return GradingProblem{"diameters", i, "sizes must be positive (m), got " + num(d[k])};
    if (k > 0 && !(d[k] > d[k - 1]))
      return GradingProblem{"diameters", i,
                            "sizes must increase strictly, got " + num(d[k]) + " after " + num(d[k - 1])};
    if (!(p[k] >= 0 && p[k] <= 100))
      return GradingProblem{"passing", i, "percent passing must lie in [0, 100], got " + num(p[k])};
    if (k > 0 && p[k] < p[k - 1])
      return GradingProblem{
          "passing", i,
          "the curve must not decrease (cumulative percent passing), got " + num(p[k]) + " after " + num(p[k - 1])};
  }
  if (p.front() != 0)
    return GradingProblem{
        "passing", 0,
        "the first point must pass 0 % (no grain is smaller than the smallest size), got " + num(p.front())};
  if (p.back() != 100)
    return GradingProblem{
        "passing", static_cast<int>(p.size() - 1),
        "the last point must pass 100 % (no grain is larger than the largest size), got " + num(p.back())};
  return std::nullopt;
}

std::optional<GradingProblem> lognormal_problem(const LogNormalSpec& s) {
  if (!(s.median > 0) || !std::isfinite(s.median))
    return GradingProblem{"median", -1, "expected a positive diameter (m), got " + num(s.median)};
  if (!(s.sigma > 0) || !std::isfinite(s.sigma))
    return GradingProblem{"sigma", -1, "expected a positive standard deviation of ln d, got " + num(s.sigma)};
  if (!(s.min_diameter >= 0) || !std::isfinite(s.min_diameter))
    return GradingProblem{"min_diameter", -1, "expected a positive diameter (m), got " + num(s.min_diameter)};
  if (!(s.max_diameter >= 0) || !std::isfinite(s.max_diameter))
    return GradingProblem{"max_diameter", -1, "expected a positive diameter (m), got " + num(s.max_diameter)};
  if (s.max_diameter > 0 && !(s.max_diameter > s.min_diameter))
    return GradingProblem{"max_diameter", -1,
                          "must be above min_diameter (" + num(s.min_diameter) + "), got " + num(s.max_diameter)};
  double mu, za, zb;
  lognormal_bounds(s, mu, za, zb);
  const double mass = za > -zb ? normal_cdf(-za) - normal_cdf(-zb) : normal_cdf(zb) - normal_cdf(za);
  if (!(mass > 1e-12))
    return GradingProblem{s.min_diameter > 0 && za > 0 ? "min_diameter" : "max_diameter", -1,
                          "the truncation leaves a fraction " + num(mass) +
                              " of the distribution (below 1e-12): the bounds lie in one far tail"};
  return std::nullopt;
}

std::vector<real> draw_sieve_diameters(const SieveCurve& c, std::size_t n, PortableRng& rng) {
  if (auto p = sieve_problem(c)) throw_problem(*p);
  const auto& d = c.diameters;
  const std::size_t segs = d.size() - 1;
  // Interval k: mass fraction f_k, uniform in u = ln d, so the number density ~ exp(-3u):
  // number weight w_k = f_k (d_0/d_k)^3 (1 - r^3) / (3 ln(1/r)), r = d_k / d_{k+1} (scaled by
  // d_0^3); within it, d^-3 is uniform in [d_{k+1}^-3, d_k^-3].
  std::vector<double> cum(segs + 1, 0.0);
  for (std::size_t k = 0; k < segs; ++k) {
    const double f = (c.passing[k + 1] - c.passing[k]) / 100.0;
    const double r = d[k] / d[k + 1], s = d[0] / d[k];
    cum[k + 1] = cum[k] + f * s * s * s * (1 - r * r * r) / (3 * std::log(1 / r));
  }
  const double total = cum[segs];
  return stratified(n, rng, [&](double xi) {
    const double w = xi * total;
    std::size_t k = static_cast<std::size_t>(std::upper_bound(cum.begin() + 1, cum.end(), w) - (cum.begin() + 1));
    if (k >= segs) k = segs - 1;
    while (k > 0 && !(cum[k + 1] > cum[k])) --k;  // never an interval without mass
    const double t = std::min(std::max((w - cum[k]) / (cum[k + 1] - cum[k]), 0.0), 1.0);
    const double r = d[k] / d[k + 1];
    const real v = d[k] * std::pow(1 - t * (1 - r * r * r), -1.0 / 3.0);
    return std::min(std::max(v, d[k]), d[k + 1]);
  });
}

std::vector<real> draw_lognormal_diameters(const LogNormalSpec& s, std::size_t n, PortableRng& rng) {
  if (auto p = lognormal_problem(s)) throw_problem(*p);
  double mu, za, zb;
  lognormal_bounds(s, mu, za, zb);
  return stratified(n, rng, [&](double xi) { return std::exp(mu + s.sigma * truncated_normal_quantile(za, zb, xi)); });
}

}  // namespace kdem
