// The standard beat-tracking measures, defined as mir_eval 0.7 (mir_eval/beat.py) computes them,
// including its quirks, so that our numbers and the literature's agree to rounding
// (tests/crosscheck/beat_eval_crosscheck.py checks this against mir_eval itself to 1e-9).
// docs/beat.md, "Evaluation", states every definition and quirk in prose.
//
// Every floating-point expression is written in the order in which mir_eval (numpy) evaluates it
// (e.g. a midpoint as (b − a) · 0.5 + a, as np.interp does, and a window test as
// e − w ≤ r ≤ e + w, as its searchsorted does), so that agreement is exact rather than "close".
#include "core/text_internal.hpp"
#include "keypose/beat/evaluate.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::beat {

namespace {

/// Beats are quantised to this many bins per second for the P-score (McKinney's 10 ms).
constexpr double kPScoreBinsPerSecond = 100.0;
// No recording is longer (≈ 31.7 years): a time past this is not a beat time, and the measures'
// integer bins (P-score: 10 ms) of such times would not fit their integers (found by fuzzing).
constexpr double kMaxBeatTimeS = 1e9;

/// Throws InputError unless `beats` is finite, within ±kMaxBeatTimeS and never decreases (equal
/// times are allowed, as mir_eval allows them).
void check_beats(const std::vector<double>& beats, const char* which) {
  for (std::size_t i = 0; i < beats.size(); ++i) {
    if (!std::isfinite(beats[i])) {
      throw InputError(std::string(which) + " beats: beat " + std::to_string(i) +
                       " is not a finite time: " + keypose::detail::to_text(beats[i]));
    }
    if (std::abs(beats[i]) > kMaxBeatTimeS) {
      throw InputError(std::string(which) + " beats: beat " + std::to_string(i) + " at " +
                       keypose::detail::to_text(beats[i]) +
                       " s is beyond any recording (|t| ≤ 1e9 s)");
    }
    if (i > 0 && beats[i] < beats[i - 1]) {
      throw InputError(std::string(which) + " beats: times must not decrease, beat " +
                       std::to_string(i) + " at " + keypose::detail::to_text(beats[i]) + " s follows " +
                       keypose::detail::to_text(beats[i - 1]) + " s");
    }
  }
}

/// The beats at or after `skip_s` (mir_eval's trim_beats keeps t ≥ 5.0).
std::vector<double> from(const std::vector<double>& beats, double skip_s) {
  const auto first = std::lower_bound(beats.begin(), beats.end(), skip_s);
  return {first, beats.end()};
}

/// Index of the first beat of `sorted` nearest to `t` — the first index on ties, as np.argmin
/// gives. |t − r| computed in floating point never increases towards t and never decreases away
/// from it, so only the two neighbours of t (and equal values left of the left one) are looked at.
std::size_t nearest_index(const std::vector<double>& sorted, double t) {
  const auto n = sorted.size();
  const auto hi =
      static_cast<std::size_t>(std::lower_bound(sorted.begin(), sorted.end(), t) - sorted.begin());
  if (hi == 0) return 0;
  std::size_t lo = hi - 1;
  const double d_lo = std::abs(t - sorted[lo]);
  while (lo > 0 && std::abs(t - sorted[lo - 1]) == d_lo) --lo;
  if (hi == n) return lo;
  return d_lo <= std::abs(t - sorted[hi]) ? lo : hi;
}

// F-measure: the largest one-to-one matching of reference and estimated beats in which a pair
// (r, e) may match when e − w ≤ r ≤ e + w. Both lists are sorted and every window has the same
// width, so matching each estimate, in order, to the earliest unmatched reference inside its
// window is a maximum matching (the interval-scheduling exchange argument); mir_eval finds the
// same size with Hopcroft–Karp.
double f_measure(const std::vector<double>& ref, const std::vector<double>& est, double window_s) {
  if (ref.empty() || est.empty()) return 0.0;
  std::size_t matched = 0;
  std::size_t i = 0;
  for (const double e : est) {
    const double low = e - window_s;
    const double high = e + window_s;
    while (i < ref.size() && ref[i] < low) ++i;
    if (i < ref.size() && ref[i] <= high) {
      ++matched;
      ++i;
    }
  }
  const double precision = static_cast<double>(matched) / static_cast<double>(est.size());
  const double recall = static_cast<double>(matched) / static_cast<double>(ref.size());
  if (precision == 0.0 && recall == 0.0) return 0.0;
  return 2.0 * precision * recall / (precision + recall);
}

// Cemgil: each reference beat scores a Gaussian of its distance to the nearest estimate; the sum
// is divided by the mean of the two counts. Only the annotated metrical level (mir_eval's first
// value, not its maximum over the variations).
double cemgil(const std::vector<double>& ref, const std::vector<double>& est, double sigma_s) {
  if (ref.empty() || est.empty()) return 0.0;
  const double two_sigma_squared = 2.0 * (sigma_s * sigma_s);
  double sum = 0.0;
  for (const double r : ref) {
    const double d = std::abs(r - est[nearest_index(est, r)]);
    sum += std::exp(-(d * d) / two_sigma_squared);
  }
  return sum / (0.5 * static_cast<double>(est.size() + ref.size()));
}

// P-score: both lists shifted so that the earliest beat is at 0, quantised to 10 ms bins as
// ceil(t · 100) (a bin holds 1 however many beats fall in it); the score is the number of
// (reference bin, estimate bin) pairs at most w bins apart, divided by the larger beat count,
// where w = round-half-even(threshold · median spacing of the reference bins). That pair count
// is the sum of the cross-correlation of the two impulse trains over lags −w … w.
double p_score(const std::vector<double>& ref, const std::vector<double>& est, double threshold) {
  if (ref.size() <= 1 || est.size() <= 1) return 0.0;
  const double offset = std::min(ref.front(), est.front());
  const auto bins = [offset](const std::vector<double>& beats) {
    std::vector<long long> b;
    b.reserve(beats.size());
    for (const double t : beats) {
      b.push_back(static_cast<long long>(std::ceil((t - offset) * kPScoreBinsPerSecond)));
    }
    b.erase(std::unique(b.begin(), b.end()), b.end());  // sorted already: t never decreases
    return b;
  };
  const std::vector<long long> ref_bins = bins(ref);
  const std::vector<long long> est_bins = bins(est);

  long long window = 0;
  if (ref_bins.size() >= 2) {
    std::vector<long long> spacing(ref_bins.size() - 1);
    for (std::size_t i = 0; i + 1 < ref_bins.size(); ++i)
      spacing[i] = ref_bins[i + 1] - ref_bins[i];
    std::sort(spacing.begin(), spacing.end());
    const std::size_t k = spacing.size();
    const double median = k % 2 == 1
                              ? static_cast<double>(spacing[k / 2])
                              : static_cast<double>(spacing[k / 2 - 1] + spacing[k / 2]) / 2.0;
    window = static_cast<long long>(std::nearbyint(threshold * median));  // half to even
  }
  // else: every reference beat fell into one bin. mir_eval fails there (the median of no
  // spacing is NaN); we count exact coincidences only (w = 0).

  std::size_t pairs = 0;
  for (const long long r : ref_bins) {
    const auto lo = std::lower_bound(est_bins.begin(), est_bins.end(), r - window);
    const auto hi = std::upper_bound(lo, est_bins.end(), r + window);
    pairs += static_cast<std::size_t>(hi - lo);
  }
  return static_cast<double>(pairs) / static_cast<double>(std::max(ref.size(), est.size()));
}

/// The five metrical variations of the annotation mir_eval compares against: the annotation,
/// its off-beats, double tempo (the annotation and its off-beats interleaved), and half tempo
/// on the odd and on the even beats. A midpoint is (b − a) · 0.5 + a, as np.interp forms it.
std::vector<std::vector<double>> reference_variations(const std::vector<double>& ref) {
  std::vector<double> off_beat, double_tempo, half_odd, half_even;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    double_tempo.push_back(ref[i]);
    if (i + 1 < ref.size()) {
      const double mid = (ref[i + 1] - ref[i]) * 0.5 + ref[i];
      off_beat.push_back(mid);
      double_tempo.push_back(mid);
    }
    (i % 2 == 0 ? half_odd : half_even).push_back(ref[i]);
  }
  return {ref, off_beat, double_tempo, half_odd, half_even};
}

