// Goto's onset function (paper section 2.2, eq. 4 and the text after it):
//
//   p(t,f)  = |FFT(hann · x_t)|² / (Σ hann)²          spectral power of hop t, bin f (power), or
//   p(t,b)  = log(1 + g · Σ_k w_bk |X_k| / Σ hann)    log magnitude of band b (log_bands)
//   p'(t,f) = max(p(t−1,f), p(t−1,f−1), p(t−1,f+1))
//   d(t,f)  = max(p(t,f), p(t+1,f)) − p'(t,f)   if min(p(t,f), p(t+1,f)) ≥ p'(t,f), else 0
//   D(t)    = Σ_f d(t,f)
//
// Time stamps: window t is centred at t · hop − ⌊hop/2⌋ (the signal is preceded by silence), so
// D(t), which compares p(t−1) with windows t and t+1, is stamped midway between the centres of
// windows t and t+1, i.e. at t · hop. docs/beat.md explains why (step and impulse onsets).
#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <sstream>
#include <string>

#include "audio/resampler_internal.hpp"
#include "beat/fft_internal.hpp"
#include "beat/onset_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"

namespace keypose::beat {

namespace {

constexpr double kMinAnalysisRateHz = 4000.0;
constexpr double kMaxAnalysisRateHz = 192000.0;
constexpr double kMinWindowS = 0.005;
constexpr double kMaxWindowS = 0.5;
constexpr double kMinHopS = 0.001;
constexpr std::size_t kMinWindowFrames = 64;
constexpr std::size_t kSlackHops = 64;


// Zeros placed before the first input sample so that window t starts at input sample
// t · hop − lead. lead = n/2 + ⌊hop/2⌋ centres window t at t · hop − ⌊hop/2⌋.
std::size_t lead_frames(std::size_t window, std::size_t hop) noexcept {
  return window / 2 + hop / 2;
}

// Triangular bands, log-spaced: band centres c_i = min_hz · 2^(i / bpo), each band rising from
// c_{i−1} to c_i and falling to c_{i+1}, sampled at the bin frequencies and normalised to unit
// sum (a band is the weighted mean magnitude of its bins). Below the frequency where bands get
// narrower than the bin spacing, several bands would weigh the same single bin: only the first
// band of each peak bin is kept, so the lowest bands are single bins.
struct Band {
  std::size_t first = 0;
  std::vector<float> weights;
};

std::vector<Band> make_bands(std::size_t n, double rate_hz, double bpo, double min_hz, double max_hz) {
  const std::size_t bins = n / 2 + 1;
  const double bin_hz = rate_hz / static_cast<double>(n);
  const double top = std::min(max_hz, 0.5 * rate_hz);
  std::vector<Band> bands;
  std::size_t last_peak = static_cast<std::size_t>(-1);
  for (int i = 1;; ++i) {
    const double lo = min_hz * std::exp2((i - 1) / bpo);
    const double c = min_hz * std::exp2(i / bpo);
    const double hi = min_hz * std::exp2((i + 1) / bpo);
    if (hi > top) break;
    Band band;
    std::size_t peak = 0;
    float peak_w = 0.0f;
    double sum = 0.0;
    std::vector<float> w;
    for (std::size_t k = static_cast<std::size_t>(std::floor(lo / bin_hz)); k < bins; ++k) {
      const double f = static_cast<double>(k) * bin_hz;
      if (f >= hi) break;
      const double v = f <= c ? (f - lo) / (c - lo) : (hi - f) / (hi - c);
      if (v <= 0.0) {
        if (w.empty()) continue;
        w.push_back(0.0f);
        continue;
      }
      if (w.empty()) band.first = k;
      w.push_back(static_cast<float>(v));
      sum += v;
      if (static_cast<float>(v) > peak_w) {
        peak_w = static_cast<float>(v);
        peak = k;
      }
    }
    if (w.empty() || peak == last_peak) continue;
    while (!w.empty() && w.back() == 0.0f) w.pop_back();
    for (float& x : w) x = static_cast<float>(x / sum);
    band.weights = std::move(w);
    bands.push_back(std::move(band));
    last_peak = peak;
  }
  return bands;
}

// log(1 + x) for x ≥ 0, to about 1e-7 relative, in a form the compiler vectorises (std::log1p
// is a library call per value, and the log bands call it ~90 times per hop). 1 + x = m · 2^e
// with m in [√½, √2); log m = 2 atanh(s), s = (m − 1) / (m + 1), |s| ≤ 0.172, by its series to
// s⁹.
inline float log1p_fast(float x) {
  const float y = 1.0f + x;
  std::uint32_t bits = std::bit_cast<std::uint32_t>(y);
  // The exponent, with the split between mantissae at √½ rather than 1.
  const auto e = static_cast<std::int32_t>((bits - 0x3f3504f3u) >> 23);  // y ≥ 1: e ≥ 0
  bits -= static_cast<std::uint32_t>(e) << 23;
  const float m = std::bit_cast<float>(bits);
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float series = s * (2.0f + s2 * (2.0f / 3.0f + s2 * (2.0f / 5.0f + s2 * (2.0f / 7.0f + s2 * (2.0f / 9.0f)))));
  return static_cast<float>(e) * 0.693147180559945f + series;
}

}  // namespace

const char* to_string(Spectrum spectrum) noexcept {
  return spectrum == Spectrum::log_bands ? "log_bands" : "power";
}

std::size_t OnsetOptions::window_frames(double rate_hz) const noexcept {
  const double target = std::max(1.0, window_s * rate_hz);
  // The power of two nearest in ratio.
  const auto e = static_cast<int>(std::lround(std::log2(target)));
  return std::max(kMinWindowFrames, std::size_t{1} << std::clamp(e, 0, 30));
}

std::size_t OnsetOptions::halvings(double signal_rate_hz) const noexcept {
  if (analysis_rate_hz > 0.0) return 0;
  std::size_t n = 0;
  while (signal_rate_hz / 2.0 >= 2.0 * max_hz && signal_rate_hz / 2.0 >= kMinAnalysisRateHz) {
    signal_rate_hz /= 2.0;
    ++n;
  }
  return n;
}

std::size_t OnsetOptions::hop_frames(double rate_hz) const noexcept {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(hop_s * rate_hz)));
}

