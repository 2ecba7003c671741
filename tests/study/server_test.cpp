// `keypose study serve` (study::Server) over loopback with httplib::Client: the whole flow for
// two participants, blindness (no condition id ever reaches a participant before the vote; the
// player data locked, without keypose times or anything that differs between the conditions),
// votes refused when they name tracks the trial did not show, idempotent and conflicting votes,
// every kind of bad request mapped to its 4xx with a JSON message, no path outside the study's
// media, resuming after a reload or a restart, the admin page, many participants at once, and
// acknowledged votes surviving SIGKILL of the CLI.
#include "keypose/study/server.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::study {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kStudyId = "00112233445566778899aabbccddeeff";
constexpr const char* kSongBytes =
    "ID3"
    "\x03"
    "fake mp3 bytes of the song for d1";

// Distinct per track, so that a test can tell which condition a renamed track carries. None
// contains a condition id.
std::string origin_of(const std::string& track) {
  if (track == "keypose") return "b64:f32:AAAAAAAAAAAAAAAA";
  if (track == "uniform") return "b64:f32:CCCCCCCCCCCCCCCC";
  return "b64:f32:BBBBBBBBBBBBBBBB";
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A study of three dances (d1 with a song, d2 and d3 without), every dance once (T = 3). The
// player files carry the report's labels and a note naming the
// conditions, which the server must not pass on.
struct StudyFixture {
  test::TempDir dir;
  Study study;

  StudyFixture() {
    fs::create_directories(dir / "dances");
    Study s;
    s.id = kStudyId;
    s.created_utc = "2026-12-12T23:00:00Z";
    s.trials_per_participant = 3;
    s.randomisation.seed = 12345;
    for (int i = 1; i <= 3; ++i) {
      const std::string id = "d" + std::to_string(i);
      Json tracks = Json::array();
      for (const std::string t : {"keypose", "original", "uniform"}) {
        const std::string label = t == "keypose"   ? "Keypose-based reconstruction"
                                  : t == "uniform" ? "Uniform reconstruction"
                                                   : "Original";
        tracks.push_back(Json{
            {"id", t}, {"label", label}, {"origin", origin_of(t)}, {"offsets_mm", "b64:i16:AAAA"}});
      }
      Json player = {{"rate_hz", 30.0},
                     {"step", 4},
                     {"source_rate_hz", 120.0},
                     {"frames", 2},
                     {"points", 1},
                     {"bones", Json::array()},
                     {"tracks", tracks},
                     {"order", {"keypose", "original", "uniform"}},
                     {"keyposes_s", {0.5}},
                     {"note", "keypose vs uniform"}};
      Dance d;
      d.id = id;
      d.name = "DANCE_" + std::to_string(i);
      d.analysis = (dir / ("analysis" + std::to_string(i))).string();
      d.player = "dances/" + id + ".player.json";
      if (i == 1) {
        d.song = "dances/d1.mp3";
        player["audio"] = {{"src", "dances/d1.mp3"}, {"offset_s", 0.25}, {"duration_s", 10.0}};
        write_text(dir / "dances/d1.mp3", kSongBytes);
      } else {
        player["audio"] = nullptr;
      }
      write_text(dir / d.player, player.dump());
      s.dances.push_back(d);
    }
    write_text(dir / "STUDY.json", study_json(s));
    study = read_study((dir / "STUDY.json").string());
  }
};

// A server on a free loopback port over a fresh database.
struct Running {
  StudyFixture fx;
  std::unique_ptr<Store> store;
  std::unique_ptr<Server> server;

  explicit Running(std::size_t max_body = 64 * 1024) {
    store = std::make_unique<Store>(fx.dir / "votes.sqlite", fx.study.id);
    ServeOptions o;
    o.port = 0;
    o.admin_token = "admin-token-0123456789";
    o.max_body_bytes = max_body;
    server = std::make_unique<Server>(fx.study, *store, o);
    server->start();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", server->port());
    c.set_connection_timeout(5);
    c.set_read_timeout(10);
    return c;
  }
};

Json json_of(const httplib::Result& r) {
  EXPECT_TRUE(r) << "no response";
  if (!r) return Json();
  const Json j = Json::parse(r->body, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << "not JSON: " << r->body;
  return j;
}

std::string new_participant(httplib::Client& c) {
  const auto r = c.Post("/api/participants", R"({"consent": true})", "application/json");
  EXPECT_TRUE(r);
  EXPECT_EQ(r->status, 201) << r->body;
  return json_of(r).at("token").get<std::string>();
}

// The `shown` of a vote for trial `trial` of `token`: the ids the server gives that trial's tracks
// under A and B (tests that read them from the trial's player data say so).
Json shown_for(const std::string& token, std::int64_t trial) {
  return Json{{"A", trial_track_id(token, trial, 'A')}, {"B", trial_track_id(token, trial, 'B')}};
}

// The `shown` read from a trial's player data, as the page reads it from its player: the ids of
// the tracks labelled A and B.
Json shown_of(const Json& trial) {
  Json shown = Json::object();
  for (const Json& t : trial.at("player").at("tracks")) {
    if (t.at("label") != "Original") shown[t.at("label").get<std::string>()] = t.at("id");
  }
  return shown;
}

httplib::Result vote(httplib::Client& c, const std::string& token, std::int64_t trial,
                     const std::string& choice, const Json& extra = Json::object()) {
  Json body = {{"token", token}, {"trial", trial}, {"choice", choice}};
  body["shown"] = shown_for(token, trial);
  body.update(extra);
  return c.Post("/api/vote", body.dump(), "application/json");
}

Json trial_of(httplib::Client& c, const std::string& token) {
  const auto r = c.Get(("/api/trial?token=" + token).c_str());
  EXPECT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  // Blindness: the condition ids appear nowhere in what a participant gets before voting; nor
  // does the word "keypose" (the keypose times, a cue, are not sent).
  EXPECT_THAT(r->body, Not(HasSubstr("keypose")));
  EXPECT_THAT(r->body, Not(HasSubstr("uniform")));
  EXPECT_THAT(r->body, Not(HasSubstr("reconstruction")));
  const Json j = json_of(r);
  if (j.value("done", true)) return j;
  // The player data: locked, only what the player needs, and nothing that differs between the
  // conditions but their motion (no keypose times, no colours, no notes).
  const Json& player = j.at("player");
  std::set<std::string> keys;
  for (const auto& [key, value] : player.items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"audio", "bones", "frames", "locked", "order", "points",
                                         "rate_hz", "source_rate_hz", "step", "tracks"}));
  EXPECT_EQ(player.at("locked"), true);
  EXPECT_FALSE(player.contains("keyposes_s"));
  const Json& tracks = player.at("tracks");
  EXPECT_EQ(tracks.size(), 3u);
  if (tracks.size() != 3) return j;
  for (const Json& t : tracks) {
    std::set<std::string> track_keys;
    for (const auto& [key, value] : t.items()) track_keys.insert(key);
    EXPECT_EQ(track_keys, (std::set<std::string>{"id", "label", "offsets_mm", "origin"}));
  }
  EXPECT_EQ(tracks[0].at("label"), "A");
  EXPECT_EQ(tracks[1].at("label"), "Original");
  EXPECT_EQ(tracks[2].at("label"), "B");
  EXPECT_EQ(tracks[1].at("id"), "original");
  // The ids under A and B are the trial's own, tell nothing of the condition, and the order is
  // the tracks' order.
  const std::regex id_form("t[0-9a-f]{16}");
  EXPECT_TRUE(std::regex_match(tracks[0].at("id").get<std::string>(), id_form)) << tracks[0]["id"];
  EXPECT_TRUE(std::regex_match(tracks[2].at("id").get<std::string>(), id_form)) << tracks[2]["id"];
  EXPECT_NE(tracks[0].at("id"), tracks[2].at("id"));
  EXPECT_EQ(tracks[0].at("id"), trial_track_id(token, j.at("index").get<std::int64_t>(), 'A'));
  EXPECT_EQ(tracks[2].at("id"), trial_track_id(token, j.at("index").get<std::int64_t>(), 'B'));
  EXPECT_EQ(player.at("order"), Json({tracks[0]["id"], tracks[1]["id"], tracks[2]["id"]}));
  return j;
}

