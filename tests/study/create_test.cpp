// study::create_study, read_study and study_json (docs/study.md, "STUDY.json"), on analyses of the
// built-in example and, when present, of two shared dances.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/write.hpp"
#include "keypose/study/study.hpp"
#include "support/base64.hpp"
#include "support/test_data.hpp"

namespace keypose::study {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

template <typename T>
std::vector<T> typed(const json& j, const std::string& type) {
  const std::string s = j.get<std::string>();
  const std::string prefix = "b64:" + type + ":";
  EXPECT_THAT(s, StartsWith(prefix));
  const std::string bytes = test::unbase64(s.substr(prefix.size()));
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

// The data block of a report.html, parsed independently of the library.
json data_block(const fs::path& html) {
  const std::string page = test::read_text(html);
  const std::string open = "<script type=\"application/json\" id=\"keypose-data\">";
  const std::size_t a = page.find(open);
  const std::size_t b = page.find("</script>", a);
  EXPECT_NE(a, std::string::npos);
  return json::parse(page.substr(a + open.size(), b - a - open.size()));
}

json read_json(const fs::path& p) { return json::parse(test::read_text(p)); }

const json& track(const json& player, const std::string& id) {
  for (const json& t : player["tracks"]) {
    if (t["id"] == id) return t;
  }
  ADD_FAILURE() << "no track " << id;
  static const json none;
  return none;
}

std::vector<std::string> track_ids(const json& player) {
  std::vector<std::string> ids;
  for (const json& t : player["tracks"]) ids.push_back(t["id"]);
  return ids;
}

// Expects `f` to throw E whose message contains every one of `parts`.
template <typename E>
void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception: " << e.what();
  }
}

std::vector<std::string> folder_entries(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Two demo analyses with the player's reconstructions: "alpha" (20 s, the song embedded) and
// "beta" (16 s, another seed, the song linked beside report.html).
class StudyCreate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    analyse("alpha", 20.0, 20101, report::ReportAudio::embed);
    analyse("beta", 16.0, 7, report::ReportAudio::link);
  }
  static void TearDownTestSuite() { delete dir_; }

  static void analyse(const std::string& name, double duration_s, std::uint64_t seed,
                      report::ReportAudio audio) {
    demo::DemoOptions d;
    d.duration_s = duration_s;
    d.seed = seed;
    demo::write_demo_dance(dance(name).string(), d);
    pipeline::AnalyzeOptions o;
    o.reduce.keep_reconstructions = true;
    const pipeline::AnalyzeResult r = pipeline::analyze(dance(name).string(), o);
    report::OutputOptions out;
    out.html_options.audio = audio;
    report::write_analysis(r, analysis(name).string(), {}, out);
    // The same analysis with the player decimated (every few frames shown).
    out.html_options.max_player_point_frames = 4000;
    report::write_analysis(r, analysis(name + "-step").string(), {}, out);
  }
  static fs::path dance(const std::string& name) { return *dir_ / ("dances/" + name); }
  static fs::path analysis(const std::string& name) { return *dir_ / ("analyses/" + name); }

  // A fresh folder for one test's study.
  fs::path study_dir() { return here_.path(); }
  CreateOptions options(std::uint64_t seed = 7) {
    CreateOptions o;
    o.out = (study_dir() / "STUDY.json").string();
    o.seed = seed;
    return o;
  }

  static test::TempDir* dir_;
  test::TempDir here_;
};
test::TempDir* StudyCreate::dir_ = nullptr;

