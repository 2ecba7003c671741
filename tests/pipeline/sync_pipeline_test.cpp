// One clock for motion and music, end to end (issue 17): the built-in example with a known sync
// error, a song that is not the dance's, the beat level from the dance, and bad input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "keypose/demo/score.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;

/// The tolerances: the offset within one frame of the 25-Hz motion, the drift within
/// 0.05 %, and the keyposes back to precision and recall 0.95 against the truth.
constexpr double kOffsetToleranceS = 1.0 / 25.0;
constexpr double kRatioTolerance = 5e-4;
constexpr double kMinScore = 0.95;

struct DemoRun {
  demo::Truth truth;
  pipeline::AnalyzeResult result;
  demo::Score score;
};

DemoRun run_demo(const fs::path& dir, const demo::DemoOptions& o, pipeline::AnalyzeOptions options = {}) {
  DemoRun r;
  r.truth = demo::write_demo_dance(dir.string(), o);
  r.result = pipeline::analyze(dir.string(), options);
  std::vector<std::size_t> found;
  for (const auto& k : r.result.keyposes.keyposes) found.push_back(k.frame);
  r.score = demo::score_frames(r.truth.keypose_frames, found, 1);
  return r;
}

TEST(SyncPipeline, RecoversAKnownOffsetAndDriftOfTheSong) {
  TempDir tmp;
  struct Case {
    double offset_error_s, drift;
  };
  for (const Case c : {Case{0.23, 0.0}, Case{0.23, 0.008}, Case{0.23, -0.015}}) {
    SCOPED_TRACE(::testing::Message() << "offset error " << c.offset_error_s << " s, drift " << c.drift);
    demo::DemoOptions o;
    o.song_offset_error_s = c.offset_error_s;
    o.song_drift = c.drift;
    const DemoRun r = run_demo(tmp / ("d" + std::to_string(c.drift)), o);
    const sync::Result& s = r.result.sync;
    EXPECT_TRUE(s.applied) << s.decision;
    EXPECT_EQ(s.estimate.basis, "pauses");
    EXPECT_NEAR(s.used.offset_s, r.truth.true_offset_s, kOffsetToleranceS);
    EXPECT_NEAR(s.used.rate_ratio, r.truth.true_rate_ratio, kRatioTolerance);
    EXPECT_NEAR(r.result.audio.offset_s, r.truth.true_offset_s, kOffsetToleranceS);
    EXPECT_NEAR(r.result.clip.rate_hz(), 25.0 * r.truth.true_rate_ratio, 25.0 * kRatioTolerance);
    EXPECT_GE(r.score.precision, kMinScore);
    EXPECT_GE(r.score.recall, kMinScore);
    EXPECT_TRUE(r.result.evidence.locked);
    // The evidence at the given sync was poor: that is why the estimate was applied.
    EXPECT_GT(s.evidence_given.p_value, 1e-3);
  }
}

TEST(SyncPipeline, WithoutTheSyncTheShiftedSongLosesTheKeyposes) {
  TempDir tmp;
  demo::DemoOptions o;
  o.song_offset_error_s = 0.23;
  pipeline::AnalyzeOptions off;
  off.sync.mode = sync::Mode::off;
  const DemoRun r = run_demo(tmp / "d", o, off);
  EXPECT_FALSE(r.result.sync.applied);
  EXPECT_EQ(r.result.sync.used, r.result.sync.given);
  EXPECT_LT(r.score.recall, 0.5);  // what --sync auto repairs
  EXPECT_FALSE(r.result.evidence.locked);
}

