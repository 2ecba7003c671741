// The 1-D cubic the retime resamples translations with (src/motion/resample_internal.hpp).
#include "motion/resample_internal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace keypose::motion::detail {
namespace {

/// Cubic Hermite arithmetic on values of order 10: a few ulps.
constexpr double kArithmeticTolerance = 1e-12;

TEST(CubicAt, PassesThroughEverySampleExactly) {
  const std::vector<double> p = {0.3, -1.7, 2.25, 8.0, 8.5, -3.0};
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(cubic_at(p.data(), 1, p.size(), static_cast<double>(i)), p[i]) << i;
  }
}

TEST(CubicAt, KnownAnswerHalfWay) {
  // p = 0, 1, 4, 9 (squares): at 1.5, m1 = (4 − 0)/2 = 2, m2 = (9 − 1)/2 = 4:
  // p(½) = ½(1 + 4) + (2 − 4)/8 = 2.25 — the square of 1.5, as Catmull-Rom is exact on quadratics
  // inside.
  const std::vector<double> p = {0.0, 1.0, 4.0, 9.0};
  EXPECT_NEAR(cubic_at(p.data(), 1, 4, 1.5), 2.25, kArithmeticTolerance);
  // The first segment, one-sided tangent m0 = 1, m1 = 2: p(½) = ½ + (1 − 2)/8 = 0.375.
  EXPECT_NEAR(cubic_at(p.data(), 1, 4, 0.5), 0.375, kArithmeticTolerance);
}

TEST(CubicAt, ExactOnStraightLines) {
  std::vector<double> p;
  for (int i = 0; i < 7; ++i) p.push_back(2.5 * i - 4.0);
  for (double t = 0.0; t <= 6.0; t += 0.125) {
    EXPECT_NEAR(cubic_at(p.data(), 1, p.size(), t), 2.5 * t - 4.0, kArithmeticTolerance) << t;
  }
}

TEST(CubicAt, ConstantStaysConstant) {
  const std::vector<double> p(5, 3.75);
  for (double t = -1.0; t <= 5.0; t += 0.3) EXPECT_EQ(cubic_at(p.data(), 1, 5, t), 3.75) << t;
}

TEST(CubicAt, ClampsOutsideAndTakesOneSample) {
  const std::vector<double> p = {1.0, 5.0, -2.0};
  EXPECT_EQ(cubic_at(p.data(), 1, 3, -4.0), 1.0);
  EXPECT_EQ(cubic_at(p.data(), 1, 3, 2.0), -2.0);
  EXPECT_EQ(cubic_at(p.data(), 1, 3, 1e300), -2.0);
  EXPECT_EQ(cubic_at(p.data(), 1, 1, 0.7), 1.0);
}

TEST(CubicAt, ReadsEveryStrideTh) {
  // Two interleaved signals: x = i, y = 10 − i².
  std::vector<double> xy;
  for (int i = 0; i < 5; ++i) {
    xy.push_back(i);
    xy.push_back(10.0 - i * i);
  }
  EXPECT_NEAR(cubic_at(xy.data(), 2, 5, 2.5), 2.5, kArithmeticTolerance);
  EXPECT_NEAR(cubic_at(xy.data() + 1, 2, 5, 2.5), 10.0 - 6.25, kArithmeticTolerance);
}

TEST(CubicAt, SlopeIsContinuousAcrossFrames) {
  const std::vector<double> p = {0.0, 3.0, -1.0, 4.0, 4.0, 0.5};
  constexpr double kStep = 1e-6;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const double at = static_cast<double>(i);
    const double left = (cubic_at(p.data(), 1, p.size(), at) - cubic_at(p.data(), 1, p.size(), at - kStep)) / kStep;
    const double right = (cubic_at(p.data(), 1, p.size(), at + kStep) - cubic_at(p.data(), 1, p.size(), at)) / kStep;
    EXPECT_NEAR(left, right, 1e-4) << i;                    // C1
    EXPECT_NEAR(right, 0.5 * (p[i + 1] - p[i - 1]), 1e-4) << i;  // the central difference
  }
}

TEST(SegmentAt, SplitsAndClamps) {
  EXPECT_EQ(segment_at(5, 2.25).i, 2u);
  EXPECT_EQ(segment_at(5, 2.25).h, 0.25);
  EXPECT_EQ(segment_at(5, 4.0).i, 3u);
  EXPECT_EQ(segment_at(5, 4.0).h, 1.0);
  EXPECT_EQ(segment_at(5, -2.0).h, 0.0);
  EXPECT_EQ(segment_at(1, 3.0).i, 0u);
}

}  // namespace
}  // namespace keypose::motion::detail
