// Exact binomial statistics of the perceptual study (docs/study.md, "Results"): the two-sided
// binomial test and the Clopper–Pearson interval of a proportion k/n, as R's binom.test and
// scipy.stats.binomtest compute them.
//
// Accuracy: p-values and interval bounds are within a relative 1e-13 of the exact values for the
// reference cases, n ≤ 10^4 (tests/study/stats_test.cpp asks 1e-12; its values are exact decimal
// results re-checked, with scipy, by tests/crosscheck/study_stats_crosscheck.py). The p-value
// sums O(n) terms. Every function is thread-safe (no lgamma: it writes the global signgam) and
// allocates nothing.
#pragma once

#include <cstdint>

namespace keypose::study {

/// A two-sided confidence interval of a proportion, both bounds in [0, 1].
struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};

/// P(X = k) for X ~ Binomial(n, p), by Loader's saddle-point expansion (as R's dbinom): accurate
/// to a relative 1e-14 for any n. 0 ≤ k ≤ n and p in [0, 1], else OptionError.
double binomial_pmf(std::int64_t k, std::int64_t n, double p);

/// The exact two-sided binomial test of k successes in n trials against the success probability
/// p0: the sum of the probabilities of all outcomes no more likely than k, an outcome counting as
/// "no more likely" when its probability is ≤ P(X = k) · (1 + 1e-7) (the relative tolerance of
/// R's binom.test and scipy's binomtest, which keeps symmetric outcomes together despite
/// rounding). 1 when k = n·p0 exactly; capped at 1.
///
/// 0 ≤ k ≤ n and p0 in [0, 1], else OptionError. n = 0 has no test: the result is NaN.
double binomial_two_sided_p(std::int64_t k, std::int64_t n, double p0 = 0.5);

/// The exact one-sided binomial test: P(X ≥ k) for X ~ Binomial(n, p), as the regularised
/// incomplete beta function I_p(k, n − k + 1) (scipy.stats.binom.sf(k − 1, n, p)). 1 for k = 0.
/// Used beyond the study too: the keypose evidence (keypose/evidence.hpp).
/// 0 ≤ k ≤ n and p in [0, 1], else OptionError.
double binomial_upper_p(std::int64_t k, std::int64_t n, double p);

/// The Clopper–Pearson ("exact") interval of the proportion k/n at the given confidence level:
/// lo = the (1 − c)/2 quantile of Beta(k, n − k + 1), hi = the (1 + c)/2 quantile of
/// Beta(k + 1, n − k), found by a safeguarded Newton iteration on the regularised incomplete
/// beta function (a continued fraction evaluated by Lentz's method; src/study/beta_internal.hpp).
/// lo = 0 when k = 0 and hi = 1 when k = n.
///
/// 0 ≤ k ≤ n and confidence in (0, 1), else OptionError. n = 0 has no interval: both bounds NaN.
Interval clopper_pearson(std::int64_t k, std::int64_t n, double confidence = 0.95);

}  // namespace keypose::study
