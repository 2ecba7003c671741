// The study's results: counts, intervals and tests per dance and in total (the paper's 32/34 and
// 92/102 rebuilt vote by vote), the side-bias check, inconsistent votes, the terminal table, the
// JSON, and the raw votes as RFC 4180 CSV (parsed back by an independent reader).
#include "keypose/study/results.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::study {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

const std::vector<std::string> kConditions = {"keypose", "uniform"};

/// n votes on `dance` (trial `trial` of participants t0 … t(n−1)); the first k prefer keypose.
/// Odd participants see keypose as B. Side A is chosen by the even ones among the first k and
/// the odd ones among the rest.
void add_votes(std::vector<Vote>& votes, const std::string& dance, std::int64_t trial, int n, int k) {
  for (int i = 0; i < n; ++i) {
    Vote v;
    v.token = "t" + std::to_string(i);
    v.participant_number = i;
    v.trial = trial;
    v.dance_id = dance;
    const bool swap = i % 2 == 1;
    v.condition_a = swap ? "uniform" : "keypose";
    v.condition_b = swap ? "keypose" : "uniform";
    v.chosen_condition = i < k ? "keypose" : "uniform";
    v.choice = v.chosen_condition == v.condition_a ? "A" : "B";
    v.answered_utc = "2026-12-12T23:10:00Z";
    votes.push_back(v);
  }
}

/// The paper's counts: 32/34 on d1, 60/68 on d2, 92/102 in total. Side A: d1 16 + 1 = 17/34,
/// d2 30 + 4 = 34/68, total 51/102.
std::vector<Vote> paper_votes() {
  std::vector<Vote> votes;
  add_votes(votes, "d1", 0, 34, 32);
  add_votes(votes, "d2", 1, 68, 60);
  return votes;
}

void expect_proportion(const Proportion& p, std::int64_t k, std::int64_t n) {
  EXPECT_EQ(p.k, k);
  EXPECT_EQ(p.n, n);
  EXPECT_DOUBLE_EQ(p.proportion, static_cast<double>(k) / static_cast<double>(n));
  const Interval ci = clopper_pearson(k, n, 0.95);
  EXPECT_EQ(p.interval.lo, ci.lo);
  EXPECT_EQ(p.interval.hi, ci.hi);
  EXPECT_EQ(p.p_value, binomial_two_sided_p(k, n, 0.5));
}

TEST(Summarise, ThePapersCountsPerDanceAndInTotal) {
  const Summary s = summarise(paper_votes(), kConditions);
  EXPECT_EQ(s.condition, "keypose");
  EXPECT_EQ(s.other_condition, "uniform");
  EXPECT_EQ(s.confidence, 0.95);
  ASSERT_EQ(s.dances.size(), 2U);
  EXPECT_EQ(s.dances[0].dance_id, "d1");
  EXPECT_EQ(s.dances[0].name, "d1");
  EXPECT_EQ(s.dances[0].participants, 34);
  expect_proportion(s.dances[0].preferred, 32, 34);
  expect_proportion(s.dances[0].side_a, 17, 34);
  EXPECT_EQ(s.dances[1].dance_id, "d2");
  EXPECT_EQ(s.dances[1].participants, 68);
  expect_proportion(s.dances[1].preferred, 60, 68);
  expect_proportion(s.dances[1].side_a, 34, 68);
  EXPECT_EQ(s.total.name, "total");
  EXPECT_EQ(s.total.participants, 68);  // t0 … t33 voted on both
  expect_proportion(s.total.preferred, 92, 102);
  expect_proportion(s.total.side_a, 51, 102);
  // The reference values of tests/study/stats_test.cpp (exact decimal arithmetic).
  EXPECT_NEAR(s.total.preferred.p_value, 9.39946402002789e-18, 1e-29);
  EXPECT_NEAR(s.dances[0].preferred.interval.lo, 0.8032267906644245, 1e-14);
  EXPECT_EQ(s.total.side_a.p_value, 1.0);
}

TEST(Summarise, SwappingTheConditionsCountsTheOther) {
  const Summary s = summarise(paper_votes(), std::vector<std::string>{"uniform", "keypose"});
  expect_proportion(s.total.preferred, 10, 102);
  expect_proportion(s.total.side_a, 51, 102);  // unchanged
}

