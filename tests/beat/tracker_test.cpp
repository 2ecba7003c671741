#include "keypose/beat/tracker.hpp"
#include "keypose/beat/evaluate.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "support/audio_signals.hpp"
#include "support/test_data.hpp"

namespace keypose::beat {
namespace {

namespace fs = std::filesystem;

constexpr double kRateHz = 22050.0;
/// One hop at the defaults (256 / 22050 s = 11.6 ms), the time resolution of D: a beat must
/// land within one hop of the click it stands for.
constexpr double kHopS = 256.0 / 22050.0;
/// Tempo of a click track: the brief's ±1 BPM (the tracker's period refinement measures
/// 0.01 BPM on these tracks).
constexpr double kTempoToleranceBpm = 1.0;
/// Beat-tracking evaluation window, the usual ±70 ms (MIREX, mir_eval).
constexpr double kFMeasureWindowS = 0.070;
/// Annotations and detections before this time are ignored (tracker warm-up in the usual
/// evaluation; the brief's choice).
constexpr double kFMeasureSkipS = 5.0;

// Every click has a beat within `tolerance_s`, and every beat inside the span of the clicks is
// within `tolerance_s` of a click.
void expect_beats_on_clicks(const BeatResult& r, const std::vector<double>& clicks,
                            double tolerance_s) {
  ASSERT_FALSE(r.beats_s.empty());
  const auto nearest = [](const std::vector<double>& v, double t) {
    double best = 1e9;
    for (double x : v) best = std::min(best, std::abs(x - t));
    return best;
  };
  for (double c : clicks) EXPECT_LE(nearest(r.beats_s, c), tolerance_s) << "click at " << c;
  const double half_period = 0.5 * r.period_s;
  for (double b : r.beats_s) {
    if (b < clicks.front() - half_period || b > clicks.back() + half_period) continue;
    EXPECT_LE(nearest(clicks, b), tolerance_s) << "beat at " << b;
  }
}

TEST(TrackTest, ClickTrackAt120BpmIsFoundToWithinOneHop) {
  std::vector<double> clicks;
  const std::vector<float> x = test::click_track(120.0, 0.25, 30.0, kRateHz, &clicks);
  const BeatResult r = track_signal(x, kRateHz);
  EXPECT_NEAR(r.tempo_bpm, 120.0, kTempoToleranceBpm);
  EXPECT_NEAR(r.period_s, 0.5, kTempoToleranceBpm / 120.0 * 0.5);
  expect_beats_on_clicks(r, clicks, kHopS);
  EXPECT_EQ(r.beats_s.size(), clicks.size());
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_GT(r.confidence, 0.9);  // measured 0.96
}

class TrackTempoTest : public ::testing::TestWithParam<double> {};

TEST_P(TrackTempoTest, ClickTrackTempoAndBeats) {
  const double bpm = GetParam();
  std::vector<double> clicks;
  const std::vector<float> x = test::click_track(bpm, 0.137, 30.0, kRateHz, &clicks);
  const BeatResult r = track_signal(x, kRateHz);
  EXPECT_NEAR(r.tempo_bpm, bpm, kTempoToleranceBpm);
  expect_beats_on_clicks(r, clicks, kHopS);
}

// The brief's tempi, then a sweep of the default range in steps that land between whole hops:
// the tempi of a metronome where the autocorrelation's period and its double are equally
// strong, so the octave decision is exercised.
INSTANTIATE_TEST_SUITE_P(TrackClicks, TrackTempoTest,
                         ::testing::Values(90.0, 100.0, 140.0, 60.0, 67.5, 75.0, 82.5, 97.5, 112.5,
                                           124.5, 127.5, 133.3, 145.5, 159.0, 164.0, 169.5, 175.0,
                                           180.0));

TEST(TrackTest, FourMinuteClickTrackDoesNotDrift) {
  // 123.4 BPM is 41.87 hops per beat: a period rounded to whole hops, or even to a tenth of a
  // hop, would drift by far more than a hop over the 494 beats of four minutes.
  std::vector<double> clicks;
  const std::vector<float> x = test::click_track(123.4, 0.05, 240.0, kRateHz, &clicks);
  const BeatResult r = track_signal(x, kRateHz);
  EXPECT_NEAR(r.tempo_bpm, 123.4, kTempoToleranceBpm);
  expect_beats_on_clicks(r, clicks, kHopS);
  EXPECT_EQ(r.beats_s.size(), clicks.size());
}

TEST(TrackTest, DelayingTheSignalDelaysTheBeats) {
  constexpr double kDelayS = 0.3;
  const std::vector<float> x = test::click_track(120.0, 0.25, 30.0, kRateHz);
  std::vector<float> delayed(static_cast<std::size_t>(std::lround(kDelayS * kRateHz)), 0.0f);
  delayed.insert(delayed.end(), x.begin(), x.end());
  const BeatResult a = track_signal(x, kRateHz);
  const BeatResult b = track_signal(delayed, kRateHz);
  EXPECT_NEAR(b.tempo_bpm, a.tempo_bpm, kTempoToleranceBpm);
  ASSERT_FALSE(a.beats_s.empty());
  for (double t : a.beats_s) {
    double best = 1e9;
    for (double u : b.beats_s) best = std::min(best, std::abs(u - (t + kDelayS)));
    EXPECT_LE(best, kHopS) << "beat at " << t << " s";
  }
}

TEST(TrackTest, SilenceGivesNoBeatsAndAWarning) {
  const std::vector<float> zeros(static_cast<std::size_t>(10.0 * kRateHz), 0.0f);
  const BeatResult r = track_signal(zeros, kRateHz);
  EXPECT_TRUE(r.beats_s.empty());
  EXPECT_EQ(r.tempo_bpm, 0.0);
  EXPECT_EQ(r.confidence, 0.0);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("silent"), std::string::npos) << r.warnings[0];
  EXPECT_NEAR(r.duration_s, 10.0, 1e-9);
  EXPECT_FALSE(r.onset.empty());
}

TEST(TrackTest, EmptySignalGivesNoBeatsAndAWarning) {
  const BeatResult r = track_signal({}, kRateHz);
  EXPECT_TRUE(r.beats_s.empty());
  EXPECT_FALSE(r.warnings.empty());
}

TEST(TrackTest, HalfSecondFileGivesNoBeatsAndAWarning) {
  test::TempDir dir;
  const auto path = dir / "short.wav";
  const std::vector<float> x = test::click_track(120.0, 0.1, 0.5, kRateHz);
  test::write_sound(path, x, 1, static_cast<int>(kRateHz), SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const BeatResult r = track_file(path.string());
  EXPECT_TRUE(r.beats_s.empty());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("too short"), std::string::npos) << r.warnings[0];
  EXPECT_NEAR(r.duration_s, 0.5, 1e-9);
}

// FuzzRegression (audio): a song recorded below 4 kHz was refused with an error about an option
// the user had not set; it is analysed resampled to 8 kHz, with a warning naming the file.
TEST(TrackTest, ASongBelowFourKilohertzIsAnalysedResampled) {
  test::TempDir dir;
  const auto path = dir / "low.wav";
  constexpr double kLowHz = 3000.0;
  std::vector<double> clicks;
  const std::vector<float> x = test::click_track(120.0, 0.25, 20.0, kLowHz, &clicks);
  test::write_sound(path, x, 1, static_cast<int>(kLowHz), SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const BeatResult r = track_file(path.string());
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find(path.string() + ": sample rate 3000 Hz is below the 4000 Hz"), std::string::npos)
      << r.warnings[0];
  EXPECT_NEAR(r.tempo_bpm, 120.0, kTempoToleranceBpm);
  EXPECT_NEAR(r.duration_s, 20.0, 0.01);
}

TEST(TrackTest, SingleClickHasNoPeriod) {
  std::vector<float> x(static_cast<std::size_t>(10.0 * kRateHz), 0.0f);
  test::add_click(x, 3.1, kRateHz);
  const BeatResult r = track_signal(x, kRateHz);
  EXPECT_TRUE(r.beats_s.empty());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("no periodicity"), std::string::npos) << r.warnings[0];
}

