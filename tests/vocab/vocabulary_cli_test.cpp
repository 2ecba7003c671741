// The pose vocabulary through the CLI: the demo's true classes recovered, `keypose vocabulary` on
// analyses, its refusals, and a shared real dance (docs/method.md §8).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "keypose/vocab/vocabulary.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test::q;
using test::run_cli;
using test::TempDir;
using ::testing::HasSubstr;

// The bar for the demo: the true classes recovered with an adjusted Rand index ≥ 0.9.
constexpr double kDemoMinAri = 0.9;
// A detected keypose matches a true one within ±1 frame (the demo's own keypose score).
constexpr long kMatchFrames = 1;

json read_json(const fs::path& p) { return json::parse(test::read_text(p)); }

// One demo analysis for the whole suite (the demo takes a second; the browser and Python tests
// run their own).
class VocabCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir();
    const auto r = run_cli("demo --out " + q(tmp_->path() / "demo") + " --report none");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    out_ = new std::string(r.out);
  }
  static void TearDownTestSuite() {
    delete tmp_;
    delete out_;
  }
  static fs::path demo() { return tmp_->path() / "demo"; }
  static TempDir* tmp_;
  static std::string* out_;
};
TempDir* VocabCli::tmp_ = nullptr;
std::string* VocabCli::out_ = nullptr;

TEST_F(VocabCli, DemoRecoversTheTrueClassesAndTheirCycle) {
  const json truth = read_json(demo() / "truth.json");
  const json result = read_json(demo() / "result.json");
  const auto true_frames = truth.at("keyposes").at("frames").get<std::vector<long>>();
  const auto true_class = truth.at("vocabulary").get<std::vector<std::size_t>>();
  ASSERT_EQ(true_frames.size(), true_class.size());
  const json& v = result.at("vocabulary");
  const auto sequence = v.at("sequence").get<std::vector<std::size_t>>();
  ASSERT_EQ(sequence.size(), result.at("keyposes").size());
  // The matched keyposes' true and found classes (recomputed here, not read from the CLI's line).
  std::vector<std::size_t> a, b;
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    const long f = result["keyposes"][i]["frame"].get<long>();
    for (std::size_t j = 0; j < true_frames.size(); ++j) {
      if (std::abs(f - true_frames[j]) <= kMatchFrames) {
        a.push_back(true_class[j]);
        b.push_back(sequence[i]);
        break;
      }
    }
  }
  ASSERT_GE(a.size(), true_frames.size() - 2);
  const double ari = vocab::adjusted_rand_index(a, b);
  EXPECT_GE(ari, kDemoMinAri);
  EXPECT_EQ(v.at("classes").size(), 8u);
  // Each class: the names the compare side reads, members that partition the keyposes.
  std::vector<int> seen(sequence.size(), 0);
  for (const auto& c : v.at("classes")) {
    for (const char* k : {"id", "label", "medoid_frame", "members", "spread_m"})
      EXPECT_TRUE(c.contains(k)) << k;
    for (const auto& m : c.at("members")) {
      ++seen.at(m.get<std::size_t>());
      EXPECT_EQ(sequence[m.get<std::size_t>()], c.at("id").get<std::size_t>());
    }
    EXPECT_LT(c.at("spread_m").get<double>(), vocab::kSamePoseM);
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), static_cast<long>(seen.size()));
  const json& p = v.at("pattern");
  EXPECT_TRUE(p.at("found").get<bool>());
  EXPECT_EQ(p.at("period_beats").get<int>(), 12);  // the choreography's cycle
  EXPECT_GE(p.at("repeats").get<int>(), 10);
  EXPECT_THAT(p.at("text").get<std::string>(), HasSubstr("8 poses A–H on a 12-beat cycle"));
  EXPECT_THAT(*out_, HasSubstr("\npattern  8 poses A–H on a 12-beat cycle"));
  EXPECT_THAT(*out_, HasSubstr("adjusted Rand index"));
}

TEST_F(VocabCli, ClassesOptionAndItsRange) {
  TempDir tmp;
  const auto r = run_cli("analyze " + q(demo() / "input") + " --out " + q(tmp / "k3") +
                         " --report none --classes 3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json v = read_json(tmp / "k3" / "result.json").at("vocabulary");
  EXPECT_EQ(v.at("classes").size(), 3u);
  EXPECT_EQ(v.at("chosen_by"), "option");
  const auto bad = run_cli("analyze " + q(demo() / "input") + " --out " + q(tmp / "bad") +
                           " --report none --classes 1000");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("--classes"));
  EXPECT_FALSE(fs::exists(tmp / "bad" / "result.json"));
  EXPECT_EQ(run_cli("analyze x --out y --classes -1").exit_code, 1);
}