TEST(Summarise, DancesInTheGivenOrderWithNamesAndEmptyOnes) {
  const std::vector<DanceLabel> dances = {{"d2", "DANCE_C_2"}, {"d3", ""}, {"d1", "DANCE_A"}};
  const Summary s = summarise(paper_votes(), kConditions, dances);
  ASSERT_EQ(s.dances.size(), 3U);
  EXPECT_EQ(s.dances[0].dance_id, "d2");
  EXPECT_EQ(s.dances[0].name, "DANCE_C_2");
  EXPECT_EQ(s.dances[1].dance_id, "d3");
  EXPECT_EQ(s.dances[1].name, "d3");
  EXPECT_EQ(s.dances[1].preferred.n, 0);
  EXPECT_TRUE(std::isnan(s.dances[1].preferred.proportion));
  EXPECT_TRUE(std::isnan(s.dances[1].preferred.interval.lo));
  EXPECT_TRUE(std::isnan(s.dances[1].preferred.p_value));
  EXPECT_EQ(s.dances[2].preferred.k, 32);

  const std::vector<DanceLabel> missing_d2 = {{"d1", ""}};
  try {
    summarise(paper_votes(), kConditions, missing_d2);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("participant 0"), HasSubstr("'d2' is not in the study")));
  }
  const std::vector<DanceLabel> twice = {{"d1", ""}, {"d1", ""}};
  EXPECT_THROW(summarise(paper_votes(), kConditions, twice), OptionError);
}

TEST(Summarise, NoVotes) {
  const Summary s = summarise({}, kConditions);
  EXPECT_TRUE(s.dances.empty());
  EXPECT_EQ(s.total.preferred.n, 0);
  EXPECT_TRUE(std::isnan(s.total.preferred.p_value));
  EXPECT_THAT(results_text(s), HasSubstr("no votes"));
  const auto j = nlohmann::json::parse(results_json(s));
  EXPECT_TRUE(j["total"]["preferred"]["p_value"].is_null());
  EXPECT_TRUE(j["total"]["preferred"]["interval"][0].is_null());
}

TEST(Summarise, InvalidConditions) {
  const auto votes = paper_votes();
  EXPECT_THROW(summarise(votes, std::vector<std::string>{"keypose"}), OptionError);
  EXPECT_THROW(summarise(votes, std::vector<std::string>{"keypose", "keypose"}), OptionError);
  EXPECT_THROW(summarise(votes, std::vector<std::string>{"keypose", ""}), OptionError);
  EXPECT_THROW(summarise(votes, std::vector<std::string>{"a", "b", "c"}), OptionError);
}

TEST(Summarise, InconsistentVotesAreInputErrors) {
  const auto expect_error = [](const std::vector<Vote>& votes, const std::string& what) {
    try {
      summarise(votes, kConditions);
      FAIL() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr("participant 3 on trial 0"), HasSubstr(what)));
    }
  };
  auto votes = paper_votes();
  votes[3].condition_b = "mine";
  expect_error(votes, "compares 'uniform' with 'mine'");
  votes = paper_votes();
  votes[3].choice = "C";
  expect_error(votes, "the choice must be");
  votes = paper_votes();
  votes[3].chosen_condition = votes[3].choice == "A" ? votes[3].condition_b : votes[3].condition_a;
  expect_error(votes, "is not the condition of side");
  votes = paper_votes();
  votes.push_back(votes[3]);
  expect_error(votes, "answered twice");
}

TEST(ResultsText, OneReadableLinePerDance) {
  const std::vector<DanceLabel> dances = {{"d1", "DANCE_A"}, {"d2", ""}};
  const std::string text = results_text(summarise(paper_votes(), kConditions, dances));
  EXPECT_THAT(text, HasSubstr("Preference for keypose over uniform"));
  EXPECT_THAT(text, HasSubstr("95 % Clopper-Pearson"));
  // 32/34: [0.8032, 0.9928], p = 6.94e-08; 92/102: [0.8271, 0.9520], p = 9.40e-18 (stats_test).
  EXPECT_THAT(text, HasSubstr("32/34 = 94.1 % [80.3, 99.3] p = 6.9e-08"));
  EXPECT_THAT(text, HasSubstr("92/102 = 90.2 % [82.7, 95.2] p = 9.4e-18"));
  EXPECT_THAT(text, HasSubstr("17/34 = 50.0 %"));
  EXPECT_THAT(text, HasSubstr("51/102 = 50.0 %"));
  EXPECT_THAT(text, HasSubstr("d1 DANCE_A"));
  // One header, two dances, the total; the columns line up.
  std::vector<std::string> table;
  std::size_t start = text.find("\n\n") + 2;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    table.push_back(text.substr(start, end - start));
  }
  ASSERT_EQ(table.size(), 4U);
  EXPECT_EQ(table[0].rfind("dance", 0), 0U);
  EXPECT_EQ(table[3].rfind("total", 0), 0U);
  const std::size_t column = table[1].find("32/34");
  EXPECT_EQ(table[2].find("60/68"), column);
  EXPECT_EQ(table[3].find("92/102"), column);
  EXPECT_EQ(table[0].find("keypose"), column);
}

