#include "beat/hmm_internal.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace keypose::beat::detail {
namespace {

std::vector<float> impulses(std::size_t frames, std::size_t first, std::size_t period, float a) {
  std::vector<float> x(frames, 0.0f);
  for (std::size_t f = first; f < frames; f += period) x[f] = a;
  return x;
}

TEST(DecodeBeats, ImpulsesAreTheBeatsWhateverThePhase) {
  for (const std::size_t first : {0u, 5u, 12u, 40u, 80u}) {
    const auto x = impulses(2000, first, 86, 0.7f);
    HmmOptions o;
    o.min_period = 74;
    o.max_period = 99;
    const HmmBeats b = decode_beats(x, o);
    // Inside the signal every impulse is a beat, at its frame. Within two periods of either end
    // the model's free phase may leave impulses out (a path that ends inside a period avoids
    // a beat region): the tracker's edge completion deals with those (TrackTest, click tracks).
    std::vector<std::size_t> inner;
    for (std::size_t f = first + 2 * 86; f + 2 * 86 < 2000; f += 86) inner.push_back(f);
    for (std::size_t f : inner) {
      const auto it = std::find(b.frames.begin(), b.frames.end(), f);
      ASSERT_NE(it, b.frames.end()) << "impulse at " << f << ", first " << first;
      const auto i = static_cast<std::size_t>(it - b.frames.begin());
      // The period state may wander within the beat region's slack (τ/16 frames) near the
      // ends; the tracker reports tempo from the beat times instead.
      EXPECT_NEAR(static_cast<double>(b.periods[i]), 86.0, 86.0 / 8.0) << f;
    }
    for (std::size_t i = 1; i < b.frames.size(); ++i) EXPECT_GE(b.frames[i] - b.frames[i - 1], 74u);
  }
}

TEST(DecodeBeats, FollowsAGradualTempoChange) {
  // Periods 50 → 60 frames over 30 beats.
  std::vector<float> x(2000, 0.0f);
  std::vector<std::size_t> truth;
  double t = 10.0;
  for (int k = 0; k < 30 && t < 1990; ++k) {
    truth.push_back(static_cast<std::size_t>(t));
    x[static_cast<std::size_t>(t)] = 0.7f;
    t += 50.0 + 10.0 * k / 29.0;
  }
  HmmOptions o;
  o.min_period = 45;
  o.max_period = 66;
  const HmmBeats b = decode_beats(x, o);
  std::size_t hits = 0;
  for (std::size_t f : truth) {
    for (std::size_t g : b.frames) hits += (g == f) ? 1 : 0;
  }
  EXPECT_GE(hits, truth.size() - 1);
}

TEST(DecodeBeats, EmptyAndSilent) {
  HmmOptions o;
  o.min_period = 20;
  o.max_period = 30;
  EXPECT_TRUE(decode_beats({}, o).frames.empty());
  const std::vector<float> zeros(500, 0.0f);
  const HmmBeats b = decode_beats(zeros, o);
  // Silence still has a path (the model counts on); the tracker drops such beats at the edges.
  for (std::size_t i = 1; i < b.frames.size(); ++i) {
    EXPECT_GE(b.frames[i] - b.frames[i - 1], 20u);
    EXPECT_LE(b.frames[i] - b.frames[i - 1], 30u);
  }
}

}  // namespace
}  // namespace keypose::beat::detail
