// `keypose beats` as a user meets it: each output format, --out, --eval with one annotation file
// and with a folder, exit codes and messages. Songs are click tracks made in the test.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "support/audio_signals.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using test::q;
using test::run_cli;
using test::TempDir;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr int kRateHz = 22050;
/// A click track's beats sit within a few ms of the clicks (docs/beat.md, "Measured"); 20 ms
/// leaves room for a tracker being tuned while still failing on a wrong tempo or phase.
constexpr double kClickBeatToleranceS = 0.02;

std::string exact(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

/// A 16-bit WAV click track; returns the click times.
std::vector<double> write_click_wav(const fs::path& path, double bpm, double duration_s) {
  std::vector<double> times;
  const std::vector<float> x = test::click_track(bpm, 0.5, duration_s, kRateHz, &times);
  test::write_sound(path, x, 1, kRateHz, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  return times;
}

void write_beats(const fs::path& path, const std::vector<double>& beats) {
  std::string text = "# test annotation\n";
  for (const double t : beats) text += exact(t) + "\n";
  test::write_text(path, text);
}

std::vector<double> parse_lines(const std::string& text) {
  std::vector<double> v;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) v.push_back(std::stod(line));
  return v;
}

/// A folder with a 120-BPM click track (song.wav) and its clicks.
class BeatsCli : public ::testing::Test {
 protected:
  void SetUp() override { clicks_ = write_click_wav(song(), 120.0, 20.0); }
  fs::path song() const { return tmp_ / "song.wav"; }
  TempDir tmp_;
  std::vector<double> clicks_;
};

TEST_F(BeatsCli, HelpDescribesEveryOption) {
  const auto r = run_cli("beats --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* o : {"--min-bpm", "--max-bpm", "--tempo-hint-bpm", "--constant-tempo",
                        "--format", "--out", "--eval", "--from-beats", "--group-by-prefix"}) {
    EXPECT_THAT(r.out, HasSubstr(o));
  }
}

