// prepare(): the preparation every format shares — gap filling, the zero-phase low-pass, the up
// axis (stated, given, detected), unseen points, body centre and heading by name, frozen runs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "keypose/io/c3d.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/trc.hpp"
#include "keypose/motion/clip.hpp"
#include "motion/lowpass_internal.hpp"
#include "motion/up_axis_internal.hpp"
#include "support/test_data.hpp"

namespace keypose::motion {
namespace {

using ::testing::HasSubstr;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Double arithmetic on values of order 1–100: what is left is rounding.
constexpr double kRounding = 1e-12;

bool any_warning(const Clip& clip, const std::string& text) {
  for (const auto& w : clip.warnings()) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

std::vector<std::string> centre_names_of(const Clip& clip) {
  std::vector<std::string> n;
  for (std::size_t i : clip.centre_markers()) n.push_back(clip.names()[i]);
  return n;
}

// One point whose x follows `x` (y and z constant), metres, y up, no detection surprises.
RawMotion one_point(const std::vector<double>& x, double rate_hz = 10.0) {
  RawMotion raw;
  raw.source = "mem";
  raw.format = "test";
  raw.rate_hz = rate_hz;
  raw.frames = x.size();
  raw.names = {"p"};
  for (double v : x) {
    raw.positions.push_back(v);
    raw.positions.push_back(std::isnan(v) ? kNaN : 1.0);
    raw.positions.push_back(std::isnan(v) ? kNaN : 2.0);
  }
  return raw;
}

std::vector<double> x_of(const Clip& clip) {
  std::vector<double> x;
  for (std::size_t f = 0; f < clip.frames(); ++f) x.push_back(clip.frame(f)[0]);
  return x;
}

PrepareOptions fill(GapFill method, double max_gap_s = 0.3) {
  PrepareOptions o;
  o.gap_fill = method;
  o.max_gap_s = max_gap_s;
  return o;
}

// ---------------------------------------------------------------------------------------------
// Gap filling.

TEST(PrepareGaps, LinearKnownAnswer) {
  // Frames 4 → 8: 10 → 18 across a 3-frame gap (0.3 s at 10 Hz).
  const Clip clip = prepare(one_point({0, 1, 2, 3, 10, kNaN, kNaN, kNaN, 18, 19}), fill(GapFill::linear));
  const auto x = x_of(clip);
  EXPECT_DOUBLE_EQ(x[5], 12.0);
  EXPECT_DOUBLE_EQ(x[6], 14.0);
  EXPECT_DOUBLE_EQ(x[7], 16.0);
  EXPECT_DOUBLE_EQ(clip.frame(6)[1], 1.0);  // every axis of the point is filled
  EXPECT_EQ(clip.valid_frames(), 10u);
  EXPECT_EQ(clip.filled_samples(), 3u);
  EXPECT_TRUE(any_warning(clip, "1 gap (3 samples) of at most")) << "issue 23: not \"1 gaps\"";
}

TEST(PrepareGaps, CubicKnownAnswers) {
  // Reference values from SciPy 1.10's PchipInterpolator (Fritsch–Butland slopes, the same
  // shape-preserving end conditions) on the finite samples:
  //   PchipInterpolator([0,1,2,3,4,8,9,10], [0,1,4,9,16,20,21,21.5])([5,6,7])
  const Clip a = prepare(one_point({0, 1, 4, 9, 16, kNaN, kNaN, kNaN, 20, 21, 21.5}), fill(GapFill::cubic));
  EXPECT_NEAR(x_of(a)[5], 17.595588235294116, kRounding);
  EXPECT_NEAR(x_of(a)[6], 18.529411764705884, kRounding);
  EXPECT_NEAR(x_of(a)[7], 19.19852941176471, kRounding);
  // The gap after the first sample: the end slope (one-sided, limited to 0 here).
  //   PchipInterpolator([0,4,5,6], [1,3,5,5.5])([1,2,3])
  const Clip b = prepare(one_point({1, kNaN, kNaN, kNaN, 3, 5, 5.5}), fill(GapFill::cubic));
  EXPECT_NEAR(x_of(b)[1], 1.1420454545454546, kRounding);
  EXPECT_NEAR(x_of(b)[2], 1.5454545454545454, kRounding);
  EXPECT_NEAR(x_of(b)[3], 2.1761363636363638, kRounding);
  // A straight line is reproduced exactly.
  const Clip c = prepare(one_point({0, 0.5, 1, kNaN, kNaN, 2.5, 3}), fill(GapFill::cubic));
  EXPECT_NEAR(x_of(c)[3], 1.5, kRounding);
  EXPECT_NEAR(x_of(c)[4], 2.0, kRounding);
}

TEST(PrepareGaps, CubicDoesNotOvershootAStep) {
  const Clip clip = prepare(one_point({0, 0, 0, 0, kNaN, kNaN, kNaN, 1, 1, 1}), fill(GapFill::cubic));
  const auto x = x_of(clip);
  for (std::size_t f = 1; f < x.size(); ++f) {
    EXPECT_GE(x[f], x[f - 1]) << "monotone at " << f;
    EXPECT_GE(x[f], 0.0);
    EXPECT_LE(x[f], 1.0);
  }
  EXPECT_GT(x[5], 0.0);
  EXPECT_LT(x[5], 1.0);
  EXPECT_NEAR(x[5], 0.5, kRounding);  // symmetric step: the middle of the gap is half way
}

TEST(PrepareGaps, MaxGapIsRespectedAndEndsStayGaps) {
  // 10 Hz, 0.3 s: gaps of up to 3 frames are filled; the 4-frame gap and the ends stay.
  const std::vector<double> x = {kNaN, 0, 1, kNaN, kNaN, kNaN, 5, kNaN, kNaN, kNaN, kNaN, 10, 11, kNaN};
  for (GapFill m : {GapFill::linear, GapFill::cubic}) {
    SCOPED_TRACE(to_string(m));
    const Clip clip = prepare(one_point(x), fill(m));
    const auto out = x_of(clip);
    EXPECT_TRUE(std::isnan(out[0]));
    EXPECT_FALSE(std::isnan(out[4]));
    for (std::size_t f = 7; f <= 10; ++f) EXPECT_TRUE(std::isnan(out[f])) << f;
    EXPECT_TRUE(std::isnan(out[13]));
    EXPECT_EQ(clip.status()[0], FrameStatus::missing);
    EXPECT_EQ(clip.status()[8], FrameStatus::missing);
    EXPECT_EQ(clip.status()[4], FrameStatus::valid);
    EXPECT_EQ(clip.valid_frames(), 14u - 6u);
    EXPECT_TRUE(any_warning(clip, "3 gaps (6 samples) stay missing"));
  }
  // max_gap_s = 0 and GapFill::none fill nothing.
  EXPECT_TRUE(std::isnan(x_of(prepare(one_point(x), fill(GapFill::cubic, 0.0)))[4]));
  EXPECT_TRUE(std::isnan(x_of(prepare(one_point(x), fill(GapFill::none)))[4]));
  // 0.4 s takes the 4-frame gap too.
  EXPECT_FALSE(std::isnan(x_of(prepare(one_point(x), fill(GapFill::linear, 0.4)))[8]));
}

TEST(PrepareGaps, ASampleMissingOneCoordinateIsMissingAsAWhole) {
  RawMotion raw = one_point({0, 1, 2, 3, 4});
  raw.positions[2 * 3 + 1] = kNaN;  // frame 2: y only
  const Clip clip = prepare(raw, fill(GapFill::linear));
  EXPECT_DOUBLE_EQ(clip.frame(2)[0], 2.0);
  EXPECT_DOUBLE_EQ(clip.frame(2)[1], 1.0);
  EXPECT_EQ(clip.filled_samples(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Low-pass.

PrepareOptions lowpass(double hz) {
  PrepareOptions o;
  o.lowpass_hz = hz;
  return o;
}

// RMS of x over [from, to) after removing its mean.
double rms(const std::vector<double>& x, std::size_t from, std::size_t to) {
  double mean = 0.0;
  for (std::size_t i = from; i < to; ++i) mean += x[i];
  mean /= static_cast<double>(to - from);
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += (x[i] - mean) * (x[i] - mean);
  return std::sqrt(s / static_cast<double>(to - from));
}

std::vector<double> tone(std::size_t n, double rate_hz, double hz, double amplitude = 1.0) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = amplitude * std::sin(2.0 * std::numbers::pi * hz * static_cast<double>(i) / rate_hz);
  }
  return x;
}

TEST(PrepareLowpass, DcGainIsOne) {
  const Clip clip = prepare(one_point(std::vector<double>(300, 0.731), 100.0), lowpass(6.0));
  for (double v : x_of(clip)) EXPECT_NEAR(v, 0.731, kRounding);
  // The section alone: b0 + b1 + b2 = 1 + a1 + a2.
  const detail::Biquad s = detail::zero_phase_lowpass_section(6.0, 100.0);
  EXPECT_NEAR((s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2), 1.0, kRounding);
}

TEST(PrepareLowpass, MinusThreeDecibelsAtTheCutoffAndFortyWellAbove) {
  const double rate = 200.0, cutoff = 5.0;
  const std::size_t n = 4000, from = 1000, to = 3000;  // the middle, far from the padded ends
  auto gain = [&](double hz) {
    const auto x = tone(n, rate, hz);
    const Clip clip = prepare(one_point(x, rate), lowpass(cutoff));
    return rms(x_of(clip), from, to) / rms(x, from, to);
  };
  EXPECT_NEAR(gain(cutoff), 1.0 / std::numbers::sqrt2, 0.005) << "the −3 dB point is the option";
  EXPECT_GT(gain(0.5), 0.999) << "the pass band is flat";
  EXPECT_LE(gain(40.0), 0.01) << "≥ 40 dB down at 8× the cutoff";
}

TEST(PrepareLowpass, ZeroPhaseKeepsASymmetricPulseSymmetric) {
  const std::size_t n = 401, c = 200;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double d = (static_cast<double>(i) - static_cast<double>(c)) / 6.0;
    x[i] = std::exp(-0.5 * d * d);
  }
  const auto y = x_of(prepare(one_point(x, 100.0), lowpass(4.0)));
  for (std::size_t k = 1; k < 150; ++k) EXPECT_NEAR(y[c - k], y[c + k], 1e-9) << k;
  for (std::size_t i = 0; i < n; ++i) EXPECT_LE(y[i], y[c]) << "the peak stays at the centre";
  EXPECT_LT(y[c], 1.0);  // and is smoothed
}

TEST(PrepareLowpass, EachStretchBetweenGapsSeparately) {
  // A 30 Hz ripple on a constant; each stretch begins and ends on a zero of the ripple, so that
  // the odd reflection at its ends continues it exactly and only the filter is measured.
  std::vector<double> x = tone(201, 100.0, 30.0, 0.01);
  for (double& v : x) v += 1.0;
  for (std::size_t i = 91; i < 120; ++i) x[i] = kNaN;  // 0.29 s: longer than max_gap_s
  const auto y = x_of(prepare(one_point(x, 100.0), lowpass(5.0)));
  for (std::size_t i = 91; i < 120; ++i) EXPECT_TRUE(std::isnan(y[i]));
  for (std::size_t i : {0u, 45u, 90u, 120u, 160u, 200u}) {
    EXPECT_NEAR(y[i], 1.0, 1e-4) << i << ": the ripple (0.01) is gone, the ends are not pulled";
  }
}

TEST(PrepareLowpass, CutoffMustBeBelowHalfTheRate) {
  EXPECT_THROW(prepare(one_point({0, 1, 2}, 10.0), lowpass(5.0)), OptionError);
  EXPECT_THROW(prepare(one_point({0, 1, 2}, 10.0), lowpass(-1.0)), OptionError);
  EXPECT_NO_THROW(prepare(one_point({0, 1, 2}, 10.0), lowpass(4.9)));
}

TEST(PrepareLowpass, PaddingSaturatesForACutoffFarBelowTheRate) {
  EXPECT_EQ(detail::lowpass_padding(5.0, 100.0), 60u);  // three periods of the cutoff
  // rate / cutoff beyond size_t: the most, not an out-of-range conversion; the stretch cuts it.
  EXPECT_EQ(detail::lowpass_padding(1e-300, 100.0),
            static_cast<std::size_t>(detail::kMaxLowpassPadding));
  const auto y = x_of(prepare(one_point({0.5, 1, 2, 1}, 100.0), lowpass(1e-300)));
  for (double v : y) EXPECT_TRUE(std::isfinite(v));
}

// ---------------------------------------------------------------------------------------------
// Up axis.

// A standing dancer, metres, y up, 16 points, 4 s at 50 Hz: she steps in place (one foot always
// on the floor), bobs a little, travels along x, and raises her hands above her head in turns.
constexpr std::size_t kFigurePoints = 16;
constexpr std::size_t kFigureFrames = 200;
constexpr double kFigureRate = 50.0;

std::array<double, 3> figure(std::size_t f, std::size_t j, bool jump = false) {
  const double t = static_cast<double>(f) / kFigureRate;
  const double bob = jump ? 0.25 * std::abs(std::sin(std::numbers::pi * t)) : 0.02 * std::sin(4.0 * t);
  const double raise_l = jump ? 0.0 : std::pow(std::max(0.0, std::sin(std::numbers::pi * t)), 2);
  const double raise_r = jump ? 0.0 : std::pow(std::max(0.0, -std::sin(std::numbers::pi * t)), 2);
  const double lift_l = jump ? 0.0 : 0.12 * std::max(0.0, std::sin(2.0 * std::numbers::pi * t));
  const double lift_r = jump ? 0.0 : 0.12 * std::max(0.0, -std::sin(2.0 * std::numbers::pi * t));
  const double travel = 0.3 * t;
  static constexpr std::array<std::array<double, 3>, kFigurePoints> body = {{
      {0.0, 1.75, 0.0},    // 0 head top
      {0.0, 1.55, 0.08},   // 1 face
      {0.2, 1.45, 0.0},    // 2 left shoulder
      {-0.2, 1.45, 0.0},   // 3 right shoulder
      {0.25, 1.15, 0.0},   // 4 left elbow
      {-0.25, 1.15, 0.0},  // 5 right elbow
      {0.3, 0.85, 0.05},   // 6 left hand
      {-0.3, 0.85, 0.05},  // 7 right hand
      {0.1, 0.95, 0.0},    // 8 left hip
      {-0.1, 0.95, 0.0},   // 9 right hip
      {0.1, 0.5, 0.05},    // 10 left knee
      {-0.1, 0.5, 0.05},   // 11 right knee
      {0.1, 0.08, 0.0},    // 12 left ankle
      {-0.1, 0.08, 0.0},   // 13 right ankle
      {0.1, 0.02, 0.15},   // 14 left toe
      {-0.1, 0.02, 0.15},  // 15 right toe
  }};
  std::array<double, 3> p = body[j];
  if (j <= 11) p[1] += bob;
  if (j == 6) p[1] += 1.2 * raise_l;
  if (j == 7) p[1] += 1.2 * raise_r;
  if (j == 4) p[1] += 0.6 * raise_l;
  if (j == 5) p[1] += 0.6 * raise_r;
  if (j == 10 || j == 12 || j == 14) p[1] += lift_l;
  if (j == 11 || j == 13 || j == 15) p[1] += lift_r;
  if (jump && j >= 12) p[1] += bob;
  p[0] += travel;
  return p;
}

const std::vector<std::string> kGenericNames = {"p0", "p1", "p2", "p3", "p4", "p5", "p6", "p7",
                                                "p8", "p9", "p10", "p11", "p12", "p13", "p14", "p15"};
const std::vector<std::string> kBodyNames = {"Head", "Nose", "LShoulder", "RShoulder", "LElbow", "RElbow",
                                             "LeftHand", "RightHand", "LHip", "RHip", "LKnee", "RKnee",
                                             "LAnkle", "RAnkle", "LeftToe", "RightToe"};

// A proper rotation taking the y-up figure to a file whose up axis is `up` (independent of
// prepare's own maps: cyclic permutations and half turns).
std::array<double, 3> to_file(const std::array<double, 3>& p, UpAxis up) {
  const double x = p[0], y = p[1], z = p[2];
  switch (up) {
    case UpAxis::y: return {x, y, z};
    case UpAxis::z: return {z, x, y};        // file z = up
    case UpAxis::x: return {y, z, x};        // file x = up
    case UpAxis::minus_y: return {-x, -y, z};  // half turn about z
    case UpAxis::minus_z: return {x, z, -y};
    case UpAxis::minus_x: return {-y, x, z};
  }
  return p;
}

RawMotion figure_in(UpAxis file_up, UpAxis stated, bool stated_flag,
                    const std::vector<std::string>& names = kGenericNames, bool jump = false) {
  RawMotion raw;
  raw.source = "figure";
  raw.format = "test";
  raw.rate_hz = kFigureRate;
  raw.frames = kFigureFrames;
  raw.names = names;
  raw.up_axis = stated;
  raw.up_axis_stated = stated_flag;
  for (std::size_t f = 0; f < kFigureFrames; ++f) {
    for (std::size_t j = 0; j < kFigurePoints; ++j) {
      const auto q = to_file(figure(f, j, jump), file_up);
      raw.positions.insert(raw.positions.end(), q.begin(), q.end());
    }
  }
  return raw;
}

// The prepared figure equals the original up to a rotation about the vertical: heights equal,
// and the signed volume of four points (handedness) too.
void expect_upright(const Clip& clip, bool jump = false) {
  for (std::size_t f : {0u, 37u, 150u}) {
    for (std::size_t j = 0; j < kFigurePoints; ++j) {
      EXPECT_NEAR(clip.frame(f)[j * 3 + 1], figure(f, j, jump)[1], kRounding) << f << " " << j;
    }
    auto volume = [](const std::array<std::array<double, 3>, 4>& q) {
      std::array<double, 3> a{}, b{}, c{};
      for (std::size_t k = 0; k < 3; ++k) {
        a[k] = q[1][k] - q[0][k];
        b[k] = q[2][k] - q[0][k];
        c[k] = q[3][k] - q[0][k];
      }
      return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
             a[2] * (b[0] * c[1] - b[1] * c[0]);
    };
    std::array<std::array<double, 3>, 4> before{}, after{};
    const std::size_t pts[4] = {0, 2, 14, 9};
    for (std::size_t i = 0; i < 4; ++i) {
      before[i] = figure(f, pts[i], jump);
      for (std::size_t k = 0; k < 3; ++k) after[i][k] = clip.frame(f)[pts[i] * 3 + k];
    }
    EXPECT_NEAR(volume(after), volume(before), kRounding) << "a proper rotation keeps handedness";
  }
}

TEST(PrepareUpAxis, StatedAxesOfAStandingFigure) {
  for (UpAxis up : {UpAxis::y, UpAxis::z, UpAxis::x, UpAxis::minus_y, UpAxis::minus_z, UpAxis::minus_x}) {
    SCOPED_TRACE(to_string(up));
    const Clip clip = prepare(figure_in(up, up, true));
    EXPECT_EQ(clip.up_axis(), up);
    EXPECT_FALSE(clip.up_axis_detected()) << "the data agrees with the file";
    EXPECT_FALSE(any_warning(clip, "up axis"));
    expect_upright(clip);
  }
}

TEST(PrepareUpAxis, DetectedWhenTheFileSaysNothing) {
  for (UpAxis up : {UpAxis::z, UpAxis::minus_y, UpAxis::x, UpAxis::minus_z, UpAxis::minus_x, UpAxis::y}) {
    SCOPED_TRACE(to_string(up));
    const Clip clip = prepare(figure_in(up, UpAxis::y, false));
    EXPECT_EQ(clip.up_axis(), up);
    EXPECT_TRUE(clip.up_axis_detected());
    EXPECT_EQ(any_warning(clip, "up axis"), up != UpAxis::y) << "a warning only when it is not y";
    expect_upright(clip);
  }
}

TEST(PrepareUpAxis, AWrongStatedAxisIsOverriddenWithAWarning) {
  const Clip clip = prepare(figure_in(UpAxis::z, UpAxis::y, true));  // Vicon z-up data, file says y
  EXPECT_EQ(clip.up_axis(), UpAxis::z);
  EXPECT_TRUE(clip.up_axis_detected());
  EXPECT_TRUE(any_warning(clip, "the file says y up, but the data shows z up"));
  expect_upright(clip);
  // Upside down (the file's y points down, as in image coordinates): −y.
  const Clip down = prepare(figure_in(UpAxis::minus_y, UpAxis::y, true));
  EXPECT_EQ(down.up_axis(), UpAxis::minus_y);
  expect_upright(down);
}

TEST(PrepareUpAxis, TheOptionAndDetectionOffWin) {
  PrepareOptions o;
  o.up_axis = UpAxis::z;
  const Clip forced = prepare(figure_in(UpAxis::z, UpAxis::x, true), o);
  EXPECT_EQ(forced.up_axis(), UpAxis::z);
  EXPECT_FALSE(forced.up_axis_detected());
  expect_upright(forced);
  PrepareOptions trust;
  trust.detect_up_axis = false;
  const Clip trusted = prepare(figure_in(UpAxis::z, UpAxis::y, true), trust);
  EXPECT_EQ(trusted.up_axis(), UpAxis::y);
  EXPECT_FALSE(any_warning(trusted, "up axis"));
}

TEST(PrepareUpAxis, HeadAndFeetByNameDecideWhenTheFloorCannot) {
  // The figure jumps: both ends move alike, the floor side is unclear.
  const auto ev_raw = figure_in(UpAxis::minus_z, UpAxis::y, false, kGenericNames, true);
  const auto ev = detail::detect_up_axis(ev_raw.positions, ev_raw.frames, kFigurePoints);
  ASSERT_TRUE(ev.long_axis.has_value());
  EXPECT_EQ(*ev.long_axis, 2u);
  EXPECT_FALSE(ev.floor_clear);
  // With names (Head, LeftToe, …) the sign is found.
  const Clip named = prepare(figure_in(UpAxis::minus_z, UpAxis::y, false, kBodyNames, true));
  EXPECT_EQ(named.up_axis(), UpAxis::minus_z);
  expect_upright(named, true);
  // Without: the long axis is used with a + sign, and the warning says the sign is a guess.
  const Clip unnamed = prepare(figure_in(UpAxis::minus_z, UpAxis::y, false, kGenericNames, true));
  EXPECT_EQ(unnamed.up_axis(), UpAxis::z);
  EXPECT_TRUE(any_warning(unnamed, "the sign is a guess"));
  // A file that states z keeps it when the data cannot tell the sign.
  const Clip stated = prepare(figure_in(UpAxis::z, UpAxis::z, true, kGenericNames, true));
  EXPECT_EQ(stated.up_axis(), UpAxis::z);
  EXPECT_FALSE(stated.up_axis_detected());
}

// Issue 23, item 2: a marker set that is not a whole body does not override the axis its file
// states. The figure's lower body (hips to toes, 0.95 m) and four virtual points a model puts at
// the feet, jittering by a centimetre: the low end moves more than the hips, a floor at the top.
RawMotion lower_body_with_jitter(UpAxis file_up, UpAxis stated, bool stated_flag) {
  RawMotion raw = figure_in(file_up, stated, stated_flag);
  std::mt19937_64 rng(23);
  std::normal_distribution<double> jitter(0.0, 0.01);
  RawMotion out = raw;
  out.names.clear();
  out.positions.clear();
  for (std::size_t j = 8; j < kFigurePoints; ++j) out.names.push_back(raw.names[j]);
  for (std::size_t k = 0; k < 4; ++k) out.names.push_back("v" + std::to_string(k));
  for (std::size_t f = 0; f < kFigureFrames; ++f) {
    const double* p = raw.positions.data() + f * kFigurePoints * 3;
    out.positions.insert(out.positions.end(), p + 8 * 3, p + kFigurePoints * 3);
    for (std::size_t k = 0; k < 4; ++k) {
      auto q = figure(f, 12 + k, false);  // ankles and toes
      q[1] -= 0.03;
      for (double& c : q) c += jitter(rng);
      const auto t = to_file(q, file_up);
      out.positions.insert(out.positions.end(), t.begin(), t.end());
    }
  }
  return out;
}

TEST(PrepareUpAxis, AStatedAxisStandsAgainstALowerBody) {
  const RawMotion raw = lower_body_with_jitter(UpAxis::z, UpAxis::z, true);
  const auto ev = detail::detect_up_axis(raw.positions, raw.frames, raw.names.size());
  ASSERT_TRUE(ev.up.has_value());
  EXPECT_EQ(*ev.up, UpAxis::minus_z) << "the floor test alone is fooled";
  const Clip clip = prepare(raw);
  EXPECT_EQ(clip.up_axis(), UpAxis::z);
  EXPECT_FALSE(clip.up_axis_detected());
  EXPECT_TRUE(any_warning(clip, "less than a whole body's 1.2 m: using z"));
  std::vector<std::string> warnings;
  EXPECT_EQ(choose_up_axis(raw, std::nullopt, warnings), UpAxis::z) << "convert --y-up decides alike";
  // A whole body still overrides a wrong statement (AWrongStatedAxisIsOverriddenWithAWarning).
}

// The shared captures cut down to marker sets without a head. Each file's stated axis must stand:
// none of these sets is evidence against it.
RawMotion keep_points(const RawMotion& raw, const std::vector<std::string>& names) {
  RawMotion out = raw;
  out.names.clear();
  out.positions.clear();
  std::vector<std::size_t> idx;
  for (const auto& n : names) {
    const auto it = std::find(raw.names.begin(), raw.names.end(), n);
    EXPECT_NE(it, raw.names.end()) << n;
    if (it == raw.names.end()) continue;
    idx.push_back(static_cast<std::size_t>(it - raw.names.begin()));
    out.names.push_back(n);
  }
  const std::size_t points = raw.names.size();
  for (std::size_t f = 0; f < raw.frames; ++f) {
    for (std::size_t i : idx) {
      const double* p = raw.positions.data() + (f * points + i) * 3;
      out.positions.insert(out.positions.end(), p, p + 3);
    }
  }
  return out;
}

TEST(PrepareShared, MarkerSetsWithoutAHeadKeepTheStatedUpAxis) {
  KEYPOSE_REQUIRE_SHARED(c3d, "motion/c3d");
  const auto read = [&](const char* f) { return io::read_c3d((c3d / f).string()); };
  struct Case {
    const char* what;
    RawMotion raw;
    UpAxis stated;
  };
  std::vector<Case> cases;
  // Plug-in Gait lower body, z up and saying so: pelvis, knees, ankles, heels and the model's foot
  // points (pyCGM2), which jitter near the floor. Before issue 23 it came out −z up.
  const RawMotion gait = read("c3dorg_s00_vicon_pyCGM2_Walking01.c3d");
  cases.push_back({"lower body (pyCGM2)",
                   keep_points(gait, {"LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK",
                                      "LHEE", "RHEE", "LFOOT_CGM_2.4O", "LFOOT_CGM_2.4L", "LFOOT_CGM_2.4P",
                                      "RFOOT_CGM_2.4O", "RFOOT_CGM_2.4L", "RFOOT_CGM_2.4P"}),
                   UpAxis::z});
  // Xsens, z up and saying so: the upper body and the hands alone.
  const RawMotion xsens = read("c3dorg_s34_xsens_Basketball.c3d");
  std::vector<std::string> upper, hands;
  for (const auto& n : xsens.names) {
    static const char* kLower[] = {"Hip", "ASI", "CSI", "Ischial", "Sacrum", "L5", "L3", "Trochanter", "Knee",
                                   "Malleolus", "Tibial", "Heel", "Metatarsal", "Pivot", "Toe"};
    if (std::none_of(std::begin(kLower), std::end(kLower), [&](const char* k) { return n.find(k) != std::string::npos; })) {
      upper.push_back(n);
    }
    if (n.find("Hand") != std::string::npos || n.find("Pinky") != std::string::npos ||
        n.find("Styloid") != std::string::npos) {
      hands.push_back(n);
    }
  }
  cases.push_back({"upper body (Xsens)", keep_points(xsens, upper), UpAxis::z});
  cases.push_back({"hands (Xsens)", keep_points(xsens, hands), UpAxis::z});
  // ART says y; its whole body is z up (c3dorg_s37 in docs/formats.md). Its upper body and its
  // hands and forearms have a long axis x but no floor: before issue 23 they came out x up, a
  // guessed sign against the file.
  const RawMotion art = read("c3dorg_s37_ART-Human_real.c3d");
  std::vector<std::string> art_upper, art_hands;
  for (const auto& n : art.names) {
    const bool lower = n.starts_with("PELV") || n.starts_with("LLSP") || n.find("ULE") != std::string::npos ||
                       n.find("LLE") != std::string::npos || n.find("FOO") != std::string::npos;
    if (!lower) art_upper.push_back(n);
    if (n.find("HAN") != std::string::npos || n.find("LAR") != std::string::npos) art_hands.push_back(n);
  }
  cases.push_back({"upper body (ART)", keep_points(art, art_upper), UpAxis::y});
  cases.push_back({"hands and forearms (ART)", keep_points(art, art_hands), UpAxis::y});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    ASSERT_GE(c.raw.names.size(), detail::kUpAxisMinPoints) << "enough points for the detection to look";
    ASSERT_TRUE(c.raw.up_axis_stated);
    ASSERT_EQ(c.raw.up_axis, c.stated);
    const Clip clip = prepare(c.raw);
    EXPECT_EQ(clip.up_axis(), c.stated);
    EXPECT_FALSE(clip.up_axis_detected());
    std::vector<std::string> warnings;
    EXPECT_EQ(choose_up_axis(c.raw, std::nullopt, warnings), c.stated) << "convert --y-up";
  }
  // The whole ART body still overrides its file (overwhelming: 1.49 m long, a clear floor).
  EXPECT_EQ(prepare(art).up_axis(), UpAxis::z);
}

// Real captures: OpenSim and Pose2Sim TRC (y up by convention, not stated) and a dance folder
// (y up, stated). Detection must confirm both, and find the pelvis and hips by name in the TRCs.
TEST(PrepareShared, RealCapturesAreConfirmedUpright) {
  KEYPOSE_REQUIRE_SHARED(trc, "motion/trc");
  const struct {
    const char* file;
    std::vector<std::string> centre;
    std::array<const char*, 2> heading;
  } cases[] = {
      {"opensim_gait2354_subject01_walk1.trc", {"L.ASIS", "R.ASIS", "V.Sacral"}, {"L.ASIS", "R.ASIS"}},
      // Running: both feet leave the floor; the head and feet found by name give the sign.
      {"opensim_hamner_subject02_running.trc", {"L.ASIS", "R.ASIS", "V.Sacral"}, {"L.ASIS", "R.ASIS"}},
      {"pose2sim_BalancingTrial_0-100.trc", {"LHip", "RHip"}, {"LHip", "RHip"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const Clip clip = prepare(io::read_trc((trc / c.file).string()));
    EXPECT_EQ(clip.up_axis(), UpAxis::y);
    EXPECT_TRUE(clip.up_axis_detected());
    EXPECT_FALSE(any_warning(clip, "up axis"));
    EXPECT_EQ(centre_names_of(clip), c.centre);
    ASSERT_TRUE(clip.heading_pair().has_value());
    EXPECT_EQ(clip.names()[(*clip.heading_pair())[0]], c.heading[0]);
    EXPECT_EQ(clip.names()[(*clip.heading_pair())[1]], c.heading[1]);
    EXPECT_EQ(clip.valid_frames(), clip.frames());
  }
  KEYPOSE_REQUIRE_SHARED(dance, "dance/DANCE_R_2");
  const Clip folder = prepare(io::read_dance_folder(dance.string()));
  EXPECT_EQ(folder.up_axis(), UpAxis::y);
  EXPECT_FALSE(folder.up_axis_detected()) << "stated, and confirmed";
  EXPECT_FALSE(any_warning(folder, "up axis"));
}

TEST(PrepareUpAxis, NoBodyNoDetection) {
  // A still cube of 8 corners: no long axis. The stated axis stands; an assumed one is said.
  RawMotion raw;
  raw.source = "cube";
  raw.rate_hz = 10;
  raw.frames = 5;
  for (std::size_t j = 0; j < 8; ++j) raw.names.push_back("c" + std::to_string(j));
  for (std::size_t f = 0; f < 5; ++f) {
    for (std::size_t j = 0; j < 8; ++j) {
      raw.positions.push_back(static_cast<double>(j & 1) + 1e-3 * static_cast<double>(f));
      raw.positions.push_back(static_cast<double>((j >> 1) & 1));
      raw.positions.push_back(static_cast<double>((j >> 2) & 1));
    }
  }
  raw.up_axis = UpAxis::z;
  EXPECT_EQ(prepare(raw).up_axis(), UpAxis::z);
  raw.up_axis_stated = false;
  const Clip assumed = prepare(raw);
  EXPECT_EQ(assumed.up_axis(), UpAxis::z);
  EXPECT_FALSE(assumed.up_axis_detected());
  EXPECT_TRUE(any_warning(assumed, "does not show it"));
}

TEST(PrepareUpAxis, EveryAxisMapsUpOntoYByAProperRotation) {
  for (UpAxis up : {UpAxis::x, UpAxis::y, UpAxis::z, UpAxis::minus_x, UpAxis::minus_y, UpAxis::minus_z}) {
    SCOPED_TRACE(to_string(up));
    std::vector<double> e = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // the file's unit vectors
    detail::rotate_to_y_up(e, up);
    const std::size_t a = detail::axis_index(up);
    EXPECT_EQ(e[a * 3 + 1], detail::axis_sign(up)) << "the file's up direction lands on +y";
    const double det = e[0] * (e[4] * e[8] - e[5] * e[7]) - e[1] * (e[3] * e[8] - e[5] * e[6]) +
                       e[2] * (e[3] * e[7] - e[4] * e[6]);
    EXPECT_EQ(det, 1.0);
  }
  EXPECT_EQ(parse_up_axis("-Z"), UpAxis::minus_z);
  EXPECT_EQ(parse_up_axis("+x"), UpAxis::x);
  EXPECT_EQ(std::string(to_string(UpAxis::minus_y)), "-y");
  EXPECT_THROW(parse_up_axis("up"), OptionError);
}

// ---------------------------------------------------------------------------------------------
// Unseen points, body centre, heading.

RawMotion named_points(const std::vector<std::string>& names, std::size_t frames = 6) {
  RawMotion raw;
  raw.source = "named";
  raw.format = "test";
  raw.rate_hz = 10;
  raw.frames = frames;
  raw.names = names;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t j = 0; j < names.size(); ++j) {
      raw.positions.push_back(static_cast<double>(j) + 0.01 * static_cast<double>(f));
      raw.positions.push_back(0.1 * static_cast<double>(j));
      raw.positions.push_back(0.05 * static_cast<double>(f * j));
    }
  }
  return raw;
}

TEST(PrepareUnseen, DroppedWithTheirIndicesRemapped) {
  RawMotion raw = named_points({"a", "ghost1", "b", "ghost2", "c"});
  for (std::size_t f = 0; f < raw.frames; ++f) {
    for (std::size_t j : {1u, 3u}) {
      for (std::size_t k = 0; k < 3; ++k) raw.positions[(f * 5 + j) * 3 + k] = kNaN;
    }
  }
  raw.bones = {Bone{{0, 0}, {2, 2}}, Bone{{2, 2}, {3, 3}}, Bone{{0, 4}, {4, 4}}};
  raw.centre_points = {0, 2, 3};
  raw.heading_pair = std::array<std::size_t, 2>{2, 4};
  const Clip clip = prepare(raw);
  EXPECT_EQ(clip.names(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(clip.markers(), 3u);
  EXPECT_EQ(clip.dropped_points(), (std::vector<std::string>{"ghost1", "ghost2"}));
  EXPECT_EQ(clip.bones(), (std::vector<Bone>{Bone{{0, 0}, {1, 1}}, Bone{{0, 2}, {2, 2}}}));
  EXPECT_EQ(clip.centre_markers(), (std::vector<std::size_t>{0, 1}));
  ASSERT_TRUE(clip.heading_pair().has_value());
  EXPECT_EQ(*clip.heading_pair(), (std::array<std::size_t, 2>{1, 2}));
  EXPECT_EQ(clip.valid_frames(), raw.frames);
  EXPECT_DOUBLE_EQ(clip.frame(3)[2 * 3], 4.0 + 0.03);  // c of frame 3
  EXPECT_TRUE(any_warning(clip, "ghost1, ghost2"));
  // Kept when asked: then every frame misses them.
  PrepareOptions keep;
  keep.drop_unseen = false;
  const Clip kept = prepare(raw, keep);
  EXPECT_EQ(kept.markers(), 5u);
  EXPECT_EQ(kept.valid_frames(), 0u);
  // A point never seen cannot be named as the centre.
  PrepareOptions ghost;
  ghost.centre_names = {"ghost1"};
  try {
    (void)prepare(raw, ghost);
    ADD_FAILURE();
  } catch (const OptionError& e) {
    EXPECT_THAT(e.what(), HasSubstr("ghost1"));
    EXPECT_THAT(e.what(), HasSubstr("missing in every frame"));
  }
}

TEST(PrepareCentre, FoundByNames) {
  const struct {
    std::vector<std::string> names;
    std::vector<std::string> centre;
    std::vector<std::string> heading;  // empty: none
  } cases[] = {
      {{"vsk:LFHD", "vsk:LASI", "vsk:RASI", "vsk:LPSI", "vsk:RPSI", "vsk:LTOE"},
       {"vsk:LASI", "vsk:RASI", "vsk:LPSI", "vsk:RPSI"}, {"vsk:LASI", "vsk:RASI"}},
      {{"R.ASIS", "L.ASIS", "V.Sacral", "Top.Head"}, {"L.ASIS", "R.ASIS", "V.Sacral"}, {"L.ASIS", "R.ASIS"}},
      {{"LFWT", "RFWT", "LBWT", "RBWT", "LKNE"}, {"LFWT", "RFWT", "LBWT", "RBWT"}, {"LFWT", "RFWT"}},
      {{"Hips", "Spine", "LeftUpLeg", "RightUpLeg"}, {"Hips"}, {"LeftUpLeg", "RightUpLeg"}},
      {{"mixamorig:Hips", "mixamorig:Head"}, {"mixamorig:Hips"}, {}},
      {{"root", "lhipjoint", "rhipjoint", "lfemur"}, {"root"}, {"lhipjoint", "rhipjoint"}},
      {{"Nose", "LHip", "RHip", "LKnee"}, {"LHip", "RHip"}, {"LHip", "RHip"}},
      {{"left_head", "left_waist", "right_waist"}, {"left_waist", "right_waist"}, {"left_waist", "right_waist"}},
      {{"L_ASIS", "R_ASIS", "SACRUM", "L_HEEL"}, {"L_ASIS", "R_ASIS", "SACRUM"}, {"L_ASIS", "R_ASIS"}},  // Qualisys
      {{"pHipOrigin", "pRightASI", "pLeftASI", "pSacrum"}, {"pLeftASI", "pRightASI", "pSacrum"},
       {"pLeftASI", "pRightASI"}},                                                                      // Xsens
      {{"HEAD", "PELV", "PELVY", "LFOO"}, {"PELV"}, {}},                                                // ART
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.names.front());
    const Clip clip = prepare(named_points(c.names));
    EXPECT_EQ(centre_names_of(clip), c.centre);
    EXPECT_FALSE(any_warning(clip, "centroid"));
    if (c.heading.empty()) {
      EXPECT_FALSE(clip.heading_pair().has_value());
    } else {
      ASSERT_TRUE(clip.heading_pair().has_value());
      EXPECT_EQ(clip.names()[(*clip.heading_pair())[0]], c.heading[0]);
      EXPECT_EQ(clip.names()[(*clip.heading_pair())[1]], c.heading[1]);
    }
  }
  // Nothing recognisable: the centroid, with a warning, and no heading pair.
  const Clip none = prepare(named_points({"p", "q", "r"}));
  EXPECT_EQ(none.centre_markers(), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(any_warning(none, "centroid"));
  EXPECT_FALSE(none.heading_pair().has_value());
}

TEST(PrepareCentre, OptionsThenReaderThenNames) {
  RawMotion raw = named_points({"LASI", "RASI", "Spine", "LKNE", "RKNE"});
  raw.centre_points = {2};
  raw.heading_pair = std::array<std::size_t, 2>{3, 4};
  const Clip reader = prepare(raw);
  EXPECT_EQ(centre_names_of(reader), (std::vector<std::string>{"Spine"}));
  EXPECT_EQ(*reader.heading_pair(), (std::array<std::size_t, 2>{3, 4}));
  PrepareOptions o;
  o.centre_names = {"lasi", "RASI"};  // case aside
  o.heading_names = {"RKNE", "LKNE"};
  const Clip opt = prepare(raw, o);
  EXPECT_EQ(centre_names_of(opt), (std::vector<std::string>{"LASI", "RASI"}));
  EXPECT_EQ(*opt.heading_pair(), (std::array<std::size_t, 2>{4, 3}));
  EXPECT_NEAR(opt.centre(2)[0], 0.5 + 0.02, kRounding);

  PrepareOptions bad;
  bad.centre_names = {"LASI", "Pelvis"};
  try {
    (void)prepare(raw, bad);
    ADD_FAILURE();
  } catch (const OptionError& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"Pelvis\""));
    EXPECT_THAT(e.what(), HasSubstr("named"));  // the source
    EXPECT_THAT(e.what(), HasSubstr("LASI, RASI, Spine"));
  }
  PrepareOptions one;
  one.heading_names = {"LASI"};
  EXPECT_THROW(prepare(raw, one), OptionError);
  PrepareOptions same;
  same.heading_names = {"LASI", "LASI"};
  EXPECT_THROW(prepare(raw, same), OptionError);
  PrepareOptions unknown;
  unknown.heading_names = {"LASI", "Nope"};
  EXPECT_THROW(prepare(raw, unknown), OptionError);
}

// ---------------------------------------------------------------------------------------------
// Frozen runs are judged on the data as stored, before filling and filtering change it.

TEST(PrepareFrozen, DetectedOnTheRawData) {
  std::vector<double> x(60);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.3 * static_cast<double>(i));
  for (std::size_t i = 21; i <= 25; ++i) x[i] = x[20];  // frames 20–25 repeat bit for bit
  x[40] = kNaN;                                         // a gap that gets filled
  PrepareOptions o;
  o.lowpass_hz = 2.0;  // smooths the frozen run into non-identical values
  const Clip clip = prepare(one_point(x, 10.0), o);
  for (std::size_t f = 20; f <= 25; ++f) EXPECT_EQ(clip.status()[f], FrameStatus::frozen) << f;
  EXPECT_EQ(clip.status()[19], FrameStatus::valid);
  EXPECT_EQ(clip.status()[26], FrameStatus::valid);
  EXPECT_EQ(clip.status()[40], FrameStatus::valid) << "filled";
  EXPECT_NE(clip.frame(21)[0], clip.frame(22)[0]) << "the filter did change the run";
  EXPECT_EQ(clip.valid_frames(), 60u - 6u);
}

// Issue 23, item 9: the reader's own flags (a dance folder's stream frozen on its own) were counted
// whatever frozen_min_frames said: runs of 2 always.
TEST(PrepareFrozen, TheReadersFlagsCountByTheSameLength) {
  std::vector<double> x(60);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.3 * static_cast<double>(i));
  RawMotion raw = one_point(x, 10.0);
  raw.reader_frozen.assign(60, 0);
  for (std::size_t f = 30; f <= 34; ++f) raw.reader_frozen[f] = 1;  // a run of 5
  raw.reader_frozen[50] = 1;                                        // and one of 1
  const auto frozen_with = [&](std::size_t min_frames) {
    PrepareOptions o;
    o.frozen_min_frames = min_frames;
    const Clip clip = prepare(raw, o);
    std::vector<std::size_t> out;
    for (std::size_t f = 0; f < clip.frames(); ++f) {
      if (clip.status()[f] == FrameStatus::frozen) out.push_back(f);
    }
    return out;
  };
  EXPECT_EQ(frozen_with(2), (std::vector<std::size_t>{30, 31, 32, 33, 34}));
  EXPECT_EQ(frozen_with(5), (std::vector<std::size_t>{30, 31, 32, 33, 34}));
  EXPECT_TRUE(frozen_with(6).empty());
  EXPECT_TRUE(frozen_with(1000).empty());
  EXPECT_TRUE(frozen_with(0).empty()) << "0 turns the check off";
}

