// Keypose evidence (docs/method.md, "Keypose evidence"): the observed share of beats with a pause,
// the share expected by chance, the exact binomial p, and each keypose's strength.
#include "keypose/keypose/evidence.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "keypose/error.hpp"
#include "keypose/study/stats.hpp"
#include "support/synthetic.hpp"

namespace keypose::keypose {
namespace {

motion::Clip moving_clip(std::size_t frames, double rate) {
  return test::make_clip(frames, 2, rate, [](std::size_t f, std::size_t m) {
    return std::array<double, 3>{static_cast<double>(f) * 0.01, static_cast<double>(m), 0.0};
  });
}

pause::Candidate cand(std::size_t frame, double rate, double eg = 0.0, double el = 0.0,
                      pause::Source source = pause::Source::global) {
  return pause::Candidate{frame, static_cast<double>(frame) / rate, source, eg, el};
}

/// P(X ≥ k), X ~ Binomial(n, p), by the direct sum of the pmf (an independent route).
double upper_tail(std::int64_t k, std::int64_t n, double p) {
  double s = 0.0;
  for (std::int64_t i = k; i <= n; ++i) s += study::binomial_pmf(i, n, p);
  return s;
}

TEST(KeyposeEvidence, ChanceIsTheShareOfFramesWithAPauseInTheirWindow) {
  const double rate = 10.0;
  const auto clip = moving_clip(101, rate);  // 0 … 10 s
  // One pause at 5 s, window ±0.1 s: frames 4.9, 5.0 and 5.1 s have it: 3 of 101.
  const std::vector<pause::Candidate> c = {cand(50, rate)};
  const std::vector<double> beats = {1.0, 2.0, 5.0, 7.0};
  const Evidence e = keypose_evidence(clip, beats, c, 0.1);
  EXPECT_EQ(e.beats, 4u);
  EXPECT_EQ(e.hits, 1u);
  EXPECT_DOUBLE_EQ(e.observed_share, 0.25);
  EXPECT_DOUBLE_EQ(e.chance_share, 3.0 / 101.0);
  EXPECT_NEAR(e.p_value, upper_tail(1, 4, 3.0 / 101.0), 1e-14);
  EXPECT_FALSE(e.locked);  // one hit of four: p ≈ 0.11
  // A centre moved by 0.3 s: the window [5.2, 5.4] misses the pause.
  EXPECT_EQ(keypose_evidence(clip, beats, c, 0.1, 0.3).hits, 0u);
  EXPECT_EQ(keypose_evidence(clip, beats, c, 0.1, -0.05).hits, 1u);
}

TEST(KeyposeEvidence, PausesOnEveryBeatAreLockedAndRandomOnesAreNot) {
  const double rate = 25.0;
  const auto clip = moving_clip(1501, rate);  // 60 s
  std::vector<double> beats;
  std::vector<pause::Candidate> on;
  for (double b = 0.3; b < 60.0; b += 0.5) {
    beats.push_back(b);
    on.push_back(cand(static_cast<std::size_t>(std::lround(b * rate)), rate));
  }
  const Evidence locked = keypose_evidence(clip, beats, on, 0.1);
  EXPECT_EQ(locked.hits, locked.beats);
  EXPECT_TRUE(locked.locked);
  EXPECT_LT(locked.p_value, 1e-40);  // 120 of 120 beats at chance 0.4
  EXPECT_NEAR(locked.p_value, upper_tail(static_cast<std::int64_t>(locked.hits),
                                         static_cast<std::int64_t>(locked.beats), locked.chance_share),
              locked.p_value * 1e-9);
  // The same number of pauses at random times.
  std::mt19937_64 rng(4);
  std::uniform_int_distribution<std::size_t> frame(0, 1500);
  std::vector<pause::Candidate> random;
  for (std::size_t i = 0; i < on.size(); ++i) random.push_back(cand(frame(rng), rate));
  std::sort(random.begin(), random.end(), [](const auto& a, const auto& b) { return a.frame < b.frame; });
  const Evidence chance = keypose_evidence(clip, beats, random, 0.1);
  EXPECT_FALSE(chance.locked);
  EXPECT_GT(chance.p_value, 0.01);
  EXPECT_NEAR(chance.observed_share, chance.chance_share, 0.15);
}

TEST(KeyposeEvidence, BeatsOutsideTheMotionOrOnInvalidFramesDoNotCount) {
  const double rate = 10.0;
  motion::RawMotion raw = test::make_raw(50, 1, rate, [](std::size_t f, std::size_t) {
    return std::array<double, 3>{static_cast<double>(f), 0, 0};
  });
  raw.positions[20 * 3] = std::nan("");
  motion::PrepareOptions keep_gaps;
  keep_gaps.gap_fill = motion::GapFill::none;
  const auto clip = motion::prepare(raw, keep_gaps);
  const std::vector<pause::Candidate> c = {cand(20, rate), cand(30, rate)};
  const Evidence e = keypose_evidence(clip, std::vector<double>{-1.0, 2.0, 3.0, 100.0, NAN}, c, 0.1);
  EXPECT_EQ(e.beats, 1u);  // 2.0 is on the invalid frame 20; -1, 100 and NaN are outside
  EXPECT_EQ(e.hits, 1u);
  // Unsorted candidates give the same evidence.
  const std::vector<pause::Candidate> reversed = {cand(30, rate), cand(20, rate)};
  EXPECT_EQ(keypose_evidence(clip, std::vector<double>{3.0}, reversed, 0.1).hits, 1u);
}

TEST(KeyposeEvidence, NoBeatsOrNoPausesGiveNoEvidence) {
  const auto clip = moving_clip(100, 25.0);
  const Evidence none = keypose_evidence(clip, std::vector<double>{}, std::vector<pause::Candidate>{}, 0.1);
  EXPECT_EQ(none.beats, 0u);
  EXPECT_EQ(none.p_value, 1.0);
  EXPECT_FALSE(none.locked);
  const Evidence no_pauses = keypose_evidence(clip, std::vector<double>{1.0, 2.0}, std::vector<pause::Candidate>{}, 0.1);
  EXPECT_EQ(no_pauses.hits, 0u);
  EXPECT_EQ(no_pauses.chance_share, 0.0);
  EXPECT_EQ(no_pauses.p_value, 1.0);
  EXPECT_FALSE(no_pauses.locked);
}

TEST(KeyposeEvidence, InvalidWindowsAreOptionErrors) {
  const auto clip = moving_clip(100, 25.0);
  const std::vector<double> beats = {1.0};
  const std::vector<pause::Candidate> c;
  for (double w : {0.0, -0.1, 1.5, std::nan("")}) {
    EXPECT_THROW(keypose_evidence(clip, beats, c, w), OptionError) << w;
  }
  EXPECT_THROW(keypose_evidence(clip, beats, c, 0.1, INFINITY), OptionError);
}

TEST(KeyposeStrength, DepthAndClosenessOfEachKeypose) {
  const double rate = 25.0;
  const auto clip = moving_clip(200, rate);
  pause::Result pauses;
  pauses.threshold_global_m_s = 0.4;
  pauses.threshold_local_m_s = 0.2;
  pauses.candidates = {cand(25, rate, 0.1, 0.3, pause::Source::global),   // depth 1 − 0.1/0.4 = 0.75
                       cand(51, rate, 0.5, 0.05, pause::Source::both)};   // both: 1 − 0.05/0.2
  const Result k = select_keyposes(clip, {1.0, 2.0}, pauses.candidates);
  ASSERT_EQ(k.keyposes.size(), 2u);
  const std::vector<Strength> s = keypose_strengths(k, pauses);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s[0].depth, 0.75);
  EXPECT_DOUBLE_EQ(s[0].offset_s, 0.0);
  EXPECT_DOUBLE_EQ(s[0].closeness, 1.0);
  EXPECT_DOUBLE_EQ(s[0].strength, 0.75);
  EXPECT_DOUBLE_EQ(s[1].depth, 0.75);
  EXPECT_NEAR(s[1].offset_s, 0.04, 1e-12);
  EXPECT_NEAR(s[1].closeness, 0.6, 1e-12);
  EXPECT_NEAR(s[1].strength, 0.45, 1e-12);
}

}  // namespace
}  // namespace keypose::keypose
