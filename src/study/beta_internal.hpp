// The beta-function machinery behind study::clopper_pearson and study::binomial_pmf, exposed to
// the tests only. Arguments are trusted (asserted): the public functions validate first.
#pragma once

namespace keypose::study::detail {

/// Loader's "dbinom_raw" (as R's): Γ(n + 1) / (Γ(x + 1) Γ(n − x + 1)) · p^x · q^(n − x) for
/// real 0 ≤ x ≤ n, p in [0, 1] and q = 1 − p (passed separately, so that whichever of the two
/// is small is exact). Accurate to a relative 1e-14 however large n is.
double binomial_density(double x, double n, double p, double q);

/// The regularised incomplete beta function I_x(a, b) (the CDF of Beta(a, b) at x), a ≥ 1,
/// b ≥ 1, x in [0, 1]: the continued fraction of Numerical Recipes' betacf evaluated by the
/// modified Lentz method, on the side of the mean where it converges fast, and its prefactor
/// through binomial_density.
double incomplete_beta(double a, double b, double x);

/// The q-quantile of Beta(a, b) (the inverse of incomplete_beta in x), a ≥ 1, b ≥ 1, q in
/// [0, 1]: Newton's method on I_x(a, b) − q kept inside a shrinking bracket (a bisection step
/// whenever Newton would leave it). Returns 0 for q = 0 and 1 for q = 1.
double incomplete_beta_inverse(double a, double b, double q);

}  // namespace keypose::study::detail
