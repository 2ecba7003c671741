// resample_bvh: the document at other times, rotations as quaternions (squad), translations
// cubic; and the rotation channels ↔ rotation conversions it rests on.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "io/bvh_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;

/// Resampling at the source frames gives the source back: quaternion ↔ angle arithmetic only.
constexpr double kIdentityTolerance_m = 1e-9;
/// Angles recovered from their rotation: a few ulps of π, in degrees.
constexpr double kAngleTolerance_deg = 1e-9;
/// Angle between two rotations computed in different ways (radians).
constexpr double kRotationTolerance_rad = 1e-9;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Order {
  const char* name;
  std::array<int, 3> axes;
};
constexpr std::array<Order, 6> kOrders = {{{"XYZ", {0, 1, 2}},
                                           {"XZY", {0, 2, 1}},
                                           {"YXZ", {1, 0, 2}},
                                           {"YZX", {1, 2, 0}},
                                           {"ZXY", {2, 0, 1}},
                                           {"ZYX", {2, 1, 0}}}};

double max_difference(const motion::RawMotion& a, const motion::RawMotion& b) {
  EXPECT_EQ(a.positions.size(), b.positions.size());
  double d = 0.0;
  for (std::size_t k = 0; k < std::min(a.positions.size(), b.positions.size()); ++k) {
    d = std::max(d, std::abs(a.positions[k] - b.positions[k]));
  }
  return d;
}

std::vector<double> source_times(std::size_t frames, double frame_time_s) {
  std::vector<double> t;
  for (std::size_t i = 0; i < frames; ++i) t.push_back(static_cast<double>(i) * frame_time_s);
  return t;
}

/// A root with position channels and rotation channels in `order`, an End Site 10 units up.
BvhDocument one_joint(const Order& order, const std::vector<Quaterniond>& rotations) {
  BvhDocument doc;
  BvhJoint root{"Root", -1, false, {0, 0, 0},
                {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position}};
  for (const int a : order.axes) root.channels.push_back(static_cast<BvhChannel>(3 + a));
  doc.joints.push_back(root);
  doc.joints.push_back(BvhJoint{"Root_end", 0, true, {3, 10, -2}, {}});
  doc.frame_time_s = 0.04;
  std::array<double, 3> previous{};
  for (std::size_t f = 0; f < rotations.size(); ++f) {
    std::array<double, 3> angles{};
    detail::channel_angles(rotations[f].toRotationMatrix(), order.axes.data(), 3, previous.data(),
                           angles.data());
    previous = angles;
    const std::array<double, 3> p = {1.0 * static_cast<double>(f), 2.0, -0.5 * static_cast<double>(f * f)};
    doc.values.insert(doc.values.end(), p.begin(), p.end());
    doc.values.insert(doc.values.end(), angles.begin(), angles.end());
  }
  doc.frames = rotations.size();
  return doc;
}

Quaterniond rotation_of_frame(const BvhDocument& doc, std::size_t f, const Order& order) {
  const std::size_t n = doc.channel_count();
  return detail::channel_rotation(order.axes.data(), doc.values.data() + f * n + 3, 3);
}

class BvhResampleOrder : public ::testing::TestWithParam<Order> {};

TEST_P(BvhResampleOrder, ChannelAnglesGiveTheRotationBack) {
  const Order order = GetParam();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-179.0, 179.0);
  for (int trial = 0; trial < 200; ++trial) {
    const std::array<double, 3> a = {angle(rng), angle(rng) / 2.0, angle(rng)};
    const Quaterniond q = detail::channel_rotation(order.axes.data(), a.data(), 3);
    std::array<double, 3> out{};
    detail::channel_angles(q.toRotationMatrix(), order.axes.data(), 3, a.data(), out.data());
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(out[k], a[k], kAngleTolerance_deg) << trial;
    // Against a reference 360° away, each angle moves by the turn.
    const std::array<double, 3> far = {a[0] + 360.0, a[1] - 720.0, a[2] + 360.0};
    detail::channel_angles(q.toRotationMatrix(), order.axes.data(), 3, far.data(), out.data());
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(out[k], far[k], kAngleTolerance_deg) << trial;
  }
}