void OnsetOptions::validate() const {
  if (!(analysis_rate_hz == 0.0 ||
        (analysis_rate_hz >= kMinAnalysisRateHz && analysis_rate_hz <= kMaxAnalysisRateHz))) {
    throw OptionError("analysis_rate_hz: must be 0 (the file's rate) or in [" +
                      keypose::detail::to_text(kMinAnalysisRateHz) + ", " + keypose::detail::to_text(kMaxAnalysisRateHz) +
                      "] Hz, got " + keypose::detail::to_text(analysis_rate_hz));
  }
  if (!(window_s >= kMinWindowS && window_s <= kMaxWindowS)) {
    throw OptionError("window_s: must be in [" + keypose::detail::to_text(kMinWindowS) + ", " + keypose::detail::to_text(kMaxWindowS) +
                      "] s, got " + keypose::detail::to_text(window_s));
  }
  if (!(hop_s >= kMinHopS && hop_s <= window_s)) {
    throw OptionError("hop_s: must be in [" + keypose::detail::to_text(kMinHopS) + " s, window_s = " +
                      keypose::detail::to_text(window_s) + " s], got " + keypose::detail::to_text(hop_s));
  }
  if (spectrum == Spectrum::log_bands) {
    if (!(log_gain > 0.0 && log_gain <= 1e9)) {
      throw OptionError("log_gain: must be in (0, 1e9], got " + keypose::detail::to_text(log_gain));
    }
    if (!(bands_per_octave >= 1.0 && bands_per_octave <= 48.0)) {
      throw OptionError("bands_per_octave: must be in [1, 48], got " + keypose::detail::to_text(bands_per_octave));
    }
    if (!(min_hz >= 10.0 && min_hz < max_hz)) {
      throw OptionError("min_hz: must be in [10, max_hz = " + keypose::detail::to_text(max_hz) + "), got " +
                        keypose::detail::to_text(min_hz));
    }
  }
}

