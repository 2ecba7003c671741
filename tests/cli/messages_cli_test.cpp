// What the tool says when a value or a file is wrong (issue 23, items 10, 12, 13, 14, 17): every
// numeric option states its range in words and is named as the user typed it, a file that is not
// audio is said to be so on one line, and counts agree with their nouns.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using test::q;
using test::run_cli;
using test::TempDir;

// A short demo dance (its input folder: skeletons.json, config.json, audio.wav).
class MessagesCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto r = run_cli("demo --out " + q(dir_->path() / "demo") + " --duration-s 12 --report none");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    fs::create_directories(dir_->path() / "corpus");
    fs::rename(dir_->path() / "demo" / "input", dance());  // a folder holding one dance folder
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path dance() { return dir_->path() / "corpus" / "dance"; }
  static TempDir* dir_;
};
TempDir* MessagesCli::dir_ = nullptr;

// No number of 20 digits or more in a message (2^64 − 1 or a 308-digit bound).
bool has_a_huge_number(const std::string& text) { return std::regex_search(text, std::regex("[0-9]{20,}")); }

// Item 13: a negative or zero count was read as 2^64 − 1, or refused with a 308-digit bound.
TEST_F(MessagesCli, WholeNumberOptionsStateTheirRangeInWords) {
  TempDir tmp;
  const struct {
    std::string args;
    const char* message;
  } cases[] = {
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --dim -1",
       "--dim: must be a whole number from 1 to 3 × the markers, got -1"},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --dim 1.5",
       "--dim: must be a whole number from 1 to 3 × the markers, got 1.5"},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --frozen-min-frames -2",
       "--frozen-min-frames: must be 0 (off) or a whole number ≥ 2, got -2"},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --frozen-min-frames 1",
       "--frozen-min-frames: must be 0 (off) or at least 2, got 1"},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --dim 0", "--dim: must be in [1, 69] (3 × markers), got 0"},
      {"batch " + q(dance().parent_path()) + " --out " + q(tmp / "b") + " --item 0",
       "--item: must be a whole number ≥ 1 (an item number of --list), got 0"},
      {"batch " + q(dance().parent_path()) + " --out " + q(tmp / "b") + " --jobs 0",
       "--jobs: must be a whole number ≥ 1, got 0"},
      {"batch " + q(dance().parent_path()) + " --out " + q(tmp / "b") + " --jobs -3",
       "--jobs: must be a whole number ≥ 1, got -3"},
      {"demo --out " + q(tmp / "d") + " --seed -1", "--seed: must be a whole number from 0 to 2^64 − 1, got -1"},
      {"study serve " + q(dance() / "skeletons.json") + " --db " + q(tmp / "v.sqlite") + " --port 99999",
       "--port: must be a port number from 0 to 65535 (0 = any free port), got 99999"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_cli(c.args);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("keypose: bad option: "));
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_FALSE(has_a_huge_number(r.err)) << r.err;
  }
  EXPECT_FALSE(fs::exists(tmp / "o"));
  EXPECT_FALSE(fs::exists(tmp / "d"));
}

// The library names an option by its field (window_s, skip_s, asf_path); the tool by the long
// option the user typed. Item 17: `--eval-skip-s` errors named `skip_s`, the AMC one `asf_path`.
TEST_F(MessagesCli, LibraryRangesNameTheLongOption) {
  TempDir tmp;
  test::write_text(tmp / "song.beats", "1.0\n1.5\n");
  const struct {
    std::string args;
    const char* message;
  } cases[] = {
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --window-s 2", "bad option: --window-s: must be in (0, 1] s, got 2"},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --dim 1000", "bad option: --dim: must be in [1, "},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --max-gap-s 11", "bad option: --max-gap-s: "},
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --asf " + q(tmp / "song.beats"),
       "bad option: --asf: a skeleton file goes with an .amc motion"},
      {"beats " + q(dance() / "audio.wav") + " --eval " + q(tmp / "song.beats") + " --eval-skip-s -1",
       "bad option: --eval-skip-s: must be finite and ≥ 0 s, got -1"},
      {"demo --out " + q(tmp / "d") + " --tempo-bpm 1", "bad option: --tempo-bpm: must be in [60, 200], got 1"},
      // Found trying the fixes: a negative --default-weight was accepted (and ignored without --weights).
      {"analyze " + q(dance()) + " --out " + q(tmp / "o") + " --default-weight -1",
       "bad option: --default-weight: must be a finite weight ≥ 0, got -1"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_cli(c.args);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_THAT(r.err, Not(HasSubstr("skip_s:")));
    EXPECT_THAT(r.err, Not(HasSubstr("asf_path")));
  }
}

