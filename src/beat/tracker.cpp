// Tempo and beats from Goto's onset function D(t) (paper section 2.2): one constant tempo and one
// phase for the whole song.
//
//   1. period: the highest peak, among the lags of [min_bpm, max_bpm], of the autocorrelation of
//      D − mean(D) (lightly smoothed) summed at the lag and its first multiples (a metrical
//      comb), refined to a fraction of a hop by a parabola;
//   2. period and phase together: the pulse train phase + k · period best correlated with D
//      (Σ_k D(phase + k · period) / √n, D linearly interpolated), on a fine grid of periods within
//      ±2 % of step 1's period — and of its double and half, which the autocorrelation cannot
//      tell apart — and of phases;
//   3. beats = phase + k · period over the whole signal.
//
// docs/beat.md gives the reasons for each choice and the confidence's definition.
#include "core/text_internal.hpp"
#include "keypose/beat/tracker.hpp"

#include <algorithm>
#include <thread>
#include <limits>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>

#include "beat/block_pipe_internal.hpp"
#include "beat/hmm_internal.hpp"
#include "beat/onset_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"

namespace keypose::beat {

namespace {

constexpr double kMaxBpmLimit = 400.0;
// Songs recorded below the onset function's lowest rate are analysed resampled to this rate.
constexpr double kLowestNativeRateHz = 4000.0;
constexpr double kLowRateAnalysisHz = 8000.0;
/// The shortest period searched must span at least this many onset values, so that the
/// autocorrelation has a lag on each side of its peak.
constexpr double kMinPeriodValues = 2.0;
/// A tempo needs this many periods of the slowest tempo searched in the signal.
constexpr double kMinPeriodsInSignal = 2.0;
/// Before the autocorrelation (step 1 only), D − mean(D) is smoothed by a Gaussian of this many
/// onset values (23 ms at the defaults). An onset peak of D is 2–3 values wide and its sampled
/// shape depends on where the onset falls between two hops; unsmoothed, the autocorrelation at
/// a period that is not a whole number of hops comes out lower than at a multiple of it that
/// is, which decides octave ties by rounding (docs/beat.md, "Tempo").
constexpr double kAutocorrelationSmoothingValues = 2.0;
/// Step 1 scores a lag L by the autocorrelation summed at L, 2L, …, kCombMultiples·L (a metrical
/// comb, docs/beat.md "Tempo"): a beat period recurs at every beat of the bar, while a period
/// made of accents that straddle beats (the 3+3+2 of Latin rhythms) does not (docs/beat.md).
constexpr std::size_t kCombMultiples = 4;
/// Dynamic mode: the tempo prior of step 1, a log-Gaussian over the period centred at 120 BPM
/// with a standard deviation of one octave (Ellis 2007; librosa's defaults): the listener's
/// preferred beat rate (Moelants 2002: ≈ 120 BPM), broad enough to leave the choice to the music.
constexpr double kPriorCentreBpm = 120.0;
constexpr double kPriorOctaves = 1.0;
/// With a tempo hint, the prior is centred at the hint and narrower.
constexpr double kHintPriorOctaves = 0.3;
/// Dynamic mode: when the comb score (prior applied) of half or twice the chosen period comes
/// within kTieRatio of the best, the prior has not decided between the levels; the pulse train
/// (weighted by the prior) that explains D best decides. kLevelTolerance: how far from an exact
/// 2:1 the other level's peak may lie.
constexpr double kTieRatio = 0.9;
constexpr double kLevelTolerance = 0.04;
/// Dynamic mode: the HMM's periods span step 1's period ×/÷ this factor.
constexpr double kDriftFactor = 1.15;
/// Dynamic mode: local tempo windows (length, step) and the width of their prior around the
/// global period, octaves.
constexpr double kLocalWindowS = 10.0;
constexpr double kLocalStepS = 2.5;
constexpr double kLocalPriorOctaves = 0.25;
/// Dynamic mode: D is scaled by this quantile of its values to give the HMM's activation.
constexpr double kActivationQuantile = 0.99;
/// Dynamic mode: the activation is at most this: even the strongest onset keeps a probability of
/// 1 − kActivationCeiling of not being a beat (syncopation, off-beat accents), so that one loud
/// off-beat onset costs the path log((1 − 0.7) / 15) ≈ −3.9 instead of log(0) (docs/beat.md).
constexpr float kActivationCeiling = 0.7f;
/// Dynamic mode: leading and trailing beats with an activation below this are dropped.
constexpr float kMinEdgeActivation = 0.02f;
/// Onset values at either end of the signal that are ignored when tracking (23 ms at 86 /s).
constexpr std::size_t kEdgeValues = 2;
/// Onset values below this fraction of the largest are treated as 0 when tracking.
constexpr float kNegligibleOnset = 1e-4f;
/// Step 1 evaluates the comb on a grid of lags this fine (onset values).
constexpr double kLagGridStep = 0.25;
/// Step 2 searches periods within this fraction of the autocorrelation's period.
constexpr double kPeriodSearchFraction = 0.02;
/// Neighbouring periods of the coarse grid drift apart by at most this many hops over the whole
/// signal, less than the width of an onset peak of D (2–3 hops), so the best one is not missed.
constexpr double kCoarseDriftHops = 1.0;
/// Cap of the coarse period grid (reached only beyond ~20 minutes of audio at the defaults).
constexpr std::size_t kMaxCoarsePeriods = 4001;
/// The fine grid splits a coarse period step, and a hop of phase, into this many steps.
constexpr int kFineSteps = 16;
/// Block of samples read from the decoder by track_file, and how many blocks may wait.
constexpr std::size_t kReadBlockFrames = 16384;
constexpr std::size_t kPipeBlocks = 8;


// D linearly interpolated at position x ∈ [0, size − 1].
double sample_at(std::span<const float> d, double x) {
  const double base = std::floor(x);
  const auto i = static_cast<std::size_t>(base);
  if (i + 1 >= d.size()) return static_cast<double>(d.back());
  const double frac = x - base;
  return static_cast<double>(d[i]) + frac * static_cast<double>(d[i + 1] - d[i]);
}

// Cross-correlation of D with the unit-energy pulse train phase + k · period (k = 0, 1, …, the
// n pulses inside [0, size − 1]): Σ_k D(phase + k · period) / √n, D linearly interpolated.
// `phase` is taken modulo the period.
double pulse_correlation(std::span<const float> d, double period, double phase) {
  phase -= std::floor(phase / period) * period;
  const double last = static_cast<double>(d.size() - 1);
  double sum = 0.0;
  std::size_t pulses = 0;
  for (double x = phase; x <= last; x = phase + static_cast<double>(pulses) * period) {
    sum += sample_at(d, x);
    ++pulses;
  }
  return pulses == 0 ? 0.0 : sum / std::sqrt(static_cast<double>(pulses));
}

// x smoothed by a Gaussian of `sigma` values (a copy when sigma is 0), normalised over the part
// of the kernel inside the signal, so the ends are not damped.
std::vector<double> smoothed(std::span<const double> x, double sigma) {
  const std::size_t k = x.size();
  if (!(sigma > 0.0)) return {x.begin(), x.end()};
  const auto radius = static_cast<std::size_t>(std::ceil(3.0 * sigma));
  std::vector<double> kernel(2 * radius + 1);
  for (std::size_t i = 0; i < kernel.size(); ++i) {
    const double u = (static_cast<double>(i) - static_cast<double>(radius)) / sigma;
    kernel[i] = std::exp(-0.5 * u * u);
  }
  std::vector<double> y(k, 0.0);
  for (std::size_t t = 0; t < k; ++t) {
    double sum = 0.0;
    double weight = 0.0;
    const std::size_t from = t >= radius ? t - radius : 0;
    const std::size_t to = std::min(k - 1, t + radius);
    for (std::size_t u = from; u <= to; ++u) {
      const double w = kernel[u + radius - t];
      sum += w * x[u];
      weight += w;
    }
    y[t] = sum / weight;
  }
  return y;
}

// D − mean(D), smoothed by a Gaussian of `sigma` onset values (none when sigma is 0).
std::vector<double> centred_smoothed(std::span<const float> d, double sigma) {
  double mean = 0.0;
  for (float v : d) mean += static_cast<double>(v);
  mean /= static_cast<double>(d.size());
  std::vector<double> x(d.size());
  for (std::size_t t = 0; t < d.size(); ++t) x[t] = static_cast<double>(d[t]) - mean;
  return smoothed(std::span<const double>(x), sigma);
}

// Biased autocorrelation a(L) = Σ_t x(t) x(t + L) / K for lags first … last (a[L]; the others
// are 0). The biased estimator gently prefers the shorter of two equally strong periods.
// Σ_t a[t] b[t] in eight interleaved single-precision partial sums: a form the compiler
// vectorises (the strict order of a plain double loop forbids it). Relative error ~1e-6.
double dot(const float* a, const float* b, std::size_t n) {
  float part[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::size_t t = 0;
  for (; t + 8 <= n; t += 8) {
    for (std::size_t k = 0; k < 8; ++k) part[k] += a[t + k] * b[t + k];
  }
  double sum = 0.0;
  for (; t < n; ++t) sum += static_cast<double>(a[t]) * b[t];
  for (float p : part) sum += static_cast<double>(p);
  return sum;
}

// Biased autocorrelation a(L) = Σ_t x(t) x(t + L) / K for lags first … last (a[L]; the others
// are 0). The biased estimator gently prefers the shorter of two equally strong periods.
// Direct sums: for the lags a tempo needs (a few hundred) they cost less than an FFT's plan.
std::vector<double> autocorrelation(std::span<const double> x, std::size_t first,
                                    std::size_t last) {
  const std::size_t k = x.size();
  std::vector<double> a(last + 1, 0.0);
  if (k == 0) return a;
  const std::vector<float> xf(x.begin(), x.end());
  for (std::size_t lag = first; lag <= last && lag < k; ++lag) {
    a[lag] = dot(xf.data(), xf.data() + lag, k - lag) / static_cast<double>(k);
  }
  return a;
}

struct PulseTrain {
  double period = 0.0;        // onset values
  double phase = 0.0;         // onset values, any real (taken modulo the period)
  double correlation = -1.0;  // pulse_correlation() at (period, phase)
};

// Step 2: the pulse train best correlated with D, periods in [lo, hi] around `period`.
// Phases are parametrised by a pulse near the middle of the signal, so that changing the period
// moves the pulses at the two ends and not the ones in the middle.
PulseTrain refine_period_phase(std::span<const float> d, double period, double lo, double hi) {
  const double k = static_cast<double>(d.size());
  const double middle = (k - 1.0) / 2.0;
  const double reach = std::max(period - lo, hi - period);
  double step = kCoarseDriftHops * period / k;  // drift over the signal: (k / period) · step
  auto half = static_cast<std::size_t>(reach / step);
  if (2 * half + 1 > kMaxCoarsePeriods) {
    half = (kMaxCoarsePeriods - 1) / 2;
    step = reach / static_cast<double>(half);
  }
  PulseTrain best;
  const auto consider = [&](double p, double centre) {
    if (p < lo || p > hi) return;
    const double c = pulse_correlation(d, p, centre);
    if (c > best.correlation) best = {p, centre, c};
  };
  const auto h = static_cast<std::ptrdiff_t>(half);
  for (std::ptrdiff_t j = -h; j <= h; ++j) {
    const double p = period + static_cast<double>(j) * step;
    for (double offset = 0.0; offset < p; offset += 1.0) consider(p, middle + offset);
  }
  const PulseTrain coarse = best;
  for (int a = -kFineSteps; a <= kFineSteps; ++a) {
    const double p = coarse.period + step * a / kFineSteps;
    for (int b = -kFineSteps; b <= kFineSteps; ++b) {
      consider(p, coarse.phase + static_cast<double>(b) / kFineSteps);
    }
  }
  best.phase -= std::floor(best.phase / best.period) * best.period;  // into [0, period)
  return best;
}

// Confidence: 1 − (mean over phases, one hop apart, of the pulse-train correlation at the chosen
// period) / (the chosen correlation). A train that hits every onset of a clean click track
// scores near 1; one that does no better at its best phase than on average (noise, a steady
// tone) scores near 0.
double confidence_of(std::span<const float> d, const PulseTrain& best) {
  if (!(best.correlation > 0.0)) return 0.0;
  double sum = 0.0;
  std::size_t phases = 0;
  for (double phase = 0.0; phase < best.period; phase += 1.0) {
    sum += pulse_correlation(d, best.period, phase);
    ++phases;
  }
  const double mean = sum / static_cast<double>(phases);
  return std::clamp(1.0 - mean / best.correlation, 0.0, 1.0);
}

struct PeriodPeak {
  double period = 0.0;  // onset values
  double value = 0.0;   // comb score at the peak (prior applied)
  bool found = false;   // a local maximum inside the range (else the range's strongest lag)
  double grid_start = 0.0;     // lag of scores[0]
  std::vector<double> scores;  // comb score (prior applied) on the lag grid; −∞ outside the range
};

// The highest comb score on the grid within ×/÷ (1 + tolerance) of `lag`.
double score_near(const PeriodPeak& peak, double lag, double tolerance) {
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < peak.scores.size(); ++k) {
    const double l = peak.grid_start + static_cast<double>(k) * kLagGridStep;
    if (l >= lag / (1.0 + tolerance) && l <= lag * (1.0 + tolerance)) best = std::max(best, peak.scores[k]);
  }
  return best;
}

// The strongest peak of the metrical comb s(L) = Σ_{m=1..kCombMultiples} a(mL) over the lags of
// [lag_min, lag_max], optionally weighted by a log-Gaussian tempo prior centred at
// `prior_centre` (onset values; 0 = none) with `prior_octaves` standard deviation. The comb is
// evaluated on a grid of kLagGridStep onset values, a(·) interpolated linearly: at whole lags
// only, a period between two lags would be read ever further off its multiples (4L is up to
// 2 values from 4τ). Each local maximum is refined by the parabola through it and its grid
// neighbours; peaks are compared by the parabola's vertex.
PeriodPeak strongest_period(std::span<const float> d, double lag_min, double lag_max,
                            double prior_centre, double prior_octaves) {
  const double grid_start = std::max(1.0, std::floor(lag_min) - 1.0);
  const double grid_end = std::ceil(lag_max) + 1.0;
  const auto top = static_cast<std::size_t>(std::ceil(grid_end * kCombMultiples)) + 1;
  const std::vector<double> x = centred_smoothed(d, kAutocorrelationSmoothingValues);
  const auto first_whole = static_cast<std::size_t>(grid_start);
  const std::vector<double> a = autocorrelation(x, first_whole, top);
  const auto at = [&](double lag) {
    const auto i = static_cast<std::size_t>(lag);
    const double frac = lag - static_cast<double>(i);
    return i + 1 < a.size() ? a[i] + frac * (a[i + 1] - a[i]) : 0.0;
  };
  const auto points = static_cast<std::size_t>((grid_end - grid_start) / kLagGridStep) + 1;
  PeriodPeak peak;
  peak.grid_start = grid_start;
  peak.scores.assign(points, 0.0);
  std::vector<double>& sc = peak.scores;
  for (std::size_t k = 0; k < points; ++k) {
    const double lag = grid_start + static_cast<double>(k) * kLagGridStep;
    for (std::size_t m = 1; m <= kCombMultiples; ++m) sc[k] += at(lag * static_cast<double>(m));
    if (prior_centre > 0.0) {
      const double octaves = std::log2(lag / prior_centre) / prior_octaves;
      sc[k] *= std::exp(-0.5 * octaves * octaves);
    }
  }
  const auto lag_of = [&](std::size_t k) { return grid_start + static_cast<double>(k) * kLagGridStep; };
  peak.period = 0.5 * (lag_min + lag_max);
  peak.value = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 1; k + 1 < points; ++k) {
    if (lag_of(k) < lag_min || lag_of(k) > lag_max) continue;
    if (!(sc[k] > sc[k - 1] && sc[k] >= sc[k + 1])) continue;
    const double curvature = sc[k - 1] - 2.0 * sc[k] + sc[k + 1];
    const double offset =
        curvature < 0.0 ? std::clamp(0.5 * (sc[k - 1] - sc[k + 1]) / curvature, -0.5, 0.5) : 0.0;
    const double vertex = sc[k] - 0.25 * (sc[k - 1] - sc[k + 1]) * offset;
    if (!peak.found || vertex > peak.value) {
      peak.found = true;
      peak.value = vertex;
      peak.period = std::clamp(lag_of(k) + offset * kLagGridStep, lag_min, lag_max);
    }
  }
  if (!peak.found) {
    for (std::size_t k = 0; k < points; ++k) {
      if (lag_of(k) < lag_min || lag_of(k) > lag_max) continue;
      if (sc[k] > peak.value) {
        peak.value = sc[k];
        peak.period = lag_of(k);
      }
    }
  }
  for (std::size_t k = 0; k < points; ++k) {
    if (lag_of(k) < lag_min || lag_of(k) > lag_max) sc[k] = -std::numeric_limits<double>::infinity();
  }
  return peak;
}

// The model's phase at the first frame is free, so a path may start inside a beat period and
// leave out a first onset (and likewise a last one): where a whole period before the first beat
// (after the last) the activation peaks at least half as high as the median beat, that beat is
// added, and so on outwards.
void extend_to_the_edges(std::span<const float> activation, detail::HmmBeats& beats) {
  if (beats.frames.size() < 2) return;
  std::vector<float> at_beats;
  for (std::size_t f : beats.frames) at_beats.push_back(activation[f]);
  std::nth_element(at_beats.begin(), at_beats.begin() + static_cast<std::ptrdiff_t>(at_beats.size() / 2),
                   at_beats.end());
  const float needed = 0.5f * at_beats[at_beats.size() / 2];
  if (!(needed > 0.0f)) return;
  const auto peak_near = [&](double centre, std::size_t reach, std::size_t& where) {
    if (centre < 0.0 || centre >= static_cast<double>(activation.size())) return false;
    const auto c = static_cast<std::size_t>(std::lround(centre));
    const std::size_t lo = c > reach ? c - reach : 0;
    const std::size_t hi = std::min(activation.size() - 1, c + reach);
    where = lo;
    for (std::size_t f = lo; f <= hi; ++f) {
      if (activation[f] > activation[where]) where = f;
    }
    return activation[where] >= needed;
  };
  for (;;) {
    const std::size_t period = beats.periods.front();
    const std::size_t reach = std::max<std::size_t>(1, period / 16);
    std::size_t where = 0;
    const double centre = static_cast<double>(beats.frames.front()) - static_cast<double>(period);
    if (!peak_near(centre, reach, where) || where >= beats.frames.front()) break;
    beats.frames.insert(beats.frames.begin(), where);
    beats.periods.insert(beats.periods.begin(), period);
  }
  for (;;) {
    const std::size_t period = beats.periods.back();
    const std::size_t reach = std::max<std::size_t>(1, period / 16);
    std::size_t where = 0;
    const double centre = static_cast<double>(beats.frames.back() + period);
    if (!peak_near(centre, reach, where) || where <= beats.frames.back()) break;
    beats.frames.push_back(where);
    beats.periods.push_back(period);
  }
}

// Dynamic mode, after step 1: an HMM over beat period × position (hmm_internal.hpp), with
// periods within ×/÷ kDriftFactor of step 1's period (the tempo may drift that far; metrical
// level changes are left out, the prior has chosen the level). The activation is D scaled by
// its kActivationQuantile quantile, clipped to [0, 1] and scaled by kActivationCeiling.
void track_dynamic(std::span<const float> d, double period, double lag_min, double lag_max,
                   BeatResult& result) {
  // The activation: D scaled by its kActivationQuantile quantile, clipped to 1 and scaled by
  // the ceiling.
  std::vector<float> sorted(d.begin(), d.end());
  const auto q = static_cast<std::size_t>(kActivationQuantile * static_cast<double>(sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(q), sorted.end());
  const float scale = sorted[q] > 0.0f ? sorted[q] : *std::max_element(d.begin(), d.end());
  std::vector<float> activation(d.size());
  for (std::size_t t = 0; t < d.size(); ++t) {
    activation[t] = kActivationCeiling * std::min(1.0f, d[t] / scale);
  }

  // Local tempo: the comb's peak in overlapping windows, with a narrow prior at the global
  // period (same metrical level). The HMM's period range covers every local period, ×/÷ the
  // drift factor: a song that changes tempo is followed, a steady one keeps a narrow range.
  double low = period, high = period;
  const auto window = static_cast<std::size_t>(kLocalWindowS * result.onset_rate_hz);
  const auto step = static_cast<std::size_t>(kLocalStepS * result.onset_rate_hz);
  if (d.size() > window + step) {
    std::vector<double> local;
    for (std::size_t start = 0; start + window <= d.size(); start += step) {
      const PeriodPeak p = strongest_period(d.subspan(start, window), std::max(lag_min, period / 2.0),
                                            std::min(lag_max, period * 2.0), period, kLocalPriorOctaves);
      if (p.found && p.value > 0.0) local.push_back(p.period);
    }
    if (!local.empty()) {
      std::sort(local.begin(), local.end());
      low = std::min(low, local[local.size() / 10]);
      high = std::max(high, local[local.size() - 1 - local.size() / 10]);
    }
  }
  detail::HmmOptions hmm;
  hmm.min_period = static_cast<std::size_t>(
      std::max(std::ceil(lag_min), std::floor(low / kDriftFactor)));
  hmm.max_period = static_cast<std::size_t>(
      std::min(std::floor(lag_max), std::ceil(high * kDriftFactor)));
  hmm.min_period = std::max<std::size_t>(hmm.min_period, 2);
  hmm.max_period = std::max(hmm.max_period, hmm.min_period);
  detail::HmmBeats beats = detail::decode_beats(activation, hmm);
  extend_to_the_edges(activation, beats);

  const double rate = result.onset_rate_hz;
  // Beats before the first and after the last onset of substance (a silent intro or outro,
  // where the model only counts on) are dropped; beats inside the music are all kept, rests
  // included.
  std::size_t first = 0, last = beats.frames.size();
  while (first < last && activation[beats.frames[first]] < kMinEdgeActivation) ++first;
  while (last > first && activation[beats.frames[last - 1]] < kMinEdgeActivation) --last;
  std::vector<std::size_t> kept;
  for (std::size_t i = first; i < last; ++i) {
    // Sub-hop position: the vertex of the parabola through D around the beat's peak.
    const std::size_t f = beats.frames[i];
    double shift = 0.0;
    if (f > 0 && f + 1 < d.size()) {
      const double l = d[f - 1], c = d[f], r = d[f + 1];
      const double curvature = l - 2.0 * c + r;
      if (c >= l && c >= r && curvature < 0.0) shift = std::clamp(0.5 * (l - r) / curvature, -0.5, 0.5);
    }
    const double t = result.onset_start_s + (static_cast<double>(f) + shift) / rate;
    if (t < 0.0 || t > result.duration_s) continue;
    result.beats_s.push_back(t);
    kept.push_back(f);
  }
  // The local tempo at each beat, from the beat times (centred difference; one-sided at the
  // ends): the model's period state may wander within the slack of the beat region.
  const std::size_t n = result.beats_s.size();
  for (std::size_t i = 0; i < n && n >= 2; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == n ? n - 1 : i + 1;
    const double span = (result.beats_s[b] - result.beats_s[a]) / static_cast<double>(b - a);
    result.tempo_curve.push_back({result.beats_s[i], 60.0 / span});
  }
  // Confidence: how much stronger D is on the beats than half-way between them,
  // 1 − mean(off-beat) / mean(on-beat), each the largest D within a hop of the position.
  const auto around = [&](std::size_t f) {
    float m = d[f];
    if (f > 0) m = std::max(m, d[f - 1]);
    if (f + 1 < d.size()) m = std::max(m, d[f + 1]);
    return static_cast<double>(m);
  };
  double on = 0.0, off = 0.0;
  for (std::size_t i = 0; i + 1 < kept.size(); ++i) {
    on += around(kept[i]);
    off += around((kept[i] + kept[i + 1]) / 2);
  }
  const double contrast = on > 0.0 ? std::clamp(1.0 - off / on, 0.0, 1.0) : 0.0;
  // … times how periodic D is at the tracked period: the autocorrelation of D − mean at the
  // median period and its multiples, relative to its value at lag 0 (≈ 0 for noise, ≈ 1 for a
  // metronome). Contrast alone is biased upwards on noise: the path picks the noise's peaks.
  double periodicity = 0.0;
  if (kept.size() >= 2) {
    std::vector<double> intervals;
    for (std::size_t i = 1; i < kept.size(); ++i) intervals.push_back(static_cast<double>(kept[i] - kept[i - 1]));
    std::nth_element(intervals.begin(), intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2),
                     intervals.end());
    const double tau = intervals[intervals.size() / 2];
    const std::vector<double> x = centred_smoothed(d, kAutocorrelationSmoothingValues);
    const auto lag_product = [&](std::size_t lag) {
      double sum = 0.0;
      for (std::size_t t = 0; t + lag < x.size(); ++t) sum += x[t] * x[t + lag];
      return sum;
    };
    const double zero = lag_product(0);
    double comb = 0.0;
    for (std::size_t m = 1; m <= kCombMultiples; ++m) {
      const double lag = tau * static_cast<double>(m);
      const auto lo = static_cast<std::size_t>(lag);
      const double frac = lag - static_cast<double>(lo);
      comb += (1.0 - frac) * lag_product(lo) + frac * lag_product(lo + 1);
    }
    periodicity = zero > 0.0 ? std::clamp(comb / (static_cast<double>(kCombMultiples) * zero), 0.0, 1.0) : 0.0;
  }
  result.confidence = contrast * periodicity;

  // The overall tempo: the median inter-beat interval.
  if (result.beats_s.size() >= 2) {
    std::vector<double> intervals;
    for (std::size_t i = 1; i < result.beats_s.size(); ++i) {
      intervals.push_back(result.beats_s[i] - result.beats_s[i - 1]);
    }
    std::nth_element(intervals.begin(), intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2),
                     intervals.end());
    result.period_s = intervals[intervals.size() / 2];
  } else {
    result.period_s = period / rate;
  }
  result.tempo_bpm = 60.0 / result.period_s;
  result.phase_s = result.beats_s.empty() ? 0.0 : result.beats_s.front();
}