// The stream is virtual: `lead + hop` zeros, then the input. Virtual window s (s = 0, 1, …) spans
// [s · hop, s · hop + n) and holds p(s − 1); so p(−1) is the spectrum just before the first, and
// D(t) is complete once p(t + 1), i.e. virtual window t + 2, is.
struct GotoOnset::Impl {
  std::size_t n;
  std::size_t hop;
  std::size_t bins;
  double value_rate_hz;
  double time_offset_s;
  Spectrum kind;
  float log_gain;
  std::vector<Band> bands;                    // log_bands only
  std::size_t width;                          // values of p per spectrum: bins or bands
  std::unique_ptr<detail::PowerSpectrum> fft;
  std::vector<float> window;                  // periodic Hann, peak 1 at n/2
  float power_scale;                          // 1 / (Σ hann)²: a full-scale sine peaks near 0.25
  // The last virtual samples, ending at `count`: buffer[0, used) with used ≥ n + hop once full.
  // New hops are appended; only when the buffer is full are its last n + hop samples moved to
  // the front (once every kSlackHops hops, instead of a shift per hop).
  std::vector<float> buffer;
  std::size_t used;
  std::vector<float> frame;                   // windowed frame handed to the FFT
  std::vector<float> power;                   // |X|² of the last frame (log_bands only)
  std::array<std::vector<float>, 3> spectra;  // p of virtual windows s−2, s−1, s (ring by s % 3)
  std::uint64_t count;                        // virtual samples so far
  std::uint64_t next_end;                     // virtual end of the next window to analyse
  std::uint64_t windows_done = 0;             // virtual windows analysed
  bool finished = false;

  Impl(const OnsetOptions& options, double rate_hz)
      : n(options.window_frames(rate_hz)),
        hop(options.hop_frames(rate_hz)),
        bins(n / 2 + 1),
        value_rate_hz(options.value_rate_hz(rate_hz)),
        time_offset_s(options.value_time_offset_s(rate_hz)),
        kind(options.spectrum),
        log_gain(static_cast<float>(options.log_gain)),
        fft(detail::make_power_spectrum(n)),
        window(n),
        buffer(n + hop * (1 + kSlackHops), 0.0f),
        used(n + hop),
        frame(n),
        count(lead_frames(n, hop) + hop),
        next_end(n) {
    if (hop > n) {
      throw OptionError("hop_s: " + keypose::detail::to_text(options.hop_s) + " s is " + std::to_string(hop) +
                        " samples at " + keypose::detail::to_text(rate_hz) + " Hz, longer than the " +
                        std::to_string(n) + "-sample window");
    }
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double w = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(k) /
                                            static_cast<double>(n));
      window[k] = static_cast<float>(w);
      sum += w;
    }
    power_scale = static_cast<float>(1.0 / (sum * sum));
    width = bins;
    if (kind == Spectrum::log_bands) {
      bands = make_bands(n, rate_hz, options.bands_per_octave, options.min_hz, options.max_hz);
      if (bands.empty()) {
        throw OptionError("min_hz/max_hz: no band of " + keypose::detail::to_text(options.bands_per_octave) +
                          " per octave fits between " + keypose::detail::to_text(options.min_hz) + " Hz and " +
                          keypose::detail::to_text(std::min(options.max_hz, 0.5 * rate_hz)) + " Hz");
      }
      width = bands.size();
      power.assign(bins, 0.0f);
    }
    for (auto& sp : spectra) sp.assign(width, 0.0f);
    float unused = 0.0f;
    analyse_complete_windows(unused);  // the leading windows that hold only zeros
  }

  // Appends hop samples (or zeros when `samples` is empty) to the virtual stream.
  void append(std::span<const float> samples) {
    if (used + hop > buffer.size()) {
      const std::size_t keep = n + hop;
      std::memmove(buffer.data(), buffer.data() + used - keep, keep * sizeof(float));
      used = keep;
    }
    float* end = buffer.data() + used;
    if (samples.empty()) {
      std::fill(end, end + hop, 0.0f);
    } else {
      std::copy(samples.begin(), samples.end(), end);
    }
    used += hop;
    count += hop;
  }

  // p of the frame just windowed, into `p`.
  void spectrum_of_frame(std::vector<float>& p) {
    if (kind == Spectrum::power) {
      fft->compute(frame, p);
      for (float& v : p) v *= power_scale;
      return;
    }
    fft->compute(frame, power);
    for (float& v : power) v = std::sqrt(v * power_scale);  // |X| / Σ hann
    for (std::size_t b = 0; b < bands.size(); ++b) {
      const Band& band = bands[b];
      float m = 0.0f;
      for (std::size_t k = 0; k < band.weights.size(); ++k) m += band.weights[k] * power[band.first + k];
      p[b] = log_gain * m;
    }
    for (float& v : p) v = log1p_fast(v);  // a separate loop: vectorised
  }

  // Analyses every window that the stream now holds; true when that completed a D value.
  bool analyse_complete_windows(float& value) {
    bool produced = false;
    while (next_end <= count) {
      assert(count - next_end < hop || windows_done == 0);
      const std::size_t start = used - static_cast<std::size_t>(count - next_end) - n;
      for (std::size_t k = 0; k < n; ++k) frame[k] = buffer[start + k] * window[k];
      spectrum_of_frame(spectra[windows_done % 3]);
      ++windows_done;
      next_end += hop;
      if (windows_done >= 3) {
        assert(!produced);  // one window per hop, hence at most one value per push
        value = onset_value();
        produced = true;
      }
    }
    return produced;
  }

  // D(t) from p(t−1), p(t), p(t+1): the last three windows analysed.
  float onset_value() const {
    const std::uint64_t s = windows_done - 1;
    const std::vector<float>& before = spectra[(s - 2) % 3];  // p(t−1)
    const std::vector<float>& now = spectra[(s - 1) % 3];     // p(t)
    const std::vector<float>& after = spectra[s % 3];         // p(t+1)
    double sum = 0.0;
    for (std::size_t f = 0; f < width; ++f) {
      float previous = before[f];  // p'(t,f)
      if (f > 0) previous = std::max(previous, before[f - 1]);
      if (f + 1 < width) previous = std::max(previous, before[f + 1]);
      const float a = now[f];
      const float b = after[f];
      if (std::min(a, b) >= previous) sum += static_cast<double>(std::max(a, b) - previous);
    }
    return static_cast<float>(sum);
  }
};

