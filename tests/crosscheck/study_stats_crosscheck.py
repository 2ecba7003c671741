#!/usr/bin/env python3
"""Independent check of the reference values of tests/study/stats_test.cpp (the exact binomial
test and the Clopper-Pearson interval, keypose::study), computed two ways outside keypose:

  * exactly, in 60-digit decimal arithmetic (Python's decimal module, no third-party code): the
    two-sided p-value as R's binom.test defines it (the sum of P(X = i) over every i with
    P(X = i) <= P(X = k) * (1 + 1e-7)), and each Clopper-Pearson bound as the root of its
    binomial-tail equation, P(X >= k | lo) = alpha/2 and P(X <= k | hi) = alpha/2, found by a
    bracketed Newton iteration;
  * with scipy, when it is installed: scipy.stats.binomtest(k, n, p0).pvalue and
    scipy.stats.beta.ppf for the Clopper-Pearson bounds (boost's ibeta_inv). Not binomtest's
    proportion_ci('exact'): scipy 1.10 solves it with brentq to a looser tolerance (it differs
    from the exact bounds by up to ~5e-13, e.g. 32/34's lower bound).

Usage:
  study_stats_crosscheck.py check TEST_FILE   compares every reference row of TEST_FILE (between
                                              its "BEGIN REFERENCE" and "END REFERENCE" lines) with
                                              both; exits 1 on a difference
  study_stats_crosscheck.py print             prints the rows (C++ initialisers) for the cases below

Rows: {k, n, p0, p_value} in kBinomialCases and {k, n, confidence, lo, hi} in kIntervalCases.
Agreement asked: 1e-13 relative with the decimal values (the rows hold 17 significant digits),
1e-10 relative with scipy (boost's ibeta_inv and binomial CDFs, a few 1e-15 in practice). Without
scipy only the decimal half runs (and says so): it needs nothing beyond Python's standard library.
"""
import re
import sys
from decimal import Decimal, getcontext

getcontext().prec = 60

BINOMIAL_CASES = [
    # (k, n, p0)
    (92, 102, 0.5), (32, 34, 0.5), (10, 102, 0.5), (0, 10, 0.5), (10, 10, 0.5), (5, 10, 0.5),
    (6, 10, 0.5), (1, 1, 0.5), (0, 1, 0.5), (1, 2, 0.5), (51, 100, 0.5), (60, 100, 0.5),
    (7, 20, 0.5), (17, 40, 0.3), (3, 100, 0.05), (12, 20, 0.7), (2, 3, 0.25), (0, 1000, 0.5),
    (4500, 10000, 0.5), (5100, 10000, 0.5),
]
INTERVAL_CASES = [
    # (k, n, confidence)
    (92, 102, 0.95), (32, 34, 0.95), (10, 102, 0.95), (0, 10, 0.95), (10, 10, 0.95),
    (5, 10, 0.95), (1, 1, 0.95), (0, 1, 0.95), (1, 10, 0.95), (50, 100, 0.95), (17, 40, 0.90),
    (3, 100, 0.99), (7, 20, 0.5), (0, 1000, 0.95), (1, 10000, 0.95), (9999, 10000, 0.95),
    (4500, 10000, 0.95),
]

# The rows hold 17 significant digits; the decimal values are exact to ~50.
DECIMAL_TOLERANCE = Decimal("1e-13")
# scipy (boost) is accurate to a few 1e-15 here; 1e-10 is what the C++ tests ask of keypose.
SCIPY_TOLERANCE = 1e-10
RELATIVE_ERROR = Decimal(1) + Decimal("1e-7")   # R's binom.test / scipy's binomtest


def pmf_all(n, p):
    """[P(X = i) for i in 0..n], X ~ Binomial(n, p), p a Decimal in [0, 1]."""
    q = 1 - p
    if p == 0:
        return [Decimal(1)] + [Decimal(0)] * n
    if q == 0:
        return [Decimal(0)] * n + [Decimal(1)]
    terms = [q ** n]
    ratio = p / q
    for i in range(n):
        terms.append(terms[-1] * (n - i) / (i + 1) * ratio)
    return terms


def exact_p_value(k, n, p0):
    p = Decimal(p0)   # the double's exact binary value, as C++ and scipy see it
    if Decimal(k) == n * p:
        return Decimal(1)
    terms = pmf_all(n, p)
    threshold = terms[k] * RELATIVE_ERROR
    return min(Decimal(1), sum(t for t in terms if t <= threshold))


def tail_at_least(k, n, p):
    """P(X >= k) and its derivative in p."""
    terms = pmf_all(n, p)
    tail = sum(terms[k:])
    # d/dp P(X >= k) = n C(n-1, k-1) p^(k-1) (1-p)^(n-k) = k/p * P(X = k)
    return tail, terms[k] * k / p


def solve(f, lo, hi, start):
    """The root of the increasing f (value, derivative) in [lo, hi], bracketed Newton."""
    x = start
    for _ in range(400):
        value, slope = f(x)
        if value == 0:
            return x
        if value < 0:
            lo = x
        else:
            hi = x
        nxt = x - value / slope if slope > 0 else None
        if nxt is None or not (lo < nxt < hi):
            nxt = (lo + hi) / 2
        if abs(nxt - x) <= abs(x) * Decimal("1e-45") or hi - lo <= hi * Decimal("1e-45"):
            return nxt
        x = nxt
    raise RuntimeError("no convergence")


