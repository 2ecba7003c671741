// Goto's onset function (paper section 2.2, eq. 4 and the text after it):
//
//   p(t,f)  = |FFT(hann · x_t)|² / (Σ hann)²          spectral power of hop t, bin f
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
#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"

namespace keypose::beat {

namespace {

constexpr double kMinAnalysisRateHz = 4000.0;
constexpr double kMaxAnalysisRateHz = 96000.0;
constexpr std::size_t kMinWindowFrames = 64;
constexpr std::size_t kMaxWindowFrames = 16384;
constexpr std::size_t kMinHopFrames = 16;

std::string number(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

// Zeros placed before the first input sample so that window t starts at input sample
// t · hop − lead. lead = n/2 + ⌊hop/2⌋ centres window t at t · hop − ⌊hop/2⌋.
std::size_t lead_frames(std::size_t window, std::size_t hop) noexcept {
  return window / 2 + hop / 2;
}

}  // namespace

void OnsetOptions::validate() const {
  if (!(analysis_rate_hz >= kMinAnalysisRateHz && analysis_rate_hz <= kMaxAnalysisRateHz)) {
    throw OptionError("analysis_rate_hz: must be in [" + number(kMinAnalysisRateHz) + ", " +
                      number(kMaxAnalysisRateHz) + "] Hz, got " + number(analysis_rate_hz));
  }
  if (window_frames < kMinWindowFrames || window_frames > kMaxWindowFrames ||
      !std::has_single_bit(window_frames)) {
    throw OptionError("window_frames: must be a power of two in [" +
                      std::to_string(kMinWindowFrames) + ", " + std::to_string(kMaxWindowFrames) +
                      "], got " + std::to_string(window_frames));
  }
  if (hop_frames < kMinHopFrames || hop_frames > window_frames) {
    throw OptionError("hop_frames: must be in [" + std::to_string(kMinHopFrames) +
                      ", window_frames = " + std::to_string(window_frames) + "], got " +
                      std::to_string(hop_frames));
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
  std::unique_ptr<detail::PowerSpectrum> fft;
  std::vector<float> window;                  // periodic Hann, peak 1 at n/2
  float power_scale;                          // 1 / (Σ hann)²: a full-scale sine peaks near 0.25
  std::vector<float> buffer;                  // the last n + hop virtual samples, ending at `count`
  std::vector<float> frame;                   // windowed frame handed to the FFT
  std::array<std::vector<float>, 3> spectra;  // p of virtual windows s−2, s−1, s (ring by s % 3)
  std::uint64_t count;                        // virtual samples so far
  std::uint64_t next_end;                     // virtual end of the next window to analyse
  std::uint64_t windows_done = 0;             // virtual windows analysed
  bool finished = false;

  explicit Impl(const OnsetOptions& options)
      : n(options.window_frames),
        hop(options.hop_frames),
        bins(options.window_frames / 2 + 1),
        value_rate_hz(options.analysis_rate_hz / static_cast<double>(options.hop_frames)),
        fft(detail::make_power_spectrum(options.window_frames)),
        window(options.window_frames),
        buffer(options.window_frames + options.hop_frames, 0.0f),
        frame(options.window_frames),
        count(lead_frames(options.window_frames, options.hop_frames) + options.hop_frames),
        next_end(options.window_frames) {
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double w = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(k) /
                                            static_cast<double>(n));
      window[k] = static_cast<float>(w);
      sum += w;
    }
    power_scale = static_cast<float>(1.0 / (sum * sum));
    for (auto& s : spectra) s.assign(bins, 0.0f);
    float unused = 0.0f;
    analyse_complete_windows(unused);  // the leading windows that hold only zeros
  }

  // Appends hop samples (or zeros when `samples` is empty) to the virtual stream.
  void append(std::span<const float> samples) {
    const std::size_t keep = buffer.size() - hop;
    std::memmove(buffer.data(), buffer.data() + hop, keep * sizeof(float));
    if (samples.empty()) {
      std::fill(buffer.begin() + static_cast<std::ptrdiff_t>(keep), buffer.end(), 0.0f);
    } else {
      std::copy(samples.begin(), samples.end(), buffer.begin() + static_cast<std::ptrdiff_t>(keep));
    }
    count += hop;
  }

  // Analyses every window that the stream now holds; true when that completed a D value.
  bool analyse_complete_windows(float& value) {
    bool produced = false;
    while (next_end <= count) {
      assert(count - next_end < hop || windows_done == 0);
      const std::size_t start = buffer.size() - static_cast<std::size_t>(count - next_end) - n;
      for (std::size_t k = 0; k < n; ++k) frame[k] = buffer[start + k] * window[k];
      std::vector<float>& p = spectra[windows_done % 3];
      fft->compute(frame, p);
      for (float& v : p) v *= power_scale;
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
    for (std::size_t f = 0; f < bins; ++f) {
      float previous = before[f];  // p'(t,f)
      if (f > 0) previous = std::max(previous, before[f - 1]);
      if (f + 1 < bins) previous = std::max(previous, before[f + 1]);
      const float a = now[f];
      const float b = after[f];
      if (std::min(a, b) >= previous) sum += static_cast<double>(std::max(a, b) - previous);
    }
    return static_cast<float>(sum);
  }
};

GotoOnset::GotoOnset(const OnsetOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(options);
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

double GotoOnset::value_rate_hz() const noexcept { return impl_->value_rate_hz; }

namespace detail {

OnsetStream::OnsetStream(const OnsetOptions& options)
    : onset_(options), hop_(options.hop_frames, 0.0f) {}

void OnsetStream::write(std::span<const float> samples) {
  written_ += samples.size();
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
    throw InputError("signal: sample rate must be a positive number, got " + number(rate_hz) +
                     " Hz");
  }
  detail::OnsetStream stream(options);
  if (rate_hz == options.analysis_rate_hz) {
    stream.write(mono);
    return stream.finish();
  }
  if (!audio::detail::Resampler::supports(rate_hz, options.analysis_rate_hz)) {
    throw InputError("signal: cannot resample from " + number(rate_hz) + " Hz to " +
                     number(options.analysis_rate_hz) + " Hz");
  }
  audio::detail::Resampler resampler(rate_hz, options.analysis_rate_hz);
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