GotoOnset::GotoOnset(const OnsetOptions& options, double rate_hz) {
  options.validate();
  if (!(rate_hz >= kMinAnalysisRateHz && rate_hz <= kMaxAnalysisRateHz)) {
    throw OptionError("analysis rate: must be in [" + keypose::detail::to_text(kMinAnalysisRateHz) + ", " +
                      keypose::detail::to_text(kMaxAnalysisRateHz) + "] Hz, got " + keypose::detail::to_text(rate_hz) +
                      " (set analysis_rate_hz to resample)");
  }
  impl_ = std::make_unique<Impl>(options, rate_hz);
}

GotoOnset::~GotoOnset() = default;

bool GotoOnset::push(std::span<const float> hop, float& value) {
  assert(!impl_->finished && "GotoOnset::push after flush");
  assert(hop.size() == impl_->hop && "GotoOnset::push takes exactly hop_frames() samples");
  impl_->append(hop);
  return impl_->analyse_complete_windows(value);
}

bool GotoOnset::flush(float& value) {
  if (impl_->finished) return false;
  impl_->finished = true;
  // D(last) needs one spectrum past the last complete one: append silence until it exists.
  // Without p(0) (input shorter than the part of window 0 after the signal starts) there is no D.
  if (impl_->windows_done < 2) return false;
  for (;;) {
    impl_->append({});
    if (impl_->analyse_complete_windows(value)) return true;
  }
}

std::size_t GotoOnset::hop_frames() const noexcept { return impl_->hop; }

std::size_t GotoOnset::window_frames() const noexcept { return impl_->n; }

std::size_t GotoOnset::bands() const noexcept { return impl_->width; }

double GotoOnset::value_rate_hz() const noexcept { return impl_->value_rate_hz; }

double GotoOnset::time_offset_s() const noexcept { return impl_->time_offset_s; }