TEST(TrackTest, NoiseHasLowConfidence) {
  std::mt19937 rng(42);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  std::vector<float> x(static_cast<std::size_t>(20.0 * kRateHz));
  for (float& v : x) v = noise(rng);
  for (const TempoMode mode : {TempoMode::dynamic, TempoMode::constant}) {
    TrackOptions o;
    o.mode = mode;
    const BeatResult r = track_signal(x, kRateHz, o);
    EXPECT_GE(r.confidence, 0.0) << to_string(mode);
    // Measured 0.00 (dynamic) and 0.25 (constant); a click track gives 0.85 and more.
    EXPECT_LT(r.confidence, 0.3) << to_string(mode);
  }
}

TEST(TrackTest, ConstantModeResultIsConsistent) {
  const std::vector<float> x = test::click_track(100.0, 0.4, 20.0, kRateHz);
  TrackOptions o;
  o.mode = TempoMode::constant;
  const BeatResult r = track_signal(x, kRateHz, o);
  EXPECT_DOUBLE_EQ(r.onset_rate_hz, kRateHz / 256.0);
  EXPECT_NEAR(r.duration_s, 20.0, 1e-9);
  EXPECT_NEAR(static_cast<double>(r.onset.size()) / r.onset_rate_hz, r.duration_s, 3 * kHopS);
  EXPECT_EQ(r.onset, onset_function(x, kRateHz));
  ASSERT_FALSE(r.beats_s.empty());
  EXPECT_DOUBLE_EQ(r.beats_s.front(), r.phase_s);
  EXPECT_GE(r.phase_s, 0.0);
  EXPECT_LT(r.phase_s, r.period_s);
  EXPECT_LE(r.beats_s.back(), r.duration_s);
  EXPECT_GT(r.beats_s.back() + r.period_s, r.duration_s);  // covers the whole signal
  EXPECT_NEAR(r.tempo_bpm, 60.0 / r.period_s, 1e-9);
  for (std::size_t i = 1; i < r.beats_s.size(); ++i) {
    EXPECT_NEAR(r.beats_s[i] - r.beats_s[i - 1], r.period_s, 1e-9);
  }
  ASSERT_EQ(r.tempo_curve.size(), r.beats_s.size());
  for (const auto& p : r.tempo_curve) EXPECT_DOUBLE_EQ(p.bpm, r.tempo_bpm);
  EXPECT_GE(r.confidence, 0.0);
  EXPECT_LE(r.confidence, 1.0);
}

