#include <algorithm>
#include <cmath>
#include <numbers>

#include "beat/halfband_internal.hpp"
#include "core/simd_internal.hpp"

namespace keypose::beat::detail {

namespace {
// Zeroth-order modified Bessel function of the first kind (series), for the Kaiser window.
double bessel_i0(double x) {
  double sum = 1.0, term = 1.0;
  for (int k = 1; k < 50; ++k) {
    term *= (x / (2.0 * k)) * (x / (2.0 * k));
    sum += term;
    if (term < 1e-12 * sum) break;
  }
  return sum;
}
}  // namespace

// Windowed-sinc half-band: h[n] = 0.5 · sinc(n / 2) · kaiser(n), n = −M…M. Kaiser β = 8 gives
// about 80 dB stop-band attenuation; with 47 taps the transition band is about 0.2 of the output
// Nyquist wide, so the onset bands up to ~0.8 of it pass flat.
HalfBand::HalfBand() : taps_(kTaps), work_(kTaps - 1, 0.0f) {
  constexpr double kBeta = 8.0;
  const double m = (kTaps - 1) / 2.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < kTaps; ++i) {
    const double n = static_cast<double>(i) - m;
    const double sinc = n == 0.0 ? 1.0 : std::sin(std::numbers::pi * n / 2.0) / (std::numbers::pi * n / 2.0);
    const double r = n / m;
    const double w = bessel_i0(kBeta * std::sqrt(std::max(0.0, 1.0 - r * r))) / bessel_i0(kBeta);
    taps_[i] = static_cast<float>(0.5 * sinc * w);
    sum += 0.5 * sinc * w;
  }
  for (float& t : taps_) t = static_cast<float>(t / sum);  // unit gain at DC
}

KEYPOSE_HOT_LOOP void HalfBand::process(std::span<const float> in, std::vector<float>& out) {
  // Pending input: the kTaps − 1 samples of history (or fewer at the very start, zeros), then
  // the new block. Output m stands at pending input 2m + kTaps − 1 (the last tap), i.e. it needs
  // samples 2m … 2m + kTaps − 1. Split into even and odd samples, each non-zero tap is then a
  // contiguous multiply-add over one of the two streams: y[m] = c · odd[m + 11] +
  // Σ_j h_j (even[m + j] + even[m + 23 − j]) for kTaps = 47.
  work_.insert(work_.end(), in.begin(), in.end());
  if (work_.size() < kTaps) return;
  const std::size_t outputs = (work_.size() - kTaps) / 2 + 1;
  const std::size_t evens = outputs + kTaps / 2;
  even_.resize(evens);
  odd_samples_.resize(outputs + kTaps / 2);
  for (std::size_t i = 0; i < evens; ++i) even_[i] = work_[2 * i];
  for (std::size_t i = 0; i + 1 < 2 * odd_samples_.size() && 2 * i + 1 < work_.size(); ++i) {
    odd_samples_[i] = work_[2 * i + 1];
  }
  const std::size_t base = out.size();
  out.resize(base + outputs);
  float* y = out.data() + base;
  constexpr std::size_t kCentre = (kTaps - 1) / 2;  // 23: an odd sample
  const float c = taps_[kCentre];
  const float* o = odd_samples_.data() + kCentre / 2;
  for (std::size_t m = 0; m < outputs; ++m) y[m] = c * o[m];
  for (std::size_t k = 0; k < kCentre; k += 2) {  // taps at even k: odd distance from the centre
    const float h = taps_[k];
    const float* a = even_.data() + k / 2;
    const float* b = even_.data() + (kTaps - 1 - k) / 2;
    for (std::size_t m = 0; m < outputs; ++m) y[m] += h * (a[m] + b[m]);
  }
  // Keep what the next outputs need: from sample 2 · outputs on.
  work_.erase(work_.begin(), work_.begin() + static_cast<std::ptrdiff_t>(2 * outputs));
}

}  // namespace keypose::beat::detail
