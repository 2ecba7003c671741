// Bad and unusual audio: a sensible result or a clear error, never a crash or a hang.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sndfile.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"
#include "support/audio_signals.hpp"
#include "support/test_data.hpp"

namespace keypose::beat {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

/// A beat within ±15 ms of each click (an analysis hop at any of these rates is ≤ 11.6 ms, plus
/// the resampled rates' shorter filters).
constexpr double kBeatToleranceS = 0.015;
constexpr double kTempoToleranceBpm = 1.0;

std::size_t clicks_hit(const BeatResult& r, const std::vector<double>& clicks) {
  std::size_t hit = 0;
  for (double c : clicks) {
    for (double b : r.beats_s) {
      if (std::abs(b - c) <= kBeatToleranceS) {
        ++hit;
        break;
      }
    }
  }
  return hit;
}

TEST(TrackRobustness, EveryRateFrom8To192Kilohertz) {
  for (const double rate : {8000.0, 16000.0, 22050.0, 44100.0, 48000.0, 96000.0, 192000.0}) {
    std::vector<double> clicks;
    const std::vector<float> x = test::click_track(112.0, 0.3, 20.0, rate, &clicks);
    const BeatResult r = track_signal(x, rate);
    EXPECT_NEAR(r.tempo_bpm, 112.0, kTempoToleranceBpm) << rate;
    EXPECT_EQ(clicks_hit(r, clicks), clicks.size()) << rate;
    EXPECT_TRUE(r.warnings.empty()) << rate;
  }
}

TEST(TrackRobustness, DcAndSilenceGiveNoBeatsAndAWarning) {
  for (const float level : {0.0f, 0.5f, -1.0f}) {
    const std::vector<float> x(static_cast<std::size_t>(10 * 22050), level);
    const BeatResult r = track_signal(x, 22050.0);
    EXPECT_TRUE(r.beats_s.empty()) << level;
    EXPECT_FALSE(r.warnings.empty()) << level;
  }
}

TEST(TrackRobustness, HeavyClippingStillTracks) {
  std::vector<double> clicks;
  std::vector<float> x = test::click_track(131.0, 0.2, 20.0, 22050.0, &clicks);
  for (float& v : x) v = std::clamp(v * 20.0f, -0.3f, 0.3f);  // squared-off clicks
  const BeatResult r = track_signal(x, 22050.0);
  EXPECT_NEAR(r.tempo_bpm, 131.0, kTempoToleranceBpm);
  EXPECT_EQ(clicks_hit(r, clicks), clicks.size());
}

TEST(TrackRobustness, MonoStereoAndSixChannelFilesAgree) {
  test::TempDir dir;
  std::vector<double> clicks;
  const std::vector<float> mono = test::click_track(97.0, 0.25, 15.0, 44100.0, &clicks);
  std::vector<double> results;
  for (const int channels : {1, 2, 6}) {
    std::vector<float> interleaved(mono.size() * static_cast<std::size_t>(channels));
    for (std::size_t i = 0; i < mono.size(); ++i) {
      for (int c = 0; c < channels; ++c) {
        // Channel c holds the clicks scaled differently; the mean stays a click track.
        interleaved[i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)] =
            mono[i] * (0.5f + 0.1f * static_cast<float>(c));
      }
    }
    const fs::path path = dir / ("c" + std::to_string(channels) + ".wav");
    test::write_sound(path, interleaved, channels, 44100, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
    const BeatResult r = track_file(path.string());
    EXPECT_NEAR(r.tempo_bpm, 97.0, kTempoToleranceBpm) << channels;
    EXPECT_EQ(clicks_hit(r, clicks), clicks.size()) << channels;
  }
}

TEST(TrackRobustness, CorruptAndTruncatedFilesAreClearErrors) {
  test::TempDir dir;
  const std::vector<float> x = test::click_track(120.0, 0.1, 5.0, 22050.0);
  const fs::path good = dir / "good.flac";
  test::write_sound(good, x, 1, 22050, SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  const std::string bytes = test::read_text(good);
  // Junk with a valid extension, a header only, and the FLAC stream corrupted in the middle.
  test::write_text(dir / "junk.wav", std::string(4096, '\x5a'));
  test::write_text(dir / "header.flac", bytes.substr(0, 60));
  std::string corrupt = bytes;
  for (std::size_t i = corrupt.size() / 2; i < corrupt.size() / 2 + 200 && i < corrupt.size(); ++i) {
    corrupt[i] = static_cast<char>(0xff ^ static_cast<unsigned char>(corrupt[i]));
  }
  test::write_text(dir / "corrupt.flac", corrupt);
  for (const char* name : {"junk.wav", "header.flac", "corrupt.flac", "missing.mp3"}) {
    const fs::path p = dir / name;
    try {
      const BeatResult r = track_file(p.string());
      // A decoder may read what it can of a damaged stream: then the result must be sane.
      EXPECT_TRUE(std::is_sorted(r.beats_s.begin(), r.beats_s.end())) << name;
      for (double b : r.beats_s) EXPECT_TRUE(b >= 0.0 && b <= r.duration_s) << name;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(p.string())) << name;
    }
  }
  EXPECT_THROW(track_file((dir / "junk.wav").string()), InputError);
  EXPECT_THROW(track_file((dir / "missing.mp3").string()), InputError);
}

TEST(TrackRobustness, ATempoHintChoosesTheLevel) {
  // A click track with equally loud eighth notes is ambiguous between 85 and 170: the hint decides.
  std::vector<float> x = test::click_track(170.0, 0.2, 20.0, 22050.0);
  TrackOptions slow;
  slow.tempo_hint_bpm = 85.0;
  TrackOptions fast;
  fast.tempo_hint_bpm = 170.0;
  EXPECT_NEAR(track_signal(x, 22050.0, slow).tempo_bpm, 85.0, kTempoToleranceBpm);
  EXPECT_NEAR(track_signal(x, 22050.0, fast).tempo_bpm, 170.0, kTempoToleranceBpm);
  TrackOptions bad;
  bad.tempo_hint_bpm = 300.0;  // outside [min_bpm, max_bpm]
  EXPECT_THROW(bad.validate(), OptionError);
}

}  // namespace
}  // namespace keypose::beat