TEST(TrackTest, DynamicModeResultIsConsistent) {
  const std::vector<float> x = test::click_track(100.0, 0.4, 20.0, kRateHz);
  const BeatResult r = track_signal(x, kRateHz);
  ASSERT_GT(r.beats_s.size(), 10u);
  EXPECT_DOUBLE_EQ(r.beats_s.front(), r.phase_s);
  EXPECT_TRUE(std::is_sorted(r.beats_s.begin(), r.beats_s.end()));
  EXPECT_GE(r.beats_s.front(), 0.0);
  EXPECT_LE(r.beats_s.back(), r.duration_s);
  EXPECT_NEAR(r.tempo_bpm, 60.0 / r.period_s, 1e-9);
  ASSERT_EQ(r.tempo_curve.size(), r.beats_s.size());
  for (std::size_t i = 0; i < r.beats_s.size(); ++i) {
    EXPECT_DOUBLE_EQ(r.tempo_curve[i].time_s, r.beats_s[i]);
    EXPECT_NEAR(r.tempo_curve[i].bpm, 100.0, 100.0 * 0.03);  // whole-hop periods: ±3 %
  }
  EXPECT_NEAR(r.onset_start_s, 0.5 * kHopS, 1e-12);  // log bands: half a hop (docs/beat.md)
  EXPECT_GT(r.confidence, 0.8);  // measured 0.88 (contrast × periodicity); noise gives < 0.1
  EXPECT_LE(r.confidence, 1.0);
}