TEST(StudyServer, TwoParticipantsAnswerEveryTrialBlindAndTheVotesMatchTheAssignment) {
  Running run;
  auto c = run.client();
  const std::string t0 = new_participant(c);
  const std::string t1 = new_participant(c);
  EXPECT_NE(t0, t1);
  EXPECT_EQ(t0.size(), 32u);

  for (const std::string& token : {t0, t1}) {
    const std::optional<Participant> p = run.store->find_participant(token);
    ASSERT_TRUE(p);
    EXPECT_TRUE(p->consented_utc.has_value());
    const std::vector<Trial> trials = assign(run.fx.study, static_cast<std::size_t>(p->number));
    for (std::size_t i = 0; i < trials.size(); ++i) {
      const Json t = trial_of(c, token);
      ASSERT_FALSE(t.at("done").get<bool>());
      EXPECT_EQ(t.at("index"), i);
      EXPECT_EQ(t.at("total"), 3);
      EXPECT_EQ(t.at("question"), run.fx.study.question);
      const Json& player = t.at("player");
      ASSERT_EQ(player.at("tracks").size(), 3u);
      EXPECT_EQ(player["tracks"][0]["label"], "A");
      EXPECT_EQ(player["tracks"][1]["id"], "original");
      EXPECT_EQ(player["tracks"][2]["label"], "B");
      // Side A carries the assigned condition's motion, B the other's.
      EXPECT_EQ(player["tracks"][0]["origin"], origin_of(trials[i].condition_a));
      EXPECT_EQ(player["tracks"][1]["origin"], origin_of("original"));
      EXPECT_EQ(player["tracks"][2]["origin"], origin_of(trials[i].condition_b));
      if (trials[i].dance_id == "d1") {
        EXPECT_EQ(player["audio"]["src"], "/media/d1.mp3?token=" + token);
        EXPECT_EQ(player["audio"]["offset_s"], 0.25);
      } else {
        EXPECT_TRUE(player["audio"].is_null());
      }
      // The ids as the page reads them from its player data.
      const auto r = vote(c, token, static_cast<std::int64_t>(i), i % 2 == 0 ? "A" : "B",
                          {{"confidence", 4}, {"comment", "fine"}, {"shown", shown_of(t)}});
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 200) << r->body;
      EXPECT_EQ(json_of(r).at("status"), "recorded");
      EXPECT_EQ(json_of(r).at("done"), i + 1 == trials.size());
    }
    const Json done = trial_of(c, token);
    EXPECT_TRUE(done.at("done").get<bool>());

    const std::vector<Vote> votes = run.store->votes_of(token);
    ASSERT_EQ(votes.size(), trials.size());
    for (std::size_t i = 0; i < votes.size(); ++i) {
      EXPECT_EQ(votes[i].dance_id, trials[i].dance_id);
      EXPECT_EQ(votes[i].condition_a, trials[i].condition_a);
      EXPECT_EQ(votes[i].condition_b, trials[i].condition_b);
      EXPECT_EQ(votes[i].choice, i % 2 == 0 ? "A" : "B");
      EXPECT_EQ(votes[i].chosen_condition,
                i % 2 == 0 ? trials[i].condition_a : trials[i].condition_b);
      EXPECT_EQ(votes[i].confidence, 4);
      EXPECT_EQ(votes[i].comment, "fine");
    }
  }
  EXPECT_EQ(run.store->progress().votes, 6);
}

