#include "keypose/compare/compare.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/write.hpp"
#include "keypose/retime/retime.hpp"
#include "keypose/retime/write.hpp"
#include "keypose/vocab/vocabulary.hpp"
#include "support/test_data.hpp"

namespace keypose::compare {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

/// The demo's frame period, s: the timing the checks ask for ("within ±1 frame").
constexpr double kDemoFrameS = 1.0 / 25.0;
/// Rounding slack on top of a frame, s (offsets are differences of song times).
constexpr double kTimeSlackS = 1e-9;
/// A matched keypose is the same beat frame within one frame.
constexpr long kMatchFrames = 1;

// The demo and its student, written and analysed once for the suite.
struct Demo {
  TempDir dir;
  demo::Truth truth;
  pipeline::AnalyzeResult ref;
  pipeline::AnalyzeResult student;
  Result beats;  // compared with the default (beats, both being beat-locked)
};

Demo& demo_pair() {
  static std::unique_ptr<Demo> d = [] {
    auto p = std::make_unique<Demo>();
    const demo::DemoOptions o;
    p->truth = demo::write_demo_dance((p->dir / "input").string(), o);
    p->truth.student = demo::write_demo_student((p->dir / "student").string(), o, p->truth);
    p->ref = pipeline::analyze((p->dir / "input").string());
    p->student = pipeline::analyze((p->dir / "student").string());
    p->beats = compare(p->ref, p->student, Options{});
    return p;
  }();
  return *d;
}

// REF keypose index of each true keypose (−1 when REF did not find it).
std::vector<long> ref_index_of_truth(const Demo& d, const Result& r) {
  std::vector<long> out;
  for (std::size_t f : d.truth.keypose_frames) {
    long found = -1;
    for (const auto& k : r.keyposes) {
      if (std::abs(static_cast<long>(k.frame) - static_cast<long>(f)) <= kMatchFrames)
        found = static_cast<long>(k.index);
    }
    out.push_back(found);
  }
  return out;
}

void expect_student_found(const Demo& d, const Result& r, double offset_tolerance_s,
                          const char* what) {
  const demo::StudentTruth& st = *d.truth.student;
  const std::vector<long> idx = ref_index_of_truth(d, r);
  std::size_t found = 0, within = 0, timed = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0) continue;
    ++found;
    const KeyposeResult& k = r.keyposes[static_cast<std::size_t>(idx[i])];
    const bool skipped = std::find(st.skipped.begin(), st.skipped.end(), i) != st.skipped.end();
    EXPECT_EQ(k.hit, !skipped) << what << ": true keypose " << i << " (REF keypose " << k.index
                               << ")";
    if (skipped || !k.hit) continue;
    ++timed;
    const double e = std::abs(*k.offset_s - *st.offsets_s[i]);
    worst = std::max(worst, e);
    if (e <= offset_tolerance_s + kTimeSlackS) ++within;
    EXPECT_LE(e, offset_tolerance_s + kTimeSlackS)
        << what << ": true keypose " << i << ": offset " << *k.offset_s << " s, truth "
        << *st.offsets_s[i] << " s";
  }
  std::printf(
      "[%s] %zu of %zu true keyposes found by REF; offsets within %.0f ms: %zu of %zu (worst %.1f "
      "ms)\n",
      what, found, idx.size(), 1000.0 * offset_tolerance_s, within, timed, 1000.0 * worst);
  // REF must find (nearly) every true keypose, or the check says little.
  EXPECT_GE(found + 2, idx.size());
}

void expect_deviations_first(const Demo& d, const Result& r, const char* what) {
  const demo::StudentTruth& st = *d.truth.student;
  const std::vector<long> idx = ref_index_of_truth(d, r);
  // Among hits, the ranks by pose error: the deviating keyposes come before every other hit.
  std::vector<const KeyposeResult*> hits;
  for (const auto& k : r.keyposes) {
    if (k.hit && k.pose_error_m) hits.push_back(&k);
  }
  std::sort(hits.begin(), hits.end(),
            [](auto* a, auto* b) { return *a->pose_error_m > *b->pose_error_m; });
  ASSERT_GE(hits.size(), st.deviations.size());
  for (const auto& dev : st.deviations) {
    ASSERT_GE(idx[dev.keypose], 0)
        << what << ": REF missed the deviating true keypose " << dev.keypose;
    const auto& k = r.keyposes[static_cast<std::size_t>(idx[dev.keypose])];
    const auto pos = std::find(hits.begin(), hits.end(), &k) - hits.begin();
    EXPECT_LT(pos, static_cast<long>(st.deviations.size()))
        << what << ": the " << dev.angle_deg << "° arm (true keypose " << dev.keypose << ") ranks "
        << pos + 1 << " among the hits, pose error " << k.pose_error_m.value_or(-1);
    ASSERT_TRUE(k.worst_part.has_value());
    EXPECT_EQ(*k.worst_part, Part::arms) << what << ": true keypose " << dev.keypose;
    std::printf("[%s] %g° %s arm: pose error %.0f mm, arms %.0f mm, rank %zu\n", what,
                dev.angle_deg, dev.side.c_str(), 1000.0 * *k.pose_error_m,
                1000.0 * k.parts[0].rms_m, k.rank);
  }
  // Summary's worst five begin with the deviations.
  ASSERT_GE(r.summary.worst.size(), st.deviations.size());
}