TEST_P(BvhResampleOrder, GimbalLockKeepsTheFirstAngleAndTheRotation) {
  const Order order = GetParam();
  const std::array<double, 3> a = {30.0, 90.0, -40.0};
  const Quaterniond q = detail::channel_rotation(order.axes.data(), a.data(), 3);
  const std::array<double, 3> reference = {55.0, 80.0, 0.0};
  std::array<double, 3> out{};
  detail::channel_angles(q.toRotationMatrix(), order.axes.data(), 3, reference.data(), out.data());
  EXPECT_EQ(out[0], 55.0);
  EXPECT_NEAR(out[1], 90.0, 1e-6);
  const Quaterniond back = detail::channel_rotation(order.axes.data(), out.data(), 3);
  EXPECT_LT(back.angularDistance(q), 1e-7);
}

TEST_P(BvhResampleOrder, AtTheSourceTimesTheDocumentComesBack) {
  const Order order = GetParam();
  std::vector<Quaterniond> r;
  for (int f = 0; f < 9; ++f) {
    r.emplace_back(AngleAxisd(0.7 * f, Vector3d(1, -2, 0.5).normalized()) *
                   AngleAxisd(0.3 * f * f, Vector3d::UnitY()));
  }
  const BvhDocument doc = one_joint(order, r);
  const BvhDocument out = resample_bvh(doc, source_times(doc.frames, doc.frame_time_s), doc.frame_time_s);
  EXPECT_EQ(out.frames, doc.frames);
  EXPECT_LE(max_difference(bvh_motion(doc), bvh_motion(out)), kIdentityTolerance_m);
  for (std::size_t k = 0; k < doc.values.size(); ++k) {
    EXPECT_NEAR(out.values[k], doc.values[k], kAngleTolerance_deg) << k;
  }
}

TEST_P(BvhResampleOrder, HalfWayIsTheGeodesicHalfWayNotTheEulerMean) {
  const Order order = GetParam();
  // A large rotation at a constant rate: 50° per frame about a tilted axis.
  const Vector3d axis = Vector3d(1, 2, 3).normalized();
  std::vector<Quaterniond> r;
  for (int f = 0; f < 5; ++f) r.emplace_back(AngleAxisd(50.0 * kDeg * f, axis));
  const BvhDocument doc = one_joint(order, r);
  const BvhDocument out = resample_bvh(doc, {1.5 * doc.frame_time_s}, doc.frame_time_s);
  ASSERT_EQ(out.frames, 1u);
  const Quaterniond expected(AngleAxisd(75.0 * kDeg, axis));
  EXPECT_LT(rotation_of_frame(out, 0, order).angularDistance(expected), kRotationTolerance_rad);
  // The Euler mean of the two keys is another rotation, far off: the test tells them apart.
  std::array<double, 3> mean{};
  for (std::size_t k = 0; k < 3; ++k) mean[k] = 0.5 * (doc.values[1 * 6 + 3 + k] + doc.values[2 * 6 + 3 + k]);
  const Quaterniond euler_mean = detail::channel_rotation(order.axes.data(), mean.data(), 3);
  EXPECT_GT(euler_mean.angularDistance(expected), 2.0 * kDeg);
  // Position channels: the cubic (x = f is a line, z = −f²/2 a parabola, both exact inside).
  EXPECT_NEAR(out.values[0], 1.5, 1e-12);
  EXPECT_NEAR(out.values[2], -0.5 * 2.25, 1e-12);
}