// Server::respond, the fuzzer's way in (fuzz/server_fuzz.cpp): one request answered in process,
// before start() and without a socket, as a connection is answered.
TEST(StudyServer, RespondAnswersARequestInProcess) {
  StudyFixture fx;
  Store store(fx.dir / "votes.sqlite", fx.study.id);
  ServeOptions o;
  o.admin_token = "admin-token-0123456789";
  Server server(fx.study, store, o);
  const std::string ok = server.respond("GET /api/study HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_THAT(ok, ::testing::StartsWith("HTTP/1.1 200 OK\r\n"));
  EXPECT_THAT(ok, HasSubstr("\"total\":3"));
  const std::string bad =
      server.respond("POST /api/vote HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello");
  EXPECT_THAT(bad, ::testing::StartsWith("HTTP/1.1 400 Bad Request\r\n"));
  EXPECT_THAT(bad, HasSubstr("malformed JSON: expected an object"));
  const std::string unknown = server.respond("GET /nowhere HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_THAT(unknown, ::testing::StartsWith("HTTP/1.1 404 Not Found\r\n"));
  EXPECT_THAT(unknown, HasSubstr("{\"error\":\"not found\",\"status\":404}"));
  EXPECT_EQ(server.respond(""), "");
  EXPECT_EQ(store.progress().participants, 0);
}

TEST(StudyServer, ConsentPageAndScriptsAreServed) {
  Running run;
  auto c = run.client();
  const auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->body, HasSubstr("/static/player.js"));
  EXPECT_THAT(page->body, HasSubstr("/static/study.js"));
  EXPECT_THAT(page->get_header_value("Content-Security-Policy"), HasSubstr("default-src 'self'"));
  for (const char* path : {"/static/player.js", "/static/study.js", "/static/report.css"}) {
    const auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_GT(r->body.size(), 100u) << path;
  }
  const Json s = json_of(c.Get("/api/study"));
  EXPECT_EQ(s.at("question"), run.fx.study.question);
  EXPECT_EQ(s.at("total"), 3);
  EXPECT_FALSE(s.contains("conditions"));
}

TEST(StudyServer, ASecondIdenticalVoteIsIdempotentAndADifferentOneIsAConflict) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  auto r = vote(c, token, 0, "A", {{"confidence", 3}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(json_of(r).at("status"), "recorded");
  r = vote(c, token, 0, "A", {{"confidence", 3}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(json_of(r).at("status"), "duplicate");
  r = vote(c, token, 0, "B", {{"confidence", 3}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  EXPECT_EQ(json_of(r).at("status"), "conflict");
  EXPECT_THAT(json_of(r).at("error").get<std::string>(), HasSubstr("already answered"));
  r = vote(c, token, 0, "A", {{"confidence", 5}});  // another confidence is another answer
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  const std::vector<Vote> votes = run.store->votes_of(token);
  ASSERT_EQ(votes.size(), 1u);
  EXPECT_EQ(votes[0].choice, "A");
  EXPECT_EQ(votes[0].confidence, 3);
  EXPECT_EQ(trial_of(c, token).at("index"), 1);
}

// The condition under A in participant `token`'s first trial (what a vote for B must not store).
std::string trials_of_0_a(const Running& run, const std::string& token) {
  const std::optional<Participant> p = run.store->find_participant(token);
  return assign(run.fx.study, static_cast<std::size_t>(p->number))[0].condition_a;
}

// The issue's bug: a participant swapped the figures with the player's controls, the labels
// stayed, and the vote went to the condition they had not chosen. Now a vote names the tracks the
// page drew under A and B; one naming any other track is refused with 409 "mismatch" and nothing
// is stored, before or after the trial is answered. The trial's own ids are stored, with the
// chosen_condition of the motion that was under the chosen label.
TEST(StudyServer, AVoteNamingTracksTheTrialDidNotShowUnderItsLabelsIs409AndNothingIsStored) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  const std::string other = new_participant(c);
  const Json t0 = trial_of(c, token);
  ASSERT_EQ(t0.at("index"), 0);
  const Json shown = shown_of(t0);
  const std::string a = shown.at("A");
  const std::string b = shown.at("B");
  const Json swapped = {{"A", b}, {"B", a}};
  std::string upper = a;
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  struct Case {
    Json shown;
    std::string message;
  };
  const std::vector<Case> cases = {
      {swapped, "(under A: its B; under B: its A)"},
      {{{"A", a}, {"B", a}}, "(under B: its A)"},
      {{{"A", b}, {"B", b}}, "(under A: its B)"},
      {{{"A", "original"}, {"B", b}}, "(under A: the original)"},
      {{{"A", a}, {"B", "original"}}, "(under B: the original)"},
      {shown_for(token, 1), "under A: no track of this trial; under B: no track of this trial"},
      {shown_for(other, 0), "under A: no track of this trial"},
      {{{"A", "A"}, {"B", "B"}}, "under A: no track of this trial"},  // the labels
      {{{"A", upper}, {"B", b}}, "under A: no track of this trial"},
      {{{"A", a + " "}, {"B", b}}, "under A: no track of this trial"},
      {{{"A", ""}, {"B", b}}, "under A: no track of this trial"},
      {{{"A", a}, {"B", std::string(1000, 'x')}}, "under B: no track of this trial"},
  };
  for (const Case& k : cases) {
    for (const char* choice : {"A", "B"}) {
      const auto r = vote(c, token, 0, choice, {{"shown", k.shown}});
      ASSERT_TRUE(r);
      EXPECT_EQ(r->status, 409) << k.shown << " → " << r->body;
      const Json j = json_of(r);
      EXPECT_EQ(j.value("status", ""), "mismatch") << r->body;
      EXPECT_THAT(j.value("error", ""), HasSubstr(k.message)) << k.shown;
      EXPECT_THAT(j.value("error", ""), HasSubstr("trial 0"));
      EXPECT_THAT(j.value("error", ""), HasSubstr("not stored"));
      EXPECT_THAT(r->body, Not(HasSubstr("keypose")));  // the message names no condition
      EXPECT_THAT(r->body, Not(HasSubstr("uniform")));
    }
  }
  EXPECT_EQ(run.store->progress().votes, 0);
  EXPECT_EQ(trial_of(c, token).at("index"), 0);

  // Fields a vote cannot set (the server fills them from the assignment) are ignored.
  const auto ok = vote(c, token, 0, "B",
                       {{"shown", shown},
                        {"chosen_condition", trials_of_0_a(run, token)},
                        {"condition_a", "uniform"},
                        {"condition_b", "keypose"},
                        {"dance_id", "d9"}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(json_of(ok).at("status"), "recorded");
  const std::vector<Trial> trials = assign(run.fx.study, 0);
  std::vector<Vote> votes = run.store->votes_of(token);
  ASSERT_EQ(votes.size(), 1u);
  EXPECT_EQ(votes[0].choice, "B");
  EXPECT_EQ(votes[0].chosen_condition, trials[0].condition_b);
  EXPECT_EQ(votes[0].condition_a, trials[0].condition_a);
  EXPECT_EQ(votes[0].dance_id, trials[0].dance_id);
  // The track the page was given under B moves as the stored chosen condition.
  EXPECT_EQ(t0["player"]["tracks"][2]["origin"], origin_of(votes[0].chosen_condition));

  // Answered: a vote naming other tracks is still a mismatch (not a duplicate or a conflict),
  // the stored vote stays; the trial's own ids and the same answer are a duplicate.
  for (const char* choice : {"A", "B"}) {
    const auto r = vote(c, token, 0, choice, {{"shown", swapped}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 409);
    EXPECT_EQ(json_of(r).value("status", ""), "mismatch") << r->body;
  }
  const auto dup = vote(c, token, 0, "B", {{"shown", shown}});
  ASSERT_TRUE(dup);
  EXPECT_EQ(json_of(dup).value("status", ""), "duplicate") << dup->body;
  votes = run.store->votes_of(token);
  ASSERT_EQ(votes.size(), 1u);
  EXPECT_EQ(votes[0].choice, "B");
  EXPECT_TRUE(run.store->votes_of(other).empty());
}

// Nothing in a trial's size tells the sides: a dance's player data has the same length whichever
// condition is A (participants 0 and 1 see each dance with opposite sides).
TEST(StudyServer, ADancesTrialHasTheSameSizeWhicheverConditionIsA) {
  Running run;
  auto c = run.client();
  std::map<std::string, std::vector<std::pair<std::string, std::size_t>>> by_dance;
  for (int p = 0; p < 2; ++p) {
    const std::string token = new_participant(c);
    const std::vector<Trial> trials = assign(run.fx.study, static_cast<std::size_t>(p));
    for (std::size_t i = 0; i < trials.size(); ++i) {
      const auto r = c.Get(("/api/trial?token=" + token).c_str());
      ASSERT_TRUE(r);
      const auto at = r->body.find("\"player\":");
      ASSERT_NE(at, std::string::npos);
      by_dance[trials[i].dance_id].emplace_back(trials[i].condition_a, r->body.size() - at);
      ASSERT_EQ(vote(c, token, static_cast<std::int64_t>(i), "A")->status, 200);
    }
  }
  ASSERT_EQ(by_dance.size(), 3u);
  for (const auto& [dance, seen] : by_dance) {
    ASSERT_EQ(seen.size(), 2u) << dance;
    EXPECT_NE(seen[0].first, seen[1].first) << dance << ": the same condition was A twice";
    EXPECT_EQ(seen[0].second, seen[1].second) << dance;
  }
}

TEST(StudyServer, UnknownOrMalformedTokensAreRefused) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  const std::string unknown = "ffffffffffffffffffffffffffffffff";
  for (const std::string& t :
       {unknown, std::string("nothex"), std::string(), std::string("../../etc")}) {
    const auto r = c.Get(("/api/trial?token=" + t).c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403) << t;
    EXPECT_THAT(json_of(r).at("error").get<std::string>(), HasSubstr("unknown participant token"));
    const auto v = vote(c, t, 0, "A");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->status, 403) << t;
    const auto m = c.Get(("/media/d1.mp3?token=" + t).c_str());
    ASSERT_TRUE(m);
    EXPECT_EQ(m->status, 403) << t;
  }
  EXPECT_EQ(json_of(c.Get(("/api/session?token=" + unknown).c_str())).at("participant"), false);
  EXPECT_EQ(json_of(c.Get("/api/session")).at("participant"), false);
  const Json known = json_of(c.Get(("/api/session?token=" + token).c_str()));
  EXPECT_EQ(known.at("participant"), true);
  EXPECT_EQ(known.at("answered"), 0);
  const auto wrong_type =
      c.Post("/api/vote", R"({"token": 5, "trial": 0, "choice": "A"})", "application/json");
  ASSERT_TRUE(wrong_type);
  EXPECT_EQ(wrong_type->status, 400);
  EXPECT_EQ(run.store->progress().votes, 0);
  EXPECT_EQ(trial_of(c, token).at("index"), 0);
}

TEST(StudyServer, MalformedVotesAre400UnknownTrials404FutureTrials409) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  struct Case {
    std::string body;
    int status;
    std::string message;
  };
  // A well-formed `shown` (ids of no trial: the cases fail before they are compared).
  const std::string sh = R"(, "shown": {"A": "t0", "B": "t1"})";
  const std::string vote0 = R"({"token": ")" + token + R"(", "trial": 0, "choice": "A")";
  const std::vector<Case> cases = {
      {"{not json", 400, "malformed JSON"},
      {"[1, 2]", 400, "malformed JSON"},
      {"", 400, "malformed JSON"},
      {R"({"token": ")" + token + R"(", "choice": "A"})", 400, "trial"},
      {R"({"token": ")" + token + R"(", "trial": "0", "choice": "A"})", 400, "trial"},
      {R"({"token": ")" + token + R"(", "trial": 0.5, "choice": "A"})", 400, "trial"},
      {R"({"token": ")" + token + R"(", "trial": 0})", 400, "choice"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "C"})", 400, "choice"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "A", "confidence": 6})", 400,
       "confidence"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "A", "confidence": 0})", 400,
       "confidence"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "A", "confidence": "3"})", 400,
       "confidence"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "A", "comment": 7})", 400, "comment"},
      {R"({"token": ")" + token + R"(", "trial": 0, "choice": "A", "comment": ")" +
           std::string(2001, 'x') + R"(", "shown": )" + shown_for(token, 0).dump() + "}",
       400, "comment"},
      {R"({"token": ")" + token + R"(", "trial": 3, "choice": "A")" + sh + "}", 404,
       "unknown trial 3"},
      {R"({"token": ")" + token + R"(", "trial": -1, "choice": "A")" + sh + "}", 404,
       "unknown trial -1"},
      {R"({"token": ")" + token + R"(", "trial": 99999999999, "choice": "A")" + sh + "}", 404,
       "unknown trial"},
      {R"({"token": ")" + token + R"(", "trial": 1, "choice": "A")" + sh + "}", 409,
       "has not been shown yet"},
      // `shown`: missing, of another type, without A or B, with more, ids that are not strings.
      {vote0 + "}", 400, "shown"},
      {vote0 + R"(, "shown": null})", 400, "shown"},
      {vote0 + R"(, "shown": "A"})", 400, "shown"},
      {vote0 + R"(, "shown": ["t0", "t1"]})", 400, "shown"},
      {vote0 + R"(, "shown": {}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": "t0"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"B": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": "t0", "B": "t1", "original": "original"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": "t0", "C": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"a": "t0", "b": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": 1, "B": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": "t0", "B": null}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": ["t0"], "B": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": {"id": "t0"}, "B": "t1"}})", 400, "shown"},
      {vote0 + R"(, "shown": {"A": true, "B": false}})", 400, "shown"},
      // A key twice: which one would count? (nlohmann keeps the last.)
      {vote0 + R"(, "choice": "B", "shown": )" + shown_for(token, 0).dump() + "}", 400,
       "each key once"},
      {vote0 + R"(, "shown": {"A": "t0", "A": ")" + trial_track_id(token, 0, 'A') + R"(", "B": ")" +
           trial_track_id(token, 0, 'B') + R"("}})",
       400, "each key once"},
  };
  for (const Case& k : cases) {
    const auto r = c.Post("/api/vote", k.body, "application/json");
    ASSERT_TRUE(r) << k.body;
    EXPECT_EQ(r->status, k.status) << k.body << " → " << r->body;
    const Json j = json_of(r);
    ASSERT_TRUE(j.contains("error")) << r->body;
    EXPECT_THAT(j["error"].get<std::string>(), HasSubstr(k.message)) << k.body;
  }
  EXPECT_EQ(run.store->progress().votes, 0);
  const auto consent = c.Post("/api/participants", R"({"consent": false})", "application/json");
  ASSERT_TRUE(consent);
  EXPECT_EQ(consent->status, 400);
  const auto bad = c.Post("/api/participants", "{{", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  // Consent said twice, once refused: which one counts? Neither.
  const auto twice =
      c.Post("/api/participants", R"({"consent": false, "consent": true})", "application/json");
  ASSERT_TRUE(twice);
  EXPECT_EQ(twice->status, 400);
  EXPECT_THAT(json_of(twice).value("error", ""), HasSubstr("each key once"));
  EXPECT_EQ(run.store->progress().participants, 1);
}