namespace detail {

OnsetTiming onset_timing(const OnsetOptions& options, double input_rate_hz) {
  OnsetTiming t;
  t.halvings = options.halvings(input_rate_hz);
  t.analysis_rate_hz = input_rate_hz / static_cast<double>(std::size_t{1} << t.halvings);
  t.value_rate_hz = options.value_rate_hz(t.analysis_rate_hz);
  // Each stage delays its output by the filter's half length, at its own input rate.
  double delay_s = 0.0;
  double rate = input_rate_hz;
  for (std::size_t i = 0; i < t.halvings; ++i) {
    delay_s += HalfBand::delay_input_samples() / rate;
    rate /= 2.0;
  }
  t.start_s = options.value_time_offset_s(t.analysis_rate_hz) - delay_s;
  return t;
}

OnsetStream::OnsetStream(const OnsetOptions& options, double input_rate_hz)
    : timing_(onset_timing(options, input_rate_hz)),
      onset_(options, timing_.analysis_rate_hz),
      halvers_(timing_.halvings),
      hop_(onset_.hop_frames(), 0.0f) {}

void OnsetStream::write(std::span<const float> samples) {
  written_ += samples.size();
  if (halvers_.empty()) {
    write_analysis(samples);
    return;
  }
  // In chunks, so that the stage buffers stay small whatever the caller hands over.
  constexpr std::size_t kChunk = 8192;
  while (!samples.empty()) {
    std::span<const float> in = samples.first(std::min(kChunk, samples.size()));
    samples = samples.subspan(in.size());
    for (std::size_t i = 0; i < halvers_.size(); ++i) {
      std::vector<float>& out = i % 2 == 0 ? stage_a_ : stage_b_;
      out.clear();
      halvers_[i].process(in, out);
      in = out;
    }
    write_analysis(in);
  }
}

void OnsetStream::write_analysis(std::span<const float> samples) {
  while (!samples.empty()) {
    const std::size_t take = std::min(samples.size(), hop_.size() - fill_);
    std::copy_n(samples.begin(), take, hop_.begin() + static_cast<std::ptrdiff_t>(fill_));
    fill_ += take;
    samples = samples.subspan(take);
    if (fill_ == hop_.size()) {
      float value = 0.0f;
      if (onset_.push(hop_, value)) values_.push_back(value);
      fill_ = 0;
    }
  }
}

std::vector<float> OnsetStream::finish() {
  float value = 0.0f;
  if (fill_ > 0) {
    std::fill(hop_.begin() + static_cast<std::ptrdiff_t>(fill_), hop_.end(), 0.0f);
    if (onset_.push(hop_, value)) values_.push_back(value);
    fill_ = 0;
  }
  if (onset_.flush(value)) values_.push_back(value);
  return std::move(values_);
}

}  // namespace detail

std::vector<float> onset_function(std::span<const float> mono, double rate_hz,
                                  const OnsetOptions& options) {
  options.validate();
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw InputError("signal: sample rate must be a positive number, got " + keypose::detail::to_text(rate_hz) +
                     " Hz");
  }
  if (options.analysis_rate_hz == 0.0 || options.analysis_rate_hz == rate_hz) {
    detail::OnsetStream stream(options, rate_hz);
    stream.write(mono);
    return stream.finish();
  }
  const double analysis_rate_hz = options.analysis_rate_hz;
  detail::OnsetStream stream(options, analysis_rate_hz);
  if (!audio::detail::Resampler::supports(rate_hz, analysis_rate_hz)) {
    throw InputError("signal: cannot resample from " + keypose::detail::to_text(rate_hz) + " Hz to " +
                     keypose::detail::to_text(analysis_rate_hz) + " Hz");
  }
  audio::detail::Resampler resampler(rate_hz, analysis_rate_hz);
  constexpr std::size_t kBlock = 8192;
  std::vector<float> scratch(
      static_cast<std::size_t>(std::ceil(static_cast<double>(kBlock) * resampler.ratio())) + 64);
  const auto sink = [&stream](std::span<const float> block) { stream.write(block); };
  while (!mono.empty()) {
    const std::size_t take = std::min(mono.size(), kBlock);
    audio::detail::resample_into(resampler, mono.first(take), false, scratch, sink);
    mono = mono.subspan(take);
  }
  audio::detail::resample_into(resampler, {}, true, scratch, sink);
  return stream.finish();
}

}  // namespace keypose::beat