TEST(SyncPipeline, AutoLeavesACorrectTakeAsItIs) {
  // `auto` is the default only if it never makes a correct take worse: on correct takes of the
  // built-in example (two tempi, two seeds, both metres) it applies nothing and the keyposes are
  // those of --sync off.
  TempDir tmp;
  struct Case {
    double tempo;
    int bar;
    std::uint64_t seed;
  };
  for (const Case c : {Case{116.0, 4, 20101}, Case{96.0, 4, 3}, Case{87.0, 3, 5}}) {
    SCOPED_TRACE(c.tempo);
    demo::DemoOptions o;
    o.tempo_bpm = c.tempo;
    o.beats_per_bar = c.bar;
    o.seed = c.seed;
    o.duration_s = 40.0;
    const DemoRun automatic = run_demo(tmp / ("a" + std::to_string(c.seed)), o);
    pipeline::AnalyzeOptions off;
    off.sync.mode = sync::Mode::off;
    const DemoRun fixed = run_demo(tmp / ("o" + std::to_string(c.seed)), o, off);
    EXPECT_FALSE(automatic.result.sync.applied) << automatic.result.sync.decision;
    EXPECT_EQ(automatic.result.sync.estimate.basis, "pauses");  // found, not needed
    EXPECT_EQ(automatic.score.matched, fixed.score.matched);
    EXPECT_EQ(automatic.result.keyposes.keyposes.size(), fixed.result.keyposes.keyposes.size());
    EXPECT_TRUE(automatic.result.evidence.locked);
  }
}