// ---- The demo against its student ------------------------------------------------------------

TEST(CompareDemoStudent, SkippedKeyposesAreMissedAndOffsetsAreWithinOneFrameOfTheTruth) {
  const Demo& d = demo_pair();
  EXPECT_EQ(d.beats.alignment.method, "beats") << d.beats.alignment.reason;
  expect_student_found(d, d.beats, kDemoFrameS, "beats");
  EXPECT_EQ(d.beats.summary.missed.size(), d.truth.student->skipped.size());
}

TEST(CompareDemoStudent, DeviatingArmsRankAboveEveryOtherKeyposeWithTheirPart) {
  const Demo& d = demo_pair();
  expect_deviations_first(d, d.beats, "beats");
}

TEST(CompareDemoStudent, EachKeyposeCarriesItsClassFromRefsVocabulary) {
  const Demo& d = demo_pair();
  const auto& seq = d.ref.vocabulary.sequence;
  ASSERT_EQ(seq.size(), d.beats.keyposes.size());
  for (const auto& k : d.beats.keyposes) {
    ASSERT_TRUE(k.vocabulary_class.has_value()) << "keypose " << k.index;
    EXPECT_EQ(*k.vocabulary_class, static_cast<long>(seq[k.index])) << "keypose " << k.index;
  }
  // The classes say which of the demo's 8 poses each keypose is (as the vocabulary's own check).
  const std::vector<long> idx = ref_index_of_truth(d, d.beats);
  std::vector<std::size_t> truth_class, found_class;
  for (std::size_t t = 0; t < idx.size(); ++t) {
    if (idx[t] < 0) continue;
    truth_class.push_back(d.truth.keypose_poses[t]);
    found_class.push_back(static_cast<std::size_t>(
        *d.beats.keyposes[static_cast<std::size_t>(idx[t])].vocabulary_class));
  }
  constexpr double kMinAdjustedRand = 0.9;  // the issue's bar for the vocabulary on the demo
  EXPECT_GE(vocab::adjusted_rand_index(truth_class, found_class), kMinAdjustedRand);
}

TEST(CompareDemoStudent, BodyScaleIsTheInverseOfTheStudentsSizeFromBoneLengths) {
  const Demo& d = demo_pair();
  // Bone lengths of the demo's body are exact (forward kinematics); marker noise of 4 mm moves a
  // median of 400 frames' lengths by well under 1 mm in 20–50 cm: 0.5 % is generous.
  constexpr double kScaleTolerance = 0.005;
  EXPECT_EQ(d.beats.normalisation.scale_from, "bones");
  EXPECT_NEAR(d.beats.normalisation.body_scale, 1.0 / demo::kStudentBodyScale, kScaleTolerance);
  EXPECT_EQ(d.beats.normalisation.points.size(), 23u);
  EXPECT_TRUE(d.beats.normalisation.dropped_ref.empty());
}

TEST(CompareDemoStudent, DtwAlignmentFindsTheSameSkipsAndDeviations) {
  const Demo& d = demo_pair();
  Options o;
  o.align = AlignMode::dtw;
  const Result r = compare(d.ref, d.student, o);
  EXPECT_EQ(r.alignment.method, "dtw");
  // DTW's map is smoothed over ±2 s, so most of each hold's own offset stays; the map still
  // absorbs part of the slow drift of the offsets (they are a sinusoid of period ≈ 7 keyposes):
  // a beat is the bound here, the beats alignment is the exact one.
  const std::vector<long> idx = ref_index_of_truth(d, r);
  for (std::size_t i : d.truth.student->skipped) {
    ASSERT_GE(idx[i], 0);
    EXPECT_FALSE(r.keyposes[static_cast<std::size_t>(idx[i])].hit) << "skipped true keypose " << i;
  }
  expect_deviations_first(d, r, "dtw");
}

