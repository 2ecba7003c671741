// The beat-tracking measures on hand-worked cases (each number below is derived in the comment
// beside it, and mir_eval 0.7 gives the same: tests/crosscheck/beat_eval_crosscheck.py checks
// many more cases against mir_eval itself), invalid options, and the annotation reader.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "keypose/beat/evaluate.hpp"
#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::beat {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

/// Hand-worked values are ratios of small integers or exponentials; 1e-12 leaves room for the
/// rounding of a few operations only.
constexpr double kExact = 1e-12;

/// The reference of every case: 8 beats at 120 BPM from 6.0 s to 9.5 s (after the 5-s skip).
std::vector<double> reference() {
  std::vector<double> r;
  for (int i = 0; i < 8; ++i) r.push_back(6.0 + 0.5 * i);
  return r;
}

std::vector<double> shifted(std::vector<double> v, double by_s) {
  for (double& t : v) t += by_s;
  return v;
}

void expect_scores(const Scores& s, double f, double cemgil, double cmlc, double cmlt, double amlc,
                   double amlt, double p) {
  EXPECT_NEAR(s.f_measure, f, kExact) << "F-measure";
  EXPECT_NEAR(s.cemgil, cemgil, kExact) << "Cemgil";
  EXPECT_NEAR(s.cmlc, cmlc, kExact) << "CMLc";
  EXPECT_NEAR(s.cmlt, cmlt, kExact) << "CMLt";
  EXPECT_NEAR(s.amlc, amlc, kExact) << "AMLc";
  EXPECT_NEAR(s.amlt, amlt, kExact) << "AMLt";
  EXPECT_NEAR(s.p_score, p, kExact) << "P-score";
}

/// Cemgil's term for an error of d seconds at σ = 40 ms.
double gauss(double d) { return std::exp(-(d * d) / (2.0 * 0.04 * 0.04)); }

TEST(EvalMeasures, PerfectEstimateScoresOne) {
  const Scores s = evaluate_beats(reference(), reference());
  expect_scores(s, 1, 1, 1, 1, 1, 1, 1);
  EXPECT_EQ(s.reference_beats, 8u);
  EXPECT_EQ(s.estimated_beats, 8u);
}

// 60 ms late: inside the ±70 ms F window; Cemgil e^(−0.06²/(2·0.04²)) = e^(−1.125) per beat;
// continuity phase 0.06 / 0.5 = 0.12 < 0.175; P: 6 bins apart, inside w = round(0.2 · 50) = 10.
TEST(EvalMeasures, ShiftedBy60msStillHitsTheFWindow) {
  const Scores s = evaluate_beats(reference(), shifted(reference(), 0.06));
  expect_scores(s, 1, std::exp(-1.125), 1, 1, 1, 1, 1);
}

// 80 ms late (or early): outside the F window, so F = 0; Cemgil e^(−2); continuity phase
// 0.08 / 0.5 = 0.16 is still < 0.175, and 8 bins < w = 10: both still score 1.
TEST(EvalMeasures, ShiftedBy80msMissesTheFWindowOnly) {
  for (const double by : {0.08, -0.08}) {
    const Scores s = evaluate_beats(reference(), shifted(reference(), by));
    expect_scores(s, 0, std::exp(-2.0), 1, 1, 1, 1, 1);
  }
}

// 120 ms: phase 0.24 > 0.175 for every variation (off-beats are 130 ms away), 12 bins > 10.
TEST(EvalMeasures, ShiftedBy120msFailsEveryMeasure) {
  const Scores s = evaluate_beats(reference(), shifted(reference(), 0.12));
  expect_scores(s, 0, gauss(0.12), 0, 0, 0, 0, 0);
}

// mir_eval tests a window as e − w ≤ r ≤ e + w: with e = 6.07, e − 0.07 rounds to 6.0, so the pair
// counts although |6.0 − 6.07| = 0.0700000000000003 > 0.07 in doubles.
TEST(EvalMeasures, FWindowEdgeIsTestedAsMirEvalDoes) {
  ASSERT_GT(std::abs(6.0 - 6.07), 0.07);
  EXPECT_DOUBLE_EQ(evaluate_beats({6.0}, {6.07}).f_measure, 1.0);
  EXPECT_DOUBLE_EQ(evaluate_beats({6.0}, {6.0701}).f_measure, 0.0);
}