// The tempo changes from 100 to 130 BPM half-way: dynamic mode follows; every click keeps a beat.
TEST(TrackTest, DynamicModeFollowsATempoChange) {
  std::vector<float> x(static_cast<std::size_t>(40.0 * kRateHz), 0.0f);
  std::vector<double> clicks;
  double t = 0.3;
  for (; t < 20.0; t += 0.6) clicks.push_back(t);
  for (; t < 39.5; t += 60.0 / 130.0) clicks.push_back(t);
  for (double c : clicks) test::add_click(x, c, kRateHz);
  const BeatResult r = track_signal(x, kRateHz);
  expect_beats_on_clicks(r, clicks, kHopS);
  ASSERT_FALSE(r.tempo_curve.empty());
  EXPECT_NEAR(r.tempo_curve.front().bpm, 100.0, 3.0);
  EXPECT_NEAR(r.tempo_curve.back().bpm, 130.0, 4.0);
  // The paper's constant tempo cannot: at most half the clicks are hit.
  TrackOptions o;
  o.mode = TempoMode::constant;
  const BeatResult c = track_signal(x, kRateHz, o);
  std::size_t hit = 0;
  for (double click : clicks) {
    for (double b : c.beats_s) hit += std::abs(b - click) <= kHopS ? 1 : 0;
  }
  EXPECT_LT(hit, clicks.size() * 3 / 4);
}

// Eight seconds of silence before the music: no beats in the silence, all clicks found after.
TEST(TrackTest, SilenceAtTheStartHasNoBeats) {
  std::vector<double> clicks;
  std::vector<float> x = test::click_track(118.0, 8.0, 30.0, kRateHz, &clicks);
  const BeatResult r = track_signal(x, kRateHz);
  expect_beats_on_clicks(r, clicks, kHopS);
  ASSERT_FALSE(r.beats_s.empty());
  EXPECT_GT(r.beats_s.front(), 8.0 - kHopS);
}

// A loud off-beat accent (a noise burst on the "and" of every fourth beat, louder than the
// beat's click — syncopation): the beats stay on the pulse, and the tempo is not doubled.
TEST(TrackTest, OffBeatAccentDoesNotMoveTheBeat) {
  std::vector<float> x(static_cast<std::size_t>(30.0 * kRateHz), 0.0f);
  std::vector<double> clicks;
  const double period = 60.0 / 110.0;
  for (double t = 0.2; t < 29.5; t += period) {
    clicks.push_back(t);
    test::add_click(x, t, kRateHz, 0.5);
    if (clicks.size() % 4 == 0) test::add_noise_burst(x, t + 0.5 * period, kRateHz, 0.9);
  }
  const BeatResult r = track_signal(x, kRateHz);
  EXPECT_NEAR(r.tempo_bpm, 110.0, kTempoToleranceBpm);
  expect_beats_on_clicks(r, clicks, kHopS);
}

