#include "keypose/keypose/select.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"

namespace keypose::keypose {
namespace {

motion::Clip moving_clip(std::size_t frames, double rate) {
  return test::make_clip(frames, 2, rate, [](std::size_t f, std::size_t m) {
    return std::array<double, 3>{static_cast<double>(f) * 0.01, static_cast<double>(m), 0.0};
  });
}

pause::Candidate cand(std::size_t frame, double rate) {
  return pause::Candidate{frame, static_cast<double>(frame) / rate, pause::Source::global, 0.0, 0.0};
}

TEST(SelectKeyposes, CandidatesNearBeatsMakeKeyposesAtTheBeatFrame) {
  const double rate = 25.0;
  const auto clip = moving_clip(200, rate);
  // Beats every 0.5 s; candidates at 0.52 s (near beat 0.5), 1.3 s (no beat within 0.1),
  // 2.04 and 1.96 s (both near beat 2.0).
  const std::vector<double> beats = {0.5, 1.0, 1.5, 2.0, 2.5};
  const std::vector<pause::Candidate> c = {cand(13, rate), cand(32, rate), cand(49, rate), cand(51, rate)};
  const Result r = select_keyposes(clip, beats, c);
  ASSERT_EQ(r.keyposes.size(), 2u);
  EXPECT_EQ(r.keyposes[0].frame, 13u);  // round(0.5 · 25) = 12.5 → 13 (lround)
  EXPECT_DOUBLE_EQ(r.keyposes[0].beat_s, 0.5);
  EXPECT_EQ(r.keyposes[0].candidates, (std::vector<std::size_t>{0}));
  EXPECT_EQ(r.keyposes[1].frame, 50u);
  EXPECT_EQ(r.keyposes[1].candidates, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(r.beats_in_motion, 5u);
  EXPECT_EQ(r.beats_without_candidate, 3u);
}

TEST(SelectKeyposes, WindowBoundsAreInclusive) {
  const double rate = 100.0;
  const auto clip = moving_clip(300, rate);
  Options o;
  o.window_s = 0.1;
  EXPECT_EQ(select_keyposes(clip, {1.0}, {cand(110, rate)}, o).keyposes.size(), 1u);
  EXPECT_EQ(select_keyposes(clip, {1.0}, {cand(111, rate)}, o).keyposes.size(), 0u);
  EXPECT_EQ(select_keyposes(clip, {1.0}, {cand(90, rate)}, o).keyposes.size(), 1u);
  EXPECT_EQ(select_keyposes(clip, {1.0}, {cand(89, rate)}, o).keyposes.size(), 0u);
}

TEST(SelectKeyposes, BeatsOutsideTheMotionAndOnInvalidFramesAreSkipped) {
  const double rate = 10.0;
  motion::RawMotion raw = test::make_raw(50, 1, rate, [](std::size_t f, std::size_t) {
    return std::array<double, 3>{static_cast<double>(f), 0, 0};
  });
  raw.positions[20 * 3] = std::nan("");  // frame 20 missing
  motion::PrepareOptions keep_gaps;  // a one-frame gap would be filled by default
  keep_gaps.gap_fill = motion::GapFill::none;
  const auto clip = motion::prepare(raw, keep_gaps);
  const std::vector<pause::Candidate> c = {cand(20, rate), cand(30, rate)};
  const Result r = select_keyposes(clip, {-1.0, 2.0, 3.0, 100.0}, c);
  EXPECT_EQ(r.beats_in_motion, 2u);
  EXPECT_EQ(r.beats_on_invalid_frames, 1u);
  ASSERT_EQ(r.keyposes.size(), 1u);
  EXPECT_EQ(r.keyposes[0].frame, 30u);
}

TEST(SelectKeyposes, TwoBeatsOnOneFrameMakeOneKeypose) {
  const double rate = 10.0;
  const auto clip = moving_clip(50, rate);
  const Result r = select_keyposes(clip, {2.0, 2.02}, {cand(20, rate)});
  EXPECT_EQ(r.keyposes.size(), 1u);
  EXPECT_EQ(r.beats_sharing_a_frame, 1u);
}

// Issue 23, item 8: the merged beat's own candidates (within its window, outside the keypose's
// beat's) were listed on the keypose.
TEST(SelectKeyposes, AKeyposeListsOnlyTheCandidatesOfItsOwnBeat) {
  const double rate = 2.0;
  const auto clip = moving_clip(400, rate);
  Options o;
  o.window_s = 1.0;
  // Beats 128.77 s and 129.2 s both fall on frame 258 (DANCE_C_4 at --rate-hz 2 --window-s 1);
  // candidate frame 257 (128.5 s) is within 1 s of the first, 260 (130 s) only of the second.
  const std::vector<pause::Candidate> c = {cand(257, rate), cand(260, rate)};
  const Result r = select_keyposes(clip, {128.77, 129.2}, c, o);
  ASSERT_EQ(r.keyposes.size(), 1u);
  EXPECT_EQ(r.keyposes[0].frame, 258u);
  EXPECT_DOUBLE_EQ(r.keyposes[0].beat_s, 128.77);
  EXPECT_EQ(r.keyposes[0].candidates, (std::vector<std::size_t>{0}));
  EXPECT_EQ(r.beats_sharing_a_frame, 1u);
  for (const auto& k : r.keyposes) {
    for (std::size_t i : k.candidates) {
      EXPECT_LE(std::abs(c[i].time_s - k.beat_s), o.window_s) << "candidate frame " << c[i].frame;
    }
  }
}

// Issue 23, item 6: beats and candidates were assumed ascending; reversed beats gave no keypose
// and shuffled candidates few.
TEST(SelectKeyposes, BeatsAndCandidatesInAnyOrderGiveTheSameKeyposes) {
  const double rate = 25.0;
  const auto clip = moving_clip(400, rate);
  std::vector<double> beats;
  std::vector<pause::Candidate> c;
  for (int k = 1; k < 25; ++k) {
    beats.push_back(0.6 * k);
    c.push_back(cand(static_cast<std::size_t>(std::lround(0.6 * k * rate)) + 1, rate));
  }
  const Result sorted = select_keyposes(clip, beats, c);
  ASSERT_EQ(sorted.keyposes.size(), 24u);
  const auto frames_and_candidates = [&](const Result& r, const std::vector<pause::Candidate>& list) {
    std::vector<std::pair<std::size_t, std::vector<std::size_t>>> out;
    for (const auto& k : r.keyposes) {
      std::vector<std::size_t> f;
      for (std::size_t i : k.candidates) f.push_back(list[i].frame);
      out.emplace_back(k.frame, f);
    }
    return out;
  };
  std::vector<double> reversed(beats.rbegin(), beats.rend());
  const Result r1 = select_keyposes(clip, reversed, c);
  EXPECT_EQ(frames_and_candidates(r1, c), frames_and_candidates(sorted, c));
  std::vector<pause::Candidate> shuffled = c;
  std::mt19937 rng(23);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const Result r2 = select_keyposes(clip, beats, shuffled);
  EXPECT_EQ(frames_and_candidates(r2, shuffled), frames_and_candidates(sorted, c));
  EXPECT_EQ(r2.beats_in_motion, 24u);
  // Repeated beats share their frame; NaN beats and candidates are ignored.
  std::vector<double> twice = beats;
  twice.insert(twice.end(), beats.begin(), beats.end());
  twice.push_back(std::nan(""));
  std::vector<pause::Candidate> with_nan = c;
  with_nan.insert(with_nan.begin(), pause::Candidate{0, std::nan(""), pause::Source::global, 0.0, 0.0});
  const Result r3 = select_keyposes(clip, twice, with_nan);
  EXPECT_EQ(r3.keyposes.size(), 24u);
  EXPECT_EQ(r3.beats_sharing_a_frame, 24u);
  EXPECT_EQ(r3.beats_in_motion, 48u);
}

TEST(SelectKeyposes, TimeShiftMovesKeyposesByTheSameFrames) {
  const double rate = 25.0;
  const auto clip = moving_clip(400, rate);
  std::vector<double> beats;
  std::vector<pause::Candidate> c;
  for (int k = 1; k < 20; ++k) beats.push_back(0.6 * k);
  for (int k = 1; k < 20; k += 2) c.push_back(cand(static_cast<std::size_t>(std::lround(0.6 * k * rate)), rate));
  const Result a = select_keyposes(clip, beats, c);
  for (double& b : beats) b += 1.0;
  for (auto& x : c) {
    x.frame += 25;
    x.time_s += 1.0;
  }
  const Result b = select_keyposes(clip, beats, c);
  ASSERT_EQ(a.keyposes.size(), b.keyposes.size());
  for (std::size_t i = 0; i < a.keyposes.size(); ++i) EXPECT_EQ(a.keyposes[i].frame + 25, b.keyposes[i].frame);
}

TEST(SelectKeyposes, InvalidWindow) {
  Options o;
  for (double w : {0.0, -0.1, 1.5, std::nan("")}) {
    o.window_s = w;
    EXPECT_THROW(o.validate(), OptionError) << w;
  }
}

TEST(SelectKeyposes, NoBeatsOrNoCandidates) {
  const auto clip = moving_clip(50, 10.0);
  EXPECT_TRUE(select_keyposes(clip, {}, {cand(5, 10.0)}).keyposes.empty());
  const Result r = select_keyposes(clip, {1.0, 2.0}, {});
  EXPECT_TRUE(r.keyposes.empty());
  EXPECT_EQ(r.beats_without_candidate, 2u);
}

}  // namespace
}  // namespace keypose::keypose
