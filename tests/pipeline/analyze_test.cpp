#include "keypose/pipeline/analyze.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "keypose/demo/score.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"
#include "support/synthetic.hpp"
#include "support/test_data.hpp"

namespace keypose::pipeline {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The bar for the built-in example: keyposes within ±1 frame of the truth.
constexpr std::size_t kMatchToleranceFrames = 1;
constexpr double kMinPrecision = 0.9;
constexpr double kMinRecall = 0.9;

// One demo dance shared by the tests of this file (writing it takes a moment).
class DemoDance : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    truth_ = new demo::Truth(demo::write_demo_dance(((*dir_) / "dance").string()));
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete dir_;
  }
  static std::string dance() { return ((*dir_) / "dance").string(); }
  static test::TempDir* dir_;
  static demo::Truth* truth_;
};
test::TempDir* DemoDance::dir_ = nullptr;
demo::Truth* DemoDance::truth_ = nullptr;

std::vector<std::size_t> keypose_frames(const AnalyzeResult& r) {
  std::vector<std::size_t> f;
  for (const auto& k : r.keyposes.keyposes) f.push_back(k.frame);
  return f;
}

TEST_F(DemoDance, FindsTheTrueKeyposes) {
  const AnalyzeResult r = analyze(dance());
  EXPECT_NEAR(r.beats.tempo_bpm, truth_->tempo_bpm, 1.0);
  const auto s = demo::score_frames(truth_->keypose_frames, keypose_frames(r), kMatchToleranceFrames);
  EXPECT_GE(s.precision, kMinPrecision) << s.matched << " of " << s.detected << " found are true";
  EXPECT_GE(s.recall, kMinRecall) << s.matched << " of " << s.truth << " true ones found";
  // Through beats (the figure moving at full speed) must not become keyposes.
  const auto through = demo::score_frames(truth_->through_frames, keypose_frames(r), kMatchToleranceFrames);
  EXPECT_LE(static_cast<double>(through.matched), 0.1 * static_cast<double>(truth_->through_frames.size()));
  ASSERT_TRUE(r.reduction.keypose && r.reduction.uniform && r.reduction.all_frames);
  EXPECT_EQ(r.reduction.keypose->frames.size(), r.keyposes.keyposes.size());
  EXPECT_EQ(r.reduction.uniform->frames.size(), r.keyposes.keyposes.size());
}

TEST_F(DemoDance, RotatingTheDanceAboutTheVerticalLeavesKeyposesUnchanged) {
  AnalyzeOptions o;
  o.reduce.space = reduce::PoseSpace::heading;
  motion::RawMotion raw = io::read_dance_folder(dance());
  const AnalyzeResult a = analyze(motion::prepare(raw), o);
  test::rotate_raw_about_y(raw, 2.1, 350.0, -120.0);  // centimetres, as the folder stores them
  const AnalyzeResult b = analyze(motion::prepare(raw), o);
  EXPECT_EQ(keypose_frames(a), keypose_frames(b));
  ASSERT_TRUE(a.reduction.keypose && b.reduction.keypose);
  for (std::size_t d = 0; d < 5; ++d) {
    EXPECT_NEAR(a.reduction.keypose->contribution[d], b.reduction.keypose->contribution[d], 1e-9);
  }
  EXPECT_NEAR(a.reduction.keypose->errors.error_total_m, b.reduction.keypose->errors.error_total_m, 1e-6);
}

TEST_F(DemoDance, AudioOffsetPastTheEndIsAnError) {
  AnalyzeOptions o;
  o.audio_offset_s = 1e4;
  try {
    (void)analyze(dance(), o);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("past the end of the song"));
    EXPECT_THAT(e.what(), HasSubstr("audio.wav"));
  }
}

TEST_F(DemoDance, SongEndingBeforeTheMotionIsAWarning) {
  AnalyzeOptions o;
  // Start the motion 30 s into a ~67 s song: the last half of the motion has no music.
  o.audio_offset_s = truth_->audio_offset_s + 30.0;
  const AnalyzeResult r = analyze(dance(), o);
  bool warned = false;
  for (const auto& w : r.warnings) warned = warned || w.find("song ends") != std::string::npos;
  EXPECT_TRUE(warned);
  ASSERT_FALSE(r.beats_motion_s.empty());
  EXPECT_LE(r.beats_motion_s.back(), r.audio.duration_s - *o.audio_offset_s + 1e-9);
}