BeatResult track(std::vector<float> onset, double onset_rate_hz, double onset_start_s,
                 double duration_s, const TrackOptions& options) {
  options.validate();
  if (!(onset_rate_hz > 0.0) || !std::isfinite(onset_rate_hz)) {
    throw InputError("onset function: rate must be a positive number, got " +
                     keypose::detail::to_text(onset_rate_hz) + " Hz");
  }
  for (std::size_t i = 0; i < onset.size(); ++i) {
    if (!std::isfinite(onset[i])) {
      throw InputError("onset function: value " + std::to_string(i) + " is not finite");
    }
  }
  const double lag_min = onset_rate_hz * 60.0 / options.max_bpm;  // onset values per beat
  const double lag_max = onset_rate_hz * 60.0 / options.min_bpm;
  if (lag_min < kMinPeriodValues) {
    throw OptionError(
        "max_bpm: the shortest period, 60 / max_bpm = " + keypose::detail::to_text(60.0 / options.max_bpm) +
        " s, must span at least " + keypose::detail::to_text(kMinPeriodValues) + " onset values (" +
        keypose::detail::to_text(kMinPeriodValues / onset_rate_hz) + " s at " + keypose::detail::to_text(onset_rate_hz) +
        " values/s), got max_bpm = " + keypose::detail::to_text(options.max_bpm));
  }

  BeatResult result;
  result.onset_rate_hz = onset_rate_hz;
  result.onset_start_s = onset_start_s;
  result.duration_s = duration_s;
  const auto give_up = [&](std::string warning) {
    result.warnings.push_back(std::move(warning));
    result.onset = std::move(onset);
    return std::move(result);
  };
  // Values below kNegligibleOnset of the largest are rounding noise (a DC offset or a steady
  // tone leaves ~1e-6 after its start); tracking them would find beats in nothing. The raw D
  // is still returned.
  // The first and last kEdgeValues values see the file's edges: a song cut mid-music (or a DC
  // offset) starts and stops with a broadband step that is no onset of the music.
  std::vector<float> cleaned(onset);
  const std::size_t edge = std::min(cleaned.size(), kEdgeValues);
  std::fill(cleaned.begin(), cleaned.begin() + static_cast<std::ptrdiff_t>(edge), 0.0f);
  std::fill(cleaned.end() - static_cast<std::ptrdiff_t>(edge), cleaned.end(), 0.0f);
  const float largest = cleaned.empty() ? 0.0f : *std::max_element(cleaned.begin(), cleaned.end());
  for (float& v : cleaned) {
    if (v < kNegligibleOnset * largest) v = 0.0f;
  }
  const std::span<const float> d = cleaned;
  const double k = static_cast<double>(d.size());
  if (k < kMinPeriodsInSignal * lag_max) {
    return give_up("too short for beat tracking: " + keypose::detail::to_text(k / onset_rate_hz) +
                   " s of onsets, at least " +
                   keypose::detail::to_text(kMinPeriodsInSignal * lag_max / onset_rate_hz) + " s needed (" +
                   keypose::detail::to_text(kMinPeriodsInSignal) +
                   " periods at min_bpm = " + keypose::detail::to_text(options.min_bpm) + "); no beats");
  }
  if (std::all_of(d.begin(), d.end(), [](float v) { return v == 0.0f; })) {
    return give_up("silent (or a steady signal: DC, a held tone): the onset function is zero everywhere; no beats");
  }

  // Step 1: the period of the strongest metrical comb (with the tempo prior in dynamic mode).
  const double prior_centre_bpm = options.tempo_hint_bpm > 0.0 ? options.tempo_hint_bpm
                                  : options.mode == TempoMode::dynamic ? kPriorCentreBpm
                                                                       : 0.0;
  const double prior_octaves = options.tempo_hint_bpm > 0.0 ? kHintPriorOctaves : kPriorOctaves;
  const PeriodPeak peak = strongest_period(
      d, lag_min, lag_max,
      prior_centre_bpm > 0.0 ? onset_rate_hz * 60.0 / prior_centre_bpm : 0.0, prior_octaves);
  const double period = peak.period;
  const double peak_value = peak.value;
  const bool found = peak.found;
  if (!(peak_value > 0.0)) {
    return give_up(
        "no periodicity: the autocorrelation of the onset function is not positive at any "
        "period of the tempo range; no beats");
  }
  if (!found) {
    result.warnings.push_back("the autocorrelation of the onset function has no peak within [" +
                              keypose::detail::to_text(options.min_bpm) + ", " + keypose::detail::to_text(options.max_bpm) +
                              "] BPM; the strongest lag, at the edge of the range, was used");
  }
  if (options.mode == TempoMode::dynamic) {
    // Octave check, only where the prior has not decided: when the comb score of half or twice
    // the period comes within kTieRatio of the best, the level among the tied ones whose pulse
    // train (step 2's correlation), weighted by the prior, explains D best.
    std::vector<double> tied;
    for (const double factor : {0.5, 2.0}) {
      const double p = period * factor;
      if (p >= lag_min && p <= lag_max && score_near(peak, p, kLevelTolerance) >= kTieRatio * peak_value) {
        tied.push_back(p);
      }
    }
    double level = period;
    if (!tied.empty()) {
      tied.push_back(period);
      double level_score = -1.0;
      for (const double p : tied) {
        const double lo = std::max(lag_min, p * (1.0 - kPeriodSearchFraction));
        const double hi = std::min(lag_max, p * (1.0 + kPeriodSearchFraction));
        const PulseTrain train = refine_period_phase(d, p, lo, hi);
        const double octaves =
            std::log2(train.period / (onset_rate_hz * 60.0 / prior_centre_bpm)) / prior_octaves;
        const double score = train.correlation * std::exp(-0.5 * octaves * octaves);
        if (score > level_score) {
          level_score = score;
          level = train.period;
        }
      }
    }
    track_dynamic(d, level, lag_min, lag_max, result);
    result.onset = std::move(onset);
    return result;
  }

  // Step 2: period and phase together, within ±2 % of step 1's period and of its double and
  // half (the autocorrelation of a periodic signal is as high at twice its period: the octave
  // is decided by the pulse train that correlates best with D).
  PulseTrain best;
  for (const double factor : {1.0, 0.5, 2.0}) {
    const double p = period * factor;
    if (p < lag_min || p > lag_max) continue;
    const double lo = std::max(lag_min, p * (1.0 - kPeriodSearchFraction));
    const double hi = std::min(lag_max, p * (1.0 + kPeriodSearchFraction));
    const PulseTrain candidate = refine_period_phase(d, p, lo, hi);
    if (candidate.correlation > best.correlation) best = candidate;
  }

  // Step 3: beats over the whole signal.
  result.period_s = best.period / onset_rate_hz;
  result.tempo_bpm = 60.0 / result.period_s;
  result.phase_s = onset_start_s + best.phase / onset_rate_hz;
  if (result.phase_s >= result.period_s) result.phase_s -= result.period_s;
  result.confidence = confidence_of(d, best);
  for (std::size_t i = 0;; ++i) {
    const double t = result.phase_s + static_cast<double>(i) * result.period_s;
    if (t > duration_s) break;
    result.beats_s.push_back(t);
    result.tempo_curve.push_back({t, result.tempo_bpm});
  }
  result.onset = std::move(onset);
  return result;
}