TEST(CompareDemoStudent, ItselfIsAPerfectScore) {
  const Demo& d = demo_pair();
  const Result r = compare(d.ref, d.ref, Options{});
  EXPECT_EQ(r.summary.hits, r.summary.keyposes);
  for (const auto& k : r.keyposes) {
    ASSERT_TRUE(k.hit);
    EXPECT_EQ(*k.offset_s, 0.0) << k.index;
    EXPECT_EQ(*k.pose_error_m, 0.0) << k.index;
  }
  EXPECT_DOUBLE_EQ(r.summary.score, 100.0);
  EXPECT_DOUBLE_EQ(r.normalisation.body_scale, 1.0);
}

// The demo's dance with extra marker noise, read, changed and analysed on the demo's song.
pipeline::AnalyzeResult analyse_changed(const Demo& d,
                                        const std::function<void(motion::RawMotion&)>& change) {
  motion::RawMotion raw = io::read_dance_folder((d.dir / "input").string());
  change(raw);
  pipeline::AnalyzeOptions o;
  o.audio_path = (d.dir / "input" / "audio.wav").string();
  return pipeline::analyze(motion::prepare(std::move(raw)), o);
}

TEST(CompareDemoStudent, ItselfWithNoiseShowsTheNoiseLevel) {
  const Demo& d = demo_pair();
  constexpr double kNoiseM = 0.005;  // per coordinate, on top of the demo's own 4 mm
  const auto noisy = analyse_changed(d, [&](motion::RawMotion& raw) {
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g(0.0, 100.0 * kNoiseM);  // the dance folder is in cm
    for (double& v : raw.positions) v += g(rng);
  });
  const Result r = compare(d.ref, noisy, Options{});
  EXPECT_EQ(r.alignment.method, "beats");
  EXPECT_GE(r.summary.hits + 1, r.summary.keyposes);
  // Both poses are means of three frames: the added noise leaves σ/√3 per coordinate, σ per point
  // in 3-D; the root (two points) and the heading add a little. Expected ≈ 1.0–1.4 σ.
  EXPECT_GT(r.summary.mean_pose_error_m, 0.8 * kNoiseM);
  EXPECT_LT(r.summary.mean_pose_error_m, 2.0 * kNoiseM);
  // Noise moves the still stretch's edges by a few ms: the timing stays within a frame.
  EXPECT_LT(std::abs(r.summary.mean_offset_s), kDemoFrameS / 4.0);
  EXPECT_LT(r.summary.sd_offset_s, kDemoFrameS / 2.0);
  EXPECT_NEAR(r.normalisation.body_scale, 1.0, 0.005);
  std::printf("noise %.0f mm: pose error %.1f mm mean, offsets %+.1f ± %.1f ms, score %.1f\n",
              1000.0 * kNoiseM, 1000.0 * r.summary.mean_pose_error_m,
              1000.0 * r.summary.mean_offset_s, 1000.0 * r.summary.sd_offset_s, r.summary.score);
}