// Item 10: `--threshold-m-s 0` (or below) was taken for "unset" and ignored.
TEST_F(MessagesCli, AThresholdSpeedOfZeroOrBelowIsRefused) {
  TempDir tmp;
  for (const char* v : {"0", "-0.5", "nan", "inf"}) {
    SCOPED_TRACE(v);
    const auto r = run_cli("analyze " + q(dance()) + " --out " + q(tmp / "o") + " --threshold-m-s " + v);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("--threshold-m-s: must be a speed in (0, 1000] m/s"));
    EXPECT_FALSE(fs::exists(tmp / "o"));
  }
  const auto ok = run_cli("analyze " + q(dance()) + " --out " + q(tmp / "o") + " --threshold-m-s 0.3 --report none");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto j = nlohmann::json::parse(test::read_text(tmp / "o" / "result.json"));
  EXPECT_EQ(j["energy"]["threshold_mode"], "absolute");
  EXPECT_EQ(j["energy"]["threshold_global_m_s"], 0.3);
}

// Item 12: a file that is not audio was "File does not exist or is not a regular file (possibly a
// pipe?)", after mpg123's notes on stderr.
TEST(MessagesCliFiles, AFileThatIsNotAudioIsSaidToBeSoOnOneLine) {
  TempDir tmp;
  test::write_text(tmp / "t.mp3", "hello\n");
  test::write_text(tmp / "t.wav", "hello\n");
  std::string junk;
  for (int i = 0; i < 5000; ++i) junk += static_cast<char>((i * 7919 + 13) % 251);
  test::write_text(tmp / "junk.mp3", junk);
  fs::create_directories(tmp / "folder.mp3");
  const struct {
    fs::path file;
    const char* message;
  } cases[] = {
      {tmp / "t.mp3", "cannot decode audio: not an MP3 (MPEG audio) file: no MPEG audio frame in its first 64 KiB"},
      {tmp / "junk.mp3", "cannot decode audio: not an MP3 (MPEG audio) file"},
      {tmp / "t.wav", "cannot decode audio: Format not recognised. It is not a WAV, FLAC, OGG/Vorbis or MP3 file."},
      {tmp / "folder.mp3", "cannot decode audio: a folder, not an audio file"},
      {tmp / "absent.mp3", "cannot decode audio: no such file"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file.string());
    const auto r = run_cli("beats " + q(c.file));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("keypose: " + c.file.string() + ": cannot decode audio: ", 0), 0u) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line, no decoder chatter: " << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("Note:")));
  }
}

// Item 17: the song column of `batch --list` was "-" for a dance folder (its song is inside it).
TEST_F(MessagesCli, BatchListShowsADanceFoldersSong) {
  TempDir tmp;
  const auto r = run_cli("batch " + q(dance().parent_path()) + " --out " + q(tmp / "b") + " --list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\t" + (dance() / "audio.wav").string() + "\n")) << r.out;
  EXPECT_THAT(r.out, Not(HasSubstr("\t-\n")));
}

// Item 17: "1 points", "1 gaps".
TEST(MessagesCliFiles, ACountOfOneIsSingular) {
  TempDir tmp;
  test::write_text(tmp / "one.csv", "time_s,a_x_m,a_y_m,a_z_m\n0,1,2,3\n0.5,1,2,3\n1,1,2,3\n");
  const auto r = run_cli("convert " + q(tmp / "one.csv") + " " + q(tmp / "one.trc"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr(": 3 frames at 2 Hz, 1 point, m, y up"));
  EXPECT_THAT(r.out, Not(HasSubstr("1 points")));
}

// Item 14: duration_s was frames / rate in summary.csv and (frames − 1) / rate in result.json.
TEST_F(MessagesCli, DurationIsFramesOverRateInEveryOutput) {
  TempDir tmp;
  const auto r = run_cli("batch " + q(dance().parent_path()) + " --out " + q(tmp / "b") + " --report none --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path item = tmp / "b" / "dance";
  const auto j = nlohmann::json::parse(test::read_text(item / "result.json"));
  const double frames = j["input"]["motion"]["frames"].get<double>();
  const double rate = j["input"]["motion"]["rate_hz"].get<double>();
  EXPECT_DOUBLE_EQ(j["input"]["motion"]["duration_s"].get<double>(), frames / rate);
  EXPECT_DOUBLE_EQ(j["input"]["motion"]["last_frame_s"].get<double>(), (frames - 1.0) / rate);
  const auto summary = nlohmann::json::parse(test::read_text(tmp / "b" / "summary.json"));
  EXPECT_DOUBLE_EQ(summary["items"][0]["duration_s"].get<double>(), frames / rate);
  const auto info = nlohmann::json::parse(run_cli("info " + q(dance())).out);
  EXPECT_DOUBLE_EQ(info["duration_s"].get<double>(), frames / rate);
}

}  // namespace
}  // namespace keypose