TEST(SyncPipeline, ASongThatIsNotTheDancesIsNotLockedAndTheSyncAppliesNothing) {
  TempDir tmp;
  demo::DemoOptions other;
  other.tempo_bpm = 131.0;
  other.seed = 7;
  demo::write_demo_dance((tmp / "other").string(), other);
  demo::DemoOptions o;
  demo::write_demo_dance((tmp / "dance").string(), o);
  pipeline::AnalyzeOptions options;
  options.audio_path = (tmp / "other" / "audio.wav").string();
  const pipeline::AnalyzeResult r = pipeline::analyze((tmp / "dance").string(), options);
  EXPECT_FALSE(r.evidence.locked);
  EXPECT_GT(r.evidence.p_value, 0.05);
  EXPECT_FALSE(r.sync.applied) << r.sync.decision;
  EXPECT_EQ(r.sync.used, r.sync.given);
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("not beat-locked beyond chance") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(SyncPipeline, ASharedSongUnderTheExampleIsNotLockedEither) {
  KEYPOSE_REQUIRE_SHARED(song, "dance/DANCE_C_2/audio.mp3");
  TempDir tmp;
  demo::write_demo_dance((tmp / "dance").string(), demo::DemoOptions{});
  pipeline::AnalyzeOptions options;
  options.audio_path = song.string();
  const pipeline::AnalyzeResult r = pipeline::analyze((tmp / "dance").string(), options);
  EXPECT_FALSE(r.evidence.locked);
  EXPECT_GT(r.evidence.p_value, 0.05);
  EXPECT_FALSE(r.sync.applied) << r.sync.decision;
}

TEST(BeatLevel, AThreeFourExampleWhoseAccentsSuggestDoubleTimeKeepsItsTempo) {
  TempDir tmp;
  demo::DemoOptions o;
  o.tempo_bpm = 87.0;
  o.beats_per_bar = 3;
  o.eighth_accents = true;
  const DemoRun r = run_demo(tmp / "waltz", o);
  // The music alone: double time. The dance: 87.
  EXPECT_NEAR(r.result.level.tempo_music_bpm, 174.0, 2.0);
  EXPECT_NEAR(r.result.beats.tempo_bpm, 87.0, 1.0);
  EXPECT_EQ(r.result.level.level, "×½");
  EXPECT_EQ(r.result.level.basis, "pauses");
  EXPECT_THAT(r.result.level.reason, HasSubstr("the pauses follow the"));
  EXPECT_GE(r.score.recall, kMinScore);
  EXPECT_GE(r.score.precision, kMinScore);
  // --beat-level music keeps the music's double time, with half the beats unexplained.
  pipeline::AnalyzeOptions music;
  music.beat_level = sync::LevelMode::music;
  const pipeline::AnalyzeResult m = pipeline::analyze((tmp / "waltz").string(), music);
  EXPECT_NEAR(m.beats.tempo_bpm, 174.0, 2.0);
  EXPECT_EQ(m.level.chosen, 0u);
  EXPECT_FALSE(m.evidence.locked);
}

TEST(BeatLevel, TheSyncOfADoubleTimeSongIsFoundOnTheDancesLevel) {
  // The 3/4 example with a song late and slow: the music alone is at double time, where the
  // pauses (on every other beat) hardly lock; on its ×½ level they do, and the estimate found
  // there is applied because the dance follows that level.
  TempDir tmp;
  demo::DemoOptions o;
  o.tempo_bpm = 87.0;
  o.beats_per_bar = 3;
  o.eighth_accents = true;
  o.song_offset_error_s = 0.23;
  o.song_drift = 0.008;
  const DemoRun r = run_demo(tmp / "waltz", o);
  const sync::Result& s = r.result.sync;
  EXPECT_TRUE(s.applied) << s.decision;
  EXPECT_NE(s.estimate.grid, 0u);
  EXPECT_NEAR(s.used.offset_s, r.truth.true_offset_s, kOffsetToleranceS);
  EXPECT_NEAR(s.used.rate_ratio, r.truth.true_rate_ratio, kRatioTolerance);
  EXPECT_NEAR(r.result.beats.tempo_bpm, 87.0 / 1.008, 1.0);
  EXPECT_GE(r.score.precision, kMinScore);
  EXPECT_GE(r.score.recall, 0.9);  // its long holds' pauses sit near the window's edge
}

TEST(SyncPipeline, PausesOncePerBarDoNotPullTheSong) {
  // DANCE_C_2's pauses lock to every other beat (its ×½ level, p ≈ 5e-4 there after a shift of
  // 0.4 s) but no more than to the music's own beats: that estimate is not used.
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_C_2");
  const pipeline::AnalyzeResult r = pipeline::analyze(dir.string());
  EXPECT_FALSE(r.sync.applied) << r.sync.decision;
  EXPECT_THAT(r.sync.decision, HasSubstr("the dance follows the music's level as much"));
  EXPECT_EQ(r.audio.offset_s, 156.0 / 25.0);
}

TEST(BeatLevel, AWaltzTrackedAtDoubleTimeReturnsToItsBar) {
  // A real slow waltz whose music level is given at double time (its beats and their midpoints):
  // the dancers' motion repeats every 3 beats of 87 BPM, 6 of the doubled grid, which no cycle of
  // 1–4 of its beats explains.
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_W_1");
  pipeline::AnalyzeOptions o;
  pipeline::Inputs in = pipeline::load_inputs(dir.string(), o);
  ASSERT_TRUE(in.song && in.song->beats);
  beat::BeatResult doubled = *in.song->beats;
  std::vector<double> b;
  for (std::size_t i = 0; i < doubled.beats_s.size(); ++i) {
    b.push_back(doubled.beats_s[i]);
    if (i + 1 < doubled.beats_s.size()) b.push_back(0.5 * (doubled.beats_s[i] + doubled.beats_s[i + 1]));
  }
  doubled.beats_s = b;
  doubled.tempo_bpm *= 2.0;
  const pause::Result pauses = pause::find_pauses(in.clip);
  sync::LevelOptions lo;
  const auto levels = sync::metrical_levels(doubled, lo);
  const sync::LevelChoice c = sync::choose_level(in.clip, pauses, doubled, levels,
                                                 sync::Alignment{in.clip.audio_offset_s(), 1.0}, lo);
  EXPECT_EQ(c.level, "×½") << c.reason;
  EXPECT_EQ(c.basis, "energy");
  EXPECT_NEAR(c.tempo_bpm, 87.0, 0.5);
  EXPECT_EQ(c.levels[c.chosen].lock.beats_per_cycle, 3);
  // And the music's own level (87) stays as it is.
  const auto own = sync::metrical_levels(*in.song->beats, lo);
  const sync::LevelChoice k = sync::choose_level(in.clip, pauses, *in.song->beats, own,
                                                 sync::Alignment{in.clip.audio_offset_s(), 1.0}, lo);
  EXPECT_EQ(k.chosen, 0u) << k.reason;
}

TEST(SyncPipeline, SharedDancesKeepTheirSyncOrMendItAndSaySo) {
  KEYPOSE_REQUIRE_SHARED(root, "dance");
  for (const char* name : {"DANCE_W_1", "DANCE_R_2"}) {
    SCOPED_TRACE(name);
    const pipeline::AnalyzeResult r = pipeline::analyze((root / name).string());
    EXPECT_FALSE(r.sync.decision.empty());
    EXPECT_GT(r.sync.measure.bar.lock, 0.5);  // ballroom: the motion follows the bar
    EXPECT_LT(r.sync.measure.beat.lock, 0.3);
    EXPECT_FALSE(r.evidence.locked);
    EXPECT_EQ(r.level.chosen, 0u);
  }
}

TEST(SyncPipeline, ASongShorterThanTheMotionIsMeasuredWhereThereIsMusic) {
  TempDir tmp;
  demo::DemoOptions song;
  song.duration_s = 20.0;  // its song lasts 2 + 20 + 1 s
  demo::write_demo_dance((tmp / "short").string(), song);
  demo::DemoOptions o;
  o.duration_s = 60.0;
  demo::write_demo_dance((tmp / "long").string(), o);
  pipeline::AnalyzeOptions options;
  options.audio_path = (tmp / "short" / "audio.wav").string();
  const pipeline::AnalyzeResult r = pipeline::analyze((tmp / "long").string(), options);
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("the song ends at motion time") != std::string::npos;
  EXPECT_TRUE(said);
  EXPECT_LE(r.beats_motion_s.back(), 21.5);
  EXPECT_TRUE(r.evidence.locked);  // the first 20 s follow their song
  EXPECT_FALSE(r.sync.applied) << r.sync.decision;
}

TEST(SyncPipeline, AnOffsetPastTheEndOfTheSongIsAnInputError) {
  TempDir tmp;
  demo::write_demo_dance((tmp / "d").string(), demo::DemoOptions{});
  pipeline::AnalyzeOptions o;
  o.audio_offset_s = 500.0;
  EXPECT_THAT(test::input_error([&] { (void)pipeline::analyze((tmp / "d").string(), o); }),
              HasSubstr("past the end of the song"));
  o.audio_offset_s = NAN;
  EXPECT_THROW((void)pipeline::analyze((tmp / "d").string(), o), OptionError);
  pipeline::AnalyzeOptions bad;
  bad.sync.max_drift = -0.01;
  EXPECT_THROW((void)pipeline::analyze((tmp / "d").string(), bad), OptionError);
}

TEST(SyncPipeline, ATakeWithoutPausesHasNoEvidenceAndSaysSo) {
  // A figure that never stops: a point moving at constant speed has no local minimum of energy.
  TempDir tmp;
  demo::DemoOptions o;
  o.duration_s = 20.0;
  demo::write_demo_dance((tmp / "d").string(), o);
  const pipeline::AnalyzeResult demo_run = pipeline::analyze((tmp / "d").string());
  motion::Clip still = demo_run.clip;
  pause::Options p;
  p.threshold_mode = pause::ThresholdMode::absolute;
  p.threshold_m_s = 1e-9;  // nothing is that still: no candidate at all
  pipeline::AnalyzeOptions options;
  options.pause = p;
  options.audio_path = (tmp / "d" / "audio.wav").string();
  options.audio_offset_s = 2.0;
  const pipeline::AnalyzeResult r = pipeline::analyze(std::move(still), options);
  EXPECT_TRUE(r.pauses.candidates.empty());
  EXPECT_EQ(r.evidence.hits, 0u);
  EXPECT_EQ(r.evidence.p_value, 1.0);
  EXPECT_FALSE(r.evidence.locked);
  EXPECT_FALSE(r.sync.applied);
  EXPECT_TRUE(r.keyposes.keyposes.empty());
  EXPECT_NE(r.sync.estimate.basis, "pauses");  // the energy may still lock: no pauses to place
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("no pause candidates at all") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(SyncPipeline, TheWindowOnTheDancerFollowsItsLag) {
  TempDir tmp;
  demo::write_demo_dance((tmp / "d").string(), demo::DemoOptions{});
  pipeline::AnalyzeOptions o;
  o.window_on_dancer = true;
  const pipeline::AnalyzeResult r = pipeline::analyze((tmp / "d").string(), o);
  EXPECT_DOUBLE_EQ(r.options.keypose.centre_s, r.sync.measure.lag_s);
  EXPECT_DOUBLE_EQ(r.evidence.centre_s, r.sync.measure.lag_s);
  EXPECT_TRUE(r.evidence.locked);
}

}  // namespace
}  // namespace keypose
