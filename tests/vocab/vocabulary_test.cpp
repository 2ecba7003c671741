#include "keypose/vocab/vocabulary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"
#include "support/test_data.hpp"

namespace keypose::vocab {
namespace {

using ::keypose::test::TempDir;

// Sums of a few squares and one square root: exact to a few ulps of the values (≤ 1 m).
constexpr double kExactM = 1e-12;

// n poses of `markers` markers: template t of each keypose, plus seeded noise of sigma metres.
// Template t puts marker j at (j, t_j-dependent height, 0): templates differ by ≥ 0.3 m RMS.
std::vector<double> template_pose(std::size_t t, std::size_t markers) {
  std::vector<double> p;
  for (std::size_t j = 0; j < markers; ++j) {
    const double raise = ((j + t) % 3 == 0) ? 0.6 * static_cast<double>(t % 4 + 1) : 0.0;
    p.insert(p.end(), {0.1 * static_cast<double>(j), raise + 0.05 * static_cast<double>(t),
                       0.02 * static_cast<double>(t)});
  }
  return p;
}

Input input_of(const std::vector<std::size_t>& templates, std::size_t markers, double noise_m,
               unsigned seed, std::size_t beat_step = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  Input in;
  in.markers = markers;
  for (std::size_t i = 0; i < templates.size(); ++i) {
    for (double v : template_pose(templates[i], markers))
      in.poses_m.push_back(v + (noise_m > 0 ? noise(rng) : 0.0));
    in.frames.push_back(10 * i);
    in.beat_index.push_back(i * beat_step);
    in.offset_ms.push_back(10.0);
  }
  in.beats = templates.size() * beat_step + 1;
  in.beats_per_bar = 4;
  return in;
}

TEST(VocabDistances, KnownAnswerAndZero) {
  // Two poses of 2 markers; marker 1 moved by (0.03, 0.04, 0): 5 cm at one of two markers.
  const std::vector<double> poses = {0, 0, 0, 1, 1, 1, /**/ 0, 0, 0, 1.03, 1.04, 1};
  const auto d = distances(poses, 2);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_NEAR(d[1], std::sqrt(0.05 * 0.05 / 2.0), kExactM);
  EXPECT_EQ(d[1], d[2]);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_EQ(d[3], 0.0);
}

TEST(VocabDistances, SizeMismatchAndMissingValuesAreInputErrors) {
  EXPECT_THROW(distances(std::vector<double>(7, 0.0), 2), InputError);
  EXPECT_THROW(distances(std::vector<double>(6, 0.0), 0), InputError);
  std::vector<double> poses(12, 0.0);
  poses[4] = std::nan("");
  EXPECT_THROW(distances(poses, 2), InputError);
}

TEST(VocabLinkage, AverageLinkageKnownAnswer) {
  // Items on a line at 0, 1, 10, 11.5: merges {0,1} at 1, {2,3} at 1.5, then the mean of the
  // four cross distances (10 + 11.5 + 9 + 10.5) / 4 = 10.25.
  const std::vector<double> x = {0, 1, 10, 11.5};
  std::vector<double> d(16);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 4; ++j) d[i * 4 + j] = std::abs(x[i] - x[j]);
  const Dendrogram t = average_linkage(d, 4);
  ASSERT_EQ(t.merges.size(), 3u);
  EXPECT_DOUBLE_EQ(t.merges[0].height_m, 1.0);
  EXPECT_DOUBLE_EQ(t.merges[1].height_m, 1.5);
  EXPECT_DOUBLE_EQ(t.merges[2].height_m, 10.25);
  EXPECT_EQ(t.cut(2), (std::vector<std::size_t>{0, 0, 1, 1}));
  EXPECT_EQ(t.cut(4), (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_EQ(t.cut(1), (std::vector<std::size_t>{0, 0, 0, 0}));
  EXPECT_THROW(average_linkage(d, 3), InputError);
}

TEST(VocabSilhouette, KnownAnswer) {
  const std::vector<double> x = {0, 1, 10, 11};
  std::vector<double> d(16);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 4; ++j) d[i * 4 + j] = std::abs(x[i] - x[j]);
  // Item 0: a = 1, b = (10 + 11) / 2; item 1: a = 1, b = (9 + 10) / 2; items 2, 3 mirror them.
  const double expected = (9.5 / 10.5 + 8.5 / 9.5) / 2.0;
  EXPECT_NEAR(silhouette(d, {0, 0, 1, 1}), expected, kExactM);
  EXPECT_EQ(silhouette(d, {0, 0, 0, 0}), 0.0);  // one cluster
  EXPECT_EQ(silhouette(d, {0, 1, 2, 3}), 0.0);  // every item alone
  EXPECT_LT(silhouette(d, {0, 1, 0, 1}), 0.0);  // the wrong split
}

TEST(VocabAri, KnownAnswers) {
  EXPECT_DOUBLE_EQ(adjusted_rand_index({0, 0, 1, 1, 2}, {5, 5, 3, 3, 9}), 1.0);  // relabelled
  // The crossed split of 4: no pair agrees; index 0, expected 2·2/6, max 2 → −0.5.
  EXPECT_DOUBLE_EQ(adjusted_rand_index({0, 0, 1, 1}, {0, 1, 0, 1}), -0.5);
  EXPECT_THROW(adjusted_rand_index({0, 1}, {0}), InputError);
}

TEST(VocabPattern, KnownAnswerWithOneReplacement) {
  // "AB.CD." five times (30 beats), the A of repeat 4 danced as C.
  std::vector<int> seq;
  for (int r = 0; r < 5; ++r) seq.insert(seq.end(), {0, 1, -1, 2, 3, -1});
  seq[18] = 2;
  const Pattern p = find_pattern(seq);
  ASSERT_TRUE(p.found);
  EXPECT_EQ(p.period_beats, 6u);
  EXPECT_EQ(p.repeats, 5u);
  EXPECT_EQ(p.cycle, (std::vector<int>{0, 1, -1, 2, 3, -1}));
  ASSERT_EQ(p.exceptions.size(), 1u);
  EXPECT_EQ(p.exceptions[0].repeat, 4u);
  EXPECT_EQ(p.exceptions[0].position, 0u);
  EXPECT_EQ(p.exceptions[0].expected, 0);
  EXPECT_EQ(p.exceptions[0].found, 2);
  // The span ends at the last keypose (beat 28): 29 beats, 28 explained.
  EXPECT_NEAR(p.share, 28.0 / 29.0, kExactM);
  EXPECT_EQ(p.text,
            "4 poses A–D on a 6-beat cycle, repeated 5 times (97 %); A replaced by C at repeat 4");
}

TEST(VocabPattern, ConstantEmptyAndRandomSequences) {
  const Pattern one = find_pattern(std::vector<int>(12, 0));
  ASSERT_TRUE(one.found);
  EXPECT_EQ(one.period_beats, 1u);
  EXPECT_EQ(one.text, "1 pose A on a 1-beat cycle, repeated 12 times (100 %)");
  const Pattern none = find_pattern(std::vector<int>(12, -1));
  EXPECT_FALSE(none.found);
  EXPECT_NE(none.text.find("no repeating pattern"), std::string::npos);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> label(-1, 9);
  std::vector<int> noise(120);
  for (int& v : noise) v = label(rng);
  noise.front() = noise.back() = 0;
  const Pattern random = find_pattern(noise);
  EXPECT_FALSE(random.found) << random.text;
  EXPECT_NE(random.text.find("no repeating pattern (the best period"), std::string::npos);
}

TEST(VocabOptions, InvalidOptionsNameTheOption) {
  Options o;
  EXPECT_NO_THROW(o.validate());
  o.same_pose_m = 0.0;
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.max_classes = 0;
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.pattern_share = 0.5;
  EXPECT_THROW(o.validate(), OptionError);
  o = {};
  o.classes = 5;
  try {
    o.validate(4);
    ADD_FAILURE() << "no OptionError";
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("--classes"), std::string::npos) << e.what();
  }
  const Input in = input_of({0, 1, 2, 0}, 5, 0.0, 1);
  EXPECT_THROW(build(in, o), OptionError);
}

TEST(VocabBuild, NoKeyposesOneKeyposeAndConstantPoses) {
  Input none;
  none.markers = 3;
  none.beats = 4;
  const Result r0 = build(none);
  EXPECT_TRUE(r0.classes.empty());
  EXPECT_FALSE(r0.warnings.empty());
  EXPECT_FALSE(r0.pattern.found);

  const Result r1 = build(input_of({2}, 5, 0.0, 1));
  ASSERT_EQ(r1.classes.size(), 1u);
  EXPECT_EQ(r1.classes[0].members, (std::vector<std::size_t>{0}));
  EXPECT_EQ(r1.classes[0].spread_m, 0.0);

  // Eight times the same pose with 2 mm of noise: one class, its spread near 2 mm · √2.
  const Result rc = build(input_of(std::vector<std::size_t>(8, 1), 6, 0.002, 3));
  ASSERT_EQ(rc.classes.size(), 1u);
  EXPECT_EQ(rc.chosen_by, "same-pose bound");
  EXPECT_LT(rc.classes[0].spread_m, kSamePoseM);
}

TEST(VocabBuild, SizeMismatchIsAnInputError) {
  Input in = input_of({0, 1, 2}, 4, 0.0, 1);
  in.beat_index.pop_back();
  EXPECT_THROW(build(in), InputError);
  in = input_of({0, 1, 2}, 4, 0.0, 1);
  in.poses_m.pop_back();
  EXPECT_THROW(build(in), InputError);
  in = input_of({0, 1, 2}, 4, 0.0, 1);
  in.beat_index[1] = in.beats;
  EXPECT_THROW(build(in), InputError);
}

TEST(VocabBuild, RecoversKnownClassesAndTheirPattern) {
  // Four poses danced A B C D, six times, with 5 mm of marker noise (within the same-pose bound,
  // while the templates lie ≥ 0.2 m apart).
  std::vector<std::size_t> truth;
  for (int r = 0; r < 6; ++r) truth.insert(truth.end(), {0, 1, 2, 3});
  const Input in = input_of(truth, 8, 0.005, 11);
  const Result r = build(in);
  ASSERT_EQ(r.classes.size(), 4u);
  EXPECT_EQ(r.chosen_by, "silhouette");
  EXPECT_DOUBLE_EQ(adjusted_rand_index(truth, r.sequence), 1.0);
  EXPECT_EQ(r.sequence, truth);  // ids in order of first appearance
  for (const auto& c : r.classes) {
    EXPECT_EQ(c.members.size(), 6u);
    EXPECT_EQ(in.frames[c.medoid], c.medoid_frame);
    EXPECT_LT(c.spread_m, kSamePoseM);
    EXPECT_GT(c.spread_m, 0.0);
    // Members on beats 4r + c: always the same beat of the 4-beat bar.
    std::size_t on = 0;
    for (std::size_t b : c.bar_positions) on += b > 0 ? 1 : 0;
    EXPECT_EQ(on, 1u);
    EXPECT_DOUBLE_EQ(c.mean_offset_ms, 10.0);
  }
  EXPECT_GT(r.silhouette, 0.9);
  ASSERT_TRUE(r.pattern.found);
  EXPECT_EQ(r.pattern.period_beats, 4u);
  EXPECT_EQ(r.pattern.repeats, 6u);
  EXPECT_TRUE(r.pattern.exceptions.empty());
  EXPECT_EQ(r.beat_string.substr(0, 8), "ABCDABCD");

  Options two;
  two.classes = 2;
  EXPECT_EQ(build(in, two).classes.size(), 2u);
}

// Repeats looser than the same-pose bound (3 cm of noise per coordinate: two copies ≈ 7 cm RMS
// apart) still make one class each: the bound limits how finely a cut may split, not how loose a
// class may be.
TEST(VocabBuild, RecoversClassesLooserThanTheSamePoseBound) {
  std::vector<std::size_t> truth;
  for (int r = 0; r < 6; ++r) truth.insert(truth.end(), {0, 1, 2, 3});
  const Input in = input_of(truth, 8, 0.03, 12);
  const Result r = build(in);
  EXPECT_GT(r.classes_at_bound, 4u);
  ASSERT_EQ(r.classes.size(), 4u);
  EXPECT_DOUBLE_EQ(adjusted_rand_index(truth, r.sequence), 1.0);
  for (const auto& c : r.classes) EXPECT_GT(c.spread_m, kSamePoseM);
}

// The property: the dancer facing another way on every keypose leaves the classes unchanged in
// the heading-free pose space (reduce::pose_frames, heading), the PCA's default.
TEST(VocabBuild, RotatingTheDancerAboutTheVerticalLeavesTheClassesUnchanged) {
  constexpr std::size_t kFrames = 48, kMarkers = 7;
  const std::vector<std::size_t> tmpl = {0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2};
  auto fn = [&](double turn_per_frame) {
    return [=](std::size_t f, std::size_t m) -> std::array<double, 3> {
      const auto p = template_pose(tmpl[f / 4], kMarkers);
      const double x = p[m * 3] - 0.3, y = p[m * 3 + 1] + 1.0,
                   z = p[m * 3 + 2] + 0.1 * static_cast<double>(m % 2);
      const double a = turn_per_frame * static_cast<double>(f);
      return {std::cos(a) * x + std::sin(a) * z, y, -std::sin(a) * x + std::cos(a) * z};
    };
  };
  keypose::Result keys;
  std::vector<double> beats;
  for (std::size_t i = 0; i < tmpl.size(); ++i) {
    keypose::Keypose k;
    k.frame = 4 * i + 1;
    k.time_s = static_cast<double>(k.frame) / 25.0;
    k.beat_s = k.time_s;
    keys.keyposes.push_back(k);
    beats.push_back(k.beat_s);
  }
  const motion::Clip still = test::make_clip(kFrames, kMarkers, 25.0, fn(0.0));
  const motion::Clip turning = test::make_clip(kFrames, kMarkers, 25.0, fn(0.37));
  const Result a = build(input_from(still, keys, {}, beats, 4, reduce::PoseSpace::heading));
  const Result b = build(input_from(turning, keys, {}, beats, 4, reduce::PoseSpace::heading));
  ASSERT_EQ(a.classes.size(), 3u);
  EXPECT_EQ(a.sequence, b.sequence);
  // No noise: the repeats of a pose coincide, turned or not (rounding of the heading's rotation).
  constexpr double kRotationRoundingM = 1e-9;
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_LT(a.classes[c].spread_m, kRotationRoundingM);
    EXPECT_LT(b.classes[c].spread_m, kRotationRoundingM);
  }
  // In world coordinates the turning dancer's repeats are far apart: the heading removal is
  // what makes them one pose.
  const Result w = build(input_from(turning, keys, {}, beats, 4, reduce::PoseSpace::world));
  double widest = 0.0;
  for (const auto& c : w.classes) widest = std::max(widest, c.spread_m);
  EXPECT_GT(widest, kSamePoseM);
}