TEST(StudyServer, OversizedBodiesAre413WithAJsonMessage) {
  Running run(4096);
  auto c = run.client();
  const std::string token = new_participant(c);
  const std::string big = R"({"token": ")" + token +
                          R"(", "trial": 0, "choice": "A", "comment": ")" + std::string(8192, 'x') +
                          "\"}";
  const auto r = c.Post("/api/vote", big, "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413);
  EXPECT_THAT(json_of(r).at("error").get<std::string>(), HasSubstr("too large"));
  EXPECT_EQ(run.store->progress().votes, 0);
  // The server is still there.
  EXPECT_EQ(trial_of(c, token).at("index"), 0);
}

TEST(StudyServer, OnlyTheStudysSongsAreServedAndNoPathEscapes) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  const auto song = c.Get(("/media/d1.mp3?token=" + token).c_str());
  ASSERT_TRUE(song);
  EXPECT_EQ(song->status, 200);
  EXPECT_EQ(song->body, kSongBytes);
  EXPECT_EQ(song->get_header_value("Content-Type"), "audio/mpeg");
  const auto part = c.Get(("/media/d1.mp3?token=" + token).c_str(), {{"Range", "bytes=0-2"}});
  ASSERT_TRUE(part);
  EXPECT_EQ(part->status, 206);
  EXPECT_EQ(part->body, "ID3");

  for (const std::string path :
       {"/media/../STUDY.json", "/media/..%2FSTUDY.json", "/media/%2e%2e/STUDY.json",
        "/media/d1.player.json", "/media/dances/d1.mp3", "/media/..%2F..%2F..%2Fetc%2Fpasswd",
        "/media/STUDY.json", "/media/votes.sqlite", "/STUDY.json", "/dances/d1.mp3",
        "/dances/d1.player.json", "/votes.sqlite", "/static/../STUDY.json", "/static/server.cpp",
        "/media/d2.mp3", "/media/d1.mp3%00.json", "/%2e%2e/%2e%2e/etc/passwd"}) {
    const auto r = c.Get((path + "?token=" + token).c_str());
    ASSERT_TRUE(r) << path;
    EXPECT_TRUE(r->status == 404 || r->status == 400) << path << " → " << r->status;
    EXPECT_THAT(r->body, Not(HasSubstr(kStudyId))) << path;
    EXPECT_THAT(r->body, Not(HasSubstr("root:"))) << path;
    EXPECT_THAT(r->body, Not(HasSubstr("keypose"))) << path;
  }
}

