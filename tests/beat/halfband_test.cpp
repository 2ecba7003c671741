#include "beat/halfband_internal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace keypose::beat::detail {
namespace {

std::vector<float> tone(double hz, double rate, std::size_t n) {
  std::vector<float> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = static_cast<float>(std::sin(2.0 * std::numbers::pi * hz * static_cast<double>(i) / rate));
  }
  return x;
}

double rms(const std::vector<float>& y, std::size_t skip) {
  double s = 0.0;
  for (std::size_t i = skip; i < y.size(); ++i) s += static_cast<double>(y[i]) * y[i];
  return std::sqrt(s / static_cast<double>(y.size() - skip));
}

TEST(HalfBand, PassesTheOnsetBandAndStopsWhatWouldAlias) {
  constexpr double kRate = 44100.0;
  constexpr std::size_t kN = 44100;
  for (const double hz : {100.0, 1000.0, 8000.0}) {  // well inside the 11 kHz output band
    HalfBand h;
    std::vector<float> y;
    h.process(tone(hz, kRate, kN), y);
    EXPECT_EQ(y.size(), kN / 2);  // one output per two inputs (the filter starts on zeros)
    EXPECT_NEAR(rms(y, 100), std::sqrt(0.5), 0.01) << hz << " Hz: flat pass band (±1 %)";
  }
  for (const double hz : {14000.0, 18000.0}) {  // would fold to 8 and 4 kHz
    HalfBand h;
    std::vector<float> y;
    h.process(tone(hz, kRate, kN), y);
    EXPECT_LT(rms(y, 100), std::sqrt(0.5) * 1e-3) << hz << " Hz: at least 60 dB down";
  }
}

TEST(HalfBand, BlockSizesDoNotChangeTheOutput) {
  const std::vector<float> x = tone(440.0, 44100.0, 10007);
  HalfBand whole;
  std::vector<float> a;
  whole.process(x, a);
  HalfBand pieces;
  std::vector<float> b;
  std::size_t i = 0;
  for (std::size_t size : {1u, 2u, 3u, 100u, 4097u, 1u, 5000u}) {
    const std::size_t take = std::min(size, x.size() - i);
    pieces.process(std::span<const float>(x).subspan(i, take), b);
    i += take;
  }
  pieces.process(std::span<const float>(x).subspan(i), b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_FLOAT_EQ(a[k], b[k]) << k;
}

TEST(HalfBand, DelayIsHalfTheFilter) {
  // Output m stands at input 2m − delay: an impulse at input 223 peaks at output (223 + 23) / 2.
  std::vector<float> x(400, 0.0f);
  x[200 + 23] = 1.0f;
  HalfBand h;
  std::vector<float> y;
  h.process(x, y);
  std::size_t peak = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (std::abs(y[k]) > std::abs(y[peak])) peak = k;
  }
  EXPECT_EQ(peak * 2 - static_cast<std::size_t>(HalfBand::delay_input_samples()), 200u + 23u);
}

}  // namespace
}  // namespace keypose::beat::detail
