// `keypose score` as a user meets it (docs/method.md, "Alignment scores"): the names the checks read,
// the same numbers as result.json's `alignment`, the refusals, a song without beats.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::q;
using test::run_cli;
using test::TempDir;

/// A 24-s built-in example (a dance folder with its song) and its analysis.
class ScoreCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir();
    const auto r = run_cli("demo --duration-s 24 --report none --out " + q(*tmp_ / "demo"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static fs::path input() { return *tmp_ / "demo" / "input"; }
  static nlohmann::json score_json(const std::string& extra = "") {
    const auto r = run_cli("score " + q(input()) + " --format json " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }
  static TempDir* tmp_;
};
TempDir* ScoreCli::tmp_ = nullptr;

TEST_F(ScoreCli, JsonHasTheNamesTheChecksRead) {
  const auto j = score_json();
  for (const char* k : {"bas_fact", "bas_bailando", "score_rate_hz", "beats_s", "joint_set", "frames",
                        "motion_beats_fact", "motion_beats_bailando", "music_beats_fact", "music_beats_bailando",
                        "beat_lock", "keypose_evidence_p", "keypose_candidate_within_1_frame_share"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["score_rate_hz"].get<double>(), 60.0);
  EXPECT_EQ(j["score_rate"], "resampled");
  EXPECT_EQ(j["joint_set"], "all points");
  ASSERT_FALSE(j["beats_s"].empty());
  EXPECT_EQ(j["music_beats_fact"].get<std::size_t>(), j["beats_s"].size());  // one beat per frame here
  for (const char* k : {"bas_fact", "bas_bailando", "keypose_candidate_within_1_frame_share"}) {
    ASSERT_TRUE(j[k].is_number()) << k;
    EXPECT_GE(j[k].get<double>(), 0.0) << k;
    EXPECT_LE(j[k].get<double>(), 1.0) << k;
  }
  // The example's dancer stops on beats: with the song moved by half a beat (its offset is 2 s,
  // its beat 0.52 s; the sync off, so that it stays moved) both scores collapse.
  const auto off = score_json("--sync off --audio-offset-s 2.26");
  EXPECT_GT(j["bas_fact"].get<double>(), 3.0 * off["bas_fact"].get<double>());
  EXPECT_GT(j["bas_bailando"].get<double>(), 3.0 * off["bas_bailando"].get<double>());
}

TEST_F(ScoreCli, NativeScoresAtTheMotionsRate) {
  const auto j = score_json("--score-rate native");
  EXPECT_EQ(j["score_rate"], "native");
  EXPECT_EQ(j["score_rate_hz"].get<double>(), j["motion_rate_hz"].get<double>());
  EXPECT_EQ(j["resampling"], "none");
  const auto r = run_cli("score " + q(input()) + " --score-rate native");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\nscored   at the motion's own "));
  EXPECT_THAT(r.out, HasSubstr("\nBAS      FACT "));
}

TEST_F(ScoreCli, ResultJsonHasTheSameNumbers) {
  const fs::path out = *tmp_ / "analysis";
  const auto r = run_cli("analyze " + q(input()) + " --report none --out " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out / "result.json");
  const auto result = nlohmann::json::parse(in);
  ASSERT_TRUE(result.contains("alignment"));
  const auto j = score_json();
  for (const char* k : {"bas_fact", "bas_bailando", "score_rate_hz", "beats_s", "frames"}) {
    EXPECT_EQ(result["alignment"][k], j[k]) << k;
  }
}

TEST_F(ScoreCli, BadScoreRatesAreRefused) {
  for (const char* bad : {"0", "-60", "nan", "inf", "1e6", "sixty", "1001"}) {
    const auto r = run_cli("score " + q(input()) + " --score-rate " + bad);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_THAT(r.err, HasSubstr("--score-rate: must be native or a rate in (0, 1000] Hz")) << bad;
  }
}

TEST_F(ScoreCli, ASilentSongGivesUndefinedScoresNotACrash) {
  // 30 s of silence as 16-bit mono WAV.
  const fs::path wav = *tmp_ / "silence.wav";
  {
    std::ofstream f(wav, std::ios::binary);
    const std::uint32_t rate = 8000, n = rate * 30, bytes = n * 2;
    auto u32 = [&](std::uint32_t v) { f.write(reinterpret_cast<const char*>(&v), 4); };
    auto u16 = [&](std::uint16_t v) { f.write(reinterpret_cast<const char*>(&v), 2); };
    f.write("RIFF", 4);
    u32(36 + bytes);
    f.write("WAVEfmt ", 8);
    u32(16);
    u16(1);
    u16(1);
    u32(rate);
    u32(rate * 2);
    u16(2);
    u16(16);
    f.write("data", 4);
    u32(bytes);
    const std::string zeros(bytes, '\0');
    f.write(zeros.data(), static_cast<std::streamsize>(zeros.size()));
  }
  const auto j = score_json("--audio " + q(wav) + " --audio-offset-s 0");
  EXPECT_TRUE(j["beats_s"].empty());
  EXPECT_EQ(j["music_beats_fact"], 0);
  EXPECT_TRUE(j["bas_bailando"].is_null());  // the reference divides by zero
  if (j["motion_beats_fact"].get<std::size_t>() > 0) {
    EXPECT_TRUE(j["bas_fact"].is_null());  // the reference's argmin of nothing
  } else {
    EXPECT_EQ(j["bas_fact"].get<double>(), 0.0);
  }
  ASSERT_FALSE(j["warnings"].empty());
  EXPECT_THAT(j["warnings"].dump(), HasSubstr("bas_bailando: undefined"));
}

}  // namespace
}  // namespace keypose
