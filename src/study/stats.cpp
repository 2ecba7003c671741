// Exact binomial statistics: Loader's binomial density, the incomplete beta function and its
// inverse, the two-sided binomial test and the Clopper–Pearson interval (docs/study.md, "Results").
//
// References: C. Loader, "Fast and accurate computation of binomial probabilities" (2000), the
// algorithm of R's dbinom; W. H. Press et al., Numerical Recipes, 3rd ed., §6.4 (the continued
// fraction of I_x(a, b)) and §5.2 (the modified Lentz method); R's binom.test for the definition
// of the two-sided p-value, including its relative tolerance.
#include "keypose/study/stats.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "study/beta_internal.hpp"

namespace keypose::study {

namespace detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

/// The error of Stirling's formula, log(n!) − log(√(2πn) (n/e)^n), for real n > 0. Up to 15
/// directly from Γ(n + 1) ≤ 15! (tgamma, a few ulps; not lgamma, which writes the global
/// signgam and so is not thread-safe), an absolute error of a few 1e-15; above, its asymptotic
/// series to the n^−9 term (the next term is below 3e-16 at n = 15).
double stirling_error(double n) {
  if (n <= 15.0) {
    return std::log(std::tgamma(n + 1.0)) - (n + 0.5) * std::log(n) + n -
           0.5 * std::log(2.0 * std::numbers::pi);
  }
  constexpr double kS0 = 1.0 / 12.0;
  constexpr double kS1 = 1.0 / 360.0;
  constexpr double kS2 = 1.0 / 1260.0;
  constexpr double kS3 = 1.0 / 1680.0;
  constexpr double kS4 = 1.0 / 1188.0;
  const double nn = n * n;
  return (kS0 - (kS1 - (kS2 - (kS3 - kS4 / nn) / nn) / nn) / nn) / n;
}

/// Loader's deviance term x log(x / np) + np − x, by its series when x is close to np (where
/// the direct form cancels).
double deviance(double x, double np) {
  if (std::fabs(x - np) < 0.1 * (x + np)) {
    double v = (x - np) / (x + np);
    double s = (x - np) * v;
    double ej = 2.0 * x * v;
    v *= v;
    for (int j = 1; j < 1000; ++j) {
      ej *= v;
      const double s1 = s + ej / (2.0 * j + 1.0);
      if (s1 == s) return s1;
      s = s1;
    }
  }
  return x * std::log(x / np) + np - x;
}

/// Numerical Recipes' continued fraction for I_x(a, b) (without its prefactor), converging fast
/// for x < (a + 1) / (a + b + 2), evaluated by the modified Lentz method.
double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;       // Lentz's guard against a zero denominator
  constexpr int kMaxIterations = 100000;  // needs O(√max(a, b)) iterations; 10^5 covers a, b ≤ 10^9
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIterations; ++m) {
    const double md = m;
    const double m2 = 2.0 * md;
    double aa = md * (b - md) * x / ((qam + m2) * (a + m2));  // the even step
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + md) * (qab + md) * x / ((a + m2) * (qap + m2));  // the odd step
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) <= kEpsilon) return h;
  }
  assert(false && "incomplete beta: the continued fraction did not converge");
  return h;
}

/// The density of Beta(a, b) at x in (0, 1): a · binomial_density(a, a + b − 1, x, 1 − x) / x.
double beta_density(double a, double b, double x) {
  return a * binomial_density(a, a + b - 1.0, x, 1.0 - x) / x;
}

}  // namespace

double binomial_density(double x, double n, double p, double q) {
  assert(x >= 0.0 && x <= n && p >= 0.0 && p <= 1.0 && q >= 0.0 && q <= 1.0);
  if (p == 0.0) return x == 0.0 ? 1.0 : 0.0;
  if (q == 0.0) return x == n ? 1.0 : 0.0;
  if (x == 0.0) {
    if (n == 0.0) return 1.0;
    return std::exp(p < 0.1 ? -deviance(n, n * q) - n * p : n * std::log(q));
  }
  if (x == n) return std::exp(q < 0.1 ? -deviance(n, n * p) - n * q : n * std::log(p));
  const double lc = stirling_error(n) - stirling_error(x) - stirling_error(n - x) -
                    deviance(x, n * p) - deviance(n - x, n * q);
  const double lf = std::log(2.0 * std::numbers::pi) + std::log(x) + std::log1p(-x / n);
  return std::exp(lc - 0.5 * lf);
}

double incomplete_beta(double a, double b, double x) {
  assert(a >= 1.0 && b >= 1.0 && x >= 0.0 && x <= 1.0);
  if (x == 0.0) return 0.0;
  if (x == 1.0) return 1.0;
  // Prefactor / a = Γ(a + b) / (Γ(a + 1) Γ(b)) · x^a (1 − x)^b.
  if (x < (a + 1.0) / (a + b + 2.0)) {
    return binomial_density(a, a + b - 1.0, x, 1.0 - x) * (1.0 - x) *
           beta_continued_fraction(a, b, x);
  }
  const double y = 1.0 - x;
  return 1.0 - binomial_density(b, a + b - 1.0, y, x) * x * beta_continued_fraction(b, a, y);
}

