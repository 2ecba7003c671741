// study::assign and its generator (docs/study.md, "Trials and assignment"). The golden values come
// from an independent Python implementation, tests/study/golden_assign.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "keypose/study/study.hpp"
#include "study/random_internal.hpp"

namespace keypose::study {
namespace {

Study make_study(std::size_t dances, std::size_t trials, std::uint64_t seed) {
  Study s;
  s.id = "0123456789abcdef0123456789abcdef";
  s.created_utc = "2026-01-01T00:00:00Z";
  s.trials_per_participant = trials;
  s.randomisation.seed = seed;
  for (std::size_t i = 0; i < dances; ++i) {
    Dance d;
    d.id = "d" + std::to_string(i + 1);
    d.name = "DANCE_" + std::to_string(i);
    d.player = "dances/" + d.id + ".player.json";
    s.dances.push_back(d);
  }
  return s;
}

std::vector<std::pair<std::size_t, std::string>> dance_and_a(const std::vector<Trial>& trials) {
  std::vector<std::pair<std::size_t, std::string>> out;
  for (const Trial& t : trials) out.emplace_back(t.dance, t.condition_a);
  return out;
}

TEST(StudyRandom, SplitMix64MatchesItsPublishedOutput) {
  // Vigna's splitmix64.c from state 0 (the values every port of it checks against).
  std::uint64_t state = 0;
  EXPECT_EQ(detail::splitmix64(state), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(detail::splitmix64(state), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(detail::splitmix64(state), 0x06c45d188009454fULL);
  EXPECT_EQ(detail::mix64(0), 0u);
}

TEST(StudyRandom, Xoshiro256StarStarMatchesTheIndependentImplementation) {
  detail::Xoshiro256ss rng(42);
  EXPECT_EQ(rng.next(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(rng.next(), 0x6104d9866d113a7eULL);
  EXPECT_EQ(rng.next(), 0xae17533239e499a1ULL);
  EXPECT_EQ(rng.next(), 0xecb8ad4703b360a1ULL);
  detail::Xoshiro256ss b(42);
  const std::vector<std::uint64_t> expected{2, 1, 5, 4, 4, 1, 2, 0, 5, 5};
  std::vector<std::uint64_t> got;
  for (int i = 0; i < 10; ++i) got.push_back(b.bounded(7));
  EXPECT_EQ(got, expected);
}

TEST(StudyRandom, BoundedDrawStaysInRangeAndIsUniform) {
  detail::Xoshiro256ss rng(7);
  EXPECT_EQ(rng.bounded(1), 0u);
  // A bound just above 2^63 rejects almost half the outputs: the draw must still end and fit.
  const std::uint64_t big = (std::uint64_t{1} << 63) + 1;
  for (int i = 0; i < 100; ++i) EXPECT_LT(rng.bounded(big), big);
  // 60000 draws of {0, 1, 2}: each count is 20000 ± 4.5 σ (σ = √(60000 · 1/3 · 2/3) ≈ 115).
  constexpr double kSigmas = 4.5;
  std::array<int, 3> counts{};
  for (int i = 0; i < 60000; ++i) ++counts[static_cast<std::size_t>(rng.bounded(3))];
  for (const int c : counts) EXPECT_NEAR(c, 20000, kSigmas * 115.5);
}

TEST(StudyRandom, ShuffleGivesEveryPermutationAboutEqually) {
  // 3 items, 6000 shuffles: each of the 6 orders 1000 ± 4.5 σ (σ = √(6000 · 1/6 · 5/6) ≈ 28.9).
  constexpr double kSigmas = 4.5;
  detail::Xoshiro256ss rng(11);
  std::map<std::vector<int>, int> seen;
  for (int i = 0; i < 6000; ++i) {
    std::vector<int> v{0, 1, 2};
    detail::shuffle(v, rng);
    ++seen[v];
  }
  ASSERT_EQ(seen.size(), 6u);
  for (const auto& [order, count] : seen) EXPECT_NEAR(count, 1000, kSigmas * 28.9);
}

TEST(StudyAssign, GoldenSequenceForAFixedSeed) {
  // tests/study/golden_assign.py: a change of generator, seeding, shuffle or side rule shows here.
  const Study s = make_study(5, 7, 20101);
  using V = std::vector<std::pair<std::size_t, std::string>>;
  EXPECT_EQ(dance_and_a(assign(s, 0)), (V{{3, "uniform"},
                                          {1, "uniform"},
                                          {2, "keypose"},
                                          {0, "keypose"},
                                          {4, "keypose"},
                                          {0, "uniform"},
                                          {1, "keypose"}}));
  EXPECT_EQ(dance_and_a(assign(s, 1)), (V{{3, "keypose"},
                                          {2, "uniform"},
                                          {4, "uniform"},
                                          {0, "uniform"},
                                          {1, "keypose"},
                                          {1, "uniform"},
                                          {0, "keypose"}}));
  EXPECT_EQ(dance_and_a(assign(s, 2)), (V{{0, "keypose"},
                                          {1, "uniform"},
                                          {2, "keypose"},
                                          {4, "keypose"},
                                          {3, "uniform"},
                                          {3, "keypose"},
                                          {2, "uniform"}}));
  const Study m = make_study(3, 3, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(dance_and_a(assign(m, 12345)), (V{{2, "uniform"}, {0, "uniform"}, {1, "keypose"}}));
}

TEST(StudyAssign, TrialsCarryTheirPositionDanceAndBothSides) {
  const Study s = make_study(4, 4, 3);
  const std::vector<Trial> t = assign(s, 5);
  ASSERT_EQ(t.size(), 4u);
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_EQ(t[k].index, k);
    EXPECT_EQ(t[k].dance_id, s.dances[t[k].dance].id);
    EXPECT_NE(t[k].condition_a, t[k].condition_b);
    EXPECT_TRUE((t[k].condition_a == "keypose" && t[k].condition_b == "uniform") ||
                (t[k].condition_a == "uniform" && t[k].condition_b == "keypose"));
    EXPECT_EQ(t[k].repeat, 0u);
  }
}

TEST(StudyAssign, EveryParticipantSeesEveryDanceOnce) {
  const Study s = make_study(6, 6, 99);
  for (std::size_t p = 0; p < 100; ++p) {
    std::set<std::size_t> dances;
    for (const Trial& t : assign(s, p)) dances.insert(t.dance);
    EXPECT_EQ(dances.size(), 6u) << "participant " << p;
  }
}

TEST(StudyAssign, SidesAreCounterbalancedAcrossParticipants) {
  const Study s = make_study(5, 5, 1234);
  std::map<std::size_t, int> keypose_as_a;  // dance → participants who saw keypose as A
  for (std::size_t p = 0; p < 100; ++p) {
    for (const Trial& t : assign(s, p)) {
      // The Latin square itself: A = conditions[(p + dance) mod 2].
      EXPECT_EQ(t.condition_a, s.conditions[(p + t.dance) % 2])
          << "participant " << p << ", dance " << t.dance;
      if (t.condition_a == "keypose") ++keypose_as_a[t.dance];
    }
  }
  for (std::size_t d = 0; d < 5; ++d) EXPECT_EQ(keypose_as_a[d], 50) << "dance " << d;
}

TEST(StudyAssign, OrdersDifferBetweenParticipants) {
  const Study s = make_study(6, 6, 5);
  std::set<std::vector<std::size_t>> orders;
  for (std::size_t p = 0; p < 100; ++p) {
    std::vector<std::size_t> order;
    for (const Trial& t : assign(s, p)) order.push_back(t.dance);
    orders.insert(order);
  }
  // 100 draws from 720 orders give about 94 distinct ones; the identity for all would give 1.
  EXPECT_GE(orders.size(), 80u);
}

TEST(StudyAssign, APureFunctionOfStudyAndParticipant) {
  const Study s = make_study(8, 8, 777);
  for (std::size_t p : {0u, 1u, 17u, 1000u}) {
    EXPECT_EQ(dance_and_a(assign(s, p)), dance_and_a(assign(s, p)));
  }
  Study other = s;
  other.randomisation.seed = 778;
  int same = 0;
  for (std::size_t p = 0; p < 20; ++p)
    same += dance_and_a(assign(s, p)) == dance_and_a(assign(other, p)) ? 1 : 0;
  EXPECT_LE(same, 2) << "another seed should give other orders";
}

TEST(StudyAssign, MoreTrialsThanDancesRepeatThemWithSidesSwapped) {
  const Study s = make_study(3, 7, 42);
  for (std::size_t p = 0; p < 10; ++p) {
    const std::vector<Trial> t = assign(s, p);
    ASSERT_EQ(t.size(), 7u);
    std::map<std::size_t, std::vector<std::string>> a_by_dance;
    for (std::size_t k = 0; k < t.size(); ++k) {
      EXPECT_EQ(t[k].repeat, k / 3) << "trial " << k;
      a_by_dance[t[k].dance].push_back(t[k].condition_a);
    }
    // Rounds 0 and 1 hold every dance once each; round 2 starts a third showing.
    for (std::size_t r = 0; r < 2; ++r) {
      std::set<std::size_t> round;
      for (std::size_t k = r * 3; k < r * 3 + 3; ++k) round.insert(t[k].dance);
      EXPECT_EQ(round.size(), 3u);
    }
    for (const auto& [dance, sides] : a_by_dance) {
      ASSERT_GE(sides.size(), 2u);
      EXPECT_NE(sides[0], sides[1]) << "the second showing swaps the sides";
      if (sides.size() == 3) {
        EXPECT_EQ(sides[0], sides[2]);
      }
    }
  }
}

TEST(StudyAssign, FewerTrialsThanDancesAreDistinctDances) {
  const Study s = make_study(5, 2, 8);
  std::map<std::size_t, int> shown;
  for (std::size_t p = 0; p < 200; ++p) {
    const std::vector<Trial> t = assign(s, p);
    ASSERT_EQ(t.size(), 2u);
    EXPECT_NE(t[0].dance, t[1].dance);
    for (const Trial& x : t) ++shown[x.dance];
  }
  // Each dance is in the first two of a random order 2/5 of the time: 80 of 200, ± 4.5 σ (σ ≈ 6.9).
  constexpr double kSigmas = 4.5;
  for (std::size_t d = 0; d < 5; ++d) EXPECT_NEAR(shown[d], 80, kSigmas * 6.93) << "dance " << d;
}

TEST(StudyAssign, OneDance) {
  const Study s = make_study(1, 1, 0);
  EXPECT_EQ(assign(s, 0).at(0).condition_a, "keypose");
  EXPECT_EQ(assign(s, 1).at(0).condition_a, "uniform");
}

}  // namespace
}  // namespace keypose::study
