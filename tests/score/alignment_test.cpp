// The Beat Align Scores (docs/method.md, "Alignment scores"): each building block on small cases
// computed by hand, the edge cases of the two references, the options' refusals. The agreement
// with NumPy/SciPy on real dances is tests/crosscheck/bas_crosscheck.py.
#include "keypose/score/alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "keypose/error.hpp"

namespace keypose::score {
namespace {

/// Scores and spline values computed by hand in double precision: only rounding separates them.
constexpr double kTight = 1e-12;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One point moving along x through `xs` (frames × 1 × 3).
std::vector<double> along_x(const std::vector<double>& xs) {
  std::vector<double> p;
  for (double x : xs) p.insert(p.end(), {x, 0.0, 0.0});
  return p;
}

TEST(StrictMinima, InteriorOnlyAndStrict) {
  EXPECT_EQ(strict_minima(std::vector<double>{3, 1, 2}, 1), (std::vector<std::size_t>{1}));
  // A plateau is no strict minimum; neither end is ever one (clip compares it with itself).
  EXPECT_TRUE(strict_minima(std::vector<double>{3, 1, 1, 3}, 1).empty());
  EXPECT_TRUE(strict_minima(std::vector<double>{1, 2, 3}, 1).empty());
  EXPECT_TRUE(strict_minima(std::vector<double>{3, 2, 1}, 1).empty());
  EXPECT_TRUE(strict_minima(std::vector<double>{}, 1).empty());
  EXPECT_TRUE(strict_minima(std::vector<double>{1}, 10).empty());
  // A NaN neighbour compares false.
  EXPECT_TRUE(strict_minima(std::vector<double>{3, kNaN, 2, 5}, 1).empty());
}

TEST(StrictMinima, OrderLongerThanTheSignalClipsTheWindow) {
  // order 10 on 5 samples: frame 2 is below every other sample.
  EXPECT_EQ(strict_minima(std::vector<double>{5, 4, 1, 4, 5}, 10), (std::vector<std::size_t>{2}));
  // Near the start, the clipped window compares with x[0] again: x[1] < x[0] is needed.
  EXPECT_EQ(strict_minima(std::vector<double>{5, 1, 2, 3, 4, 5, 6}, 10), (std::vector<std::size_t>{1}));
  // order 2: frame 3 (1) has frame 1 (0.5) two frames away; frame 1 is below x[0] (clipped) and x[3].
  EXPECT_EQ(strict_minima(std::vector<double>{2, 0.5, 3, 1, 3, 4}, 2), (std::vector<std::size_t>{1}));
  EXPECT_EQ(strict_minima(std::vector<double>{2, 0.5, 3, 1, 3, 4}, 1), (std::vector<std::size_t>{1, 3}));
  EXPECT_THROW(strict_minima(std::vector<double>{1, 0, 1}, 0), OptionError);
}

TEST(FactEnvelope, ZeroAtTheFirstFrameThenSummedSpeeds) {
  // Two points: one moves 0, 1, 3 along x; the other 0, 0, 4 along y (3-4-5 step not needed).
  const std::vector<double> p = {0, 0, 0, 0, 0, 0,   //
                                 1, 0, 0, 0, 0, 0,   //
                                 3, 0, 0, 0, 4, 0};
  EXPECT_EQ(fact_envelope(p, 3, 2), (std::vector<double>{0.0, 1.0, 6.0}));
  EXPECT_THROW(fact_envelope(p, 3, 3), InputError);
}

TEST(BailandoSpeed, MeanOverPointsOneShorter) {
  const std::vector<double> p = {0, 0, 0, 0, 0, 0,   //
                                 1, 0, 0, 0, 0, 0,   //
                                 3, 0, 0, 0, 4, 0};
  EXPECT_EQ(bailando_speed(p, 3, 2), (std::vector<double>{0.5, 3.0}));
  EXPECT_TRUE(bailando_speed(along_x({1.0}), 1, 1).empty());
}

TEST(GaussianFilter, ConstantStaysConstant) {
  const std::vector<double> x(7, 2.5);  // shorter than the radius (20): repeated reflection
  for (double y : gaussian_filter1d(x, 5.0, 4.0)) EXPECT_NEAR(y, 2.5, kTight);
  EXPECT_EQ(gaussian_filter1d(std::vector<double>{}, 5.0, 4.0).size(), 0u);
}

TEST(GaussianFilter, ImpulseGivesTheNormalisedWeights) {
  std::vector<double> x(101, 0.0);
  x[50] = 1.0;
  const std::vector<double> y = gaussian_filter1d(x, 5.0, 4.0);
  double total = 0.0;
  for (int j = -20; j <= 20; ++j) total += std::exp(-0.5 * j * j / 25.0);
  for (int j = -25; j <= 25; ++j) {
    const double want = std::abs(j) <= 20 ? std::exp(-0.5 * j * j / 25.0) / total : 0.0;
    EXPECT_NEAR(y[static_cast<std::size_t>(50 + j)], want, kTight) << j;
  }
}

TEST(GaussianFilter, ReflectIsHalfSampleSymmetric) {
  // x = {1, 0}, σ 0.5, truncate 4: radius ⌊2.5⌋ = 2; extended … 0 1 | 1 0 | 0 1 …
  const double w0 = 1.0, w1 = std::exp(-2.0), w2 = std::exp(-8.0);
  const double total = w0 + 2 * w1 + 2 * w2;
  const std::vector<double> y = gaussian_filter1d(std::vector<double>{1.0, 0.0}, 0.5, 4.0);
  EXPECT_NEAR(y[0], (w0 + w1) / total, kTight);      // x[-2] = 0, x[-1] = 1, x[0] = 1, x[1] = 0, x[2] = 0
  EXPECT_NEAR(y[1], (w1 + 2 * w2) / total, kTight);  // x[-1] = 1, x[0] = 1, x[1] = 0, x[2] = 0, x[3] = 1
  EXPECT_THROW(gaussian_filter1d(std::vector<double>{1.0}, 0.0, 4.0), OptionError);
}

TEST(BeatFrames, RoundedDistinctInsideTheLimit) {
  // 60 Hz: 0.1 s → 6; 0.108 → 6.48 → 6 (a duplicate); 0.1 + 1/120 → 6.5 → 7 (half away from zero);
  // −0.005 → −0.3 → 0 (counts); −0.01 → −0.6 → −1 (before the motion); 1.0 → 60 = the limit.
  const std::vector<double> b = {1.0, 0.1, 0.108, 0.1 + 1.0 / 120.0 + 1e-12, -0.005, -0.01};
  EXPECT_EQ(beat_frames(b, 60.0, 60), (std::vector<std::size_t>{0, 6, 7}));
  EXPECT_EQ(beat_frames(b, 60.0, 61), (std::vector<std::size_t>{0, 6, 7, 60}));
  EXPECT_TRUE(beat_frames(b, 60.0, 0).empty());
}

TEST(FactScore, MeanOverMotionBeats) {
  // Motion beats 5 and 20, music beats 2 and 21: distances 3 and 1.
  const std::vector<std::size_t> motion = {5, 20}, music = {2, 21};
  EXPECT_NEAR(*fact_score(motion, music), (std::exp(-9.0 / 18.0) + std::exp(-1.0 / 18.0)) / 2.0, kTight);
  EXPECT_EQ(fact_score({}, music), 0.0);                 // no motion beat: 0, as the reference
  EXPECT_FALSE(fact_score(motion, {}).has_value());      // the reference's argmin of nothing
}

TEST(BailandoScore, MeanOverMusicBeats) {
  // Music beats 0 and 10, one motion beat at 3: distances 3 and 7.
  const std::vector<std::size_t> music = {0, 10}, motion = {3};
  EXPECT_NEAR(*bailando_score(music, motion), (std::exp(-9.0 / 18.0) + std::exp(-49.0 / 18.0)) / 2.0,
              kTight);
  EXPECT_FALSE(bailando_score({}, motion).has_value());  // the reference divides by zero
  EXPECT_FALSE(bailando_score(music, {}).has_value());   // the reference's min of nothing
}

TEST(Resample, FrameCount) {
  EXPECT_EQ(resampled_frames(101, 25.0, 60.0), 241u);  // 0 … 4 s: i / 60 ≤ 4
  EXPECT_EQ(resampled_frames(3, 25.0, 60.0), 5u);      // 0.08 s: i ≤ 4.8
  EXPECT_EQ(resampled_frames(1, 25.0, 60.0), 1u);
  EXPECT_EQ(resampled_frames(0, 25.0, 60.0), 0u);
  EXPECT_EQ(resampled_frames(121, 120.0, 60.0), 61u);  // 1 s
}

TEST(Resample, NaturalSplineByHand) {
  // Knots 0, 1, 0 at 0, 1, 2 s: M_1 = −3, S(0.5) = −3 · 0.125 / 6 + (1 + 0.5) · 0.5 = 0.6875.
  const std::vector<double> y = resample_cubic(along_x({0.0, 1.0, 0.0}), 3, 1, 1.0, 2.0);
  ASSERT_EQ(y.size(), 5u * 3u);
  const std::vector<double> want = {0.0, 0.6875, 1.0, 0.6875, 0.0};
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(y[i * 3], want[i], kTight) << i;
}

TEST(Resample, StraightLinesExactAndSameRateIsIdentity) {
  std::vector<double> xs;
  for (int k = 0; k < 26; ++k) xs.push_back(0.3 * k - 1.0);
  const std::vector<double> y = resample_cubic(along_x(xs), xs.size(), 1, 25.0, 60.0);
  ASSERT_EQ(y.size(), 61u * 3u);  // 1 s
  for (std::size_t i = 0; i < 61; ++i) {
    EXPECT_NEAR(y[i * 3], 0.3 * 25.0 * static_cast<double>(i) / 60.0 - 1.0, 1e-12) << i;
  }
  const std::vector<double> same = resample_cubic(along_x({0.0, 2.0, -1.0, 4.0}), 4, 1, 60.0, 60.0);
  const std::vector<double> knots = along_x({0.0, 2.0, -1.0, 4.0});
  ASSERT_EQ(same.size(), knots.size());
  for (std::size_t i = 0; i < knots.size(); ++i) EXPECT_NEAR(same[i], knots[i], kTight) << i;
}

TEST(BeatAlign, OptionsRefused) {
  const std::vector<double> p = along_x({0, 1, 0, 1});
  for (double bad : {-1.0, kMaxScoreRateHz * 1.01, 1e12, kNaN, std::numeric_limits<double>::infinity()}) {
    Options o;
    o.rate_hz = bad;
    EXPECT_THROW(o.validate(), OptionError) << bad;
    EXPECT_THROW(beat_align(p, 4, 1, 25.0, {}, o), OptionError) << bad;
  }
  EXPECT_EQ(parse_score_rate("native"), 0.0);
  EXPECT_EQ(parse_score_rate("Native"), 0.0);
  EXPECT_EQ(parse_score_rate("60"), 60.0);
  EXPECT_EQ(parse_score_rate("+120.5"), 120.5);
  for (const char* bad : {"0", "-60", "nan", "inf", "1e4", "", "60hz", "fast"}) {
    EXPECT_THROW(parse_score_rate(bad), OptionError) << bad;
  }
  EXPECT_THROW(beat_align(p, 4, 1, 0.0, {}), OptionError);
  EXPECT_THROW(beat_align(p, 4, 1, 25.0, std::vector<double>{kNaN}), OptionError);
  EXPECT_THROW(beat_align(p, 5, 1, 25.0, {}), InputError);   // sizes
  EXPECT_THROW(beat_align({}, 0, 1, 25.0, {}), InputError);  // no frame
  EXPECT_EQ(parse_variant("FACT"), Variant::fact);
  EXPECT_THROW(parse_variant("aist"), OptionError);
}

TEST(BeatAlign, StillMotionHasNoMotionBeat) {
  const std::vector<double> p(30 * 3, 1.0);
  const std::vector<double> beats = {0.2, 0.6};
  Options native;
  native.rate_hz = 0.0;
  const Alignment a = beat_align(p, 30, 1, 25.0, beats, native);
  EXPECT_TRUE(a.fact.motion_beats.empty());
  EXPECT_EQ(a.fact.score, 0.0);
  EXPECT_FALSE(a.bailando.score.has_value());
  EXPECT_EQ(a.fact.music_beats, (std::vector<std::size_t>{5, 15}));
  EXPECT_FALSE(a.warnings.empty());
}

TEST(BeatAlign, ShortMotionAndBeatsPastTheEnd) {
  // Two frames: FACT's envelope {0, v} and Bailando's one-sample curve have no interior minimum.
  const Alignment a = beat_align(along_x({0.0, 1.0}), 2, 1, 25.0, std::vector<double>{0.0, 5.0});
  EXPECT_EQ(a.frames, 3u);  // 0.04 s at 60 Hz: frames 0, 1, 2
  EXPECT_EQ(a.fact.score, 0.0);
  EXPECT_FALSE(a.bailando.score.has_value());
  EXPECT_EQ(a.beats_s, (std::vector<double>{0.0}));  // 5 s is past the end
  // Every beat past the end: no music beat.
  Options native;
  native.rate_hz = 0.0;
  const Alignment b = beat_align(along_x({0, 3, 2, 1, 0, 1, 2, 3, 4}), 9, 1, 25.0, std::vector<double>{9.0}, native);
  EXPECT_TRUE(b.fact.music_beats.empty());
  EXPECT_TRUE(b.beats_s.empty());
  EXPECT_FALSE(b.bailando.score.has_value());
}

TEST(BeatAlign, KnownMotionNative) {
  // One point at 1, 4, 5, 5.5, 7, 11, 12, 12.2, 14 (9 frames). FACT envelope: 0 3 1 .5 1.5 4 1 .2 1.8:
  // with order 10 on 9 frames every other sample is in the window: frame 7 (0.2) is the only
  // strict minimum below all but e(0) = 0 — and e(0) = 0 beats it: none. So FACT 0.
  // Bailando: v = 3 1 .5 1.5 4 1 .2 1.8, smoothed — checked against the blocks themselves.
  const std::vector<double> xs = {1, 4, 5, 5.5, 7, 11, 12, 12.2, 14};
  Options native;
  native.rate_hz = 0.0;
  const std::vector<double> beats = {0.1, 0.2, 0.33};  // frames 2.5 → 3, 5, 8.25 → 8 at 25 Hz
  const Alignment a = beat_align(along_x(xs), xs.size(), 1, 25.0, beats, native);
  EXPECT_TRUE(a.fact.motion_beats.empty());
  EXPECT_EQ(a.fact.score, 0.0);
  EXPECT_EQ(a.fact.music_beats, (std::vector<std::size_t>{3, 5, 8}));
  EXPECT_EQ(a.bailando.music_beats, (std::vector<std::size_t>{3, 5}));  // below T − 1 = 8
  const std::vector<double> smooth =
      gaussian_filter1d(bailando_speed(along_x(xs), xs.size(), 1), 5.0, 4.0);
  const std::vector<std::size_t> minima = strict_minima(smooth, 1);
  EXPECT_EQ(a.bailando.motion_beats, minima);
  if (!minima.empty()) {
    EXPECT_EQ(a.bailando.score, bailando_score(std::vector<std::size_t>{3, 5}, minima));
  }
}

TEST(BeatAlign, FactFindsTheStopsOfAStopAndGoMotion) {
  // A point that moves at 1 m/s and stops (speed ramps to 0) every 0.5 s, at 60 Hz (no resampling
  // effect on the frames: 60 → 60 is the identity): the motion beats are the stops.
  std::vector<double> xs;
  double x = 0.0;
  for (int f = 0; f < 181; ++f) {
    const double phase = std::fmod(f / 60.0, 0.5) / 0.5;  // 0 … 1 within each half second
    x += std::abs(std::sin(std::numbers::pi * phase)) / 60.0 + 1e-9 * f;
    xs.push_back(x);
  }
  const std::vector<double> beats = {0.5, 1.0, 1.5, 2.0, 2.5};
  const Alignment a = beat_align(along_x(xs), xs.size(), 1, 60.0, beats);
  EXPECT_EQ(a.frames, 181u);
  EXPECT_EQ(a.fact.motion_beats, (std::vector<std::size_t>{30, 60, 90, 120, 150}));
  EXPECT_NEAR(*a.fact.score, 1.0, kTight);
  // Shifting the beats by 2 frames: every motion beat 2 frames from its music beat.
  std::vector<double> late;
  for (double b : beats) late.push_back(b + 2.0 / 60.0);
  const Alignment c = beat_align(along_x(xs), xs.size(), 1, 60.0, late);
  EXPECT_NEAR(*c.fact.score, std::exp(-4.0 / 18.0), kTight);
  // Scale free: the same motion in millimetres.
  std::vector<double> mm = along_x(xs);
  for (double& v : mm) v *= 1000.0;
  const Alignment d = beat_align(mm, xs.size(), 1, 60.0, beats);
  EXPECT_EQ(d.fact.motion_beats, a.fact.motion_beats);
  EXPECT_EQ(d.bailando.motion_beats, a.bailando.motion_beats);
}

TEST(BeatAlign, MissingSamplesFilledLinearly) {
  std::vector<double> p = along_x({0, 1, 2, 3, 4, 5});
  p[2 * 3] = kNaN;  // frame 2
  p[5 * 3] = kNaN;  // frame 5: held at 4
  Options native;
  native.rate_hz = 0.0;
  const Alignment a = beat_align(p, 6, 1, 25.0, {}, native);
  EXPECT_EQ(a.filled_samples, 2u);
  EXPECT_FALSE(a.warnings.empty());
  const Alignment b = beat_align(along_x({0, 1, 2, 3, 4, 4}), 6, 1, 25.0, {}, native);
  EXPECT_EQ(a.fact.motion_beats, b.fact.motion_beats);
  std::vector<double> never(6 * 3, 0.0);
  for (std::size_t f = 0; f < 6; ++f) never[f * 3 + 1] = kNaN;
  EXPECT_THROW(beat_align(never, 6, 1, 25.0, {}, native), InputError);
}

TEST(CandidateShare, NearestJustifyingCandidate) {
  keypose::Result kr;
  kr.keyposes = {{10, 0.4, 0.4, {0, 1}}, {20, 0.8, 0.8, {2}}, {30, 1.2, 1.2, {}}};
  const std::vector<pause::Candidate> c = {{13, 0.52}, {9, 0.36}, {23, 0.92}};
  const CandidateShare s = candidate_share(kr, c);
  EXPECT_EQ(s.keyposes, 2u);  // the third has no candidate
  EXPECT_EQ(s.within_1_frame, 1u);
  EXPECT_DOUBLE_EQ(s.share, 0.5);
  EXPECT_DOUBLE_EQ(s.mean_abs_offset_frames, 2.0);  // (1 + 3) / 2
  EXPECT_EQ(candidate_share(keypose::Result{}, c).share, 0.0);
}

}  // namespace
}  // namespace keypose::score
