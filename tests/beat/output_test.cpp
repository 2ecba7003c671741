// Text forms of beats (lines, Sonic Visualiser TSV, JSON) and of evaluation reports.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "keypose/beat/eval_report.hpp"
#include "keypose/beat/output.hpp"

namespace keypose::beat {
namespace {

using ::testing::HasSubstr;

BeatResult four_beats() {
  BeatResult r;
  r.tempo_bpm = 120.0;
  r.confidence = 0.75;
  r.beats_s = {0.5, 1.0, 1.5, 2.0};
  r.tempo_curve = {{0.5, 120.0}, {1.0, 119.5}, {1.5, 120.5}, {2.0, 120.0}};
  r.duration_s = 2.5;
  return r;
}

TEST(BeatOutput, LinesReadBackExactly) {
  BeatResult r = four_beats();
  r.beats_s.push_back(2.0 + 1.0 / 3.0);
  const std::string text = to_lines(r);
  EXPECT_EQ(text.substr(0, 12), "0.5\n1\n1.5\n2\n");
  const std::string last = text.substr(12, text.size() - 13);
  EXPECT_EQ(std::stod(last), 2.0 + 1.0 / 3.0);
  EXPECT_EQ(to_lines(BeatResult{}), "");
}

TEST(BeatOutput, LabelsWithoutDownbeatsCountFromOne) {
  EXPECT_EQ(beat_labels(four_beats()), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(to_sonic_visualiser_tsv(four_beats()), "0.5\t1\n1\t2\n1.5\t3\n2\t4\n");
}

TEST(BeatOutput, LabelsCountTheBeatsOfTheBar) {
  BeatResult r;
  for (int i = 0; i < 10; ++i) r.beats_s.push_back(0.5 * i);
  r.downbeats_s = {1.0, 2.5 + 1e-4, 4.0};  // beats 2, 5, 8 (a downbeat is put on its nearest beat)
  r.beats_per_bar = 3;
  // Beats 0 and 1 are a pick-up: the last two beats of a 3-beat bar.
  EXPECT_EQ(beat_labels(r), (std::vector<int>{2, 3, 1, 2, 3, 1, 2, 3, 1, 2}));
  // Without a metre, the first bar's length (3 beats) is used for the pick-up.
  r.beats_per_bar = 0;
  EXPECT_EQ(beat_labels(r), (std::vector<int>{2, 3, 1, 2, 3, 1, 2, 3, 1, 2}));
  // A bar of changing length: counted from the latest downbeat.
  r.downbeats_s = {0.0, 2.0};
  EXPECT_EQ(beat_labels(r), (std::vector<int>{1, 2, 3, 4, 1, 2, 3, 4, 5, 6}));
  // One downbeat and no metre: the pick-up is numbered from 1.
  r.downbeats_s = {1.0};
  EXPECT_EQ(beat_labels(r), (std::vector<int>{1, 2, 1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(BeatOutput, JsonHasEveryKey) {
  BeatResult r = four_beats();
  r.downbeats_s = {0.5, 2.0};
  r.beats_per_bar = 3;
  r.warnings = {"a warning"};
  const auto j = nlohmann::json::parse(to_json(r, TempoMode::constant));
  EXPECT_EQ(j["tempo_bpm"], 120.0);
  EXPECT_EQ(j["confidence"], 0.75);
  EXPECT_EQ(j["beats_s"].get<std::vector<double>>(), r.beats_s);
  ASSERT_EQ(j["tempo_curve"].size(), 4u);
  EXPECT_EQ(j["tempo_curve"][1]["time_s"], 1.0);
  EXPECT_EQ(j["tempo_curve"][1]["bpm"], 119.5);
  EXPECT_EQ(j["downbeats_s"].get<std::vector<double>>(), r.downbeats_s);
  EXPECT_EQ(j["beats_per_bar"], 3);
  EXPECT_EQ(j["duration_s"], 2.5);
  EXPECT_EQ(j["mode"], "constant");
  EXPECT_EQ(j["warnings"].get<std::vector<std::string>>(), r.warnings);
  EXPECT_EQ(nlohmann::json::parse(to_json(r, TempoMode::dynamic))["mode"], "dynamic");
  // No beats at all (e.g. silence): an empty but complete document; NaN becomes null.
  BeatResult none;
  none.tempo_bpm = std::numeric_limits<double>::quiet_NaN();
  const auto e = nlohmann::json::parse(to_json(none, TempoMode::dynamic));
  EXPECT_TRUE(e["tempo_bpm"].is_null());
  EXPECT_TRUE(e["beats_s"].empty());
}

FileScore file(const std::string& name, double f, double tracking_s) {
  FileScore s;
  s.name = name;
  s.scores.f_measure = f;
  s.scores.amlt = 1.0;
  s.scores.reference_beats = 10;
  s.scores.estimated_beats = 12;
  s.tempo_bpm = 100.0;
  s.audio_s = 30.0;
  s.tracking_s = tracking_s;
  return s;
}

TEST(EvalReport, GroupIsTheStemUpToItsLastUnderscore) {
  EXPECT_EQ(group_of("gtzan_blues_00000"), "gtzan_blues");
  EXPECT_EQ(group_of("ballroom_waltz_Media-105901"), "ballroom_waltz");
  EXPECT_EQ(group_of("song"), "song");
  EXPECT_EQ(group_of("_x"), "");
}

TEST(EvalReport, MeansPerFileAndPerGroup) {
  const EvalReport r =
      summarize({file("a_1", 1.0, 0.5), file("a_2", 0.5, 0.25), file("b_1", 0.0, 1.0)}, true);
  EXPECT_EQ(r.mean.files, 3u);
  EXPECT_DOUBLE_EQ(r.mean.scores.f_measure, 0.5);
  EXPECT_DOUBLE_EQ(r.mean.scores.amlt, 1.0);
  EXPECT_EQ(r.mean.scores.reference_beats, 30u);  // summed
  EXPECT_DOUBLE_EQ(r.mean.audio_s, 90.0);         // total
  EXPECT_DOUBLE_EQ(r.mean.tracking_s, 1.75);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_EQ(r.groups[0].name, "a");
  EXPECT_EQ(r.groups[0].files, 2u);
  EXPECT_DOUBLE_EQ(r.groups[0].scores.f_measure, 0.75);
  EXPECT_EQ(r.groups[1].name, "b");
  EXPECT_TRUE(summarize({file("a_1", 1.0, 0.5)}, false).groups.empty());
  EXPECT_THROW(summarize({}, false), std::invalid_argument);
}

TEST(EvalReport, UnknownTimesStayUnknown) {
  FileScore s = file("x", 1.0, 0.5);
  s.tracking_s = std::numeric_limits<double>::quiet_NaN();
  s.tempo_bpm = std::numeric_limits<double>::quiet_NaN();
  const EvalReport r = summarize({s, file("y", 1.0, 0.5)}, false);
  EXPECT_TRUE(std::isnan(r.mean.tracking_s));
  const auto j = nlohmann::json::parse(to_json(r));
  EXPECT_TRUE(j["files"][0]["tempo_bpm"].is_null());
  EXPECT_TRUE(j["mean"]["tracking_s"].is_null());
  EXPECT_FALSE(j.contains("groups"));
  EXPECT_THAT(to_table(r), HasSubstr("-"));
}

TEST(EvalReport, TableHasAHeaderARowPerFileGroupsAndTheMean) {
  const EvalReport r = summarize({file("gtzan_a_1", 1.0, 0.5), file("gtzan_a_2", 0.5, 0.25)}, true);
  const std::string t = to_table(r);
  std::vector<std::string> lines;
  for (std::size_t start = 0; start < t.size();) {
    const auto end = t.find('\n', start);
    lines.push_back(t.substr(start, end - start));
    start = end + 1;
  }
  ASSERT_EQ(lines.size(), 5u);  // header, 2 files, 1 group, mean
  for (const char* h :
       {"file", "F", "Cemgil", "CMLc", "CMLt", "AMLc", "AMLt", "P", "tempo", "audio_s", "time_s"}) {
    EXPECT_THAT(lines[0], HasSubstr(h));
  }
  EXPECT_THAT(lines[1], HasSubstr("gtzan_a_1"));
  EXPECT_THAT(lines[1], HasSubstr("1.000"));
  EXPECT_THAT(lines[1], HasSubstr("100.0"));
  EXPECT_THAT(lines[2], HasSubstr("0.500"));
  EXPECT_THAT(lines[3], HasSubstr("group gtzan_a (2)"));
  EXPECT_THAT(lines[3], HasSubstr("0.750"));
  EXPECT_THAT(lines[4], HasSubstr("mean (2)"));
  EXPECT_THAT(lines[4], HasSubstr("60.0"));   // seconds of audio, total
  EXPECT_THAT(lines[4], HasSubstr("0.750"));  // tracking seconds, total
  // Every line is as wide as the header: the columns line up.
  for (const auto& l : lines) EXPECT_EQ(l.size(), lines[0].size()) << l;
}

TEST(EvalReport, JsonReadsBackExactly) {
  FileScore s = file("a_1", 2.0 / 3.0, 0.5);
  s.input = "in/a_1.wav";
  s.annotation = "ann/a_1.beats";
  const auto j = nlohmann::json::parse(to_json(summarize({s}, true)));
  const auto& f = j["files"][0];
  EXPECT_EQ(f["name"], "a_1");
  EXPECT_EQ(f["input"], "in/a_1.wav");
  EXPECT_EQ(f["annotation"], "ann/a_1.beats");
  EXPECT_EQ(f["f_measure"].get<double>(), 2.0 / 3.0);
  for (const char* k : {"cemgil", "cmlc", "cmlt", "amlc", "amlt", "p_score", "reference_beats",
                        "estimated_beats", "tempo_bpm", "audio_s", "tracking_s"}) {
    EXPECT_TRUE(f.contains(k)) << k;
  }
  EXPECT_EQ(j["groups"][0]["name"], "a");
  EXPECT_EQ(j["mean"]["name"], "mean");
  EXPECT_EQ(j["mean"]["f_measure"].get<double>(), 2.0 / 3.0);
}

}  // namespace
}  // namespace keypose::beat
