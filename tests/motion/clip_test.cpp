#include "keypose/motion/clip.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "keypose/error.hpp"

namespace keypose::motion {
namespace {

TEST(FindFrozenRuns, MarksWholeRunIncludingFirstFrame) {
  // 5 records of 2 values: records 1,2,3 identical.
  const std::vector<double> r = {0, 0, 1, 1, 1, 1, 1, 1, 2, 2};
  const auto f = find_frozen_runs(r, 2, 2);
  EXPECT_EQ(f, (std::vector<std::uint8_t>{0, 1, 1, 1, 0}));
}

TEST(FindFrozenRuns, RespectsMinimumRunAndZeroSign) {
  const std::vector<double> r = {0.0, -0.0, 1, 1, 1, 2};
  EXPECT_EQ(find_frozen_runs(r, 1, 3), (std::vector<std::uint8_t>{0, 0, 1, 1, 1, 0}));
  EXPECT_EQ(find_frozen_runs(r, 1, 4), (std::vector<std::uint8_t>(6, 0)));
  EXPECT_EQ(find_frozen_runs(r, 1, 0), (std::vector<std::uint8_t>(6, 0)));
}

RawMotion two_points(std::size_t frames) {
  RawMotion raw;
  raw.source = "mem";
  raw.format = "test";
  raw.rate_hz = 10;
  raw.frames = frames;
  raw.names = {"a", "b"};
  raw.unit = LengthUnit::centimetre;
  for (std::size_t f = 0; f < frames; ++f) {
    for (int p = 0; p < 2; ++p) {
      raw.positions.push_back(static_cast<double>(f));
      raw.positions.push_back(static_cast<double>(p) * 100.0);
      raw.positions.push_back(5.0);
    }
  }
  return raw;
}

TEST(Prepare, ConvertsUnitsAndZUp) {
  RawMotion raw = two_points(3);
  raw.up_axis = UpAxis::z;
  const Clip clip = prepare(raw);
  ASSERT_EQ(clip.frames(), 3u);
  // point b of frame 2: file (2, 100, 5) cm, z up → y up (x, z, −y) metres.
  const auto p = clip.frame(2);
  EXPECT_DOUBLE_EQ(p[3], 0.02);
  EXPECT_DOUBLE_EQ(p[4], 0.05);
  EXPECT_DOUBLE_EQ(p[5], -1.0);
  EXPECT_EQ(clip.valid_frames(), 3u);
  // No centre given: centroid of all points, with a warning.
  EXPECT_EQ(clip.centre_markers().size(), 2u);
  EXPECT_FALSE(clip.warnings().empty());
}

TEST(Prepare, MarksFrozenAndMissingFrames) {
  RawMotion raw = two_points(6);
  // Frames 2 and 3 repeat frame 1 exactly.
  for (std::size_t f = 2; f <= 3; ++f) {
    std::copy_n(raw.positions.begin() + 6, 6, raw.positions.begin() + static_cast<long>(f * 6));
  }
  raw.positions[5 * 6 + 1] = std::numeric_limits<double>::quiet_NaN();
  const Clip clip = prepare(raw);
  EXPECT_EQ(clip.status()[0], FrameStatus::valid);
  EXPECT_EQ(clip.status()[1], FrameStatus::frozen);
  EXPECT_EQ(clip.status()[3], FrameStatus::frozen);
  EXPECT_EQ(clip.status()[4], FrameStatus::valid);
  EXPECT_EQ(clip.status()[5], FrameStatus::missing);
  EXPECT_EQ(clip.valid_frames(), 2u);
}

TEST(Prepare, RejectsInconsistentInput) {
  RawMotion raw = two_points(3);
  raw.positions.pop_back();
  EXPECT_THROW(prepare(raw), InputError);
  raw = two_points(3);
  raw.rate_hz = 0;
  EXPECT_THROW(prepare(raw), InputError);
  // FuzzRegression (csv): a rate no capture system records (a frame time not in seconds) is
  // refused, not converted to frame counts beyond a size.
  raw = two_points(3);
  raw.rate_hz = 1e300;
  try {
    (void)prepare(raw);
    ADD_FAILURE() << "a rate of 1e300 Hz was prepared";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("frame rate 1e+300 Hz is above 1e+06 Hz"));
  }
  raw.rate_hz = kMaxFrameRateHz;
  EXPECT_EQ(prepare(raw).rate_hz(), kMaxFrameRateHz);
  raw = two_points(3);
  raw.centre_points = {5};
  EXPECT_THROW(prepare(raw), InputError);
  raw = two_points(3);
  PrepareOptions o;
  o.frozen_min_frames = 1;
  EXPECT_THROW(prepare(raw, o), OptionError);
}

}  // namespace
}  // namespace keypose::motion