// Double tempo: 15 estimates every 0.25 s from 6.0 to 9.5. F: 8 matches, precision 8/15,
// recall 1 → F = 16/23; Cemgil: 8 exact / (½ (15 + 8)) = 16/23; CML: every estimated interval is
// half the annotated one → 0; AML: the double variation equals the estimate → 15/15; P: 8
// coinciding bins / max(15, 8).
TEST(EvalMeasures, DoubleTempoScoresAtAnyMetricalLevelOnly) {
  std::vector<double> e;
  for (int i = 0; i < 15; ++i) e.push_back(6.0 + 0.25 * i);
  expect_scores(evaluate_beats(reference(), e), 16.0 / 23, 16.0 / 23, 0, 0, 1, 1, 8.0 / 15);
}

// Half tempo: 6, 7, 8, 9. F: precision 1, recall 1/2 → 2/3; Cemgil: (4 + 4 e^(−78.125)) / 6;
// CML 0 (period ratio 2); AML: the half-tempo-odd variation equals it → 1; P: 4 / 8.
TEST(EvalMeasures, HalfTempoScoresAtAnyMetricalLevelOnly) {
  const std::vector<double> e{6.0, 7.0, 8.0, 9.0};
  expect_scores(evaluate_beats(reference(), e), 2.0 / 3, (4 + 4 * gauss(0.5)) / 6, 0, 0, 1, 1, 0.5);
}

// Off-beat: 6.25 … 9.75. Nothing within 70 ms, Cemgil e^(−19.53125); the off-beat variation has
// 7 beats (6.25 … 9.25): 7 estimates match, the 8th's nearest annotation is taken. The
// accuracies divide by max(7, 8) = 8 → 7/8. P: 25 bins apart > 10.
TEST(EvalMeasures, OffBeatScoresAtAnyMetricalLevelOnly) {
  const Scores s = evaluate_beats(reference(), shifted(reference(), 0.25));
  expect_scores(s, 0, gauss(0.25), 0, 0, 7.0 / 8, 7.0 / 8, 0);
}

// One beat (7.5 s) missing in the middle. F: 7/8 recall → 14/15; Cemgil (7 + e^(−78.125)) / 7.5.
// Continuity: 8.0 s follows 7.0 s, an interval of 1 s against 0.5 s → wrong; runs of 3 and 3:
// CMLc = 3/8 and CMLt = 6/8 — divided by max(#annotations, #estimates) = 8, not by the 7
// estimates (mir_eval's quirk). No other variation does better. P: 7 pairs / 8.
TEST(EvalMeasures, MissingBeatBreaksContinuity) {
  std::vector<double> e = reference();
  e.erase(e.begin() + 3);
  expect_scores(evaluate_beats(reference(), e), 14.0 / 15, (7 + gauss(0.5)) / 7.5, 3.0 / 8, 6.0 / 8,
                3.0 / 8, 6.0 / 8, 7.0 / 8);
}

// An extra estimate in the middle (7.75 s): its nearest annotation (7.5 s, first of a tie with
// 8.0 s) is taken already, and the next estimate's interval (0.25 s) is half the annotated one;
// 7 of 9 correct, longest run 4 (6.0 … 7.5 s), both divided by max(8, 9) = 9.
TEST(EvalMeasures, ExtraBeatBreaksContinuity) {
  std::vector<double> e = reference();
  e.insert(e.begin() + 4, 7.75);
  const Scores s = evaluate_beats(reference(), e);
  EXPECT_NEAR(s.cmlc, 4.0 / 9, kExact);
  EXPECT_NEAR(s.cmlt, 7.0 / 9, kExact);
  EXPECT_NEAR(s.f_measure, 2.0 * (8.0 / 9) / (8.0 / 9 + 1), kExact);
}

// Each estimate and each annotation is matched at most once, and the matching is the largest
// possible: 6.06 is nearer to 6.1 than to 6.0, but pairing it with 6.0 lets 6.16 take 6.1.
TEST(EvalMeasures, FMeasureIsAMaximumOneToOneMatching) {
  EXPECT_DOUBLE_EQ(evaluate_beats({6.0, 7.0}, {6.0, 6.03}).f_measure, 0.5);
  EXPECT_DOUBLE_EQ(evaluate_beats({6.0, 6.1}, {6.06, 6.16}).f_measure, 1.0);
}