// Decoding (and resampling) on a thread of its own, the onset function on this one: the two
// costs overlap instead of adding up. A small ring of blocks bounds the memory.
void decode_on_thread(audio::Decoder& decoder, detail::OnsetStream& stream) {
  detail::BlockPipe pipe(kPipeBlocks, kReadBlockFrames);
  std::thread producer([&decoder, &pipe] {
    try {
      for (;;) {
        std::span<float> block = pipe.begin_write();
        if (block.empty()) return;  // the consumer stopped
        const std::size_t got = decoder.read(block);
        pipe.end_write(got);
        if (got == 0) return;
      }
    } catch (...) {
      pipe.fail(std::current_exception());
    }
  });
  try {
    for (;;) {
      const std::span<const float> block = pipe.begin_read();
      if (block.empty()) break;
      stream.write(block);
      pipe.end_read();
    }
  } catch (...) {
    pipe.close();
    producer.join();
    throw;
  }
  producer.join();
  pipe.rethrow();
}

}  // namespace

namespace detail {

std::vector<double> comb_scores(std::span<const float> d, std::span<const double> lags) {
  std::vector<double> out(lags.size(), 0.0);
  if (d.empty() || lags.empty()) return out;
  double longest = 0.0;
  for (double l : lags) longest = std::max(longest, l);
  const auto top = static_cast<std::size_t>(std::ceil(longest * kCombMultiples)) + 1;
  const std::vector<double> x = centred_smoothed(d, kAutocorrelationSmoothingValues);
  const std::vector<double> a = autocorrelation(x, 1, top);
  const auto at = [&](double lag) {
    const auto i = static_cast<std::size_t>(lag);
    const double frac = lag - static_cast<double>(i);
    return i + 1 < a.size() ? a[i] + frac * (a[i + 1] - a[i]) : 0.0;
  };
  for (std::size_t k = 0; k < lags.size(); ++k) {
    if (!(lags[k] >= 1.0)) continue;
    for (std::size_t m = 1; m <= kCombMultiples; ++m) out[k] += at(lags[k] * static_cast<double>(m));
  }
  return out;
}

}  // namespace detail