TEST_F(VocabCli, TheSameAnalysisTwiceIsRefused) {
  TempDir tmp;
  const auto r = run_cli("vocabulary " + q(demo()) + " " + q(demo() / "." ) + " --out " +
                         q(tmp / "v.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("is given twice"));
  EXPECT_FALSE(fs::exists(tmp / "v.json"));
}

TEST_F(VocabCli, SharedVocabularyOfTwoAnalyses) {
  TempDir tmp;
  // A second dancer with the very same keyposes: a copy of the analysis (the same folder given
  // twice is refused, VocabCli.TheSameAnalysisTwiceIsRefused).
  fs::create_directories(tmp / "copy");
  fs::copy_file(demo() / "result.json", tmp / "copy" / "result.json");
  const auto r = run_cli("vocabulary " + q(demo()) + " " + q(tmp / "copy") + " --out " +
                         q(tmp / "v") + "/");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = read_json(tmp / "v" / "vocabulary.json");
  ASSERT_EQ(j.at("dances").size(), 2u);
  EXPECT_EQ(j["dances"][0]["sequence"], j["dances"][1]["sequence"]);
  EXPECT_EQ(j.at("vocabulary").at("classes").size(), 8u);
  EXPECT_THAT(r.out, HasSubstr("8 pose classes over"));
}

TEST_F(VocabCli, BatchWritesTheSharedVocabularyOfItsItems) {
  TempDir tmp;
  const std::string input = (demo() / "input").string();
  test::write_text(tmp / "items.csv", "name,motion,audio\na," + input + "," + input +
                                          "/audio.wav\nb," + input + "," + input + "/audio.wav\n");
  const auto r = run_cli("batch " + q(tmp / "items.csv") + " --out " + q(tmp / "runs") +
                         " --jobs 1 --report none --quiet --vocabulary");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("8 pose classes over"));
  const json j = read_json(tmp / "runs" / "vocabulary.json");
  ASSERT_EQ(j.at("dances").size(), 2u);
  EXPECT_EQ(j["dances"][0]["missed"].size(), 0u);
}

// A copy of the demo's analysis with its markers renamed: the first `renamed` names get a prefix.
fs::path renamed_copy(const fs::path& from, const fs::path& to, std::size_t renamed) {
  json j = read_json(from / "result.json");
  auto& names = j["input"]["motion"]["names"];
  for (std::size_t i = 0; i < renamed && i < names.size(); ++i)
    names[i] = "other_" + names[i].get<std::string>();
  fs::create_directories(to);
  test::write_text(to / "result.json", j.dump());
  return to;
}

TEST_F(VocabCli, DifferentSkeletonsAreMatchedByNameOrRefused) {
  TempDir tmp;
  const fs::path three = renamed_copy(demo(), tmp / "three", 3);
  const auto r = run_cli("vocabulary " + q(demo()) + " " + q(three));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 marker(s) not in every dance dropped"));
  EXPECT_THAT(r.out, HasSubstr("20 markers in common"));
  const fs::path all = renamed_copy(demo(), tmp / "all", 22);
  const auto bad = run_cli("vocabulary " + q(demo()) + " " + q(all));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("share 1 marker name"));
}

TEST_F(VocabCli, FoldersThatAreNotAnalysesAndDancesWithoutKeyposes) {
  TempDir tmp;
  fs::create_directories(tmp / "empty");
  auto r = run_cli("vocabulary " + q(tmp / "empty"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not an analysis: no result.json"));
  r = run_cli("vocabulary " + q(demo() / "input"));  // the dance folder, not its analysis
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not an analysis"));
  // One keypose, then none.
  for (std::size_t keep : {1u, 0u}) {
    json j = read_json(demo() / "result.json");
    j["keyposes"] = json(
        std::vector<json>(j["keyposes"].begin(), j["keyposes"].begin() + static_cast<long>(keep)));
    auto& v = j["vocabulary"];
    for (const char* k : {"keypose_beats", "keypose_offsets_ms", "keypose_poses_m"}) {
      v[k] = json(std::vector<json>(v[k].begin(), v[k].begin() + static_cast<long>(keep)));
    }
    const fs::path dir = tmp / ("k" + std::to_string(keep));
    fs::create_directories(dir);
    test::write_text(dir / "result.json", j.dump());
    r = run_cli("vocabulary " + q(dir));
    EXPECT_EQ(r.exit_code, 2) << keep;
    EXPECT_THAT(r.err, HasSubstr("at least 2 are needed")) << keep;
  }
  // A truncated result.json.
  fs::create_directories(tmp / "cut");
  test::write_text(tmp / "cut" / "result.json",
                   test::read_text(demo() / "result.json").substr(0, 500));
  r = run_cli("vocabulary " + q(tmp / "cut"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not valid JSON"));
}

// A real dance: the vocabulary is there, its classes partition the keyposes, spreads are those of
// human poses (below half a metre RMS), and a ballroom take is not a short cycle of held figures.
TEST(VocabReal, SharedDanceHasAPlausibleVocabulary) {
  KEYPOSE_REQUIRE_SHARED(dance, "dance/DANCE_C_2");
  TempDir tmp;
  const auto r = run_cli("analyze " + q(dance) + " --out " + q(tmp / "c2") + " --report none");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = read_json(tmp / "c2" / "result.json");
  const json& v = j.at("vocabulary");
  const std::size_t k = v.at("classes").size();
  EXPECT_GE(k, 2u);
  EXPECT_LE(k, vocab::kMaxAutoClasses);
  std::size_t members = 0;
  constexpr double kHumanSpreadM = 0.5;
  for (const auto& c : v["classes"]) {
    members += c["members"].size();
    EXPECT_LT(c["spread_m"].get<double>(), kHumanSpreadM);
  }
  EXPECT_EQ(members, j["keyposes"].size());
  EXPECT_GT(v.at("silhouette").get<double>(), 0.0);
  EXPECT_FALSE(v.at("pattern").at("found").get<bool>()) << v["pattern"]["text"];
  EXPECT_THAT(r.out, HasSubstr("\nvocab    "));
}

}  // namespace
}  // namespace keypose