TEST_F(StudyCreate, WritesTheStudyAndReadsItBack) {
  const Study s = create_study({analysis("alpha").string(), analysis("beta").string()}, options(7));
  const fs::path out = study_dir() / "STUDY.json";
  EXPECT_EQ(s.path, out.string());
  EXPECT_EQ(folder_entries(study_dir()), (std::vector<std::string>{"STUDY.json", "dances"}));
  EXPECT_EQ(folder_entries(study_dir() / "dances"),
            (std::vector<std::string>{"d1.mp3", "d1.player.json", "d2.player.json", "d2.wav"}));

  const Study r = read_study(out.string());
  EXPECT_EQ(r.schema, "keypose-study/1");
  EXPECT_EQ(r.id, s.id);
  EXPECT_EQ(r.id.size(), 32u);
  EXPECT_EQ(r.id.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(r.created_utc, s.created_utc);
  EXPECT_EQ(r.created_utc.size(), 20u);
  EXPECT_EQ(r.question, "Which of A and B moves more naturally?");
  EXPECT_EQ(r.instructions, kDefaultInstructions);
  EXPECT_THAT(r.instructions, HasSubstr("headphones"));
  EXPECT_EQ(r.trials_per_participant, 2u);  // every dance once
  EXPECT_EQ(r.randomisation.seed, 7u);
  EXPECT_EQ(r.randomisation.sides, "counterbalanced");
  EXPECT_EQ(r.randomisation.order, "shuffled");
  EXPECT_EQ(r.conditions, (std::array<std::string, 2>{"keypose", "uniform"}));
  ASSERT_EQ(r.dances.size(), 2u);
  EXPECT_EQ(r.dances[0].id, "d1");
  EXPECT_EQ(r.dances[0].name, "alpha");
  EXPECT_EQ(r.dances[0].analysis, analysis("alpha").string());
  EXPECT_EQ(r.dances[0].player, "dances/d1.player.json");
  EXPECT_EQ(r.dances[0].song, "dances/d1.mp3");  // the embedded song: MP3 made from the WAV
  EXPECT_EQ(r.dances[1].id, "d2");
  EXPECT_EQ(r.dances[1].name, "beta");
  EXPECT_EQ(r.dances[1].song, "dances/d2.wav");  // the linked song, copied as it is
  EXPECT_EQ(study_file(r, r.dances[1].player), (study_dir() / "dances/d2.player.json").string());

  // STUDY.json as the doc shows it, and study_json writes the same text back.
  const json j = read_json(out);
  EXPECT_EQ(j["randomisation"]["seed"], 7);
  EXPECT_TRUE(j["dances"][0].contains("song"));
  EXPECT_EQ(study_json(r), test::read_text(out));
}

TEST_F(StudyCreate, PlayerDataHoldsTheOriginalAndBothConditionsWithTheSongLinked) {
  create_study({analysis("alpha").string(), analysis("beta").string()}, options());
  for (const std::string name : {"alpha", "beta"}) {
    SCOPED_TRACE(name);
    const std::string id = name == "alpha" ? "d1" : "d2";
    const json report = data_block(analysis(name) / "report.html")["player"];
    const json p = read_json(study_dir() / ("dances/" + id + ".player.json"));
    EXPECT_EQ(track_ids(p), (std::vector<std::string>{"keypose", "original", "uniform"}));
    EXPECT_EQ(p["order"], json({"keypose", "original", "uniform"}));
    for (const char* t : {"keypose", "original", "uniform"})
      EXPECT_EQ(track(p, t), track(report, t)) << t;
    for (const char* key :
         {"rate_hz", "step", "source_rate_hz", "frames", "points", "bones", "keyposes_s"}) {
      EXPECT_EQ(p[key], report[key]) << key;
    }
    ASSERT_TRUE(p["audio"].is_object());
    EXPECT_EQ(p["audio"]["offset_s"], report["audio"]["offset_s"]);
    EXPECT_EQ(p["audio"]["duration_s"], report["audio"]["duration_s"]);
    EXPECT_FALSE(p["audio"].contains("embedded"));
    const std::string src = p["audio"]["src"];
    EXPECT_THAT(src, StartsWith("dances/" + id + "."));
    const std::string song = test::read_text(study_dir() / src);
    const std::string report_src = report["audio"]["src"];
    if (name == "alpha") {
      const std::string prefix = "data:audio/mpeg;base64,";
      ASSERT_THAT(report_src, StartsWith(prefix));
      EXPECT_EQ(song, test::unbase64(report_src.substr(prefix.size())));
    } else {
      EXPECT_EQ(report_src, "song.wav");
      EXPECT_EQ(song, test::read_text(analysis(name) / "song.wav"));
    }
  }
}

TEST_F(StudyCreate, AConditionTheReportLacksNamesTheFolderAndItsTracks) {
  CreateOptions o = options();
  o.conditions = {"keypose", "mine"};
  expect_error<InputError>(
      [&] { create_study({analysis("alpha").string()}, o); },
      {analysis("alpha").string(), "\"mine\"", "keypose, original, uniform", "--track mine="});
  EXPECT_TRUE(folder_entries(study_dir()).empty()) << "nothing written";
}

TEST_F(StudyCreate, AnAnalysisWithoutReconstructionsSaysWhy) {
  const fs::path dir = study_dir() / "no-recon";
  pipeline::AnalyzeResult r =
      pipeline::analyze(dance("beta").string());  // keep_reconstructions off
  report::OutputOptions out;
  out.html_options.audio = report::ReportAudio::none;
  report::write_analysis(r, dir.string(), {}, out);
  CreateOptions o = options();
  o.out = (study_dir() / "s/STUDY.json").string();
  expect_error<InputError>(
      [&] { create_study({dir.string()}, o); },
      {dir.string(), "\"keypose\"", "(it has: original)", "did not keep them"});
}

TEST_F(StudyCreate, ACorruptReportIsAnInputErrorNamingIt) {
  const fs::path bad = study_dir() / "bad";
  fs::create_directories(bad);
  const fs::path html = bad / "report.html";
  const std::string page = test::read_text(analysis("beta") / "report.html");
  CreateOptions o = options();
  o.out = (study_dir() / "s/STUDY.json").string();
  const std::vector<std::string> dirs{analysis("alpha").string(), bad.string()};

  // Missing.
  expect_error<InputError>([&] { create_study(dirs, o); }, {html.string(), "no such file"});
  // Cut in the middle of the data block.
  test::write_text(html, page.substr(0, page.find("\"player\"") + 20));
  expect_error<InputError>([&] { create_study(dirs, o); }, {html.string(), "never ends"});
  // JSON broken inside the block: the byte offset is named.
  std::string broken = page;
  broken.replace(broken.find("\"player\""), 8, "\"player\"}}");
  test::write_text(html, broken);
  expect_error<InputError>([&] { create_study(dirs, o); },
                           {html.string(), "byte ", "not valid JSON"});
  // A number beyond a double's range (the bug fuzz/dance_folder_fuzz.cpp found in skeletons.json,
  // here in the data block): an InputError with the byte too.
  std::string overflow = page;
  const std::size_t number = overflow.find("\"player\"");
  overflow.insert(number, "\"huge\":1e999,");
  test::write_text(html, overflow);
  expect_error<InputError>([&] { create_study(dirs, o); },
                           {html.string(), "byte " + std::to_string(number + 11), "not valid JSON",
                            "number overflow parsing '1e999'"});
  // No data block at all.
  test::write_text(html, "<!DOCTYPE html><html><body>hello</body></html>");
  expect_error<InputError>([&] { create_study(dirs, o); }, {html.string(), "no data block"});
  // A track array of the wrong size.
  std::string short_track = page;
  const std::size_t at = short_track.find("\"offsets_mm\":\"b64:i16:") + 22;
  short_track.erase(at, 4);
  test::write_text(html, short_track);
  expect_error<InputError>([&] { create_study(dirs, o); },
                           {html.string(), "player.tracks[0].offsets_mm", "bytes"});
  // The linked song is gone.
  test::write_text(html, page);
  expect_error<InputError>([&] { create_study(dirs, o); },
                           {(bad / "song.wav").string(), "no such file"});

  // Every failure left nothing behind: no study, no dances, no staging folder.
  EXPECT_EQ(folder_entries(study_dir()), std::vector<std::string>{"bad"});
}

TEST_F(StudyCreate, AnExistingStudyIsReplacedOnlyWithForce) {
  const Study first =
      create_study({analysis("alpha").string(), analysis("beta").string()}, options());
  expect_error<OptionError>([&] { create_study({analysis("alpha").string()}, options()); },
                            {"--out", "--force"});
  CreateOptions o = options();
  o.force = true;
  const Study second = create_study({analysis("beta").string()}, o);
  EXPECT_NE(second.id, first.id);
  // The first study's second dance is gone; the new d1 is beta.
  EXPECT_EQ(folder_entries(study_dir() / "dances"),
            (std::vector<std::string>{"d1.player.json", "d1.wav"}));
  EXPECT_EQ(read_study(o.out).dances.at(0).name, "beta");
}

TEST_F(StudyCreate, TheSeedIsRecordedAndReusingItGivesTheSameAssignments) {
  CreateOptions o = options();
  o.seed.reset();
  const Study a = create_study({analysis("alpha").string(), analysis("beta").string()}, o);
  EXPECT_LT(a.randomisation.seed, std::uint64_t{1} << 53)
      << "a random seed reads back exactly in JavaScript";
  const Study ra = read_study(o.out);
  EXPECT_EQ(ra.randomisation.seed, a.randomisation.seed);

  CreateOptions again = options(ra.randomisation.seed);
  again.out = (study_dir() / "again/STUDY.json").string();
  const Study b =
      read_study(create_study({analysis("alpha").string(), analysis("beta").string()}, again).path);
  EXPECT_NE(b.id, ra.id);
  for (std::size_t p = 0; p < 50; ++p) {
    const auto ta = assign(ra, p), tb = assign(b, p);
    ASSERT_EQ(ta.size(), tb.size());
    for (std::size_t k = 0; k < ta.size(); ++k) {
      EXPECT_EQ(ta[k].dance_id, tb[k].dance_id);
      EXPECT_EQ(ta[k].condition_a, tb[k].condition_a);
    }
  }
}

TEST_F(StudyCreate, QuestionTrialsAndConditionsAreRecorded) {
  CreateOptions o = options(3);
  o.question = "Which dances better?";
  o.instructions = "";
  o.trials = 5;
  o.conditions = {"uniform", "keypose"};
  create_study({analysis("alpha").string(), analysis("beta").string()}, o);
  const Study s = read_study(o.out);
  EXPECT_EQ(s.question, "Which dances better?");
  EXPECT_EQ(s.instructions, "");
  EXPECT_EQ(s.trials_per_participant, 5u);
  EXPECT_EQ(s.conditions, (std::array<std::string, 2>{"uniform", "keypose"}));
  EXPECT_EQ(assign(s, 0).size(), 5u);
  const json p = read_json(study_dir() / "dances/d1.player.json");
  EXPECT_EQ(track_ids(p), (std::vector<std::string>{"uniform", "original", "keypose"}));
}

TEST_F(StudyCreate, TwoFoldersOfOneNameKeepTheirNames) {
  for (const char* parent : {"x", "y"}) {
    fs::create_directories(study_dir() / parent);
    fs::copy(analysis("beta"), study_dir() / parent / "DANCE", fs::copy_options::recursive);
  }
  CreateOptions o = options();
  o.out = (study_dir() / "s/STUDY.json").string();
  const Study s =
      create_study({(study_dir() / "x/DANCE").string(), (study_dir() / "y/DANCE/").string()}, o);
  ASSERT_EQ(s.dances.size(), 2u);
  EXPECT_EQ(s.dances[0].id, "d1");
  EXPECT_EQ(s.dances[1].id, "d2");
  EXPECT_EQ(s.dances[0].name, "DANCE");
  EXPECT_EQ(s.dances[1].name, "DANCE");
  EXPECT_EQ(s.dances[1].analysis, (study_dir() / "y/DANCE").string());
  // The same folder twice is a usage error.
  o.force = true;
  expect_error<OptionError>(
      [&] {
        create_study({(study_dir() / "x/DANCE").string(), (study_dir() / "x/../x/DANCE").string()},
                     o);
      },
      {"given twice"});
  expect_error<InputError>([&] { create_study({(study_dir() / "nowhere").string()}, o); },
                           {"nowhere", "no such folder"});
}

TEST_F(StudyCreate, AnExtraTrackFromTheDanceItselfEqualsTheOriginal) {
  // The motion of the dance folder, read and prepared with defaults as the analysis did, encoded
  // as the report encodes its tracks: the same bytes as the original's track, with and without
  // the player's decimation. "{name}" picks each analysis's own dance.
  for (const bool step : {false, true}) {
    SCOPED_TRACE(step ? "decimated" : "every frame");
    const std::string suffix = step ? "-step" : "";
    const fs::path folder = study_dir() / (step ? "stepped" : "plain");
    for (const char* name : {"alpha", "beta"}) {
      fs::create_directories(*dir_ / "links");
      const fs::path link = *dir_ / ("links/" + std::string(name) + suffix);
      if (!fs::exists(link)) fs::create_directory_symlink(dance(name), link);
    }
    CreateOptions o = options();
    o.out = (folder / "STUDY.json").string();
    o.extra_tracks = {{"mine", (*dir_ / "links/{name}").string()}};
    o.conditions = {"mine", "uniform"};
    create_study({analysis("alpha" + suffix).string(), analysis("beta" + suffix).string()}, o);
    for (const char* id : {"d1", "d2"}) {
      const json p = read_json(folder / ("dances/" + std::string(id) + ".player.json"));
      EXPECT_EQ(p["step"].get<std::size_t>() > 1, step) << id;
      EXPECT_EQ(track_ids(p), (std::vector<std::string>{"mine", "original", "uniform"})) << id;
      EXPECT_EQ(track(p, "mine")["origin"], track(p, "original")["origin"]) << id;
      EXPECT_EQ(track(p, "mine")["offsets_mm"], track(p, "original")["offsets_mm"]) << id;
      EXPECT_THAT(track(p, "mine")["label"].get<std::string>(), StartsWith("mine ("));
      const auto offsets = typed<std::int16_t>(track(p, "mine")["offsets_mm"], "i16");
      EXPECT_EQ(offsets.size(),
                p["frames"].get<std::size_t>() * p["points"].get<std::size_t>() * 3);
    }
  }
}

TEST_F(StudyCreate, AnExtraTrackOfAnotherLengthIsAnError) {
  CreateOptions o = options();
  o.extra_tracks = {{"mine", dance("beta").string()}};
  o.conditions = {"mine", "keypose"};
  expect_error<InputError>([&] { create_study({analysis("alpha").string()}, o); },
                           {dance("beta").string(), "track \"mine\"", "400 frames", "500 frames",
                            analysis("alpha").string()});
  // An id the report already has.
  o.extra_tracks = {{"uniform", dance("alpha").string()}};
  o.conditions = {"uniform", "keypose"};
  expect_error<OptionError>([&] { create_study({analysis("alpha").string()}, o); },
                            {"--track uniform", "already has"});
  EXPECT_TRUE(folder_entries(study_dir()).empty());
}

TEST(StudyCreateOptions, EachInvalidOptionIsAnOptionError) {
  const auto bad = [](const std::function<void(CreateOptions&)>& change, const std::string& part) {
    CreateOptions o;
    o.out = "STUDY.json";
    change(o);
    expect_error<OptionError>([&] { o.validate(); }, {part});
  };
  CreateOptions ok;
  ok.out = "STUDY.json";
  EXPECT_NO_THROW(ok.validate());
  bad([](CreateOptions& o) { o.out.clear(); }, "--out");
  bad([](CreateOptions& o) { o.question.clear(); }, "--question");
  bad([](CreateOptions& o) { o.question.assign(1001, 'x'); }, "--question");
  bad([](CreateOptions& o) { o.instructions.assign(20001, 'x'); }, "--instructions");
  bad([](CreateOptions& o) { o.trials = kMaxTrialsPerParticipant + 1; }, "--trials");
  bad([](CreateOptions& o) { o.conditions = {"keypose", "keypose"}; }, "--conditions");
  bad([](CreateOptions& o) { o.conditions = {"keypose", "original"}; }, "--conditions");
  bad([](CreateOptions& o) { o.conditions = {"keypose", "a b"}; }, "--conditions");
  bad([](CreateOptions& o) { o.conditions = {"", "keypose"}; }, "--conditions");
  bad([](CreateOptions& o) { o.extra_tracks = {{"my track", "f.trc"}}; }, "--track");
  bad([](CreateOptions& o) { o.extra_tracks = {{"original", "f.trc"}}; }, "--track");
  bad(
      [](CreateOptions& o) {
        o.extra_tracks = {{"a", "f.trc"}, {"a", "g.trc"}};
        o.conditions = {"a", "keypose"};
      },
      "given twice");
  bad(
      [](CreateOptions& o) {
        o.extra_tracks = {{"a", ""}};
        o.conditions = {"a", "keypose"};
      },
      "--track a");
  bad([](CreateOptions& o) { o.extra_tracks = {{"mine", "f.trc"}}; }, "not one of --conditions");
  expect_error<OptionError>([&] { create_study({}, ok); }, {"ANALYSIS_DIR"});
}

TEST_F(StudyCreate, ReadStudyNamesTheFileAndTheBadField) {
  create_study({analysis("alpha").string(), analysis("beta").string()}, options());
  const fs::path out = study_dir() / "STUDY.json";
  const json good = read_json(out);
  const fs::path edited = study_dir() / "EDITED.json";
  struct Case {
    std::function<void(json&)> change;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j["schema"] = "keypose-study/2"; }, {"schema", "keypose-study/1"}},
      {[](json& j) { j.erase("id"); }, {"id: missing"}},
      {[](json& j) { j["id"] = "XYZ"; }, {"id", "32 lower-case hex"}},
      {[](json& j) { j["created_utc"] = "yesterday"; }, {"created_utc", "YYYY-MM-DDTHH:MM:SSZ"}},
      {[](json& j) { j["question"] = ""; }, {"question", "non-empty"}},
      {[](json& j) { j["instructions"] = 3; }, {"instructions", "expected a string, found number"}},
      {[](json& j) { j["trials_per_participant"] = 0; }, {"trials_per_participant", "[1, 10000]"}},
      {[](json& j) { j["trials_per_participant"] = 2.5; }, {"trials_per_participant", "integer"}},
      {[](json& j) { j["randomisation"]["seed"] = -1; },
       {"randomisation.seed", "integer in [0, 2^64)"}},
      {[](json& j) { j["randomisation"]["seed"] = "7"; }, {"randomisation.seed", "found string"}},
      {[](json& j) { j["randomisation"].erase("seed"); }, {"randomisation.seed: missing"}},
      {[](json& j) { j["randomisation"]["sides"] = "fixed"; },
       {"randomisation.sides", "counterbalanced"}},
      {[](json& j) { j["randomisation"]["order"] = "fixed"; }, {"randomisation.order", "shuffled"}},
      {[](json& j) { j["randomisation"] = 1; }, {"randomisation", "an object"}},
      {[](json& j) { j["conditions"] = {"keypose"}; }, {"conditions", "two track ids"}},
      {[](json& j) {
         j["conditions"] = {"keypose", "keypose"};
       },
       {"conditions", "twice"}},
      {[](json& j) { j["conditions"][1] = "original"; }, {"conditions[1]", "original"}},
      {[](json& j) { j["conditions"][0] = 5; }, {"conditions[0]", "track id"}},
      {[](json& j) { j["dances"] = json::array(); }, {"dances", "non-empty array"}},
      {[](json& j) { j["dances"][1]["id"] = "d1"; }, {"dances[1].id", "earlier dance"}},
      {[](json& j) { j["dances"][0]["id"] = "d 1"; }, {"dances[0].id"}},
      {[](json& j) { j["dances"][1].erase("name"); }, {"dances[1].name: missing"}},
      {[](json& j) { j["dances"][1]["player"] = "dances/d9.player.json"; },
       {"dances[1].player", "no such file", "d9.player.json"}},
      {[](json& j) { j["dances"][0]["song"] = "../d1.mp3"; }, {"dances[0].song", "relative"}},
      {[](json& j) { j["dances"][0]["song"] = "/etc/passwd"; }, {"dances[0].song", "relative"}},
      {[](json& j) { j["dances"][0]["song"] = "dances/gone.mp3"; },
       {"dances[0].song", "no such file", "gone.mp3"}},
      {[](json& j) { j["dances"][0]["song"] = 1; }, {"dances[0].song", "or null"}},
      {[](json& j) { j["dances"][0] = "d1"; }, {"dances[0]", "an object"}},
      {[](json& j) { j = json::array(); }, {"the document", "JSON object"}},
  };
  for (const Case& c : cases) {
    json j = good;
    c.change(j);
    test::write_text(edited, j.dump(2));
    std::vector<std::string> parts = c.parts;
    parts.push_back(edited.string());
    SCOPED_TRACE(c.parts.front());
    expect_error<InputError>([&] { read_study(edited.string()); }, parts);
  }
  // A song of null is allowed; unknown keys are ignored.
  json j = good;
  j["dances"][0]["song"] = nullptr;
  j["note"] = "pilot";
  test::write_text(edited, j.dump(2));
  EXPECT_FALSE(read_study(edited.string()).dances[0].song.has_value());
  // Malformed JSON: the byte offset; missing file: named.
  test::write_text(edited, "{\"schema\": \"keypose-study/1\",");
  expect_error<InputError>([&] { read_study(edited.string()); },
                           {edited.string(), "byte 30", "malformed JSON"});
  expect_error<InputError>([&] { read_study((study_dir() / "none.json").string()); },
                           {"none.json", "no such file"});
}