const char* to_string(TempoMode mode) noexcept {
  return mode == TempoMode::dynamic ? "dynamic" : "constant";
}

void TrackOptions::validate() const {
  onset.validate();
  if (!(min_bpm > 0.0 && min_bpm < max_bpm) || !std::isfinite(min_bpm)) {
    throw OptionError("min_bpm: must be in (0, max_bpm) = (0, " + keypose::detail::to_text(max_bpm) +
                      ") beat/min, got " + keypose::detail::to_text(min_bpm));
  }
  if (!(max_bpm > min_bpm && max_bpm <= kMaxBpmLimit)) {
    throw OptionError("max_bpm: must be in (min_bpm, " + keypose::detail::to_text(kMaxBpmLimit) + "] = (" +
                      keypose::detail::to_text(min_bpm) + ", " + keypose::detail::to_text(kMaxBpmLimit) + "] beat/min, got " +
                      keypose::detail::to_text(max_bpm));
  }
  if (tempo_hint_bpm != 0.0 && !(tempo_hint_bpm >= min_bpm && tempo_hint_bpm <= max_bpm)) {
    throw OptionError("tempo_hint_bpm: must be 0 (none) or in [min_bpm, max_bpm] = [" +
                      keypose::detail::to_text(min_bpm) + ", " + keypose::detail::to_text(max_bpm) + "] beat/min, got " +
                      keypose::detail::to_text(tempo_hint_bpm));
  }
}