Dance dance_of(const std::string& name, const std::vector<std::string>& names, const Input& in) {
  return {name, names, in};
}

TEST(VocabShared, MatchesMarkersByNameAndNormalisesBodySize) {
  const std::vector<std::size_t> truth_a = {0, 1, 2, 0, 1, 2, 0, 1, 2};
  const std::vector<std::size_t> truth_b = {0, 1, 0, 1, 0, 1};  // dancer B never hits pose 2
  std::vector<std::string> names;
  for (int j = 0; j < 6; ++j) names.push_back("m" + std::to_string(j));
  const Input a = input_of(truth_a, 6, 0.003, 5);
  // Dancer B: 20 % taller, with an extra marker "hat" first and without "m5".
  const Input b0 = input_of(truth_b, 6, 0.003, 6);
  Input b = b0;
  b.markers = 6;
  b.poses_m.clear();
  std::vector<std::string> names_b = {"hat"};
  for (int j = 0; j < 5; ++j) names_b.push_back("m" + std::to_string(j));
  for (std::size_t k = 0; k < b0.keyposes(); ++k) {
    b.poses_m.insert(b.poses_m.end(), {0.0, 2.0, 0.0});
    for (std::size_t j = 0; j < 5; ++j)
      for (int c = 0; c < 3; ++c)
        b.poses_m.push_back(1.2 * b0.poses_m[k * 18 + j * 3 + static_cast<std::size_t>(c)]);
  }
  const Shared s = build_shared({dance_of("A", names, a), dance_of("B", names_b, b)});
  EXPECT_EQ(s.markers, (std::vector<std::string>{"m0", "m1", "m2", "m3", "m4"}));
  EXPECT_EQ(s.dances[0].dropped, (std::vector<std::string>{"m5"}));
  EXPECT_EQ(s.dances[1].dropped, (std::vector<std::string>{"hat"}));
  ASSERT_EQ(s.vocabulary.classes.size(), 3u);
  EXPECT_DOUBLE_EQ(adjusted_rand_index(truth_a, s.dances[0].sequence), 1.0);
  EXPECT_EQ(s.dances[1].sequence[0], s.dances[0].sequence[0]);  // the same poses across dancers
  EXPECT_EQ(s.dances[1].sequence[1], s.dances[0].sequence[1]);
  EXPECT_EQ(s.dances[1].missed, (std::vector<std::size_t>{s.dances[0].sequence[2]}));
  EXPECT_LT(s.dances[1].scale, 1.0);
  const auto j = nlohmann::json::parse(to_json(s));
  EXPECT_EQ(j.at("dances").size(), 2u);
  EXPECT_EQ(j.at("vocabulary").at("classes").size(), 3u);
}