TEST(StudyServer, AReloadOrARestartResumesWhereTheParticipantWas) {
  Running run;
  std::string token;
  std::string cookie;
  {
    auto c = run.client();
    const auto r = c.Post("/api/participants", R"({"consent": true})", "application/json");
    ASSERT_TRUE(r);
    token = json_of(r).at("token").get<std::string>();
    cookie = r->get_header_value("Set-Cookie");
    EXPECT_THAT(cookie, HasSubstr("kp_token=" + token));
    EXPECT_THAT(cookie, HasSubstr("HttpOnly"));
    ASSERT_EQ(vote(c, token, 0, "B")->status, 200);
  }
  {  // A reload: a new connection with the cookie only.
    auto c = run.client();
    const auto r = c.Get("/api/trial", {{"Cookie", "other=1; kp_token=" + token}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(json_of(r).at("index"), 1);
    const auto v =
        c.Post("/api/vote", {{"Cookie", "kp_token=" + token}},
               Json{{"trial", 1}, {"choice", "A"}, {"shown", shown_for(token, 1)}}.dump(),
               "application/json");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->status, 200) << v->body;
  }
  // A restart: a new server over the same database; the trial's track ids stay.
  const auto trials = assign(run.fx.study, 0);
  Json before;
  {
    auto c = run.client();
    before = trial_of(c, token);
  }
  run.server->stop();
  run.server.reset();
  run.store.reset();
  Store store(run.fx.dir / "votes.sqlite", run.fx.study.id, OpenMode::existing);
  ServeOptions o;
  o.port = 0;
  Server again(run.fx.study, store, o);
  again.start();
  httplib::Client c("127.0.0.1", again.port());
  const Json after = trial_of(c, token);
  EXPECT_EQ(after.at("index"), 2);
  EXPECT_EQ(shown_of(after), shown_of(before));
  EXPECT_EQ(vote(c, token, 0, "B")->status, 200);  // still idempotent
  EXPECT_EQ(vote(c, token, 0, "A")->status, 409);
  EXPECT_EQ(store.votes_of(token).size(), 2u);
  EXPECT_EQ(store.votes_of(token)[1].dance_id, trials[1].dance_id);
}

TEST(StudyServer, TheAdminPageNeedsItsTokenAndShowsProgressWithoutAnswers) {
  Running run;
  auto c = run.client();
  const std::string token = new_participant(c);
  ASSERT_EQ(vote(c, token, 0, "A")->status, 200);
  for (const char* path :
       {"/admin", "/admin?token=wrong", "/api/admin/progress", "/api/admin/progress?token=admin",
        "/api/admin/progress?token=admin-token-01234567890"}) {
    const auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 403) << path;
  }
  const Json p = json_of(c.Get("/api/admin/progress?token=admin-token-0123456789"));
  EXPECT_EQ(p.at("participants"), 1);
  EXPECT_EQ(p.at("votes"), 1);
  EXPECT_EQ(p.at("complete"), 0);
  EXPECT_EQ(p.at("by_participant")[0].at("answered"), 1);
  const auto html = c.Get("/admin?token=admin-token-0123456789");
  ASSERT_TRUE(html);
  EXPECT_EQ(html->status, 200);
  EXPECT_THAT(html->body, HasSubstr("1 participants"));
  EXPECT_THAT(html->body, Not(HasSubstr(token)));  // admins see progress, not participants' tokens

  ServeOptions o;
  o.port = 0;
  Server random_admin(run.fx.study, *run.store, o);
  EXPECT_EQ(random_admin.admin_token().size(), 32u);
  ServeOptions same_port;
  same_port.port = run.server->port();
  Server second(run.fx.study, *run.store, same_port);
  EXPECT_THROW(second.start(), InputError);  // no silent sharing of the port (SO_REUSEPORT)

  ServeOptions bad;
  bad.admin_token = "short";
  EXPECT_THROW(bad.validate(), OptionError);
  bad = ServeOptions{};
  bad.port = 70000;
  EXPECT_THROW(bad.validate(), OptionError);
}