TEST_P(BvhResampleOrder, NoAngleJumpsWhileSpinning) {
  const Order order = GetParam();
  // Three whole turns about a tilted axis, 37° per frame; the source's angles jump at ±180°
  // (each taken nearest 0, as many files write them).
  const Vector3d axis = Vector3d(0.3, 1.0, -0.6).normalized();
  BvhDocument doc = one_joint(order, {Quaterniond::Identity()});
  doc.values.clear();
  const std::size_t frames = 30;
  for (std::size_t f = 0; f < frames; ++f) {
    const Quaterniond q(AngleAxisd(37.0 * kDeg * static_cast<double>(f), axis));
    const std::array<double, 3> zero{};
    std::array<double, 3> a{};
    detail::channel_angles(q.toRotationMatrix(), order.axes.data(), 3, zero.data(), a.data());
    doc.values.insert(doc.values.end(), {0.0, 0.0, 0.0, a[0], a[1], a[2]});
  }
  doc.frames = frames;
  std::vector<double> t;
  for (std::size_t i = 0; i <= 4 * (frames - 1); ++i) t.push_back(0.25 * static_cast<double>(i) * doc.frame_time_s);
  const BvhDocument out = resample_bvh(doc, t, doc.frame_time_s / 4.0);
  ASSERT_EQ(out.frames, t.size());
  double worst = 0.0;
  for (std::size_t i = 1; i < out.frames; ++i) {
    for (std::size_t k = 3; k < 6; ++k) worst = std::max(worst, std::abs(out.values[i * 6 + k] - out.values[(i - 1) * 6 + k]));
    // Each quarter frame turns 9.25° about the axis: squad follows the constant-rate spin.
    const Quaterniond expected(AngleAxisd(37.0 * kDeg * 0.25 * static_cast<double>(i), axis));
    EXPECT_LT(rotation_of_frame(out, i, order).angularDistance(expected), kRotationTolerance_rad) << i;
  }
  EXPECT_LT(worst, 180.0);
  // The source itself jumps (so the test would see a resampler that copied its wrapping).
  double source_worst = 0.0;
  for (std::size_t f = 1; f < frames; ++f) {
    for (std::size_t k = 3; k < 6; ++k) source_worst = std::max(source_worst, std::abs(doc.values[f * 6 + k] - doc.values[(f - 1) * 6 + k]));
  }
  EXPECT_GT(source_worst, 180.0);
}

INSTANTIATE_TEST_SUITE_P(AllSixOrders, BvhResampleOrder, ::testing::ValuesIn(kOrders),
                         [](const ::testing::TestParamInfo<Order>& i) { return std::string(i.param.name); });

TEST(BvhResample, EverySharedBvhComesBackAtItsSourceTimes) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".bvh") continue;
    SCOPED_TRACE(e.path().filename().string());
    const BvhDocument doc = read_bvh_document(e.path().string());
    const BvhDocument out = resample_bvh(doc, source_times(doc.frames, doc.frame_time_s), doc.frame_time_s);
    const motion::RawMotion a = bvh_motion(doc);
    const motion::RawMotion b = bvh_motion(out);
    EXPECT_EQ(a.unit, b.unit);
    EXPECT_LE(max_difference(a, b), kIdentityTolerance_m);
    std::printf("%s: resampled at its own frame times, max position change %.3g m\n",
                e.path().filename().string().c_str(), max_difference(a, b));
  }
}

TEST(BvhResample, ASharedDanceAtTwiceItsRateShowsEverySourceFrameOnItsEvenFrames) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  const BvhDocument doc = read_bvh_document((dir / "bandai1_dance-short_normal_001.bvh").string());
  std::vector<double> t;
  for (std::size_t i = 0; i < 2 * doc.frames - 1; ++i) t.push_back(0.5 * static_cast<double>(i) * doc.frame_time_s);
  const BvhDocument out = resample_bvh(doc, t, 1.0 / (2.0 * doc.rate_hz()));
  EXPECT_EQ(out.frames, 2 * doc.frames - 1);
  EXPECT_EQ(out.rate_hz(), 60.0);
  const motion::RawMotion a = bvh_motion(doc);
  const motion::RawMotion b = bvh_motion(out);
  const std::size_t n = a.names.size();
  // Every even output frame is a source frame.
  double worst_frame = 0.0;
  for (std::size_t f = 0; f < doc.frames; ++f) {
    for (std::size_t k = 0; k < n * 3; ++k) {
      worst_frame = std::max(worst_frame, std::abs(a.positions[f * n * 3 + k] - b.positions[2 * f * n * 3 + k]));
    }
  }
  EXPECT_LE(worst_frame, kIdentityTolerance_m);
}