TEST_F(BeatsCli, LinesByDefaultOneBeatPerLine) {
  const auto r = run_cli("beats " + q(song()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> beats = parse_lines(r.out);
  ASSERT_GT(beats.size(), 30u);
  for (std::size_t i = 1; i < beats.size(); ++i) {
    EXPECT_NEAR(beats[i] - beats[i - 1], 0.5, kClickBeatToleranceS);
  }
  EXPECT_EQ(run_cli("beats --format lines " + q(song())).out, r.out);
}

// JSON: every promised key; the beats are those of the lines format, to the last bit.
TEST_F(BeatsCli, JsonHasEveryKeyAndTheSameBeats) {
  const auto r = run_cli("beats --format json " + q(song()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"tempo_bpm", "confidence", "beats_s", "tempo_curve", "downbeats_s",
                        "beats_per_bar", "duration_s", "mode", "warnings"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_NEAR(j["tempo_bpm"].get<double>(), 120.0, 2.0);  // a click track; accuracy: tracker_test
  EXPECT_NEAR(j["duration_s"].get<double>(), 20.0, 0.01);
  EXPECT_EQ(j["mode"], "dynamic");
  EXPECT_TRUE(j["warnings"].is_array());
  ASSERT_FALSE(j["tempo_curve"].empty());
  EXPECT_TRUE(j["tempo_curve"][0].contains("time_s"));
  EXPECT_TRUE(j["tempo_curve"][0].contains("bpm"));
  EXPECT_EQ(j["beats_s"].get<std::vector<double>>(),
            parse_lines(run_cli("beats " + q(song())).out));
  const auto c =
      nlohmann::json::parse(run_cli("beats --constant-tempo --format json " + q(song())).out);
  EXPECT_EQ(c["mode"], "constant");
}

// TSV: "TIME<tab>LABEL" per beat, the times of the lines format, integer labels counting the
// beats of the bar from the downbeats (or counting all beats from 1 without downbeats).
TEST_F(BeatsCli, TsvIsASonicVisualiserTimeInstantsLayer) {
  const auto r = run_cli("beats --format tsv " + q(song()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(run_cli("beats --format json " + q(song())).out);
  const auto beats = j["beats_s"].get<std::vector<double>>();
  const auto downbeats = j["downbeats_s"].get<std::vector<double>>();
  std::istringstream in(r.out);
  std::size_t i = 0;
  for (std::string line; std::getline(in, line); ++i) {
    const auto tab = line.find('\t');
    ASSERT_NE(tab, std::string::npos) << line;
    ASSERT_LT(i, beats.size());
    EXPECT_EQ(std::stod(line.substr(0, tab)), beats[i]);
    const int label = std::stoi(line.substr(tab + 1));
    if (downbeats.empty()) {
      EXPECT_EQ(label, static_cast<int>(i + 1));
    } else {
      EXPECT_GE(label, 1);
      if (j["beats_per_bar"].get<int>() > 0) {
        EXPECT_LE(label, j["beats_per_bar"].get<int>());
      }
    }
  }
  EXPECT_EQ(i, beats.size());
}

TEST_F(BeatsCli, OutWritesTheFileInsteadOfStdout) {
  for (const char* format : {"lines", "tsv", "json"}) {
    const fs::path out = tmp_ / (std::string("beats.") + format);
    const auto r =
        run_cli("beats --format " + std::string(format) + " --out " + q(out) + " " + q(song()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(test::read_text(out),
              run_cli("beats --format " + std::string(format) + " " + q(song())).out);
  }
  // No temporary file is left beside the outputs.
  for (const auto& entry : fs::directory_iterator(tmp_.path())) {
    EXPECT_THAT(entry.path().filename().string(), Not(HasSubstr("tmp"))) << entry.path();
  }
  // A folder that does not exist: bad input, exit 2, the path named.
  const fs::path bad = tmp_ / "no" / "such" / "dir" / "beats.txt";
  const auto r = run_cli("beats --out " + q(bad) + " " + q(song()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(bad.string()));
}

// --eval with one annotation file: the table (header, the file's row, the mean) and the JSON.
TEST_F(BeatsCli, EvalOneAnnotationFile) {
  const fs::path ann = tmp_ / "song.beats";
  write_beats(ann, clicks_);
  const auto table = run_cli("beats --eval " + q(ann) + " " + q(song()));
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_THAT(table.out, AllOf(HasSubstr("Cemgil"), HasSubstr("CMLc"), HasSubstr("AMLt"),
                               HasSubstr("tempo"), HasSubstr("song "), HasSubstr("mean (1)")));
  const auto r = run_cli("beats --eval " + q(ann) + " --format json " + q(song()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 1u);
  const auto& f = j["files"][0];
  EXPECT_EQ(f["name"], "song");
  EXPECT_EQ(f["annotation"], ann.string());
  // A click track is tracked to within a few ms: every measure is (nearly) perfect.
  for (const char* m : {"f_measure", "cmlt", "amlt", "p_score"}) {
    EXPECT_GE(f[m].get<double>(), 0.95) << m;
  }
  const auto tracked = nlohmann::json::parse(run_cli("beats --format json " + q(song())).out);
  EXPECT_EQ(f["tempo_bpm"], tracked["tempo_bpm"]);
  EXPECT_EQ(f["audio_s"], tracked["duration_s"]);
  EXPECT_NEAR(f["audio_s"].get<double>(), 20.0, 0.01);
  EXPECT_GT(f["tracking_s"].get<double>(), 0.0);
  EXPECT_EQ(f["reference_beats"].get<int>(), 30);  // clicks at 5.0, 5.5, …, 19.5 s
  EXPECT_EQ(j["mean"]["files"], 1);
  EXPECT_EQ(j["mean"]["f_measure"], f["f_measure"]);
  EXPECT_FALSE(j.contains("groups"));
}

// --from-beats scores given beat lists exactly: one beat missing of 8 gives the hand-worked
// F = 14/15, CMLt = 6/8 (tests/beat/evaluate_test.cpp).
TEST_F(BeatsCli, EvalFromBeatsFilesScoresThemExactly) {
  const fs::path ann_dir = tmp_ / "ann";
  const fs::path est_dir = tmp_ / "est";
  fs::create_directories(ann_dir);
  fs::create_directories(est_dir);
  std::vector<double> ref;
  for (int i = 0; i < 8; ++i) ref.push_back(6.0 + 0.5 * i);
  std::vector<double> est = ref;
  est.erase(est.begin() + 3);
  write_beats(ann_dir / "x_1.beats", ref);
  write_beats(est_dir / "x_1.txt", est);
  write_beats(ann_dir / "x_2.txt", ref);
  write_beats(est_dir / "x_2.txt", ref);
  const auto r = run_cli("beats --eval " + q(ann_dir) + " --from-beats --format json " +
                         q(est_dir / "x_1.txt") + " " + q(est_dir / "x_2.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 2u);
  EXPECT_EQ(j["files"][0]["f_measure"].get<double>(), 14.0 / 15);
  EXPECT_EQ(j["files"][0]["cmlt"].get<double>(), 0.75);
  EXPECT_EQ(j["files"][0]["cmlc"].get<double>(), 0.375);
  EXPECT_TRUE(j["files"][0]["tempo_bpm"].is_null());  // not tracked
  EXPECT_EQ(j["files"][1]["f_measure"].get<double>(), 1.0);
  EXPECT_EQ(j["files"][1]["annotation"], (ann_dir / "x_2.txt").string());  // NAME.txt found too
  EXPECT_DOUBLE_EQ(j["mean"]["f_measure"].get<double>(), (14.0 / 15 + 1.0) / 2);
  EXPECT_EQ(j["mean"]["estimated_beats"], 15);
  const auto table =
      run_cli("beats --eval " + q(ann_dir) + " --from-beats " + q(est_dir / "x_1.txt"));
  EXPECT_THAT(table.out, AllOf(HasSubstr("0.933"), HasSubstr("0.750"), HasSubstr("0.375")));
}

// --eval with a folder: NAME.beats or NAME.txt for each AUDIO named NAME.*; groups by prefix.
TEST_F(BeatsCli, EvalFolderMatchesAnnotationsByStemAndGroups) {
  const fs::path ann_dir = tmp_ / "annotations";
  fs::create_directories(ann_dir);
  const fs::path a = tmp_ / "click_fast.wav";
  const fs::path b = tmp_ / "click_slow.wav";
  const fs::path c = tmp_ / "other_one.wav";
  write_beats(ann_dir / "click_fast.beats", write_click_wav(a, 150.0, 15.0));
  write_beats(ann_dir / "click_slow.txt", write_click_wav(b, 90.0, 15.0));
  write_beats(ann_dir / "other_one.beats", write_click_wav(c, 120.0, 15.0));
  const auto r = run_cli("beats --eval " + q(ann_dir) + " --group-by-prefix --format json " + q(a) +
                         " " + q(b) + " " + q(c));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["files"].size(), 3u);
  EXPECT_EQ(j["files"][0]["name"], "click_fast");
  EXPECT_EQ(j["files"][1]["annotation"], (ann_dir / "click_slow.txt").string());
  // Each row carries the tracker's result for its own file (its accuracy is tracker_test's).
  for (const auto& [i, wav] : {std::pair{0, a}, std::pair{1, b}}) {
    const auto t = nlohmann::json::parse(run_cli("beats --format json " + q(wav)).out);
    EXPECT_EQ(j["files"][i]["tempo_bpm"], t["tempo_bpm"]) << wav;
    EXPECT_EQ(j["files"][i]["audio_s"], t["duration_s"]) << wav;
  }
  EXPECT_GT(j["files"][0]["tempo_bpm"].get<double>(), j["files"][1]["tempo_bpm"].get<double>());
  ASSERT_EQ(j["groups"].size(), 2u);
  EXPECT_EQ(j["groups"][0]["name"], "click");
  EXPECT_EQ(j["groups"][0]["files"], 2);
  EXPECT_EQ(j["groups"][1]["name"], "other");
  EXPECT_DOUBLE_EQ(j["groups"][0]["amlt"].get<double>(),
                   (j["files"][0]["amlt"].get<double>() + j["files"][1]["amlt"].get<double>()) / 2);
  EXPECT_EQ(j["mean"]["files"], 3);
  EXPECT_DOUBLE_EQ(j["mean"]["audio_s"].get<double>(), j["files"][0]["audio_s"].get<double>() +
                                                           j["files"][1]["audio_s"].get<double>() +
                                                           j["files"][2]["audio_s"].get<double>());
  const auto table =
      run_cli("beats --eval " + q(ann_dir) + " --group-by-prefix " + q(a) + " " + q(b));
  EXPECT_THAT(table.out, AllOf(HasSubstr("group click (2)"), HasSubstr("mean (2)")));
}

TEST_F(BeatsCli, MissingAnnotationExitsTwoNamingTheAudio) {
  const fs::path ann_dir = tmp_ / "annotations";
  fs::create_directories(ann_dir);
  const auto r = run_cli("beats --eval " + q(ann_dir) + " " + q(song()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, AllOf(HasSubstr(song().string()), HasSubstr("song.beats"),
                           HasSubstr(ann_dir.string())));
  EXPECT_EQ(r.out, "");
  const auto none = run_cli("beats --eval " + q(tmp_ / "absent.beats") + " " + q(song()));
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.err, HasSubstr("absent.beats"));
}

TEST_F(BeatsCli, BadAnnotationExitsTwoNamingFileAndLine) {
  const fs::path ann = tmp_ / "song.beats";
  test::write_text(ann, "5.0\n5.5\nfive\n");
  const auto r = run_cli("beats --eval " + q(ann) + " " + q(song()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, AllOf(HasSubstr(ann.string()), HasSubstr("line 3"), HasSubstr("five")));
}

TEST_F(BeatsCli, BadOptionsExitOne) {
  const fs::path ann = tmp_ / "song.beats";
  write_beats(ann, clicks_);
  for (const std::string& args : std::vector<std::string>{
           "beats",                            // AUDIO missing
           "beats --format xml " + q(song()),  // not a format
           "beats --min-bpm 0 " + q(song()),   // out of range
           "beats --min-bpm 200 --max-bpm 100 " + q(song()),
           "beats --tempo-hint-bpm 300 " + q(song()),  // outside [min, max]
           "beats --format table " + q(song()),        // table needs --eval
           "beats --from-beats " + q(song()),          // needs --eval
           "beats --group-by-prefix " + q(song()),     // needs --eval
           "beats " + q(song()) + " " + q(song()),     // several only with --eval
           "beats --eval " + q(ann) + " " + q(song()) + " " + q(song()),  // one file, two songs
           "beats --eval " + q(ann) + " --format tsv " + q(song()),
           "beats --eval " + q(ann) + " --eval-skip-s -1 " + q(song()),
       }) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
  }
}

TEST_F(BeatsCli, UnreadableAudioExitsTwo) {
  const auto r = run_cli("beats " + q(tmp_ / "absent.wav"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("absent.wav"));
}

// Warnings (here: a silent song) go to stderr; stdout keeps only the output.
TEST_F(BeatsCli, WarningsGoToStderr) {
  const fs::path silent = tmp_ / "silent.wav";
  const std::vector<float> zeros(static_cast<std::size_t>(10 * kRateHz), 0.0f);
  test::write_sound(silent, zeros, 1, kRateHz, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const auto r = run_cli("beats --format json " + q(silent));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("warning"));
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["warnings"].empty());
}

}  // namespace
}  // namespace keypose
