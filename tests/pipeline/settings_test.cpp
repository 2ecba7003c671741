#include "keypose/pipeline/settings.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"
#include "support/test_data.hpp"

namespace keypose::pipeline {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The message of the OptionError that `settings.options()` throws ("" when none).
std::string option_error(const AnalyzeSettings& settings) {
  try {
    (void)settings.options();
  } catch (const OptionError& e) {
    return e.what();
  }
  return "";
}

TEST(AnalyzeSettings, DefaultsAreTheLibraryDefaults) {
  const AnalyzeOptions o = AnalyzeSettings{}.options();
  const AnalyzeOptions library;
  EXPECT_EQ(o.read.rate_hz, library.read.rate_hz);
  EXPECT_EQ(o.read.asf_path, library.read.asf_path);
  EXPECT_EQ(o.prepare.frozen_min_frames, library.prepare.frozen_min_frames);
  EXPECT_FALSE(o.prepare.up_axis.has_value());
  EXPECT_EQ(o.prepare.gap_fill, library.prepare.gap_fill);
  EXPECT_EQ(o.prepare.max_gap_s, library.prepare.max_gap_s);
  EXPECT_EQ(o.prepare.lowpass_hz, library.prepare.lowpass_hz);
  EXPECT_TRUE(o.prepare.centre_names.empty());
  EXPECT_TRUE(o.prepare.heading_names.empty());
  EXPECT_EQ(o.pause.form, library.pause.form);
  EXPECT_EQ(o.pause.threshold_mode, library.pause.threshold_mode);
  EXPECT_EQ(o.pause.threshold_quantile, library.pause.threshold_quantile);
  EXPECT_EQ(o.pause.velocity_window_s, library.pause.velocity_window_s);
  EXPECT_EQ(o.pause.minimum_half_window_s, library.pause.minimum_half_window_s);
  EXPECT_TRUE(o.pause.weights.empty());
  EXPECT_EQ(o.beat.min_bpm, library.beat.min_bpm);
  EXPECT_EQ(o.beat.max_bpm, library.beat.max_bpm);
  EXPECT_EQ(o.beat.tempo_hint_bpm, library.beat.tempo_hint_bpm);
  EXPECT_EQ(o.beat.mode, library.beat.mode);
  EXPECT_EQ(o.keypose.window_s, library.keypose.window_s);
  EXPECT_EQ(o.reduce.space, library.reduce.space);
  EXPECT_EQ(o.reduce.dim, library.reduce.dim);
  EXPECT_FALSE(o.audio_offset_s.has_value());
  EXPECT_TRUE(o.audio_path.empty());
}

TEST(AnalyzeSettings, EveryFieldReachesItsOption) {
  AnalyzeSettings s;
  s.rate_hz = 60.0;
  s.asf = "a.asf";
  s.take = "Take 001";
  s.audio = "song.wav";
  s.audio_offset_s = 1.5;
  s.frozen_min_frames = 0;
  s.up_axis = "-z";
  s.gap_fill = "linear";
  s.max_gap_s = 0.5;
  s.lowpass_hz = 6.0;
  s.centre = "LASI, RASI";
  s.heading = "LASI,RASI";
  s.energy = "vector";
  s.threshold_quantile = 0.3;
  s.threshold_m_s = 0.2;
  s.velocity_window_s = 0.1;
  s.minimum_half_window_s = 0.05;
  s.min_bpm = 60.0;
  s.max_bpm = 180.0;
  s.tempo_hint_bpm = 120.0;
  s.constant_tempo = true;
  s.window_s = 0.08;
  s.pose = "world";
  s.dim = 5;
  const AnalyzeOptions o = s.options();
  EXPECT_EQ(o.read.rate_hz, 60.0);
  EXPECT_EQ(o.read.asf_path, "a.asf");
  EXPECT_EQ(o.read.take, "Take 001");
  EXPECT_EQ(o.audio_path, "song.wav");
  EXPECT_EQ(o.audio_offset_s, 1.5);
  EXPECT_EQ(o.prepare.frozen_min_frames, 0u);
  EXPECT_EQ(o.prepare.up_axis, motion::UpAxis::minus_z);
  EXPECT_EQ(o.prepare.gap_fill, motion::GapFill::linear);
  EXPECT_EQ(o.prepare.max_gap_s, 0.5);
  EXPECT_EQ(o.prepare.lowpass_hz, 6.0);
  EXPECT_THAT(o.prepare.centre_names, ElementsAre("LASI", "RASI"));
  EXPECT_THAT(o.prepare.heading_names, ElementsAre("LASI", "RASI"));
  EXPECT_EQ(o.pause.form, pause::EnergyForm::vector_sum);
  EXPECT_EQ(o.pause.threshold_mode, pause::ThresholdMode::absolute);  // --threshold-m-s > 0
  EXPECT_EQ(o.pause.threshold_m_s, 0.2);
  EXPECT_EQ(o.pause.threshold_quantile, 0.3);
  EXPECT_EQ(o.pause.velocity_window_s, 0.1);
  EXPECT_EQ(o.pause.minimum_half_window_s, 0.05);
  EXPECT_EQ(o.beat.min_bpm, 60.0);
  EXPECT_EQ(o.beat.max_bpm, 180.0);
  EXPECT_EQ(o.beat.tempo_hint_bpm, 120.0);
  EXPECT_EQ(o.beat.mode, beat::TempoMode::constant);
  EXPECT_EQ(o.keypose.window_s, 0.08);
  EXPECT_EQ(o.reduce.space, reduce::PoseSpace::world);
  EXPECT_EQ(o.reduce.dim, 5u);
}

TEST(AnalyzeSettings, WordsOutsideTheirSetNameTheLongOption) {
  AnalyzeSettings s;
  s.pose = "sideways";
  EXPECT_EQ(option_error(s), "--pose: expected world, relative or heading, got \"sideways\"");
  s = {};
  s.energy = "momentum";
  EXPECT_EQ(option_error(s), "--energy: expected speed or vector, got \"momentum\"");
  s = {};
  s.gap_fill = "spline";
  EXPECT_THAT(option_error(s), HasSubstr("--gap-fill: expected none, linear or cubic"));
  s = {};
  s.up_axis = "w";
  EXPECT_THAT(option_error(s), HasSubstr("--up-axis"));
  s = {};
  s.weights_preset = "feet";
  EXPECT_EQ(option_error(s), "--weights-preset: expected uniform or extremities, got \"feet\"");
  s = {};
  s.weights_preset = "uniform";
  s.weights = "w.txt";
  EXPECT_THAT(option_error(s), HasSubstr("excludes --weights"));
  s = {};
  s.heading = "a,b,c";
  EXPECT_EQ(option_error(s), "--heading: expected LEFT,RIGHT (two point names), got \"a,b,c\"");
  s = {};
  s.up_axis = "+y";  // as the CLI accepts it
  EXPECT_EQ(option_error(s), "");
}

TEST(AnalyzeSettings, WeightsComeFromTheFileOrThePresetForTheClipsMarkers) {
  const motion::Clip clip = test::make_clip(20, 3, 25.0, [](std::size_t f, std::size_t m) {
    return std::array<double, 3>{0.1 * static_cast<double>(m), 1.0, 0.01 * static_cast<double>(f)};
  });
  test::TempDir dir;
  test::write_text(dir / "w.txt", "m1,3\n");
  AnalyzeSettings s;
  s.weights = (dir / "w.txt").string();
  s.default_weight = 2.0;
  EXPECT_THAT(s.options_for(clip).pause.weights, ElementsAre(2.0, 3.0, 2.0));
  s = {};
  s.weights_preset = "uniform";
  EXPECT_THAT(s.options_for(clip).pause.weights, ElementsAre(1.0, 1.0, 1.0));
  s = {};
  EXPECT_TRUE(s.options_for(clip).pause.weights.empty());
  s.weights = (dir / "missing.txt").string();
  EXPECT_THROW((void)s.options_for(clip), InputError);
}

TEST(SplitNames, TrimsSpacesAndKeepsEmptyNames) {
  EXPECT_THAT(split_names("a, b ,c"), ElementsAre("a", "b", "c"));
  EXPECT_THAT(split_names("a,,b"), ElementsAre("a", "", "b"));
  EXPECT_THAT(split_names(""), ElementsAre(""));
}

}  // namespace
}  // namespace keypose::pipeline