// P-score bins are ceil(t · 100) after shifting the earliest beat to 0: 95 ms and 92.5 ms late
// land in bin 10 (inside w = 10), 102.5 ms in bin 11 (outside). Rounding instead of ceil would
// put 102.5 ms in bin 10 and score 1.
TEST(EvalMeasures, PScoreQuantisesWithCeil) {
  for (const double by : {0.095, -0.095, 0.0925}) {
    EXPECT_DOUBLE_EQ(evaluate_beats(reference(), shifted(reference(), by)).p_score, 1.0) << by;
  }
  EXPECT_DOUBLE_EQ(evaluate_beats(reference(), shifted(reference(), 0.1025)).p_score, 0.0);
  // Not one-to-one: both estimates lie within w = 20 bins of the first annotation → 2 / 2.
  EXPECT_DOUBLE_EQ(evaluate_beats({6.0, 7.0}, {6.0, 6.03}).p_score, 1.0);
}

// A 10-ms bin holds 1 however many beats fall into it: a duplicated estimate adds no pair but
// counts in max(#ref, #est) → 8 / 9. (Shifted 4 ms, it is in the next bin: 9 pairs / 9.)
TEST(EvalMeasures, PScoreCountsABinOnce) {
  std::vector<double> e = reference();
  e.insert(e.begin(), 6.0);
  EXPECT_NEAR(evaluate_beats(reference(), e).p_score, 8.0 / 9, kExact);
  std::vector<double> f = reference();
  f.insert(f.begin() + 1, 6.004);
  EXPECT_NEAR(evaluate_beats(reference(), f).p_score, 1.0, kExact);
}

// An annotation serves one estimate only. With loose tolerances (0.9) both 6.5 and 6.6 pass the
// phase and period tests against the annotation 6.5; the first takes it, the second fails:
// CMLt = 1 / max(8, 2). (Under the default 0.175 two estimates near one annotation are always
// < 0.35 intervals apart and fail the period test anyway.)
TEST(EvalMeasures, ContinuityUsesEachAnnotationOnce) {
  EvalOptions loose;
  loose.continuity_phase_tolerance = 0.9;
  loose.continuity_period_tolerance = 0.9;
  const Scores s = evaluate_beats(reference(), {6.5, 6.6}, loose);
  EXPECT_NEAR(s.cmlt, 1.0 / 8, kExact);
  EXPECT_NEAR(s.cmlc, 1.0 / 8, kExact);
}

// 7.125 is exactly as far from 7.0 as from 7.25: the earlier annotation is its nearest (as
// np.argmin picks), whose interval of 1 s makes the phase 0.125 (correct); the later one's
// interval of 0.25 s would make it 0.5 (wrong). CMLt = 2 / max(3, 2).
TEST(EvalMeasures, ContinuityTieGoesToTheEarlierAnnotation) {
  const Scores s = evaluate_beats({6.0, 7.0, 7.25}, {6.125, 7.125});
  EXPECT_NEAR(s.cmlt, 2.0 / 3, kExact);
}

// At the first annotation the intervals starting there are used, even for a later estimate:
// 6.0 follows a stray 5.2 (backward interval 0.8 s), but its forward interval (0.5 s) matches
// the annotation's. 8 of 9 correct, one run: CMLc = CMLt = 8/9.
TEST(EvalMeasures, ContinuityLooksForwardAtTheFirstAnnotation) {
  std::vector<double> e = reference();
  e.insert(e.begin(), 5.2);
  const Scores s = evaluate_beats(reference(), e);
  EXPECT_NEAR(s.cmlc, 8.0 / 9, kExact);
  EXPECT_NEAR(s.cmlt, 8.0 / 9, kExact);
}

TEST(EvalMeasures, EmptyInputsScoreZero) {
  expect_scores(evaluate_beats(reference(), {}), 0, 0, 0, 0, 0, 0, 0);
  expect_scores(evaluate_beats({}, reference()), 0, 0, 0, 0, 0, 0, 0);
  expect_scores(evaluate_beats({}, {}), 0, 0, 0, 0, 0, 0, 0);
  // Everything before the 5-s skip: nothing left.
  const Scores s = evaluate_beats({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0});
  expect_scores(s, 0, 0, 0, 0, 0, 0, 0);
  EXPECT_EQ(s.reference_beats, 0u);
  EXPECT_EQ(s.estimated_beats, 0u);
}