// Found while writing a fuzz target for report.html: frames and points so large that the array
// sizes they imply wrapped around 2^64, so that empty arrays passed for 2^62 frames.
TEST(StudyCreateFuzzRegression, ArraySizesThatWrapAroundAreRefused) {
  const test::TempDir tmp;
  const fs::path dir = tmp / "analysis";
  fs::create_directories(dir);
  // Arrays of the sizes the wrapped products ask for.
  const auto report = [&](const std::string& frames, const std::string& points,
                          const std::string& origin, const std::string& offsets) {
    json tracks = json::array();
    for (const char* id : {"keypose", "original", "uniform"}) {
      tracks.push_back({{"id", id}, {"origin", origin}, {"offsets_mm", offsets}});
    }
    const json player = {{"frames", json::parse(frames)}, {"points", json::parse(points)},
                         {"step", 1},          {"rate_hz", 30.0},
                         {"source_rate_hz", 120.0}, {"bones", json::array()},
                         {"tracks", tracks},   {"audio", nullptr}};
    test::write_text(dir / "report.html",
                     "<!DOCTYPE html><script type=\"application/json\" id=\"keypose-data\">" +
                         json{{"schema", "keypose-report/1"}, {"player", player}}.dump() +
                         "</script>");
  };
  CreateOptions o;
  o.out = (tmp / "s" / "STUDY.json").string();
  o.seed = 1;
  o.force = true;
  const std::string data_block = (dir / "report.html").string() + " (data block): ";
  report("4611686018427387904", "0", "b64:f32:", "b64:i16:");  // 2^62 × 12 bytes wraps to 0
  expect_error<InputError>([&] { create_study({dir.string()}, o); },
                           {data_block + "player.frames: expected at most 91625968981 display "
                                         "frames, found 4611686018427387904"});
  // 1 × 3074457345618258603 × 6 bytes wraps to 2.
  report("1", "3074457345618258603", "b64:f32:AAAAAAAAAAAAAAAA", "b64:i16:AAA=");
  expect_error<InputError>([&] { create_study({dir.string()}, o); },
                           {data_block + "player.points: expected at most 183251937962 points for "
                                         "1 display frames, found 3074457345618258603"});
  EXPECT_FALSE(fs::exists(tmp / "s"));
}