struct Continuity {
  double continuous = 0.0;
  double total = 0.0;
};

// Continuity against one variation (Hainsworth / Klapuri, as mir_eval computes it). Estimate m is
// correct when its nearest annotation is not yet taken by an earlier estimate, its distance to
// it is below phase_tol of the annotation interval and its own interval differs from the
// annotation interval by less than period_tol of it. The intervals are those ending at m and at
// the annotation — except for the first estimate or the first annotation, where the intervals
// starting there are used (or, past the end of a list, the last one). The fractions divide by
// max(#annotations, #estimates), not by the number of estimates.
Continuity continuity_against(const std::vector<double>& ref, const std::vector<double>& est,
                              double phase_tol, double period_tol) {
  const std::size_t n = std::max(ref.size(), est.size());
  std::vector<char> taken(ref.size(), 0);
  std::size_t correct = 0;
  std::size_t run = 0;
  std::size_t longest = 0;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (std::size_t m = 0; m < est.size(); ++m) {
    const std::size_t k = nearest_index(ref, est[m]);
    const double distance = std::abs(est[m] - ref[k]);
    bool ok = false;
    if (taken[k] == 0) {
      double phase = 0.0;
      double period = 0.0;
      if (m == 0 || k == 0) {
        // A one-annotation variation has no interval: mir_eval's ref[k] − ref[k − 1] then wraps
        // to ref[0] − ref[0] = 0.
        double ref_interval = 0.0;
        if (k + 1 < ref.size()) {
          ref_interval = ref[k + 1] - ref[k];
        } else if (k > 0) {
          ref_interval = ref[k] - ref[k - 1];
        }
        const double est_interval = m + 1 < est.size() ? est[m + 1] - est[m] : est[m] - est[m - 1];
        if (ref_interval == 0.0) {
          phase = distance == 0.0 ? 1.0 : kInf;
          period = est_interval == 0.0 ? 0.0 : kInf;
        } else {
          phase = std::abs(distance / ref_interval);
          period = std::abs(1.0 - est_interval / ref_interval);
        }
      } else {
        // Equal annotations give 0/0 or x/0 here: NaN or ∞, never below a tolerance.
        const double ref_interval = ref[k] - ref[k - 1];
        const double est_interval = est[m] - est[m - 1];
        phase = std::abs(distance / ref_interval);
        period = std::abs(1.0 - est_interval / ref_interval);
      }
      if (phase < phase_tol && period < period_tol) {
        taken[k] = 1;
        ok = true;
      }
    }
    if (ok) {
      ++correct;
      longest = std::max(longest, ++run);
    } else {
      run = 0;
    }
  }
  const auto denominator = static_cast<double>(n);
  return {static_cast<double>(longest) / denominator, static_cast<double>(correct) / denominator};
}

}  // namespace