TEST_F(DemoDance, ReadingWhileTrackingGivesTheSameAnalysis) {
  // load_inputs tracks the song while the motion is read; analyze(clip) tracks it afterwards.
  const Inputs in = load_inputs(dance(), {});
  ASSERT_TRUE(in.song.has_value());
  EXPECT_EQ(in.song->path, io::dance_folder_song(dance()));
  ASSERT_TRUE(in.song->beats.has_value());
  const AnalyzeResult overlapped = analyze(dance());
  const AnalyzeResult sequential = analyze(load_motion(dance()));
  EXPECT_EQ(overlapped.beats.beats_s, sequential.beats.beats_s);
  EXPECT_EQ(overlapped.beats.tempo_bpm, sequential.beats.tempo_bpm);
  ASSERT_EQ(overlapped.keyposes.keyposes.size(), sequential.keyposes.keyposes.size());
  for (std::size_t i = 0; i < overlapped.keyposes.keyposes.size(); ++i) {
    EXPECT_EQ(overlapped.keyposes.keyposes[i].frame, sequential.keyposes.keyposes[i].frame);
  }
  ASSERT_TRUE(overlapped.reduction.keypose && sequential.reduction.keypose);
  EXPECT_EQ(overlapped.reduction.keypose->errors.error_total_m,
            sequential.reduction.keypose->errors.error_total_m);
}

TEST_F(DemoDance, ASongTrackedWithOtherOptionsIsTrackedAgain) {
  Inputs in = load_inputs(dance(), {});
  ASSERT_TRUE(in.song && in.song->beats);
  in.song->beats->beats_s = {1.0, 2.0};  // not what tracking gives
  AnalyzeOptions same;
  const AnalyzeResult used = analyze(in.clip, same, in.song);
  EXPECT_EQ(used.beats.beats_s, (std::vector<double>{1.0, 2.0}));  // same song, same options: used
  AnalyzeOptions other;
  other.beat.min_bpm = 50.0;
  const AnalyzeResult again = analyze(in.clip, other, in.song);
  EXPECT_GT(again.beats.beats_s.size(), 2u);  // other options: tracked again
}

TEST(Analyze, MotionErrorsComeBeforeSongErrorsAndSongErrorsStillCome) {
  test::TempDir tmp;
  const fs::path d = tmp / "d";
  std::vector<double> world(30 * 23 * 3);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = static_cast<double>(i % 71) + 0.01 * static_cast<double>(i);
  io::write_dance_folder(d.string(), world, 30, 0, 30);
  test::write_text(d / "audio.wav", "RIFF this is not a song");
  try {  // a good motion, a broken song: the song's error, from analyze()
    (void)analyze(d.string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("audio.wav"));
  }
  test::write_text(d / "skeletons.json", "{\"length\": 3");
  try {  // both broken: the motion's error first, as when read one after the other
    (void)analyze(d.string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("skeletons.json"));
  }
}

TEST(Analyze, NoSongIsAClearError) {
  test::TempDir tmp;
  std::vector<double> world(30 * 23 * 3);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = static_cast<double>(i % 71) + 0.01 * static_cast<double>(i);
  io::write_dance_folder((tmp / "d").string(), world, 30, 0, 30);
  try {
    (void)analyze((tmp / "d").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("--audio"));
  }
}

TEST(Analyze, SharedDancesArePlausible) {
  KEYPOSE_REQUIRE_SHARED(root, "dance");
  // Tempi of the dances in the set (WDSF ranges, beats per minute: cha-cha 120–128, rumba 96–104,
  // waltz 84–90), widened by 10 % for tempo drift and tracker error. The folder name says the
  // dance: DANCE_<C|R|W>_n.
  struct Range {
    char dance;
    double min_bpm, max_bpm;
  };
  constexpr Range kRanges[] = {{'C', 108.0, 141.0}, {'R', 86.0, 114.0}, {'W', 76.0, 99.0}};
  std::size_t dances = 0;
  for (const auto& entry : fs::directory_iterator(root)) {
    if (!io::is_dance_folder(entry.path().string())) continue;
    ++dances;
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const AnalyzeResult r = analyze(entry.path().string());
    for (const auto& range : kRanges) {
      if (name.size() > 6 && name[6] == range.dance) {
        EXPECT_GE(r.beats.tempo_bpm, range.min_bpm);
        EXPECT_LE(r.beats.tempo_bpm, range.max_bpm);
      }
    }
    const double share = static_cast<double>(r.keyposes.keyposes.size()) / static_cast<double>(r.beats_motion_s.size());
    EXPECT_GE(share, 0.05);
    EXPECT_LE(share, 1.0);
    ASSERT_TRUE(r.reduction.keypose && r.reduction.uniform);
    for (double c : r.reduction.keypose->contribution) {
      EXPECT_GT(c, 0.0);
      EXPECT_LE(c, 1.0);
    }
    for (const auto& k : r.keyposes.keyposes) EXPECT_TRUE(r.clip.valid(k.frame));
  }
  EXPECT_GT(dances, 0u);
}

}  // namespace
}  // namespace keypose::pipeline