TEST(ResultsJson, EveryNumber) {
  const Summary s = summarise(paper_votes(), kConditions);
  const auto j = nlohmann::json::parse(results_json(s));
  EXPECT_EQ(j["schema"], "keypose-study-results/1");
  EXPECT_EQ(j["conditions"], nlohmann::json({"keypose", "uniform"}));
  EXPECT_EQ(j["confidence"], 0.95);
  EXPECT_EQ(j["total"]["preferred"]["k"], 92);
  EXPECT_EQ(j["total"]["preferred"]["n"], 102);
  EXPECT_EQ(j["total"]["participants"], 68);
  EXPECT_EQ(j["total"]["preferred"]["p_value"].get<double>(), s.total.preferred.p_value);
  EXPECT_EQ(j["total"]["preferred"]["interval"][0].get<double>(), s.total.preferred.interval.lo);
  EXPECT_EQ(j["total"]["side_a"]["k"], 51);
  ASSERT_EQ(j["dances"].size(), 2U);
  EXPECT_EQ(j["dances"][0]["dance_id"], "d1");
  EXPECT_EQ(j["dances"][0]["preferred"]["k"], 32);
  EXPECT_EQ(j["dances"][0]["preferred"]["interval"][1].get<double>(),
            s.dances[0].preferred.interval.hi);
  EXPECT_EQ(j["dances"][1]["side_a"]["n"], 68);
}

/// An RFC 4180 reader written for this test: rows of fields; CRLF ends a record outside quotes.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      EXPECT_TRUE(field.empty()) << "a quote inside an unquoted field at byte " << i;
      quoted = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
    } else if (c == '\r') {
      EXPECT_TRUE(i + 1 < text.size() && text[i + 1] == '\n') << "a bare CR at byte " << i;
      row.push_back(field);
      field.clear();
      rows.push_back(row);
      row.clear();
      ++i;
    } else {
      EXPECT_NE(c, '\n') << "a bare LF outside quotes at byte " << i;
      field += c;
    }
  }
  EXPECT_FALSE(quoted) << "unterminated quote";
  EXPECT_TRUE(row.empty() && field.empty()) << "the last record has no CRLF";
  return rows;
}

TEST(VotesCsv, Rfc4180WithAwkwardComments) {
  std::vector<Vote> votes;
  add_votes(votes, "d1", 0, 3, 2);
  votes[0].comment = "smooth, natural";
  votes[0].confidence = 5;
  votes[1].comment = "B looked \"robotic\"\r\nsecond line\nthird";
  votes[2].comment = "é — ünïcode, \"";
  const std::string csv = votes_csv(votes);
  EXPECT_EQ(csv.substr(0, csv.find("\r\n")),
            "participant,token,trial,dance_id,condition_a,condition_b,choice,chosen_condition,"
            "confidence,comment,answered_utc");
  EXPECT_THAT(csv, HasSubstr("\r\n0,t0,0,d1,keypose,uniform,A,keypose,5,\"smooth, natural\","
                             "2026-12-12T23:10:00Z\r\n"));
  EXPECT_THAT(csv, HasSubstr(",,\"B looked \"\"robotic\"\"\r\nsecond line\nthird\",2026"));
  const auto rows = parse_csv(csv);
  ASSERT_EQ(rows.size(), 4U);
  for (const auto& r : rows) EXPECT_EQ(r.size(), 11U);
  for (std::size_t i = 0; i < votes.size(); ++i) {
    const auto& r = rows[i + 1];
    const Vote& v = votes[i];
    EXPECT_EQ(r[0], std::to_string(v.participant_number));
    EXPECT_EQ(r[1], v.token);
    EXPECT_EQ(r[2], std::to_string(v.trial));
    EXPECT_EQ(r[3], v.dance_id);
    EXPECT_EQ(r[4], v.condition_a);
    EXPECT_EQ(r[5], v.condition_b);
    EXPECT_EQ(r[6], v.choice);
    EXPECT_EQ(r[7], v.chosen_condition);
    EXPECT_EQ(r[8], v.confidence ? std::to_string(*v.confidence) : "");
    EXPECT_EQ(r[9], v.comment.value_or(""));
    EXPECT_EQ(r[10], v.answered_utc);
  }
  EXPECT_EQ(votes_csv({}), csv.substr(0, csv.find("\r\n") + 2));  // the header alone
}

// From the store to the summary: what the server records is what the results count.
TEST(Summarise, VotesFromTheStore) {
  test::TempDir dir;
  Store store(dir / "votes.sqlite", "study-1");
  for (const Vote& proto : paper_votes()) {
    while (store.progress().participants <= proto.participant_number) store.add_participant();
  }
  const auto people = store.participants();
  for (Vote v : paper_votes()) {
    v.token = people[static_cast<std::size_t>(v.participant_number)].token;
    v.chosen_condition.clear();  // derived by the store
    ASSERT_EQ(store.record_vote(v), VoteOutcome::recorded);
  }
  const Summary s = summarise(store.all_votes(), kConditions);
  expect_proportion(s.total.preferred, 92, 102);
  expect_proportion(s.dances[0].preferred, 32, 34);
  expect_proportion(s.total.side_a, 51, 102);
  EXPECT_EQ(s.total.participants, 68);
}

}  // namespace
}  // namespace keypose::study