// The issue's load requirement: at least 50 participants at once on loopback, each answering
// every trial; every acknowledged vote is in the database, numbers are distinct and consecutive.
TEST(StudyServer, FiftyConcurrentParticipants) {
  Running run;
  constexpr int kParticipants = 60;
  std::atomic<int> acknowledged{0};
  std::atomic<int> failures{0};
  std::mutex m;
  std::string first_failure;
  auto report = [&](const char* what, const httplib::Result& r) {
    const std::lock_guard<std::mutex> lock(m);
    if (!first_failure.empty()) return;
    first_failure =
        std::string(what) + ": " +
        (r ? std::to_string(r->status) + " " + r->body : "error " + httplib::to_string(r.error()));
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < kParticipants; ++k) {
    threads.emplace_back([&] {
      httplib::Client c("127.0.0.1", run.server->port());
      c.set_read_timeout(30);
      const auto r = c.Post("/api/participants", R"({"consent": true})", "application/json");
      if (!r || r->status != 201) {
        ++failures;
        report("participant", r);
        return;
      }
      const std::string token = Json::parse(r->body).at("token").get<std::string>();
      for (int i = 0; i < 3; ++i) {
        const auto t = c.Get(("/api/trial?token=" + token).c_str());
        if (!t || t->status != 200 || Json::parse(t->body).at("index") != i) {
          ++failures;
          report("trial", t);
          return;
        }
        const auto v = vote(c, token, i, (i % 2) ? "A" : "B");
        if (!v || v->status != 200) {
          ++failures;
          report("vote", v);
          return;
        }
        ++acknowledged;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0) << first_failure;
  EXPECT_EQ(acknowledged.load(), kParticipants * 3);
  EXPECT_EQ(run.store->progress().votes, kParticipants * 3);
  std::set<std::int64_t> numbers;
  for (const Participant& p : run.store->participants()) numbers.insert(p.number);
  ASSERT_EQ(numbers.size(), static_cast<std::size_t>(kParticipants));
  EXPECT_EQ(*numbers.begin(), 0);
  EXPECT_EQ(*numbers.rbegin(), kParticipants - 1);
}

// A database that fails under the server (here a trigger refusing inserts, as a full disk or an
// I/O error would): the vote is answered 500 "not_recorded" with a short message, the whole
// SQLite message goes to the log, nothing is stored, and the same vote sent again once the
// database works is recorded — never counted twice.
TEST(StudyServer, ADatabaseFailureIs500NotRecordedAndTheRetryIsRecorded) {
  StudyFixture fx;
  Store store(fx.dir / "votes.sqlite", fx.study.id);
  std::mutex m;
  std::vector<std::string> logged;
  ServeOptions o;
  o.port = 0;
  o.log = [&](const std::string& line) {
    const std::lock_guard<std::mutex> lock(m);
    logged.push_back(line);
  };
  Server server(fx.study, store, o);
  server.start();
  httplib::Client c("127.0.0.1", server.port());
  const std::string token = new_participant(c);
  trial_of(c, token);

  auto sql = [&](const char* statement) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((fx.dir / "votes.sqlite").string().c_str(), &db), SQLITE_OK);
    char* error = nullptr;
    EXPECT_EQ(sqlite3_exec(db, statement, nullptr, nullptr, &error), SQLITE_OK)
        << (error != nullptr ? error : "");
    sqlite3_free(error);
    sqlite3_close(db);
  };
  sql("CREATE TRIGGER fail_votes BEFORE INSERT ON votes "
      "BEGIN SELECT RAISE(ABORT, 'disk trouble (test)'); END");

  const auto failed = vote(c, token, 0, "A");
  ASSERT_TRUE(failed);
  EXPECT_EQ(failed->status, 500) << failed->body;
  const Json j = json_of(failed);
  EXPECT_EQ(j.at("status"), "not_recorded");
  EXPECT_THAT(j.at("error").get<std::string>(), HasSubstr("send it again"));
  EXPECT_THAT(failed->body, Not(HasSubstr("votes.sqlite")));  // no server paths to participants
  EXPECT_THAT(failed->body, Not(HasSubstr("disk trouble")));
  {
    const std::lock_guard<std::mutex> lock(m);
    ASSERT_EQ(logged.size(), 1u);
    EXPECT_THAT(logged[0], HasSubstr("POST /api/vote"));
    EXPECT_THAT(logged[0], HasSubstr("votes.sqlite"));
    EXPECT_THAT(logged[0], HasSubstr("disk trouble (test)"));
  }
  EXPECT_EQ(store.progress().votes, 0);
  EXPECT_EQ(trial_of(c, token).at("index"), 0);  // still the first trial

  sql("DROP TRIGGER fail_votes");
  const auto retried = vote(c, token, 0, "A");
  ASSERT_TRUE(retried);
  EXPECT_EQ(retried->status, 200) << retried->body;
  EXPECT_EQ(json_of(retried).at("status"), "recorded");
  EXPECT_EQ(store.progress().votes, 1);

  // A failure outside the vote (a new participant) is a 500 too, through the exception handler.
  sql("CREATE TRIGGER fail_participants BEFORE INSERT ON participants "
      "BEGIN SELECT RAISE(ABORT, 'disk trouble (test)'); END");
  const auto refused = c.Post("/api/participants", R"({"consent": true})", "application/json");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 500) << refused->body;
  EXPECT_EQ(json_of(refused).at("status"), "not_recorded");
  EXPECT_THAT(refused->body, Not(HasSubstr("disk trouble")));
  EXPECT_EQ(store.progress().participants, 1);
  server.stop();
}