double incomplete_beta_inverse(double a, double b, double q) {
  assert(a >= 1.0 && b >= 1.0 && q >= 0.0 && q <= 1.0);
  if (q == 0.0) return 0.0;
  if (q == 1.0) return 1.0;
  // I_x − q rises from −q at 0 to 1 − q at 1: [lo, hi] always brackets the root.
  double lo = 0.0;
  double hi = 1.0;
  double x = a / (a + b);  // the mean: a start from which Newton converges for these shapes
  // Newton converges in a handful of steps; bisection steps (from 1 down to a root near the
  // smallest double) take at most ~1100 more.
  constexpr int kMaxIterations = 2000;
  for (int i = 0; i < kMaxIterations; ++i) {
    const double f = incomplete_beta(a, b, x) - q;
    if (f == 0.0) return x;
    if (f < 0.0) {
      lo = x;
    } else {
      hi = x;
    }
    const double density = beta_density(a, b, x);
    double next = density > 0.0 ? x - f / density : kNaN;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // also catches NaN
    if (next == x || std::fabs(next - x) <= 2.0 * kEpsilon * x ||
        hi - lo <= 2.0 * kEpsilon * hi) {
      return next;
    }
    x = next;
  }
  assert(false && "incomplete beta inverse: did not converge");
  return x;
}

}  // namespace detail

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// R's binom.test and scipy's binomtest: outcomes whose probability is within this factor of
/// P(X = k) count as "no more likely" (so that equal probabilities, computed with different
/// rounding, stay together).
constexpr double kRelativeTolerance = 1.0 + 1e-7;

void check_counts(const char* what, std::int64_t k, std::int64_t n) {
  if (n < 0) {
    throw OptionError(std::string(what) + ": the number of trials n must be ≥ 0, got " +
                      std::to_string(n));
  }
  if (k < 0 || k > n) {
    throw OptionError(std::string(what) + ": the number of successes k must be in 0 … n = " +
                      std::to_string(n) + ", got " + std::to_string(k));
  }
}

void check_probability(const char* what, const char* name, double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw OptionError(std::string(what) + ": " + name + " must be in [0, 1], got " +
                      keypose::detail::to_text(p));
  }
}

}  // namespace

double binomial_pmf(std::int64_t k, std::int64_t n, double p) {
  check_counts("binomial_pmf", k, n);
  check_probability("binomial_pmf", "p", p);
  return detail::binomial_density(static_cast<double>(k), static_cast<double>(n), p, 1.0 - p);
}

double binomial_two_sided_p(std::int64_t k, std::int64_t n, double p0) {
  check_counts("binomial test", k, n);
  check_probability("binomial test", "p0", p0);
  if (n == 0) return kNaN;
  const double nd = static_cast<double>(n);
  const double mean = nd * p0;
  if (static_cast<double>(k) == mean) return 1.0;
  const double q0 = 1.0 - p0;
  const auto pmf = [&](std::int64_t i) {
    return detail::binomial_density(static_cast<double>(i), nd, p0, q0);
  };
  const double threshold = pmf(k) * kRelativeTolerance;
  // Every outcome as likely as k or less, summed from each end inwards (small terms first).
  double sum = 0.0;
  const auto split = static_cast<std::int64_t>(std::floor(mean));  // the mode is split or split+1
  for (std::int64_t i = 0; i <= split && i <= n; ++i) {
    const double pi = pmf(i);
    if (pi > threshold) break;  // the pmf rises up to the mode: the rest are larger
    sum += pi;
  }
  for (std::int64_t i = n; i > split && i >= 0; --i) {
    const double pi = pmf(i);
    if (pi > threshold) break;  // and falls after it
    sum += pi;
  }
  return std::min(1.0, sum);
}

double binomial_upper_p(std::int64_t k, std::int64_t n, double p) {
  check_counts("binomial upper tail", k, n);
  check_probability("binomial upper tail", "p", p);
  if (k == 0) return 1.0;
  if (p == 0.0) return 0.0;
  if (p == 1.0) return 1.0;
  // P(X ≥ k) = I_p(k, n − k + 1), the regularised incomplete beta function: no sum of terms,
  // so tiny tails keep their relative accuracy.
  const double kd = static_cast<double>(k);
  return std::clamp(detail::incomplete_beta(kd, static_cast<double>(n) - kd + 1.0, p), 0.0, 1.0);
}

Interval clopper_pearson(std::int64_t k, std::int64_t n, double confidence) {
  check_counts("Clopper-Pearson interval", k, n);
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw OptionError("Clopper-Pearson interval: the confidence must be in (0, 1), got " +
                      keypose::detail::to_text(confidence));
  }
  if (n == 0) return {kNaN, kNaN};
  const double alpha = 1.0 - confidence;
  const double kd = static_cast<double>(k);
  const double nd = static_cast<double>(n);
  Interval result;
  result.lo = k == 0 ? 0.0 : detail::incomplete_beta_inverse(kd, nd - kd + 1.0, 0.5 * alpha);
  result.hi = k == n ? 1.0 : detail::incomplete_beta_inverse(kd + 1.0, nd - kd, 1.0 - 0.5 * alpha);
  return result;
}

}  // namespace keypose::study