// One beat: the continuity measures and the P-score need intervals and are 0; F and Cemgil are
// defined (mir_eval computes them too): precision 1, recall 1/8 → F = 2/9; Cemgil ≈ 1 / 4.5.
TEST(EvalMeasures, OneBeatScoresOnlyFAndCemgil) {
  const Scores s = evaluate_beats(reference(), {6.0});
  double cemgil = 0.0;
  for (const double r : reference()) cemgil += gauss(r - 6.0);
  expect_scores(s, 2.0 / 9, cemgil / 4.5, 0, 0, 0, 0, 0);
  const Scores t = evaluate_beats({6.0}, reference());
  EXPECT_NEAR(t.f_measure, 2.0 / 9, kExact);
  EXPECT_EQ(t.cmlt, 0.0);
  EXPECT_EQ(t.p_score, 0.0);
}

// mir_eval keeps beats at t ≥ skip (5.0 exactly is kept).
TEST(EvalMeasures, SkipKeepsBeatsAtTheSkipTime) {
  const Scores s = evaluate_beats({4.999, 5.0, 5.5, 6.0}, {5.0, 5.5, 6.0});
  EXPECT_EQ(s.reference_beats, 3u);
  EXPECT_EQ(s.estimated_beats, 3u);
  EXPECT_DOUBLE_EQ(s.f_measure, 1.0);
  EvalOptions none;
  none.skip_s = 0.0;
  EXPECT_EQ(evaluate_beats({1.0, 2.0}, {1.0}, none).reference_beats, 2u);
}

// Property: a perfect estimate scores 1 on every measure whatever the (irregular) tempo.
TEST(EvalMeasures, IrregularPerfectEstimateScoresOne) {
  std::vector<double> r;
  double t = 5.0;
  for (int i = 0; i < 60; ++i) {
    t += 0.4 + 0.05 * std::sin(0.7 * i);
    r.push_back(t);
  }
  expect_scores(evaluate_beats(r, r), 1, 1, 1, 1, 1, 1, 1);
}

TEST(EvalMeasures, UnsortedOrNonFiniteBeatsAreInputErrors) {
  EXPECT_THROW(evaluate_beats({6.0, 5.5}, {6.0}), InputError);
  EXPECT_THROW(evaluate_beats({6.0}, {7.0, 6.5}), InputError);
  EXPECT_THROW(evaluate_beats({6.0, std::numeric_limits<double>::quiet_NaN()}, {6.0}), InputError);
  EXPECT_THROW(evaluate_beats({6.0}, {std::numeric_limits<double>::infinity()}), InputError);
  // FuzzRegression: a time past any recording (its P-score bin overflowed a long long).
  EXPECT_THAT([] { evaluate_beats({6.0, 1.01e134}, {6.0, 7.0}); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("reference beats: beat 1 at 1.01e+134 s is beyond any recording")));
  EXPECT_NO_THROW(evaluate_beats({6.0, 1e9}, {6.0, 7.0}));
  // Equal times are allowed (as in mir_eval).
  EXPECT_NO_THROW(evaluate_beats({6.0, 6.0, 6.5}, {6.0, 6.5, 6.5}));
}

TEST(EvalOptionsTest, DefaultsAreTheLiterature) {
  const EvalOptions o;
  EXPECT_EQ(o.skip_s, 5.0);
  EXPECT_EQ(o.f_measure_window_s, 0.07);
  EXPECT_EQ(o.cemgil_sigma_s, 0.04);
  EXPECT_EQ(o.continuity_phase_tolerance, 0.175);
  EXPECT_EQ(o.continuity_period_tolerance, 0.175);
  EXPECT_EQ(o.p_score_threshold, 0.2);
  EXPECT_NO_THROW(o.validate());
}