BeatResult track_onsets(std::vector<float> onset, double onset_rate_hz,
                        const TrackOptions& options, double onset_start_s) {
  const double duration_s =
      onset_rate_hz > 0.0 ? static_cast<double>(onset.size()) / onset_rate_hz : 0.0;
  return track(std::move(onset), onset_rate_hz, onset_start_s, duration_s, options);
}

BeatResult track_signal(std::span<const float> mono, double rate_hz, const TrackOptions& options) {
  options.validate();
  // A NaN or an infinity would spread through every spectrum after it (an all-NaN signal came out
  // as "silent"): refused, naming the first.
  for (std::size_t i = 0; i < mono.size(); ++i) {
    if (!std::isfinite(mono[i])) {
      throw InputError("signal: sample " + std::to_string(i) + " of " + std::to_string(mono.size()) + " is " +
                       (std::isnan(mono[i]) ? "NaN" : "infinite") + "; samples must be finite");
    }
  }
  std::vector<float> onset = onset_function(mono, rate_hz, options.onset);
  const double duration_s = static_cast<double>(mono.size()) / rate_hz;
  const detail::OnsetTiming timing = detail::onset_timing(
      options.onset, options.onset.analysis_rate_hz > 0.0 ? options.onset.analysis_rate_hz : rate_hz);
  return track(std::move(onset), timing.value_rate_hz, timing.start_s, duration_s, options);
}