TEST(VocabShared, DifferentSkeletonsAndTooFewKeyposesAreInputErrors) {
  const Input a = input_of({0, 1, 0}, 3, 0.0, 1);
  EXPECT_THROW(build_shared({dance_of("A", {"a", "b", "c"}, a), dance_of("B", {"x", "y", "c"}, a)}),
               InputError);
  const Input one = input_of({0}, 3, 0.0, 1);
  EXPECT_THROW(build_shared({dance_of("A", {"a", "b", "c"}, one)}), InputError);
  EXPECT_THROW(build_shared({}), InputError);
  // One analysis given twice, even under another spelling of its path.
  const Input two = input_of({0, 1, 0, 1}, 3, 0.0, 1);
  const std::string twice = test::input_error([&] {
    build_shared({dance_of("A", {"a", "b", "c"}, two), dance_of("./A", {"a", "b", "c"}, two)});
  });
  EXPECT_NE(twice.find("./A is given twice (as A)"), std::string::npos) << twice;
}

TEST(VocabRead, FoldersThatAreNotAnalysesAreInputErrors) {
  TempDir dir;
  const std::string missing = (dir / "nothing").string();
  EXPECT_NE(test::input_error([&] { read_analysis(missing); }).find("not a folder"),
            std::string::npos);
  EXPECT_NE(test::input_error([&] { read_analysis(dir.path().string()); }).find("no result.json"),
            std::string::npos);
  test::write_text(dir / "result.json", "{\"keyposes\": [], \"input\": {}}");
  EXPECT_NE(test::input_error([&] { read_analysis(dir.path().string()); }).find("vocabulary"),
            std::string::npos);
  test::write_text(dir / "result.json", "{not json");
  EXPECT_NE(test::input_error([&] { read_analysis(dir.path().string()); }).find("not valid JSON"),
            std::string::npos);
}

TEST(VocabLabels, LettersThenNumbers) {
  EXPECT_EQ(class_label(0), "A");
  EXPECT_EQ(class_label(25), "Z");
  EXPECT_EQ(class_label(26), "C27");
}

}  // namespace
}  // namespace keypose::vocab