void EvalOptions::validate() const {
  if (!(skip_s >= 0.0 && std::isfinite(skip_s))) {
    throw OptionError("skip_s: must be finite and ≥ 0 s, got " + keypose::detail::to_text(skip_s));
  }
  if (!(f_measure_window_s > 0.0 && f_measure_window_s <= 1.0)) {
    throw OptionError("f_measure_window_s: must be in (0, 1] s, got " + keypose::detail::to_text(f_measure_window_s));
  }
  if (!(cemgil_sigma_s > 0.0 && cemgil_sigma_s <= 1.0)) {
    throw OptionError("cemgil_sigma_s: must be in (0, 1] s, got " + keypose::detail::to_text(cemgil_sigma_s));
  }
  if (!(continuity_phase_tolerance > 0.0 && continuity_phase_tolerance < 1.0)) {
    throw OptionError(
        "continuity_phase_tolerance: must be in (0, 1) (fraction of the beat "
        "interval), got " +
        keypose::detail::to_text(continuity_phase_tolerance));
  }
  if (!(continuity_period_tolerance > 0.0 && continuity_period_tolerance < 1.0)) {
    throw OptionError(
        "continuity_period_tolerance: must be in (0, 1) (fraction of the beat "
        "interval), got " +
        keypose::detail::to_text(continuity_period_tolerance));
  }
  if (!(p_score_threshold > 0.0 && p_score_threshold < 1.0)) {
    throw OptionError(
        "p_score_threshold: must be in (0, 1) (fraction of the median annotated "
        "interval), got " +
        keypose::detail::to_text(p_score_threshold));
  }
}

Scores evaluate_beats(const std::vector<double>& reference, const std::vector<double>& estimated,
                      const EvalOptions& options) {
  options.validate();
  check_beats(reference, "reference");
  check_beats(estimated, "estimated");
  const std::vector<double> ref = from(reference, options.skip_s);
  const std::vector<double> est = from(estimated, options.skip_s);

  Scores s;
  s.reference_beats = ref.size();
  s.estimated_beats = est.size();
  s.f_measure = f_measure(ref, est, options.f_measure_window_s);
  s.cemgil = cemgil(ref, est, options.cemgil_sigma_s);
  s.p_score = p_score(ref, est, options.p_score_threshold);
  if (ref.size() >= 2 && est.size() >= 2) {
    bool first = true;
    for (const auto& variation : reference_variations(ref)) {
      const Continuity c = continuity_against(variation, est, options.continuity_phase_tolerance,
                                              options.continuity_period_tolerance);
      if (first) {
        s.cmlc = c.continuous;
        s.cmlt = c.total;
        first = false;
      }
      s.amlc = std::max(s.amlc, c.continuous);
      s.amlt = std::max(s.amlt, c.total);
    }
  }
  return s;
}

std::vector<double> read_beat_annotations(const std::string& path) {
  const std::string text = detail::without_bom(detail::read_file(path, detail::kSmallFileLimit));
  std::vector<double> beats;
  std::size_t line_no = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    const auto first = line.find_first_not_of(" \t\r,");
    if (first == std::string_view::npos) continue;
    line = line.substr(first);
    const std::string_view field = line.substr(0, line.find_first_of(" \t\r,"));
    const auto fail = [&](const std::string& what) {
      throw InputError(path + ": line " + std::to_string(line_no) + ": " + what);
    };
    double t = 0.0;
    const auto res = std::from_chars(field.data(), field.data() + field.size(), t);
    if (res.ec != std::errc() || res.ptr != field.data() + field.size()) {
      fail("expected a beat time in seconds, found \"" + std::string(field) + "\"");
    }
    if (!std::isfinite(t))
      fail("expected a finite beat time in seconds, found \"" + std::string(field) + "\"");
    if (std::abs(t) > kMaxBeatTimeS)
      fail("the beat time " + std::string(field) + " s is beyond any recording (|t| ≤ 1e9 s)");
    if (!beats.empty() && t < beats.back()) {
      fail("beat times must not decrease: " + std::string(field) + " s follows " +
           keypose::detail::to_text(beats.back()) + " s");
    }
    beats.push_back(t);
  }
  return beats;
}

}  // namespace keypose::beat