def exact_interval(k, n, confidence):
    alpha = 1 - Decimal(confidence)
    # lo: P(X >= k | lo) = alpha/2, rising in lo.
    if k == 0:
        lo = Decimal(0)
    else:
        def f_lo(x):
            tail, slope = tail_at_least(k, n, x)
            return tail - alpha / 2, slope
        lo = solve(f_lo, Decimal(0), Decimal(1), Decimal(k) / n / 2)
    # hi: P(X <= k | hi) = alpha/2, falling in hi; by symmetry hi = 1 - lo of (n - k).
    if k == n:
        hi = Decimal(1)
    else:
        def f_hi(x):   # P(X >= k + 1 | x) - (1 - alpha/2), rising
            tail, slope = tail_at_least(k + 1, n, x)
            return tail - (1 - alpha / 2), slope
        hi = solve(f_hi, Decimal(0), Decimal(1), (Decimal(k) + 1) / n)
    return lo, hi


def scipy_values():
    try:
        from scipy.stats import beta, binomtest
    except ImportError:
        return None

    def p_value(k, n, p0):
        return binomtest(k, n, p0).pvalue

    def interval(k, n, confidence):
        alpha = 1.0 - confidence
        lo = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
        hi = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
        return lo, hi

    return p_value, interval


def relative(a, b):
    a, b = Decimal(a), Decimal(b)
    if a == b:
        return Decimal(0)
    return abs(a - b) / max(abs(a), abs(b))


def read_rows(path):
    text = open(path, encoding="utf-8").read()
    block = re.search(r"BEGIN REFERENCE(.*?)END REFERENCE", text, re.S)
    if not block:
        sys.exit(f"{path}: no BEGIN REFERENCE ... END REFERENCE block")
    number = r"\s*([-+0-9.eE]+)\s*"
    rows4, rows5 = [], []
    for line in block.group(1).splitlines():
        line = line.split("//")[0]
        m = re.fullmatch(r"\s*\{" + ",".join([number] * 5) + r"\},?\s*", line)
        if m:
            rows5.append((int(m[1]), int(m[2]), float(m[3]), float(m[4]), float(m[5])))
            continue
        m = re.fullmatch(r"\s*\{" + ",".join([number] * 4) + r"\},?\s*", line)
        if m:
            rows4.append((int(m[1]), int(m[2]), float(m[3]), float(m[4])))
    return rows4, rows5


def check(path):
    rows4, rows5 = read_rows(path)
    if len(rows4) < 10 or len(rows5) < 10:
        sys.exit(f"{path}: found {len(rows4)} binomial and {len(rows5)} interval rows, expected >= 10 each")
    sp = scipy_values()
    failures = 0
    worst_decimal = Decimal(0)
    worst_scipy = 0.0
    for k, n, p0, value in rows4:
        exact = exact_p_value(k, n, p0)
        err = relative(value, exact)
        worst_decimal = max(worst_decimal, err)
        if err > DECIMAL_TOLERANCE:
            failures += 1
            print(f"FAIL p-value {k}/{n} p0={p0}: table {value!r}, exact {exact:.20e}")
        if sp:
            s = sp[0](k, n, p0)
            e = float(relative(value, s))
            worst_scipy = max(worst_scipy, e)
            if e > SCIPY_TOLERANCE:
                failures += 1
                print(f"FAIL p-value {k}/{n} p0={p0}: table {value!r}, scipy {s!r}")
    for k, n, confidence, lo, hi in rows5:
        elo, ehi = exact_interval(k, n, confidence)
        for name, value, exact in (("lo", lo, elo), ("hi", hi, ehi)):
            err = relative(value, exact)
            worst_decimal = max(worst_decimal, err)
            if err > DECIMAL_TOLERANCE:
                failures += 1
                print(f"FAIL interval {name} {k}/{n} c={confidence}: table {value!r}, exact {exact:.20e}")
        if sp:
            slo, shi = sp[1](k, n, confidence)
            for name, value, s in (("lo", lo, slo), ("hi", hi, shi)):
                e = float(relative(value, s))
                worst_scipy = max(worst_scipy, e)
                if e > SCIPY_TOLERANCE:
                    failures += 1
                    print(f"FAIL interval {name} {k}/{n} c={confidence}: table {value!r}, scipy {s!r}")
    print(f"{len(rows4)} p-values, {len(rows5)} intervals; largest relative difference: "
          f"exact decimal {float(worst_decimal):.2e}" +
          (f", scipy {worst_scipy:.2e}" if sp else ""))
    if not sp:
        print("scipy is not installed: checked against the exact decimal values only")
    return 1 if failures else 0


def emit():
    print("constexpr BinomialCase kBinomialCases[] = {")
    print("    // k, n, p0, two-sided p")
    for k, n, p0 in BINOMIAL_CASES:
        print(f"    {{{k}, {n}, {p0!r}, {float(exact_p_value(k, n, p0))!r}}},")
    print("};")
    print("constexpr IntervalCase kIntervalCases[] = {")
    print("    // k, n, confidence, lo, hi")
    for k, n, c in INTERVAL_CASES:
        lo, hi = exact_interval(k, n, c)
        print(f"    {{{k}, {n}, {c!r}, {float(lo)!r}, {float(hi)!r}}},")
    print("};")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "check":
        sys.exit(check(sys.argv[2]))
    if len(sys.argv) == 2 and sys.argv[1] == "print":
        emit()
        sys.exit(0)
    sys.exit(__doc__)