TEST(PrepareShared, FrozenMinFramesAppliesToADanceFolder) {
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_C_4");
  const RawMotion raw = io::read_dance_folder(dir.string());
  EXPECT_EQ(prepare(raw).frames() - prepare(raw).valid_frames(), 1459u - 1422u + 1u) << "the default, 2";
  PrepareOptions o;
  o.frozen_min_frames = 1000;  // DANCE_C_4's longest frozen run is 38 frames (1422–1459)
  const Clip clip = prepare(raw, o);
  EXPECT_EQ(clip.valid_frames(), clip.frames());
  EXPECT_TRUE(clip.valid(1430));
}

TEST(PrepareOptionsValidate, Ranges) {
  PrepareOptions o;
  EXPECT_NO_THROW(o.validate());
  o.max_gap_s = -0.1;
  EXPECT_THROW(o.validate(), OptionError);
  o.max_gap_s = 10.5;
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.lowpass_hz = std::nan("");
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.centre_names = {""};
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.heading_names = {"a", "b", "c"};
  EXPECT_THROW(o.validate(), OptionError);
  EXPECT_EQ(parse_gap_fill("Linear"), GapFill::linear);
  EXPECT_THROW(parse_gap_fill("spline"), OptionError);
}

}  // namespace
}  // namespace keypose::motion