std::atomic<int> g_served_port{-1};

TEST(StudyServer, ServeRunsUntilItsStopFlagIsSet) {
  StudyFixture fx;
  Store store(fx.dir / "votes.sqlite", fx.study.id);
  ServeOptions o;
  o.port = 0;
  std::atomic<bool> stop{false};
  g_served_port = -1;
  std::thread t(
      [&] { serve(fx.study, store, o, &stop, [](const Server& s) { g_served_port = s.port(); }); });
  while (g_served_port.load() < 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  httplib::Client c("127.0.0.1", g_served_port.load());
  const auto r = c.Get("/api/study");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  stop = true;
  t.join();
  EXPECT_FALSE(c.Get("/api/study"));  // closed
}

// The CLI: `keypose study serve` prints its address, a vote stream is cut by SIGKILL, every vote
// acknowledged before the kill is in the database; restarted, it resumes; SIGTERM stops it cleanly.
struct CliServer {
  pid_t pid = -1;
  int port = -1;
  std::string admin;

  CliServer(const fs::path& study, const fs::path& db) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid = ::fork();
    if (pid == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      const std::string s = study.string();
      const std::string d = db.string();
      ::execl(KEYPOSE_CLI_PATH, KEYPOSE_CLI_PATH, "study", "serve", s.c_str(), "--db", d.c_str(),
              "--port", "0", "--admin-token", "cli-admin-token-0123", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    std::string out;
    char buf[256];
    while (out.find("admin") == std::string::npos ||
           out.find('\n', out.find("admin")) == std::string::npos) {
      const ssize_t n = ::read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fds[0]);
    const auto at = out.find("http://127.0.0.1:");
    if (at != std::string::npos) port = std::stoi(out.substr(at + 17));
    EXPECT_GT(port, 0) << out;
  }
  CliServer(const CliServer&) = delete;
  CliServer& operator=(const CliServer&) = delete;
  // A failed assertion leaves no server behind.
  ~CliServer() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
  int wait_exit() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    pid = -1;
    return status;
  }
};

TEST(StudyServerCli, AcknowledgedVotesSurviveSigkillAndSigtermStopsCleanly) {
  StudyFixture fx;
  const fs::path db = fx.dir / "votes.sqlite";
  CliServer first(fx.dir / "STUDY.json", db);
  ASSERT_GT(first.port, 0);
  std::mutex m;
  std::vector<std::pair<std::string, int>> acked;  // (token, trial)
  std::atomic<bool> stop{false};
  std::vector<std::thread> writers;
  for (int w = 0; w < 4; ++w) {
    writers.emplace_back([&] {
      httplib::Client c("127.0.0.1", first.port);
      c.set_read_timeout(5);
      while (!stop.load()) {
        const auto r = c.Post("/api/participants", R"({"consent": true})", "application/json");
        if (!r || r->status != 201) return;
        const std::string token = Json::parse(r->body).at("token").get<std::string>();
        for (int i = 0; i < 3; ++i) {
          const auto v = vote(c, token, i, "A");
          if (!v || v->status != 200) return;
          const std::lock_guard<std::mutex> lock(m);
          acked.emplace_back(token, i);
        }
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(first.pid, SIGKILL);
  stop = true;
  for (auto& t : writers) t.join();
  const int status = first.wait_exit();
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  ASSERT_GT(acked.size(), 3u) << "too few votes before the kill to test anything";

  {
    Store store(db, fx.study.id, OpenMode::existing);
    std::set<std::pair<std::string, int>> stored;
    for (const Vote& v : store.all_votes()) stored.emplace(v.token, static_cast<int>(v.trial));
    for (const auto& a : acked) EXPECT_EQ(stored.count(a), 1u) << a.first << " trial " << a.second;
  }

  CliServer second(fx.dir / "STUDY.json", db);
  ASSERT_GT(second.port, 0);
  httplib::Client c("127.0.0.1", second.port);
  const std::string token = acked.front().first;
  const auto t = c.Get(("/api/trial?token=" + token).c_str());
  ASSERT_TRUE(t);
  EXPECT_EQ(t->status, 200);
  const auto dup = vote(c, token, acked.front().second, "A");
  ASSERT_TRUE(dup);
  EXPECT_EQ(Json::parse(dup->body).at("status"), "duplicate");
  ::kill(second.pid, SIGTERM);
  const int term = second.wait_exit();
  EXPECT_TRUE(WIFEXITED(term) && WEXITSTATUS(term) == 0) << term;
}

}  // namespace
}  // namespace keypose::study