TEST(CompareDemoStudent, AnAnalysisFolderIsReusedAndGivesWhatItsMotionGives) {
  const Demo& d = demo_pair();
  TempDir t;
  // REF as an analysis folder (result.json read, its motion read again) and as its dance folder.
  const pipeline::AnalyzeResult analysed = pipeline::analyze((d.dir / "input").string());
  report::write_analysis(analysed, (t / "ref").string(), {}, {false, {}, false});
  const Result from_folder = compare((t / "ref").string(), (d.dir / "student").string(), Options{});
  const Result from_motion =
      compare((d.dir / "input").string(), (d.dir / "student").string(), Options{});
  ASSERT_EQ(from_folder.keyposes.size(), from_motion.keyposes.size());
  for (std::size_t i = 0; i < from_folder.keyposes.size(); ++i) {
    const auto& a = from_folder.keyposes[i];
    const auto& b = from_motion.keyposes[i];
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.hit, b.hit) << i;
    if (a.hit && b.hit) {
      // result.json stores its numbers in the shortest form that reads back exactly.
      EXPECT_DOUBLE_EQ(*a.offset_s, *b.offset_s) << i;
      EXPECT_DOUBLE_EQ(*a.pose_error_m, *b.pose_error_m) << i;
    }
  }
  EXPECT_EQ(from_folder.alignment.method, from_motion.alignment.method);
  // A moved motion is named.
  TempDir t2;
  fs::copy(d.dir / "input", t2 / "input", fs::copy_options::recursive);
  const pipeline::AnalyzeResult moved = pipeline::analyze((t2 / "input").string());
  report::write_analysis(moved, (t2 / "ref").string(), {}, {false, {}, false});
  fs::remove_all(t2 / "input");
  const std::string msg = test::input_error(
      [&] { (void)compare((t2 / "ref").string(), (d.dir / "student").string(), Options{}); });
  EXPECT_NE(msg.find("REF"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

// The student's truth checked on its files, independently of compare: without noise, every frame
// inside a held true keypose's shifted hold window shows the reference's held pose (scaled,
// placed), and the frames just outside it have left the pose.
TEST(CompareDemoStudentTruth, EachHoldIsTheReferencesMovedAsAWholeByItsOffset) {
  TempDir t;
  demo::DemoOptions o;
  o.marker_noise_m = 0.0;
  o.duration_s = 30.0;
  demo::Truth truth = demo::write_demo_dance((t / "ref").string(), o);
  const demo::StudentTruth st = demo::write_demo_student((t / "student").string(), o, truth);
  const motion::Clip ref = motion::prepare(io::read_dance_folder((t / "ref").string()));
  const motion::Clip stu = motion::prepare(io::read_dance_folder((t / "student").string()));
  // Root at the waist midpoint, hips' line on x, the student scaled back: the same pose gives the
  // same numbers up to the sway (±4 mm, ±0.5° of spine), which differs between the two.
  auto pose = [](const motion::Clip& c, std::size_t f, double scale) {
    const auto p = c.frame(f);
    const std::size_t l = 7, r = 16;
    double cx = 0.5 * (p[l * 3] + p[r * 3]), cy = 0.5 * (p[l * 3 + 1] + p[r * 3 + 1]),
           cz = 0.5 * (p[l * 3 + 2] + p[r * 3 + 2]);
    double hx = p[l * 3] - p[r * 3], hz = p[l * 3 + 2] - p[r * 3 + 2];
    const double n = std::hypot(hx, hz);
    hx /= n;
    hz /= n;
    std::vector<double> out;
    for (std::size_t j = 0; j < c.markers(); ++j) {
      const double x = p[j * 3] - cx, y = p[j * 3 + 1] - cy, z = p[j * 3 + 2] - cz;
      out.insert(out.end(), {scale * (x * hx + z * hz), scale * y, scale * (-x * hz + z * hx)});
    }
    return out;
  };
  auto rms = [](const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
    return std::sqrt(s / (static_cast<double>(a.size()) / 3.0));
  };
  // Without noise a held pose moves only by the breathing (±0.5° of spine): ≤ 1 mm RMS between
  // two frames of one hold (kFlatM allows 2). The student's hold against the master's adds the
  // other breathing phase and, in a glide hold, the pivot seen through the hips' line: 0.4–4.4 mm
  // measured (kSameM). A transition leaves the pose by more than kFlatM within four frames of the
  // hold's end even at its slowest (a through-beat transition stretched 1.3×: 10 τ³ · 0.3 m ≈ 9 mm).
  constexpr double kFlatM = 0.002;
  constexpr double kSameM = 0.006;
  const double period = 60.0 / o.tempo_bpm;
  const double half = 0.5 * 0.36 * period;  // the demo's hold: 36 % of a beat
  const double rate = ref.rate_hz();
  std::size_t checked = 0;
  for (std::size_t i = 0; i < truth.keypose_frames.size(); ++i) {
    if (!st.offsets_s[i]) continue;
    bool deviating = false;
    for (const auto& d : st.deviations) deviating = deviating || d.keypose == i;
    if (deviating) continue;
    const double b = static_cast<double>(truth.keypose_frames[i]) / rate;  // motion time (whole frames)
    const std::vector<double> held = pose(ref, truth.keypose_frames[i], 1.0);
    const double centre = b + *st.offsets_s[i];
    const auto middle = static_cast<std::size_t>(std::lround(centre * rate));
    const std::vector<double> own = pose(stu, middle, 1.0 / st.body_scale);
    EXPECT_LT(rms(own, held), kSameM) << "true keypose " << i << ": the student holds another pose";
    // Inside: frames whose time lies in the shifted window, less a frame's rounding of the beat.
    for (double tt = centre - half + 1.0 / rate; tt <= centre + half - 1.0 / rate; tt += 1.0 / rate) {
      const auto f = static_cast<std::size_t>(std::lround(tt * rate));
      EXPECT_LT(rms(pose(stu, f, 1.0 / st.body_scale), own), kFlatM) << "true keypose " << i << " frame " << f;
    }
    // Outside, four frames past either end: moving away.
    for (double tt : {centre - half - 4.0 / rate, centre + half + 4.0 / rate}) {
      const auto f = static_cast<std::size_t>(std::lround(tt * rate));
      if (f >= stu.frames()) continue;
      EXPECT_GT(rms(pose(stu, f, 1.0 / st.body_scale), own), kFlatM) << "true keypose " << i << " frame " << f;
    }
    ++checked;
  }
  EXPECT_GT(checked, 20u);
  // The skipped ones are never held: no frame within ± half a beat shows the pose.
  for (std::size_t i : st.skipped) {
    const std::vector<double> held = pose(ref, truth.keypose_frames[i], 1.0);
    double nearest = 1e9;
    for (long df = -6; df <= 6; ++df) {
      const auto f = static_cast<std::size_t>(static_cast<long>(truth.keypose_frames[i]) + df);
      nearest = std::min(nearest, rms(pose(stu, f, 1.0 / st.body_scale), held));
    }
    EXPECT_GT(nearest, 5.0 * kSameM) << "skipped true keypose " << i;  // 3 cm: never reached
  }
}

// ---- Bad input -------------------------------------------------------------------------------

TEST(CompareBadInput, DifferentSkeletonsAreMatchedByNameAndTheDroppedReported) {
  const Demo& d = demo_pair();
  const auto renamed = analyse_changed(d, [](motion::RawMotion& raw) {
    raw.names[5] = "LFRM_marker";   // left_forearm
    raw.names[21] = "extra_thing";  // right_arm_extra
  });
  const Result r = compare(d.ref, renamed, Options{});
  EXPECT_EQ(r.normalisation.points.size(), 21u);
  EXPECT_EQ(r.normalisation.dropped_ref,
            (std::vector<std::string>{"left_forearm", "right_arm_extra"}));
  EXPECT_EQ(r.normalisation.dropped_other,
            (std::vector<std::string>{"LFRM_marker", "extra_thing"}));
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("dropped 2 of REF's (left_forearm, right_arm_extra)"),
            std::string::npos)
      << r.warnings.front();
  EXPECT_EQ(r.summary.hits, r.summary.keyposes);
}

TEST(CompareBadInput, SkeletonsWithoutCommonNamesAreRefused) {
  const Demo& d = demo_pair();
  const auto other = analyse_changed(d, [](motion::RawMotion& raw) {
    for (std::size_t j = 0; j < raw.names.size(); ++j) raw.names[j] = "M" + std::to_string(j);
  });
  const std::string msg = test::input_error([&] { (void)compare(d.ref, other, Options{}); });
  EXPECT_NE(msg.find("share 0 point names"), std::string::npos) << msg;
  EXPECT_NE(msg.find("different skeletons"), std::string::npos) << msg;
  EXPECT_NE(msg.find("left_head"), std::string::npos) << msg;
}

TEST(CompareBadInput, ARefWithoutKeyposesIsRefused) {
  const Demo& d = demo_pair();
  // The demo's dance on a silent song: no beats, so no keyposes.
  TempDir t;
  const std::string silence = (t / "silence.wav").string();
  audio::write_wav(silence, std::vector<float>(static_cast<std::size_t>(2 * 44100 * 70), 0.0f), 2,
                   44100.0);
  motion::RawMotion raw = io::read_dance_folder((d.dir / "input").string());
  pipeline::AnalyzeOptions o;
  o.audio_path = silence;
  const auto silent = pipeline::analyze(motion::prepare(std::move(raw)), o);
  ASSERT_TRUE(silent.keyposes.keyposes.empty()) << silent.keyposes.keyposes.size() << " keyposes";
  const std::string msg = test::input_error([&] { (void)compare(silent, d.ref, Options{}); });
  EXPECT_NE(msg.find("has no keyposes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0 beats"), std::string::npos) << msg;
  // As OTHER it is compared (its pauses are there, its beats are not: DTW), with a warning.
  const Result r = compare(d.ref, silent, Options{});
  EXPECT_EQ(r.alignment.method, "dtw");
  bool warned = false;
  for (const auto& w : r.warnings)
    warned = warned || w.find("has no keyposes of its own") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(CompareBadInput, AMuchShorterOtherIsComparedOnTheOverlapWithAWarning) {
  const Demo& d = demo_pair();
  const auto short_one = analyse_changed(d, [](motion::RawMotion& raw) {
    const std::size_t keep = raw.frames / 5;
    raw.positions.resize(keep * raw.names.size() * 3);
    if (!raw.reader_frozen.empty()) raw.reader_frozen.resize(keep);
    raw.frames = keep;
  });
  const Result r = compare(d.ref, short_one, Options{});
  bool warned = false;
  for (const auto& w : r.warnings)
    warned = warned || w.find("OTHER is much shorter than REF") != std::string::npos;
  EXPECT_TRUE(warned);
  std::size_t outside = 0;
  for (const auto& k : r.keyposes) {
    if (k.outside) {
      ++outside;
      EXPECT_FALSE(k.hit);
    }
  }
  EXPECT_GT(outside, r.keyposes.size() / 2);
  EXPECT_GT(r.summary.hits, 5u);
  // The other way round the warning names REF, with the shorter duration first.
  const Result back = compare(short_one, d.ref, Options{});
  std::string said;
  for (const auto& w : back.warnings) {
    if (w.find("much shorter") != std::string::npos) said = w;
  }
  EXPECT_NE(said.find("REF is much shorter than OTHER ("), std::string::npos) << said;
  const auto open = said.find('(');
  ASSERT_NE(open, std::string::npos);
  const double first_s = std::stod(said.substr(open + 1));
  const double second_s = std::stod(said.substr(said.find("against ") + 8));
  EXPECT_LT(first_s, second_s) << said;
  EXPECT_GT(back.summary.hits + 1, back.summary.keyposes);
}

TEST(CompareBadInput, MissingInputsAndBadOptionsAreNamed) {
  TempDir t;
  const std::string msg = test::input_error(
      [&] { (void)compare((t / "nope").string(), (t / "nope2").string(), Options{}); });
  EXPECT_NE(msg.find("REF"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such file or folder"), std::string::npos) << msg;
  Options o;
  o.dtw_rate_hz = 0.5;
  EXPECT_THROW(o.validate(), OptionError);
  o = Options{};
  o.dtw_band_s = 0.0;
  EXPECT_THROW(o.validate(), OptionError);
  o = Options{};
  o.dtw_dim = 0;
  EXPECT_THROW(o.validate(), OptionError);
  EXPECT_THROW((void)parse_align_mode("beat"), OptionError);
  EXPECT_EQ(parse_align_mode("DTW"), AlignMode::dtw);
}

TEST(CompareCli, BadInputExitsTwoWithOneClearLineAndWritesNothing) {
  TempDir t;
  const auto run = test::run_cli("compare " + test::q(t / "nope") + " " + test::q(t / "nope2") +
                                 " --out " + test::q(t / "out"));
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find("REF"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("no such file or folder"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(t / "out"));
  const auto usage = test::run_cli("compare " + test::q(t / "a") + " " + test::q(t / "b") +
                                   " --out " + test::q(t / "out") + " --align sideways");
  EXPECT_EQ(usage.exit_code, 1) << usage.err;
  EXPECT_NE(usage.err.find("--align"), std::string::npos) << usage.err;
}

TEST(CompareCli, TheDemoAgainstItsStudentWritesBothFiles) {
  TempDir t;
  const auto demo = test::run_cli("demo --out " + test::q(t / "d") + " --report none");
  ASSERT_EQ(demo.exit_code, 0) << demo.err;
  ASSERT_TRUE(fs::exists(t / "d" / "student" / "skeletons.json"));
  std::ifstream tj(t / "d" / "truth.json");
  const nlohmann::json truth = nlohmann::json::parse(tj);
  ASSERT_TRUE(truth.contains("student"));
  EXPECT_EQ(truth["student"]["offsets_s"].size(), truth["keyposes"]["frames"].size());
  EXPECT_EQ(truth["student"]["skipped"].size(), 2u);
  EXPECT_EQ(truth["student"]["deviations"].size(), 3u);
  const auto run = test::run_cli("compare " + test::q(t / "d") + " " +
                                 test::q(t / "d" / "student") + " --out " + test::q(t / "c"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("aligned  by beats"), std::string::npos) << run.out;
  EXPECT_TRUE(fs::exists(t / "c" / "compare.json"));
  EXPECT_TRUE(fs::exists(t / "c" / "compare.html"));
}

// ---- Parts by name ---------------------------------------------------------------------------

TEST(ComparePartOf, NamesOfTheDanceFolderAndOfCommonMarkerSets) {
  for (const char* n : {"left_elbow", "left_forearm", "left_wrist", "right_wrist",
                        "right_arm_extra", "left_hand_extra", "LELB", "RWRA", "LFIN", "LeftForeArm",
                        "RightHand", "lhumerus", "rradius", "vsk:LUPA"}) {
    EXPECT_EQ(part_of(n), Part::arms) << n;
  }
  for (const char* n : {"left_knee", "right_toe", "left_heel", "LKNE", "RANK", "LTOE", "RHEE",
                        "LeftUpLeg", "rfemur", "RightFoot", "LTHI", "RTIB"}) {
    EXPECT_EQ(part_of(n), Part::legs) << n;
  }
  for (const char* n : {"mid_torso", "left_shoulder", "right_waist", "LSHO", "C7", "CLAV", "LASI",
                        "RPSI", "Hips", "Spine1", "lhipjoint", "LeftShoulder", "upperback"}) {
    EXPECT_EQ(part_of(n), Part::trunk) << n;
  }
  for (const char* n : {"left_head", "LFHD", "RBHD", "Head", "Neck", "HeadTop_End"}) {
    EXPECT_EQ(part_of(n), Part::head) << n;
  }
  for (const char* n : {"p0", "marker12", "*45", ""}) EXPECT_EQ(part_of(n), Part::other) << n;
}

// ---- Files -----------------------------------------------------------------------------------

TEST(CompareWrite, JsonHoldsTheNamesTheChecksReadAndThePageItsData) {
  const Demo& d = demo_pair();
  TempDir t;
  const auto files = write_compare(d.beats, (t / "out").string());
  ASSERT_EQ(files.size(), 2u);
  std::ifstream in(t / "out" / "compare.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["keyposes"].size(), d.beats.keyposes.size());
  for (const auto& k : j["keyposes"]) {
    for (const char* key : {"index", "frame", "hit", "offset_s", "pose_error_m", "parts"}) {
      EXPECT_TRUE(k.contains(key)) << key;
    }
    if (k["hit"].get<bool>()) {
      EXPECT_TRUE(k["parts"].contains("arms"));
      EXPECT_TRUE(k["offset_s"].is_number());
    } else {
      EXPECT_TRUE(k["offset_s"].is_null());
    }
  }
  EXPECT_EQ(j["summary"]["hits"].get<std::size_t>(), d.beats.summary.hits);
  EXPECT_EQ(j["summary"]["pose"]["worst"].size(), 5u);
  EXPECT_EQ(j["alignment"]["method"], "beats");
  std::ifstream page(t / "out" / "compare.html");
  const std::string html{std::istreambuf_iterator<char>(page), std::istreambuf_iterator<char>()};
  EXPECT_NE(html.find("<table id=\"table\">"), std::string::npos);
  EXPECT_EQ(html.find("@DATA@"), std::string::npos);
  // No "</" inside the data can close the script early: exactly the page's own closing tags.
  std::size_t closes = 0;
  for (std::size_t p = html.find("</script>"); p != std::string::npos;
       p = html.find("</script>", p + 1))
    ++closes;
  EXPECT_EQ(closes, 2u);
}

TEST(CompareWrite, TheSummaryLineSaysOnTimeAndNothingOfTimingWithoutHits) {
  Result r = demo_pair().beats;
  r.summary.mean_offset_s = -0.0003;  // rounds to 0 ms: neither early nor late
  std::string text = nlohmann::json::parse(compare_json(r))["summary"]["text"];
  EXPECT_NE(text.find("on time on average"), std::string::npos) << text;
  r.summary.hits = 0;
  r.summary.mean_offset_s = std::numeric_limits<double>::quiet_NaN();
  r.summary.sd_offset_s = std::numeric_limits<double>::quiet_NaN();
  r.summary.mean_pose_error_m = std::numeric_limits<double>::quiet_NaN();
  text = nlohmann::json::parse(compare_json(r))["summary"]["text"];
  EXPECT_EQ(text.find("late"), std::string::npos) << text;
  EXPECT_EQ(text.find("pose off"), std::string::npos) << text;
  EXPECT_NE(text.find("0 of "), std::string::npos) << text;
}

// ---- Real dances -----------------------------------------------------------------------------

TEST(CompareShared, ADanceAgainstItselfIsExactEvenWhereItHoldsBriefly) {
  const auto dance = test::shared_path("dance/DANCE_C_2");
  if (!dance)
    GTEST_SKIP() << "SKIPPED: ../shared/data/dance/DANCE_C_2 not found (set KEYPOSE_TEST_DATA)";
  const pipeline::AnalyzeResult ref = pipeline::analyze(dance->string());
  const Result r = compare(ref, ref, Options{});
  // Not beat-locked (a real take whose pauses do not follow the beat beyond chance): DTW, which
  // on the same motion is the diagonal.
  EXPECT_EQ(r.alignment.method, "dtw") << r.alignment.reason;
  EXPECT_EQ(r.summary.hits, r.summary.keyposes);
  for (const auto& k : r.keyposes) {
    ASSERT_TRUE(k.hit) << k.index << " still " << k.still_s.value_or(-1) << " s";
    EXPECT_EQ(*k.offset_s, 0.0) << k.index;
    EXPECT_EQ(*k.pose_error_m, 0.0) << k.index;
  }
  EXPECT_DOUBLE_EQ(r.summary.score, 100.0);
}

TEST(CompareShared, ADanceAgainstItselfRetimedHasZeroOffsets) {
  const auto dance = test::shared_path("dance/DANCE_C_2");
  if (!dance)
    GTEST_SKIP() << "SKIPPED: ../shared/data/dance/DANCE_C_2 not found (set KEYPOSE_TEST_DATA)";
  TempDir t;
  const pipeline::AnalyzeResult ref = pipeline::analyze(dance->string());
  retime::Options ro;
  ro.tempo_bpm = std::round(ref.beats.tempo_bpm * 1.08);
  const retime::Result moved = retime::retime(dance->string(), ro);
  const auto written =
      retime::write_retime(moved, (t / "retimed").string(), ro.analysis, {false, {}, false});
  const Result r = compare(ref, written.result, Options{});
  Options by_beats;
  by_beats.align = AlignMode::beats;
  const Result rb = compare(ref, written.result, by_beats);
  std::printf("DANCE_C_2 retimed, --align beats: %zu of %zu hit; offsets %+.1f ± %.1f ms; pose error %.1f mm\n",
              rb.summary.hits, rb.summary.keyposes, 1000.0 * rb.summary.mean_offset_s,
              1000.0 * rb.summary.sd_offset_s, 1000.0 * rb.summary.mean_pose_error_m);
  std::printf(
      "DANCE_C_2 retimed to %.0f BPM: %s alignment (%s); %zu of %zu hit; offsets %+.1f ± %.1f ms; "
      "pose error "
      "%.1f mm; scale %.4f; score %.1f\n",
      ro.tempo_bpm, r.alignment.method.c_str(), r.alignment.reason.c_str(), r.summary.hits,
      r.summary.keyposes, 1000.0 * r.summary.mean_offset_s, 1000.0 * r.summary.sd_offset_s,
      1000.0 * r.summary.mean_pose_error_m, r.normalisation.body_scale, r.summary.score);
  // The same body: lengths equal up to the resampling.
  EXPECT_NEAR(r.normalisation.body_scale, 1.0, 0.01);
  // Every keypose lands on its new beat: the retime's map passes through the beats, the dance
  // between them is stretched smoothly. Its holds' middles stay put within a frame on average.
  const double frame_s = 1.0 / written.result.clip.rate_hz();
  EXPECT_GE(static_cast<double>(r.summary.hits), 0.8 * static_cast<double>(r.summary.keyposes));
  EXPECT_LT(std::abs(r.summary.mean_offset_s), frame_s);
  // Aligned beat to beat (the retime put every beat on a new beat): the mean offset is zero to a
  // fraction of a frame; single holds scatter by less than a frame, the retime's smooth map
  // speeding some transitions up and slowing others (the 4-cm edges move with their pace).
  EXPECT_LT(std::abs(rb.summary.mean_offset_s), 0.25 * frame_s);
  EXPECT_LT(rb.summary.sd_offset_s, frame_s);
  EXPECT_GE(static_cast<double>(rb.summary.hits), 0.8 * static_cast<double>(rb.summary.keyposes));
}

}  // namespace
}  // namespace keypose::compare