TEST(TrackTest, TrackFileStreamsToTheSameResultAsTrackSignal) {
  test::TempDir dir;
  const auto path = dir / "clicks.wav";
  const std::vector<float> x = test::click_track(110.0, 0.2, 15.0, kRateHz);
  test::write_sound(path, x, 1, static_cast<int>(kRateHz), SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  const BeatResult from_file = track_file(path.string());
  const BeatResult from_signal = track_signal(x, kRateHz);
  EXPECT_EQ(from_file.onset, from_signal.onset);
  EXPECT_EQ(from_file.beats_s, from_signal.beats_s);
  EXPECT_EQ(from_file.tempo_bpm, from_signal.tempo_bpm);
}

TEST(TrackTest, TrackFileResamplesStereo44k) {
  test::TempDir dir;
  const auto path = dir / "clicks44k.wav";
  std::vector<double> clicks;
  const std::vector<float> mono = test::click_track(128.0, 0.3, 20.0, 44100.0, &clicks);
  std::vector<float> stereo(2 * mono.size());
  for (std::size_t i = 0; i < mono.size(); ++i) stereo[2 * i] = stereo[2 * i + 1] = mono[i];
  test::write_sound(path, stereo, 2, 44100, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const BeatResult r = track_file(path.string());
  EXPECT_NEAR(r.tempo_bpm, 128.0, kTempoToleranceBpm);
  expect_beats_on_clicks(r, clicks, kHopS);
  EXPECT_NEAR(r.duration_s, 20.0, 0.01);
}

TEST(TrackTest, TrackFileWithoutADecodingThreadGivesTheSameResult) {
  // A batch item decodes on its own thread (one core per item): same onsets, beats and length.
  test::TempDir dir;
  const auto path = dir / "clicks44k.wav";
  const std::vector<float> mono = test::click_track(97.0, 0.3, 40.0, 44100.0);
  std::vector<float> stereo(2 * mono.size());
  for (std::size_t i = 0; i < mono.size(); ++i) stereo[2 * i] = stereo[2 * i + 1] = mono[i];
  test::write_sound(path, stereo, 2, 44100, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  TrackOptions one_thread;
  one_thread.decode_thread = false;
  const BeatResult threaded = track_file(path.string());
  const BeatResult inline_decoded = track_file(path.string(), one_thread);
  ASSERT_FALSE(threaded.onset.empty());
  EXPECT_EQ(inline_decoded.onset, threaded.onset);
  EXPECT_EQ(inline_decoded.beats_s, threaded.beats_s);
  EXPECT_EQ(inline_decoded.tempo_bpm, threaded.tempo_bpm);
  EXPECT_EQ(inline_decoded.duration_s, threaded.duration_s);
  EXPECT_NEAR(inline_decoded.duration_s, 40.0, 0.01);
  EXPECT_THROW((void)track_file((dir / "missing.wav").string(), one_thread), InputError);
}

TEST(TrackTest, MissingFileIsAnInputError) {
  EXPECT_THROW((void)track_file("/no/such/song.mp3"), InputError);
}

TEST(TrackTest, InvalidOptionsThrowOptionError) {
  const auto expect_option_error = [](const TrackOptions& o, const std::string& name) {
    try {
      o.validate();
      ADD_FAILURE() << name << ": no OptionError";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  EXPECT_NO_THROW(TrackOptions{}.validate());
  TrackOptions o;
  o.min_bpm = 120.0;
  o.max_bpm = 120.0;
  expect_option_error(o, "min_bpm");
  o.min_bpm = 150.0;
  o.max_bpm = 100.0;
  expect_option_error(o, "min_bpm");
  o = {};
  o.min_bpm = 0.0;
  expect_option_error(o, "min_bpm");
  o.min_bpm = std::nan("");
  expect_option_error(o, "min_bpm");
  o = {};
  o.max_bpm = 401.0;
  expect_option_error(o, "max_bpm");
  o.max_bpm = std::nan("");
  expect_option_error(o, "min_bpm");  // min_bpm < NaN is false: reported first
  o = {};
  o.onset.hop_s = 0.0001;
  expect_option_error(o, "hop_s");

  const std::vector<float> x = test::click_track(120.0, 0.25, 5.0, kRateHz);
  TrackOptions equal;
  equal.min_bpm = equal.max_bpm = 100.0;
  EXPECT_THROW((void)track_signal(x, kRateHz, equal), OptionError);
  EXPECT_THROW((void)track_onsets(std::vector<float>(100, 0.0f), 86.0, equal), OptionError);
}

TEST(TrackTest, TrackOnsetsRejectsBadInput) {
  std::vector<float> d(1000, 0.0f);
  EXPECT_THROW((void)track_onsets(d, 0.0), InputError);
  d[10] = std::nanf("");
  EXPECT_THROW((void)track_onsets(d, 86.0), InputError);
  // A period of 60 / max_bpm must span two onset values: at 10 values/s, 400 BPM does not.
  TrackOptions fast;
  fast.max_bpm = 400.0;
  EXPECT_THROW((void)track_onsets(std::vector<float>(1000, 0.0f), 10.0, fast), OptionError);
}

// ----------------------------------------------------------------------------------------------
// Real data

std::vector<double> read_beats(const fs::path& path) {
  std::ifstream in(path);
  std::vector<double> beats;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    beats.push_back(std::stod(line));  // first column: beat time in seconds
  }
  return beats;
}

// F-measure of detected beats against annotations: each detection may match one annotation
// within ±window (nearest unmatched first); F = 2 P R / (P + R).
double f_measure(std::vector<double> reference, std::vector<double> detected, double window_s,
                 double skip_s) {
  std::erase_if(reference, [skip_s](double t) { return t < skip_s; });
  std::erase_if(detected, [skip_s](double t) { return t < skip_s; });
  if (reference.empty() && detected.empty()) return 1.0;
  if (reference.empty() || detected.empty()) return 0.0;
  std::vector<bool> used(reference.size(), false);
  std::size_t hits = 0;
  for (double d : detected) {
    std::size_t best = reference.size();
    double best_distance = window_s;
    for (std::size_t i = 0; i < reference.size(); ++i) {
      const double distance = std::abs(reference[i] - d);
      if (!used[i] && distance <= best_distance) {
        best = i;
        best_distance = distance;
      }
    }
    if (best < reference.size()) {
      used[best] = true;
      ++hits;
    }
  }
  const double precision = static_cast<double>(hits) / static_cast<double>(detected.size());
  const double recall = static_cast<double>(hits) / static_cast<double>(reference.size());
  return hits == 0 ? 0.0 : 2.0 * precision * recall / (precision + recall);
}

TEST(TrackTest, FMeasureHelperKnownAnswers) {
  const std::vector<double> ref{6.0, 6.5, 7.0, 7.5};
  EXPECT_DOUBLE_EQ(f_measure(ref, ref, kFMeasureWindowS, kFMeasureSkipS), 1.0);
  EXPECT_DOUBLE_EQ(f_measure(ref, {6.06, 6.5, 7.0, 7.5}, kFMeasureWindowS, kFMeasureSkipS), 1.0);
  EXPECT_DOUBLE_EQ(f_measure(ref, {6.08, 6.5, 7.0, 7.5}, kFMeasureWindowS, kFMeasureSkipS), 0.75);
  // Double tempo: precision 1/2, recall 1 → F = 2/3.
  EXPECT_NEAR(f_measure(ref, {6.0, 6.25, 6.5, 6.75, 7.0, 7.25, 7.5, 7.75}, kFMeasureWindowS,
                        kFMeasureSkipS),
              2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(f_measure(ref, {1.0, 2.0}, kFMeasureWindowS, kFMeasureSkipS), 0.0);
}

// The bar on the shared annotated set: mean F ≥ 0.82 and mean AMLt ≥ 0.88 (first 5 s
// ignored), scored by evaluate_beats (mir_eval's definitions, cross-checked by
// tests/crosscheck/beat_eval_crosscheck.py). Measured 0.828 / 0.891 (docs/beat.md); the paper's
// constant-tempo method (power spectrum) scores 0.74 in F on the same set.
TEST(BeatRealDataTest, SharedBeatSetMeetsTheTargets) {
  KEYPOSE_REQUIRE_SHARED(dir, "beats");
  constexpr double kTargetMeanF = 0.82;
  constexpr double kTargetMeanAmlt = 0.88;
  std::vector<fs::path> songs;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".wav") songs.push_back(entry.path());
  }
  std::sort(songs.begin(), songs.end());
  ASSERT_FALSE(songs.empty());
  double f_sum = 0.0, amlt_sum = 0.0;
  for (const fs::path& song : songs) {
    fs::path annotation = song;
    annotation.replace_extension(".beats");
    ASSERT_TRUE(fs::exists(annotation)) << annotation;
    const BeatResult r = track_file(song.string());
    const Scores s = evaluate_beats(read_beat_annotations(annotation.string()), r.beats_s);
    // Our own F-measure helper agrees with the library's (mir_eval's) definition.
    EXPECT_NEAR(f_measure(read_beats(annotation), r.beats_s, kFMeasureWindowS, kFMeasureSkipS),
                s.f_measure, 1e-12) << song;
    f_sum += s.f_measure;
    amlt_sum += s.amlt;
    std::cout << "  " << song.filename().string() << ": F " << s.f_measure << ", AMLt " << s.amlt
              << ", " << r.tempo_bpm << " BPM, confidence " << r.confidence << "\n";
  }
  const double mean_f = f_sum / static_cast<double>(songs.size());
  const double mean_amlt = amlt_sum / static_cast<double>(songs.size());
  std::cout << "mean F over " << songs.size() << " songs: " << mean_f << ", mean AMLt " << mean_amlt
            << "\n";
  RecordProperty("mean_f_measure", std::to_string(mean_f));
  RecordProperty("mean_amlt", std::to_string(mean_amlt));
  EXPECT_GE(mean_f, kTargetMeanF);
  EXPECT_GE(mean_amlt, kTargetMeanAmlt);
}

// The paper's literal constant-tempo mode stays what it was (a regression floor, not a target):
// measured 0.738 (mean F).
TEST(BeatRealDataTest, ConstantTempoModeKeepsItsScore) {
  KEYPOSE_REQUIRE_SHARED(dir, "beats");
  TrackOptions o;
  o.mode = TempoMode::constant;
  o.onset.spectrum = Spectrum::power;
  o.min_bpm = 60.0;
  o.max_bpm = 180.0;
  double f_sum = 0.0;
  std::size_t n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".wav") continue;
    fs::path annotation = entry.path();
    annotation.replace_extension(".beats");
    f_sum += evaluate_beats(read_beat_annotations(annotation.string()), track_file(entry.path().string(), o).beats_s).f_measure;
    ++n;
  }
  ASSERT_GT(n, 0u);
  const double mean_f = f_sum / static_cast<double>(n);
  std::cout << "constant tempo, power spectrum: mean F " << mean_f << "\n";
  EXPECT_GT(mean_f, 0.72);
}

TEST(BeatRealDataTest, DanceSongsDecodeWholeAndGiveBeats) {
  KEYPOSE_REQUIRE_SHARED(dir, "dance");
  std::vector<fs::path> songs;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (fs::exists(entry.path() / "audio.mp3")) songs.push_back(entry.path() / "audio.mp3");
  }
  std::sort(songs.begin(), songs.end());
  if (songs.empty()) GTEST_SKIP() << "no dance/*/audio.mp3 in the shared data";
  const TrackOptions options;
  for (const fs::path& song : songs) {
    const auto start = std::chrono::steady_clock::now();
    const BeatResult r = track_file(song.string(), options);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "  " << song.parent_path().filename().string() << ": " << r.tempo_bpm
              << " BPM, confidence " << r.confidence << ", " << r.beats_s.size() << " beats over "
              << r.duration_s << " s, tracked in " << seconds << " s\n";
    EXPECT_TRUE(r.warnings.empty()) << song;
    // (The tempo of each dance is checked against its dance's range in
    // tests/pipeline/analyze_test.cpp; within [min_bpm, max_bpm] it is by construction.)
    EXPECT_GT(r.duration_s, 60.0) << song;  // whole songs, decoded to the end
    EXPECT_GT(r.beats_s.size(), 60u) << song;
  }
}

}  // namespace
}  // namespace keypose::beat