TEST(EvalOptionsTest, EveryOutOfRangeOptionIsAnOptionErrorNamingIt) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* name;
    double EvalOptions::*field;
    std::vector<double> bad;
  };
  const std::vector<Case> cases{
      {"skip_s", &EvalOptions::skip_s, {-0.1, nan, inf}},
      {"f_measure_window_s", &EvalOptions::f_measure_window_s, {0.0, -0.07, 1.01, nan}},
      {"cemgil_sigma_s", &EvalOptions::cemgil_sigma_s, {0.0, 1.5, nan}},
      {"continuity_phase_tolerance", &EvalOptions::continuity_phase_tolerance, {0.0, 1.0, nan}},
      {"continuity_period_tolerance", &EvalOptions::continuity_period_tolerance, {0.0, 1.0, nan}},
      {"p_score_threshold", &EvalOptions::p_score_threshold, {0.0, 1.0, -0.2, nan}},
  };
  for (const Case& c : cases) {
    for (const double v : c.bad) {
      EvalOptions o;
      o.*c.field = v;
      try {
        o.validate();
        ADD_FAILURE() << c.name << " = " << v << " was accepted";
      } catch (const OptionError& e) {
        EXPECT_THAT(e.what(), HasSubstr(c.name)) << v;
      }
      EXPECT_THROW(evaluate_beats(reference(), reference(), o), OptionError) << c.name;
    }
  }
  EvalOptions edge;
  edge.skip_s = 0.0;
  edge.f_measure_window_s = 1.0;
  edge.cemgil_sigma_s = 1.0;
  EXPECT_NO_THROW(edge.validate());
}

TEST(EvalReader, ReadsCommentsExtraColumnsAndCrlf) {
  test::TempDir tmp;
  const fs::path p = tmp / "song.beats";
  test::write_text(p,
                   "# beats of a song\r\n"
                   "\r\n"
                   "0.5\t1\r\n"
                   "  1.0 2   # a downbeat\r\n"
                   "1.5,3\r\n"
                   "2 4 extra fields\r\n"
                   "2.5e0");  // no final newline
  EXPECT_EQ(read_beat_annotations(p.string()), (std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5}));
}

// Issue 23, item 11: a UTF-8 byte-order mark before the first time is skipped.
TEST(EvalReader, AByteOrderMarkIsSkipped) {
  test::TempDir tmp;
  test::write_text(tmp / "bom.beats", "\xEF\xBB\xBF" "0.5\n1.0\n");
  EXPECT_EQ(read_beat_annotations((tmp / "bom.beats").string()), (std::vector<double>{0.5, 1.0}));
}

TEST(EvalReader, EmptyFileHasNoBeats) {
  test::TempDir tmp;
  test::write_text(tmp / "empty.beats", "# nothing\n\n");
  EXPECT_TRUE(read_beat_annotations((tmp / "empty.beats").string()).empty());
}

// The message names the file and the line, and quotes what was found.
TEST(EvalReader, BadLinesAreInputErrorsNamingFileAndLine) {
  test::TempDir tmp;
  const struct {
    const char* text;
    const char* line;
    const char* found;
  } cases[] = {
      {"0.5\n1.0\nabc\n", "line 3", "\"abc\""},
      {"0.5\r\n1.0x 2\r\n", "line 2", "\"1.0x\""},
      {"# c\n0.5\nnan\n", "line 3", "\"nan\""},
      {"1.0\n0.5\n", "line 2", "must not decrease"},
      // FuzzRegression (beat_annotations): 10 followed by 160 nines.
      {"0.\n1400\n1e140\n", "line 3", "the beat time 1e140 s is beyond any recording"},
  };
  for (const auto& c : cases) {
    const fs::path p = tmp / "bad.beats";
    test::write_text(p, c.text);
    try {
      read_beat_annotations(p.string());
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr(p.string()), HasSubstr(c.line), HasSubstr(c.found)));
    }
  }
}

TEST(EvalReader, MissingFileIsAnInputError) {
  test::TempDir tmp;
  const fs::path p = tmp / "absent.beats";
  try {
    read_beat_annotations(p.string());
    ADD_FAILURE() << "accepted a missing file";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
  }
}

TEST(EvalReader, ReadsTheSharedAnnotations) {
  KEYPOSE_REQUIRE_SHARED(dir, "beats/gtzan_blues_00000.beats");
  const std::vector<double> beats = read_beat_annotations(dir.string());
  ASSERT_EQ(beats.size(), 31u);  // SOURCES.tsv: n_beats 31
  EXPECT_EQ(beats.front(), 0.217);
  EXPECT_EQ(beats[1], 0.695);
}

}  // namespace
}  // namespace keypose::beat