TEST(BvhResample, TimesAreClampedToTheTake) {
  std::vector<Quaterniond> r = {Quaterniond::Identity(), Quaterniond(AngleAxisd(1.0, Vector3d::UnitX())),
                                Quaterniond(AngleAxisd(2.0, Vector3d::UnitX()))};
  const BvhDocument doc = one_joint(kOrders[0], r);
  const BvhDocument out = resample_bvh(doc, {-5.0, 100.0}, 0.5);
  EXPECT_EQ(out.frame_time_s, 0.5);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(out.values[k], doc.values[k], kAngleTolerance_deg);
    EXPECT_NEAR(out.values[6 + k], doc.values[12 + k], kAngleTolerance_deg);
  }
}

TEST(BvhResample, OneRotationChannelTurnsTheShortWay) {
  BvhDocument doc;
  doc.joints.push_back(BvhJoint{"R", -1, false, {0, 0, 0}, {BvhChannel::z_rotation}});
  doc.joints.push_back(BvhJoint{"R_end", 0, true, {1, 0, 0}, {}});
  doc.frames = 2;
  doc.values = {170.0, -170.0};  // 20° apart through 180°, not 340° back through 0°
  doc.frame_time_s = 1.0;
  const BvhDocument out = resample_bvh(doc, {0.0, 0.5, 1.0}, 0.5);
  EXPECT_NEAR(out.values[0], 170.0, kAngleTolerance_deg);
  EXPECT_NEAR(out.values[1], 180.0, kAngleTolerance_deg);
  EXPECT_NEAR(out.values[2], 190.0, kAngleTolerance_deg);  // continuous: −170 + 360
}

TEST(BvhResample, RefusesBadTimesAndTwoRotationChannels) {
  const BvhDocument doc = one_joint(kOrders[4], {Quaterniond::Identity(), Quaterniond::Identity()});
  EXPECT_THROW(resample_bvh(doc, {}, 0.1), OptionError);
  try {
    resample_bvh(doc, {0.0, std::nan("")}, 0.1);
    ADD_FAILURE() << "no OptionError";
  } catch (const OptionError& e) {
    EXPECT_THAT(e.what(), HasSubstr("source_times_s[1]: must be a finite time"));
  }
  EXPECT_THROW(resample_bvh(doc, {0.0, HUGE_VAL}, 0.1), OptionError);
  for (const double ft : {0.0, -0.1, HUGE_VAL, std::nan("")}) EXPECT_THROW(resample_bvh(doc, {0.0}, ft), OptionError);
  BvhDocument two = doc;
  two.source = "two.bvh";
  two.joints[0].channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position,
                            BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_position};
  EXPECT_THAT(test::input_error([&] { resample_bvh(two, {0.0}, 0.1); }),
              HasSubstr("lists channel Yposition twice"));
  two.joints[0].channels.pop_back();
  two.values = {0, 0, 0, 1, 2, 0, 0, 0, 1, 2};
  EXPECT_THAT(test::input_error([&] { resample_bvh(two, {0.0}, 0.1); }),
              HasSubstr("two.bvh: joint Root has two rotation channels (Zrotation Xrotation)"));
  BvhDocument nan_value = doc;
  nan_value.values[4] = std::nan("");
  EXPECT_THROW(resample_bvh(nan_value, {0.0}, 0.1), InputError);
}

}  // namespace
}  // namespace keypose::io
