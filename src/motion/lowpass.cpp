#include "motion/lowpass_internal.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace keypose::motion::detail {

Biquad zero_phase_lowpass_section(double cutoff_hz, double rate_hz) {
  assert(cutoff_hz > 0.0 && cutoff_hz < rate_hz / 2.0);
  // Two passes square the magnitude: |H(f_c)|² per pass must be 1/√2. For a 2nd-order
  // Butterworth, 1 / (1 + (Ω/Ω_c)⁴) = 1/√2 gives Ω_c = Ω / (√2 − 1)^¼.
  const double correction = std::pow(std::numbers::sqrt2 - 1.0, 0.25);
  const double k = std::tan(std::numbers::pi * cutoff_hz / rate_hz) / correction;  // prewarped
  const double k2 = k * k;
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * k + k2);
  Biquad s;
  s.b0 = k2 * norm;
  s.b1 = 2.0 * s.b0;
  s.b2 = s.b0;
  s.a1 = 2.0 * (k2 - 1.0) * norm;
  s.a2 = (1.0 - std::numbers::sqrt2 * k + k2) * norm;
  return s;
}

std::size_t lowpass_padding(double cutoff_hz, double rate_hz) {
  // A cutoff far below the rate asks for more padding than any stretch has (it is cut to the
  // stretch): saturate rather than convert a quotient beyond size_t.
  const double periods = std::ceil(rate_hz / cutoff_hz);
  return periods < kMaxLowpassPadding / 3.0 ? 3 * static_cast<std::size_t>(periods)
                                              : static_cast<std::size_t>(kMaxLowpassPadding);
}

namespace {

// One pass in direct form II transposed, the state starting where a constant input equal to the
// first sample would have left it (unit DC gain: output = input).
void run(const Biquad& s, double* x, std::size_t n, bool backwards) {
  if (n == 0) return;
  const double u = backwards ? x[n - 1] : x[0];
  double z1 = (1.0 - s.b0) * u;
  double z2 = (s.b2 - s.a2) * u;
  for (std::size_t j = 0; j < n; ++j) {
    double& v = backwards ? x[n - 1 - j] : x[j];
    const double in = v;
    const double out = s.b0 * in + z1;
    z1 = s.b1 * in - s.a1 * out + z2;
    z2 = s.b2 * in - s.a2 * out;
    v = out;
  }
}

void filter_stretch(const Biquad& s, double* data, std::size_t n, std::size_t stride,
                    std::size_t pad, std::vector<double>& ext) {
  if (n < 2) return;
  const std::size_t p = std::min(pad, n - 1);
  ext.resize(n + 2 * p);
  auto x = [&](std::size_t i) { return data[i * stride]; };
  const double first = x(0), last = x(n - 1);
  for (std::size_t m = 0; m < p; ++m) {
    ext[p - 1 - m] = 2.0 * first - x(m + 1);
    ext[p + n + m] = 2.0 * last - x(n - 2 - m);
  }
  for (std::size_t i = 0; i < n; ++i) ext[p + i] = x(i);
  run(s, ext.data(), ext.size(), false);
  run(s, ext.data(), ext.size(), true);
  for (std::size_t i = 0; i < n; ++i) data[i * stride] = ext[p + i];
}

}  // namespace

void filter_track(const Biquad& section, double* data, std::size_t n, std::size_t stride,
                  std::size_t pad, std::vector<double>& scratch) {
  std::size_t i = 0;
  while (i < n) {
    if (!std::isfinite(data[i * stride])) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < n && std::isfinite(data[end * stride])) ++end;
    filter_stretch(section, data + i * stride, end - i, stride, pad, scratch);
    i = end;
  }
}

}  // namespace keypose::motion::detail