BeatResult track_file(const std::string& path, const TrackOptions& options) {
  options.validate();
  // A song recorded below the lowest analysis rate (4 kHz) is analysed resampled to 8 kHz, as
  // if analysis_rate_hz had been set; the song itself is untouched (found by fuzzing: the
  // onset function refused the file's own rate with an error about an option).
  std::string low_rate_warning;
  audio::Decoder decoder(path, options.onset.analysis_rate_hz);
  if (options.onset.analysis_rate_hz == 0.0 && decoder.info().rate_hz < kLowestNativeRateHz) {
    low_rate_warning = path + ": sample rate " + keypose::detail::to_text(decoder.info().rate_hz) +
                       " Hz is below the 4000 Hz the beat tracker analyses; analysed resampled to 8000 Hz";
    decoder = audio::Decoder(path, kLowRateAnalysisHz);
  }
  const double analysis_rate_hz = decoder.rate_hz();
  detail::OnsetStream stream(options.onset, analysis_rate_hz);
  if (options.decode_thread) {
    decode_on_thread(decoder, stream);
  } else {
    std::vector<float> block(kReadBlockFrames);
    for (std::size_t got = decoder.read(block); got > 0; got = decoder.read(block)) {
      stream.write(std::span<const float>(block.data(), got));
    }
  }
  const double duration_s = static_cast<double>(stream.samples_written()) / analysis_rate_hz;
  const double value_rate_hz = stream.value_rate_hz();
  const double start_s = stream.time_offset_s();
  std::vector<float> onset = stream.finish();
  BeatResult r = track(std::move(onset), value_rate_hz, start_s, duration_s, options);
  if (!low_rate_warning.empty()) r.warnings.insert(r.warnings.begin(), low_rate_warning);
  return r;
}

}  // namespace keypose::beat
