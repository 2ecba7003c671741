#include "keypose/retime/retime.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/retime/write.hpp"
#include "retime/resample_internal.hpp"
#include "support/test_data.hpp"

namespace keypose::retime {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// ---- The time map ----------------------------------------------------------------------------

TEST(TimeMap, PassesThroughEveryKnotAndRunsStraightBeyondThem) {
  const TimeMap map({1.0, 1.5, 2.4, 2.9, 4.0}, {0.2, 0.7, 1.2, 1.7, 2.2});
  const auto& t = map.target_knots();
  const auto& s = map.source_knots();
  for (std::size_t k = 0; k < t.size(); ++k) {
    EXPECT_DOUBLE_EQ(map.source_at(t[k]), s[k]) << "knot " << k;
    EXPECT_NEAR(map.target_at(s[k]), t[k], 1e-12) << "knot " << k;
  }
  // Beyond the ends: the end interval's secant.
  EXPECT_NEAR(map.source_at(0.0), 0.2 - 1.0 * (0.5 / 0.5), 1e-12);
  EXPECT_NEAR(map.source_at(5.1), 2.2 + 1.1 * (0.5 / 1.1), 1e-12);
  EXPECT_NEAR(map.slope_at(-3.0), 1.0, 1e-12);
}

TEST(TimeMap, IsMonotoneAndC1WhereTheTempoJumps) {
  // Beat intervals that halve and double: a naive cubic spline would run backwards here.
  const TimeMap map({0.0, 0.5, 1.0, 1.25, 1.5, 2.5, 3.5, 3.6}, {0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5});
  double previous = map.source_at(-0.5);
  for (double t = -0.5; t <= 4.0; t += 1e-4) {
    const double s = map.source_at(t);
    EXPECT_GT(s, previous - 1e-15) << "at " << t;
    EXPECT_GT(map.slope_at(t), 0.0) << "at " << t;
    previous = s;
  }
  for (double knot : map.target_knots()) {
    const double left = (map.source_at(knot) - map.source_at(knot - 1e-7)) / 1e-7;
    const double right = (map.source_at(knot + 1e-7) - map.source_at(knot)) / 1e-7;
    EXPECT_NEAR(left, right, 1e-4 * std::max(1.0, std::abs(left))) << "slope jumps at knot " << knot;
  }
  for (double s = -0.3; s < 3.9; s += 0.01) EXPECT_NEAR(map.source_at(map.target_at(s)), s, 1e-9);
}

TEST(TimeMap, AConstantTempoRatioIsAStraightLine) {
  std::vector<double> t, s;
  for (int k = 0; k < 10; ++k) {
    s.push_back(0.3 + 0.5 * k + 0.01 * (k % 3));  // a tracker's uneven beats
    t.push_back(2.0 + (s.back() - 0.3) / 1.25);
  }
  const TimeMap map(t, s);
  for (double x = 1.0; x < 8.0; x += 0.013) EXPECT_NEAR(map.source_at(x), 0.3 + 1.25 * (x - 2.0), 1e-12);
}

TEST(TimeMap, RefusesKnotsThatDoNotIncrease) {
  EXPECT_NE(test::input_error([] { TimeMap({0.0}, {0.0}); }).find("at least two"), std::string::npos);
  EXPECT_NE(test::input_error([] { TimeMap({0.0, 1.0, 1.0}, {0.0, 1.0, 2.0}); }).find("knot 2"), std::string::npos);
  EXPECT_NE(test::input_error([] { TimeMap({0.0, 1.0, 2.0}, {0.0, 1.0, 0.5}); }).find("does not come after"),
            std::string::npos);
  EXPECT_NE(test::input_error([] { TimeMap({0.0, NAN}, {0.0, 1.0}); }).find("not finite"), std::string::npos);
  EXPECT_NE(test::input_error([] { TimeMap({0.0, 1.0}, {0.0}); }).find("song times"), std::string::npos);
}

// ---- Resampling -------------------------------------------------------------------------------

motion::RawMotion line_motion(std::size_t frames) {
  motion::RawMotion m;
  m.rate_hz = 10.0;
  m.frames = frames;
  m.names = {"a"};
  for (std::size_t i = 0; i < frames; ++i) {
    const double x = static_cast<double>(i);
    m.positions.insert(m.positions.end(), {x * x * x, 2.0 * x, std::sin(x)});
  }
  return m;
}

TEST(Resample, WholeFramesAreTheStoredSamplesAndCubicsBetweenThem) {
  const auto m = line_motion(8);
  const auto out = detail::resample_positions(m, {0.0, 3.0, 7.0, 2.5}, 20.0);
  ASSERT_EQ(out.frames, 4u);
  EXPECT_EQ(out.rate_hz, 20.0);
  EXPECT_EQ(out.positions[3 * 1 + 0], 27.0);
  EXPECT_EQ(out.positions[3 * 2 + 2], std::sin(7.0));
  // Catmull-Rom reproduces a quadratic exactly and a line exactly; y = 2x at 2.5 → 5.
  EXPECT_DOUBLE_EQ(out.positions[3 * 3 + 1], 5.0);
  // x³ at 2.5 from samples 1, 8, 27, 64: the Hermite value with central-difference slopes.
  const double m0 = 0.5 * (27.0 - 1.0), m1 = 0.5 * (64.0 - 8.0);
  EXPECT_DOUBLE_EQ(out.positions[3 * 3 + 0], 0.5 * 8.0 + 0.125 * m0 + 0.5 * 27.0 - 0.125 * m1);
}

TEST(Resample, AMissingSampleStaysMissingAndOnlyItsOwnIntervalIsLost) {
  auto m = line_motion(8);
  m.positions[3 * 4 + 1] = NAN;
  const auto out = detail::resample_positions(m, {3.5, 4.0, 4.5, 2.5, 5.5, 2.0}, 10.0);
  EXPECT_TRUE(std::isnan(out.positions[3 * 0 + 1]));
  EXPECT_TRUE(std::isnan(out.positions[3 * 1 + 1]));
  EXPECT_TRUE(std::isnan(out.positions[3 * 2 + 1]));
  EXPECT_DOUBLE_EQ(out.positions[3 * 3 + 1], 5.0);  // one-sided slope beside the gap: still a line
  EXPECT_DOUBLE_EQ(out.positions[3 * 4 + 1], 11.0);
  EXPECT_EQ(out.positions[3 * 5 + 1], 4.0);
  EXPECT_FALSE(std::isnan(out.positions[3 * 0 + 0]));  // the other coordinates are there
}

report::OutputOptions no_report() {
  report::OutputOptions o;
  o.html = false;
  return o;
}

// ---- The demo dance, retimed ----------------------------------------------------------------

struct Demo {
  TempDir dir;
  fs::path folder;
  demo::Truth truth;
};

const Demo& demo_dance() {
  static const Demo* d = [] {
    auto* out = new Demo;
    out->folder = out->dir / "dance";
    demo::DemoOptions o;
    o.duration_s = 30.0;
    out->truth = demo::write_demo_dance(out->folder.string(), o);
    return out;
  }();
  return *d;
}

double max_marker_distance_m(const motion::RawMotion& a, const motion::RawMotion& b, std::size_t frames) {
  const double scale = motion::metres_per(a.unit);
  double worst = 0.0;
  for (std::size_t i = 0; i < frames * a.names.size(); ++i) {
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double d = (a.positions[i * 3 + static_cast<std::size_t>(c)] - b.positions[i * 3 + static_cast<std::size_t>(c)]) * scale;
      d2 += d * d;
    }
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

TEST(Retime, OntoItsOwnSongTheDanceComesBackWithinAMillimetre) {
  const Demo& d = demo_dance();
  Options o;
  o.to_song = (d.folder / "audio.wav").string();
  const Result r = retime(d.folder.string(), o);
  EXPECT_NEAR(r.tempo_ratio, 1.0, 1e-12);
  const auto raw = io::read_motion(d.folder.string());
  ASSERT_EQ(r.motion.frames, raw.frames);
  EXPECT_EQ(r.rate_hz, 25.0);
  EXPECT_NEAR(r.audio_offset_s, raw.audio_offset_s, 1e-12);
  EXPECT_LT(max_marker_distance_m(r.motion, raw, raw.frames), 1e-3);

  // And as written: the dance folder read back.
  TempDir out;
  const Written w = write_retime(r, (out / "r").string(), {}, no_report());
  const auto back = io::read_motion(w.motion);
  ASSERT_EQ(back.frames, raw.frames);
  EXPECT_DOUBLE_EQ(back.rate_hz, 25.0);
  EXPECT_LT(max_marker_distance_m(back, raw, raw.frames), 1e-3);
  EXPECT_TRUE(fs::exists(out / "r" / "motion" / "audio.wav"));
  EXPECT_TRUE(fs::exists(out / "r" / "analysis" / "result.json"));
}

TEST(Retime, EveryKeyposeLandsWithinHalfAFrameOfItsNewBeatAndTheMapNeverRunsBack) {
  const Demo& d = demo_dance();
  Options o;
  o.tempo_bpm = 130.0;
  const Result r = retime(d.folder.string(), o);
  EXPECT_NEAR(r.tempo_ratio, 130.0 / 116.0, 0.01);
  ASSERT_GT(r.keyposes.size(), 20u);
  const double period = 60.0 / 130.0;
  for (const Knot& k : r.keyposes) {
    // On the tempo grid exactly, and on an output frame within half a frame.
    const double beat = k.target_s / period;
    EXPECT_NEAR(beat, std::round(beat), 1e-9);
    const double exact = (k.target_s - r.audio_offset_s) * r.rate_hz;
    EXPECT_LE(std::abs(exact - std::round(exact)), 0.5 + 1e-9);
    // The output frame there shows the source at the keypose's beat (within half an output frame
    // of source time: the hold barely moves).
    const auto f = static_cast<std::size_t>(std::round(exact));
    ASSERT_LT(f, r.source_frames.size());
    const double source_frame = k.source_s * r.source_rate_hz;
    const double step = std::max(f > 0 ? r.source_frames[f] - r.source_frames[f - 1] : 0.0,
                                 f + 1 < r.source_frames.size() ? r.source_frames[f + 1] - r.source_frames[f] : 0.0);
    EXPECT_LE(std::abs(r.source_frames[f] - source_frame), 0.5 * step + 1e-9);
  }
  // Monotone, no frame repeated or skipped: each step is the local tempo ratio, within 5 %
  // (input frames per output frame: faster music, more of them).
  for (std::size_t i = 1; i < r.source_frames.size(); ++i) {
    const double step = r.source_frames[i] - r.source_frames[i - 1];
    EXPECT_GT(step, 0.0) << "frame " << i;
    EXPECT_NEAR(step, r.tempo_ratio * r.source_rate_hz / r.rate_hz, 0.06) << "frame " << i;
  }
}


// ---- A skeleton (BVH), and the feet of a real dance ------------------------------------------

// A click track: `beats` clicks every 60 / bpm s from 0.25 s.
fs::path click_song(const TempDir& dir, double bpm, int beats) {
  const double rate = 22050.0;
  const double period = 60.0 / bpm;
  std::vector<float> x(static_cast<std::size_t>((0.25 + period * beats + 1.0) * rate), 0.0f);
  for (int b = 0; b < beats; ++b) {
    const auto at = static_cast<std::size_t>((0.25 + period * b) * rate);
    for (std::size_t i = 0; i < 300 && at + i < x.size(); ++i) {
      x[at + i] = static_cast<float>(0.8 * std::exp(-static_cast<double>(i) / 50.0) * std::sin(0.9 * static_cast<double>(i)));
    }
  }
  const fs::path p = dir / "clicks.wav";
  audio::write_wav(p.string(), x, 1, rate);
  return p;
}

TEST(Retime, ABvhStaysABvhWithItsHierarchyAndItsKeyposesOnTheNewBeats) {
  KEYPOSE_REQUIRE_SHARED(bvh, "motion/bvh/bandai1_dance-short_normal_001.bvh");
  TempDir dir;
  Options o;
  o.analysis.audio = click_song(dir, 120.0, 140).string();
  o.tempo_bpm = 105.0;
  const Result r = retime(bvh.string(), o);
  ASSERT_TRUE(r.bvh.has_value());
  ASSERT_FALSE(r.keyposes.empty());
  const io::BvhDocument in = io::read_bvh_document(bvh.string());
  EXPECT_EQ(r.bvh->joints.size(), in.joints.size());
  for (std::size_t j = 0; j < in.joints.size(); ++j) {
    EXPECT_EQ(r.bvh->joints[j].name, in.joints[j].name);
    EXPECT_EQ(r.bvh->joints[j].channels, in.joints[j].channels);
    EXPECT_EQ(r.bvh->joints[j].offset, in.joints[j].offset);
  }
  EXPECT_EQ(r.bvh->frames, r.source_frames.size());
  EXPECT_DOUBLE_EQ(r.bvh->frame_time_s, 1.0 / 30.0);
  EXPECT_NEAR(r.tempo_ratio, 105.0 / 120.0, 0.01);
  const Written w = write_retime(r, (dir / "r").string(), o.analysis, no_report());
  EXPECT_EQ(fs::path(w.motion).filename(), "motion.bvh");
  const auto back = io::read_motion(w.motion);
  ASSERT_EQ(back.frames, r.motion.frames);
  EXPECT_LT(max_marker_distance_m(back, r.motion, back.frames), 1e-6);
  // Each keypose's output frame shows the input at its beat (to within the half-frame rounding).
  const auto input = io::read_motion(bvh.string());
  for (const Knot& k : r.keyposes) {
    const auto f = static_cast<std::size_t>(std::round((k.target_s - r.audio_offset_s) * r.rate_hz));
    EXPECT_LE(std::abs(r.source_frames[f] - k.source_s * r.source_rate_hz), 0.5 / r.tempo_ratio + 0.01);
  }
}

// The height of the lowest foot marker over the frames where a foot is down (within 3 cm of the
// take's floor: the 5th percentile of that height), and the horizontal path of that marker over
// those frames per frame: what a time warp must not change beyond the resampling's own error.
struct Feet {
  double contact_height_m = 0.0;
  double skate_m_per_contact_frame = 0.0;
  std::size_t contact_frames = 0;
};

Feet feet_of(const motion::RawMotion& m) {
  std::vector<std::size_t> feet;  // ankles, heels, toes
  for (std::size_t j = 0; j < m.names.size(); ++j) {
    const std::string& n = m.names[j];
    if (n.ends_with("_ankle") || n.ends_with("_heel") || n.ends_with("_toe")) feet.push_back(j);
  }
  EXPECT_EQ(feet.size(), 6u);
  const double scale = motion::metres_per(m.unit);
  const std::size_t stride = m.names.size() * 3;
  std::vector<double> low(m.frames);
  std::vector<std::size_t> which(m.frames);
  for (std::size_t i = 0; i < m.frames; ++i) {
    low[i] = 1e9;
    for (std::size_t f : feet) {
      const double y = m.positions[i * stride + f * 3 + 1] * scale;
      if (y < low[i]) {
        low[i] = y;
        which[i] = f;
      }
    }
  }
  std::vector<double> sorted = low;
  std::sort(sorted.begin(), sorted.end());
  const double floor = sorted[sorted.size() / 20];
  Feet out;
  double height = 0.0, path = 0.0;
  for (std::size_t i = 1; i < m.frames; ++i) {
    if (low[i] > floor + 0.03 || low[i - 1] > floor + 0.03 || which[i] != which[i - 1]) continue;
    const double* a = &m.positions[(i - 1) * stride + which[i] * 3];
    const double* b = &m.positions[i * stride + which[i] * 3];
    height += low[i];
    path += std::hypot(b[0] - a[0], b[2] - a[2]) * scale;
    ++out.contact_frames;
  }
  out.contact_height_m = height / static_cast<double>(out.contact_frames);
  out.skate_m_per_contact_frame = path / static_cast<double>(out.contact_frames);
  return out;
}

TEST(Retime, FeetOnTheFloorStayThereWithinTheResamplingsOwnError) {
  KEYPOSE_REQUIRE_SHARED(dance, "dance/DANCE_W_1");
  KEYPOSE_REQUIRE_SHARED(other, "dance/DANCE_W_3/audio.mp3");
  const auto raw = io::read_motion(dance.string());
  const Feet before = feet_of(raw);
  // The resampling's own error: the same take shown half a frame later, no warp.
  std::vector<double> half;
  for (std::size_t i = 0; i + 1 < raw.frames; ++i) half.push_back(static_cast<double>(i) + 0.5);
  const Feet shifted = feet_of(detail::resample_positions(raw, half, raw.rate_hz));
  Options o;
  o.to_song = other.string();
  const Result r = retime(dance.string(), o);
  const Feet after = feet_of(r.motion);
  const double own_height = std::abs(shifted.contact_height_m - before.contact_height_m);
  const double own_skate = std::abs(shifted.skate_m_per_contact_frame - before.skate_m_per_contact_frame);
  std::printf("feet: contact height %.4f m (%zu frames) → retimed %.4f m (%zu), half-frame shift %.4f m; "
              "skate %.4f → %.4f m/frame (shift %.4f); tempo ratio %.3f\n",
              before.contact_height_m, before.contact_frames, after.contact_height_m, after.contact_frames,
              shifted.contact_height_m, before.skate_m_per_contact_frame, after.skate_m_per_contact_frame,
              shifted.skate_m_per_contact_frame, r.tempo_ratio);
  EXPECT_LE(std::abs(after.contact_height_m - before.contact_height_m), own_height + 5e-4);
  // A planted foot's path per frame scales with the local tempo (each output frame advances
  // tempo_ratio · source rate / rate input frames); per input frame it must stay what it was.
  const double per_source_frame = after.skate_m_per_contact_frame * r.rate_hz / (r.tempo_ratio * r.source_rate_hz);
  EXPECT_LE(std::abs(per_source_frame - before.skate_m_per_contact_frame), own_skate + 0.1 * before.skate_m_per_contact_frame);
}


// A shared dance onto another shared dance's song: the retimed dance follows its new song as well
// as the original followed its own (both Beat Align Scores within 0.05), and its keyposes are as
// beat-locked as the same dance's retimed onto its own song — which measures what the resampling
// alone does (a take read at 24.84 Hz written at the format's 25 Hz: its pauses are found again
// on other frames; DANCE_W_1 keeps 27 of its 31 beats with a pause that way).
TEST(Retime, ASharedDanceOnAnotherSongAlignsAsWellAsOnItsOwn) {
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"DANCE_C_2", "DANCE_C_4"}, {"DANCE_C_4", "DANCE_C_2"}, {"DANCE_R_2", "DANCE_W_1"},
      {"DANCE_W_1", "DANCE_W_3"}, {"DANCE_W_3", "DANCE_R_3"}, {"DANCE_R_3", "DANCE_R_2"}};
  for (const auto& [from, to] : pairs) {
    KEYPOSE_REQUIRE_SHARED(dance, "dance/" + from);
    KEYPOSE_REQUIRE_SHARED(song, "dance/" + to + "/audio.mp3");
    const pipeline::AnalyzeResult before = pipeline::analyze(dance.string());
    Options o;
    o.to_song = song.string();
    const Result r = retime(dance.string(), o);
    TempDir out;
    const Written w = write_retime(r, (out / "r").string(), {}, no_report());
    const pipeline::AnalyzeResult& after = w.result;
    Options own_song;
    own_song.to_song = io::dance_folder_song(dance.string());
    const Written own = write_retime(retime(dance.string(), own_song), (out / "own").string(), {}, no_report());
    const auto score = [](const score::VariantScore& v) { return v.score.value_or(-1.0); };
    std::printf("%s → song of %s: tempo ratio %.3f; BAS FACT %.4f → %.4f, Bailando %.4f → %.4f; keyposes %zu/%zu "
                "(%.0f %%, p %.2g) → %zu/%zu (%.0f %%, p %.2g); on its own song retimed %zu/%zu\n",
                from.c_str(), to.c_str(), r.tempo_ratio, score(before.alignment.fact), score(after.alignment.fact),
                score(before.alignment.bailando), score(after.alignment.bailando), before.evidence.hits,
                before.evidence.beats, 100.0 * before.evidence.observed_share, before.evidence.p_value,
                after.evidence.hits, after.evidence.beats, 100.0 * after.evidence.observed_share,
                after.evidence.p_value, own.result.evidence.hits, own.result.evidence.beats);
    ASSERT_TRUE(before.alignment.fact.score && after.alignment.fact.score) << from;
    ASSERT_TRUE(before.alignment.bailando.score && after.alignment.bailando.score) << from;
    EXPECT_NEAR(*after.alignment.fact.score, *before.alignment.fact.score, 0.05) << from << " → " << to;
    EXPECT_NEAR(*after.alignment.bailando.score, *before.alignment.bailando.score, 0.05) << from << " → " << to;
    EXPECT_GE(after.evidence.observed_share + 1.0 / static_cast<double>(before.evidence.beats),
              std::min(before.evidence.observed_share, own.result.evidence.observed_share))
        << from << " → " << to;
  }
}

}  // namespace
}  // namespace keypose::retime
