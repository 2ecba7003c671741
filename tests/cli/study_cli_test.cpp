// `keypose study create` and `keypose study results` from the command line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::q;
using test::run_cli;
using test::TempDir;

TEST(StudyCli, CreateFromTwoAnalysedDances) {
  TempDir tmp;
  for (const char* name : {"one", "two"}) {
    const auto a = run_cli("demo --duration-s 12 --seed " + std::string(name[0] == 'o' ? "1" : "2") +
                           " --out " + q(tmp / name));
    ASSERT_EQ(a.exit_code, 0) << a.err;
  }
  const fs::path study = tmp / "study" / "STUDY.json";
  const auto r = run_cli("study create --out " + q(study) + " --seed 42 --trials 4 " + q(tmp / "one") + " " +
                         q(tmp / "two"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("2 dances, keypose vs uniform, 4 trials per participant, seed 42"));
  const study::Study s = study::read_study(study.string());
  EXPECT_EQ(s.dances.size(), 2u);
  EXPECT_EQ(s.randomisation.seed, 42u);
  EXPECT_EQ(s.trials_per_participant, 4u);
  EXPECT_EQ(s.question, study::kDefaultQuestion);
  for (const auto& d : s.dances) {
    EXPECT_TRUE(fs::is_regular_file(study::study_file(s, d.player))) << d.player;
    ASSERT_TRUE(d.song.has_value());
    EXPECT_TRUE(fs::is_regular_file(study::study_file(s, *d.song))) << *d.song;
  }
  // An existing study is kept unless --force; bad options exit 1, bad input 2, nothing written.
  const auto again = run_cli("study create --out " + q(study) + " " + q(tmp / "one"));
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_THAT(again.err, HasSubstr("--force"));
  EXPECT_EQ(study::read_study(study.string()).id, s.id) << "the first study is untouched";
  EXPECT_EQ(run_cli("study create --out " + q(tmp / "x.json") + " --conditions keypose " + q(tmp / "one")).exit_code,
            1);
  EXPECT_EQ(run_cli("study create --out " + q(tmp / "x.json") + " --track nonsense " + q(tmp / "one")).exit_code, 1);
  const auto missing = run_cli("study create --out " + q(tmp / "y.json") + " " + q(tmp / "nowhere"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("nowhere"));
  EXPECT_FALSE(fs::exists(tmp / "x.json"));
  EXPECT_FALSE(fs::exists(tmp / "y.json"));
  EXPECT_EQ(run_cli("study").exit_code, 1) << "a study command is required";

  // Votes as the server records them: 10 participants, their assigned trials; keypose chosen
  // in every trial but one.
  const fs::path db = tmp / "votes.sqlite";
  {
    study::Store store(db, s.id);
    int n = 0;
    for (int p = 0; p < 10; ++p) {
      const study::Participant who = store.add_participant();
      for (const study::Trial& t : study::assign(s, static_cast<std::size_t>(who.number))) {
        study::Vote v;
        v.token = who.token;
        v.trial = static_cast<std::int64_t>(t.index);
        v.dance_id = t.dance_id;
        v.condition_a = t.condition_a;
        v.condition_b = t.condition_b;
        const bool keypose = ++n != 7;
        v.choice = (t.condition_a == "keypose") == keypose ? "A" : "B";
        if (n == 3) v.comment = "smooth, \"natural\"";
        ASSERT_EQ(store.record_vote(v), study::VoteOutcome::recorded);
      }
    }
  }
  const auto text = run_cli("study results --db " + q(db) + " --study " + q(study) + " --csv " + q(tmp / "v.csv"));
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("39/40"));
  EXPECT_THAT(text.out, HasSubstr("one"));
  const std::string csv = test::read_text(tmp / "v.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 41) << "a header and one row per vote";
  EXPECT_THAT(csv, HasSubstr("\"smooth, \"\"natural\"\"\""));
  const auto json = run_cli("study results --db " + q(db) + " --format json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j["total"]["preferred"]["k"], 39) << json.out;
  EXPECT_EQ(j["total"]["preferred"]["n"], 40);
  const auto other = run_cli("study results --db " + q(db) + " --condition uniform --format json");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_EQ(nlohmann::json::parse(other.out)["total"]["preferred"]["k"], 1);
  // The votes of another study, or no database at all.
  const fs::path other_study = tmp / "other" / "STUDY.json";
  ASSERT_EQ(run_cli("study create --out " + q(other_study) + " " + q(tmp / "one")).exit_code, 0);
  const auto mismatch = run_cli("study results --db " + q(db) + " --study " + q(other_study));
  EXPECT_EQ(mismatch.exit_code, 2);
  EXPECT_THAT(mismatch.err, HasSubstr("votes.sqlite"));
  EXPECT_NE(run_cli("study results --db " + q(tmp / "none.sqlite")).exit_code, 0);
  EXPECT_EQ(run_cli("study results --db " + q(db) + " --condition other").exit_code, 1);
}

}  // namespace
}  // namespace keypose
