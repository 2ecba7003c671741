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
#include "keypose/beat/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>

#include "beat/onset_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"

namespace keypose::beat {

namespace {

constexpr double kMaxBpmLimit = 400.0;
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
/// made of accents that straddle beats (the 3+3+2 of Latin rhythms) does not. Measured on the
/// shared beat set: mean F 0.681 with the autocorrelation alone, 0.718 with the comb.
constexpr std::size_t kCombMultiples = 4;
/// Step 2 searches periods within this fraction of the autocorrelation's period.
constexpr double kPeriodSearchFraction = 0.02;
/// Neighbouring periods of the coarse grid drift apart by at most this many hops over the whole
/// signal, less than the width of an onset peak of D (2–3 hops), so the best one is not missed.
constexpr double kCoarseDriftHops = 1.0;
/// Cap of the coarse period grid (reached only beyond ~20 minutes of audio at the defaults).
constexpr std::size_t kMaxCoarsePeriods = 4001;
/// The fine grid splits a coarse period step, and a hop of phase, into this many steps.
constexpr int kFineSteps = 16;
/// Block of samples read from the decoder by track_file.
constexpr std::size_t kReadBlockFrames = 4096;

std::string number(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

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

// D − mean(D), smoothed by a Gaussian of `sigma` onset values (none when sigma is 0).
std::vector<double> centred_smoothed(std::span<const float> d, double sigma) {
  const std::size_t k = d.size();
  double mean = 0.0;
  for (float v : d) mean += static_cast<double>(v);
  mean /= static_cast<double>(k);
  std::vector<double> x(k);
  for (std::size_t t = 0; t < k; ++t) x[t] = static_cast<double>(d[t]) - mean;
  if (!(sigma > 0.0)) return x;
  const auto radius = static_cast<std::size_t>(std::ceil(3.0 * sigma));
  std::vector<double> kernel(2 * radius + 1);
  for (std::size_t i = 0; i < kernel.size(); ++i) {
    const double u = (static_cast<double>(i) - static_cast<double>(radius)) / sigma;
    kernel[i] = std::exp(-0.5 * u * u);
  }
  std::vector<double> y(k, 0.0);
  for (std::size_t t = 0; t < k; ++t) {
    // Normalised over the part of the kernel inside the signal, so the ends are not damped.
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

// Biased autocorrelation a(L) = Σ_t x(t) x(t + L) / K for lags first … last (a[L]; the others
// are 0). The biased estimator gently prefers the shorter of two equally strong periods.
std::vector<double> autocorrelation(std::span<const double> x, std::size_t first,
                                    std::size_t last) {
  const std::size_t k = x.size();
  std::vector<double> a(last + 1, 0.0);
  for (std::size_t lag = first; lag <= last && lag < k; ++lag) {
    double sum = 0.0;
    for (std::size_t t = 0; t + lag < k; ++t) sum += x[t] * x[t + lag];
    a[lag] = sum / static_cast<double>(k);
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

BeatResult track(std::vector<float> onset, double onset_rate_hz, double duration_s,
                 const TrackOptions& options) {
  options.validate();
  if (!(onset_rate_hz > 0.0) || !std::isfinite(onset_rate_hz)) {
    throw InputError("onset function: rate must be a positive number, got " +
                     number(onset_rate_hz) + " Hz");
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
        "max_bpm: the shortest period, 60 / max_bpm = " + number(60.0 / options.max_bpm) +
        " s, must span at least " + number(kMinPeriodValues) + " onset values (" +
        number(kMinPeriodValues / onset_rate_hz) + " s at " + number(onset_rate_hz) +
        " values/s), got max_bpm = " + number(options.max_bpm));
  }

  BeatResult result;
  result.onset_rate_hz = onset_rate_hz;
  result.duration_s = duration_s;
  const auto give_up = [&](std::string warning) {
    result.warnings.push_back(std::move(warning));
    result.onset = std::move(onset);
    return std::move(result);
  };
  const std::span<const float> d = onset;
  const double k = static_cast<double>(d.size());
  if (k < kMinPeriodsInSignal * lag_max) {
    return give_up("too short for beat tracking: " + number(k / onset_rate_hz) +
                   " s of onsets, at least " +
                   number(kMinPeriodsInSignal * lag_max / onset_rate_hz) + " s needed (" +
                   number(kMinPeriodsInSignal) +
                   " periods at min_bpm = " + number(options.min_bpm) + "); no beats");
  }
  if (std::all_of(d.begin(), d.end(), [](float v) { return v == 0.0f; })) {
    return give_up("silent: the onset function is zero everywhere; no beats");
  }

  // Step 1: the highest peak of the metrical comb over the autocorrelation (kCombMultiples)
  // among the lags of the tempo range. Each local maximum is refined by the parabola through it and its neighbours, and the peaks are
  // compared by the parabola's vertex, not by their value at a whole lag.
  const auto first_lag = static_cast<std::size_t>(std::ceil(lag_min));
  const auto last_lag = static_cast<std::size_t>(std::floor(lag_max));
  const std::vector<double> x = centred_smoothed(d, kAutocorrelationSmoothingValues);
  const std::size_t top_lag = std::max(first_lag, last_lag + 1);
  const std::vector<double> a = autocorrelation(x, first_lag - 1, top_lag * kCombMultiples);
  // The metrical comb: the autocorrelation at a lag and at its first multiples.
  std::vector<double> sc(top_lag + 1, 0.0);
  for (std::size_t lag = first_lag - 1; lag <= top_lag; ++lag) {
    for (std::size_t m = 1; m <= kCombMultiples; ++m) sc[lag] += a[lag * m];
  }
  double period = 0.5 * (lag_min + lag_max);
  double peak_value = std::max(sc[first_lag - 1], sc[first_lag]);
  bool found = false;
  for (std::size_t lag = first_lag; lag <= last_lag; ++lag) {
    if (!(sc[lag] > sc[lag - 1] && sc[lag] >= sc[lag + 1])) continue;
    const double curvature = sc[lag - 1] - 2.0 * sc[lag] + sc[lag + 1];
    const double offset =
        curvature < 0.0 ? std::clamp(0.5 * (sc[lag - 1] - sc[lag + 1]) / curvature, -0.5, 0.5) : 0.0;
    const double vertex = sc[lag] - 0.25 * (sc[lag - 1] - sc[lag + 1]) * offset;
    if (!found || vertex > peak_value) {
      found = true;
      peak_value = vertex;
      period = std::clamp(static_cast<double>(lag) + offset, lag_min, lag_max);
    }
  }
  if (!found && first_lag <= last_lag) {
    std::size_t peak = first_lag;
    for (std::size_t lag = first_lag; lag <= last_lag; ++lag) {
      if (sc[lag] > sc[peak]) peak = lag;
    }
    peak_value = sc[peak];
    period = static_cast<double>(peak);
  }
  if (!(peak_value > 0.0)) {
    return give_up(
        "no periodicity: the autocorrelation of the onset function is not positive at any "
        "period of the tempo range; no beats");
  }
  if (!found && first_lag <= last_lag) {
    result.warnings.push_back("the autocorrelation of the onset function has no peak within [" +
                              number(options.min_bpm) + ", " + number(options.max_bpm) +
                              "] BPM; the strongest lag, at the edge of the range, was used");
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
  result.phase_s = best.phase / onset_rate_hz;
  result.confidence = confidence_of(d, best);
  for (std::size_t i = 0;; ++i) {
    const double t = result.phase_s + static_cast<double>(i) * result.period_s;
    if (t > duration_s) break;
    result.beats_s.push_back(t);
  }
  result.onset = std::move(onset);
  return result;
}

}  // namespace

void TrackOptions::validate() const {
  onset.validate();
  if (!(min_bpm > 0.0 && min_bpm < max_bpm) || !std::isfinite(min_bpm)) {
    throw OptionError("min_bpm: must be in (0, max_bpm) = (0, " + number(max_bpm) +
                      ") beat/min, got " + number(min_bpm));
  }
  if (!(max_bpm > min_bpm && max_bpm <= kMaxBpmLimit)) {
    throw OptionError("max_bpm: must be in (min_bpm, " + number(kMaxBpmLimit) + "] = (" +
                      number(min_bpm) + ", " + number(kMaxBpmLimit) + "] beat/min, got " +
                      number(max_bpm));
  }
}

BeatResult track_onsets(std::vector<float> onset, double onset_rate_hz,
                        const TrackOptions& options) {
  const double duration_s =
      onset_rate_hz > 0.0 ? static_cast<double>(onset.size()) / onset_rate_hz : 0.0;
  return track(std::move(onset), onset_rate_hz, duration_s, options);
}

BeatResult track_signal(std::span<const float> mono, double rate_hz, const TrackOptions& options) {
  options.validate();
  std::vector<float> onset = onset_function(mono, rate_hz, options.onset);
  const double duration_s = static_cast<double>(mono.size()) / rate_hz;
  const double value_rate_hz =
      options.onset.analysis_rate_hz / static_cast<double>(options.onset.hop_frames);
  return track(std::move(onset), value_rate_hz, duration_s, options);
}

BeatResult track_file(const std::string& path, const TrackOptions& options) {
  options.validate();
  audio::Decoder decoder(path, options.onset.analysis_rate_hz);
  detail::OnsetStream stream(options.onset);
  std::vector<float> block(kReadBlockFrames);
  for (;;) {
    const std::size_t got = decoder.read(block);
    if (got == 0) break;
    stream.write(std::span<const float>(block.data(), got));
  }
  const double duration_s =
      static_cast<double>(stream.samples_written()) / options.onset.analysis_rate_hz;
  std::vector<float> onset = stream.finish();
  const double value_rate_hz =
      options.onset.analysis_rate_hz / static_cast<double>(options.onset.hop_frames);
  return track(std::move(onset), value_rate_hz, duration_s, options);
}

}  // namespace keypose::beat