// The bug fuzz/dance_folder_fuzz.cpp found in skeletons.json, here in STUDY.json: a number beyond a
// double's range is JSON syntax nlohmann refuses with out_of_range (not parse_error), which
// escaped read_study as an exception other than InputError.
TEST(StudyFuzzRegression, NumberBeyondADoubleNamesFileAndByte) {
  const test::TempDir tmp;
  const fs::path file = tmp / "STUDY.json";
  test::write_text(file, R"({"schema": "keypose-study/1", "trials_per_participant": -1e999})");
  try {
    (void)read_study(file.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              file.string() +
                  ": byte 62: malformed JSON ([json.exception.out_of_range.406] number overflow "
                  "parsing '-1e999')");
  }
}

// Two of the shared dances (KEYPOSE_TEST_DATA or ../shared/data): analysed, reported with the song
// embedded (DANCE_C_2) and linked (DANCE_W_1), made into a study.
TEST(StudyCreateShared, AStudyOfTwoSharedDances) {
  KEYPOSE_REQUIRE_SHARED(c2, "dance/DANCE_C_2");
  KEYPOSE_REQUIRE_SHARED(w1, "dance/DANCE_W_1");
  test::TempDir tmp;
  const std::vector<std::pair<fs::path, report::ReportAudio>> dances{
      {c2, report::ReportAudio::embed}, {w1, report::ReportAudio::link}};
  std::vector<std::string> dirs;
  for (const auto& [dance, audio] : dances) {
    pipeline::AnalyzeOptions o;
    o.reduce.keep_reconstructions = true;
    const pipeline::AnalyzeResult r = pipeline::analyze(dance.string(), o);
    report::OutputOptions out;
    out.html_options.audio = audio;
    dirs.push_back((tmp / ("analyses/" + dance.filename().string())).string());
    report::write_analysis(r, dirs.back(), {}, out);
  }
  CreateOptions o;
  o.out = (tmp / "study/STUDY.json").string();
  o.seed = 1;
  create_study(dirs, o);
  const Study s = read_study(o.out);
  ASSERT_EQ(s.dances.size(), 2u);
  EXPECT_EQ(s.dances[0].name, "DANCE_C_2");
  EXPECT_EQ(s.dances[1].name, "DANCE_W_1");
  for (std::size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(s.dances[i].name);
    // Both songs are the dance folder's MP3, byte for byte (embedded as it is, or copied).
    ASSERT_TRUE(s.dances[i].song.has_value());
    EXPECT_EQ(*s.dances[i].song, "dances/d" + std::to_string(i + 1) + ".mp3");
    EXPECT_EQ(test::read_text(study_file(s, *s.dances[i].song)),
              test::read_text(dances[i].first / "audio.mp3"));
    const json p = read_json(study_file(s, s.dances[i].player));
    const json report = data_block(fs::path(dirs[i]) / "report.html")["player"];
    EXPECT_EQ(track_ids(p), (std::vector<std::string>{"keypose", "original", "uniform"}));
    EXPECT_EQ(track(p, "keypose"), track(report, "keypose"));
    EXPECT_EQ(p["frames"], report["frames"]);
    EXPECT_EQ(p["audio"]["offset_s"], report["audio"]["offset_s"]);
  }
  const auto trials = assign(s, 0);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_NE(trials[0].dance_id, trials[1].dance_id);
}

}  // namespace
}  // namespace keypose::study
