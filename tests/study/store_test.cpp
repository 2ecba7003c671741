// The vote store: creating and reopening, refusing another study's or a foreign database,
// idempotent votes, malformed votes, concurrent writers, and durability across SIGKILL.
#include "keypose/study/store.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::study {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr const char* kStudy = "0123456789abcdef0123456789abcdef";

/// A vote of `token` on `trial`, keypose on side A unless `swap`.
Vote make_vote(const std::string& token, std::int64_t trial, const std::string& choice = "A",
               bool swap = false) {
  Vote v;
  v.token = token;
  v.trial = trial;
  v.dance_id = "d" + std::to_string(trial % 3);
  v.condition_a = swap ? "uniform" : "keypose";
  v.condition_b = swap ? "keypose" : "uniform";
  v.choice = choice;
  return v;
}

/// Whether `s` has the shape of `pattern`: '9' a digit, 'x' a lowercase hex digit, else itself.
bool has_shape(const std::string& s, const std::string& pattern) {
  if (s.size() != pattern.size()) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const bool digit = c >= '0' && c <= '9';
    if (pattern[i] == '9' ? !digit
        : pattern[i] == 'x' ? !(digit || (c >= 'a' && c <= 'f'))
                            : c != pattern[i]) {
      return false;
    }
  }
  return true;
}

/// Runs SQL on the file directly (outside the Store), failing the test on an error.
void raw_sql(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << text;
}

TEST(Store, CreatesTheDatabaseAndReopensIt) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  std::vector<Participant> made;
  {
    Store store(db, kStudy);
    EXPECT_EQ(store.path(), db);
    EXPECT_EQ(store.study_id(), kStudy);
    EXPECT_EQ(store.progress().participants, 0);
    for (int i = 0; i < 3; ++i) made.push_back(store.add_participant());
    EXPECT_EQ(store.record_vote(make_vote(made[1].token, 0)), VoteOutcome::recorded);
  }
  ASSERT_TRUE(fs::exists(db));
  std::set<std::string> tokens;
  for (std::size_t i = 0; i < made.size(); ++i) {
    EXPECT_EQ(made[i].number, static_cast<std::int64_t>(i));
    EXPECT_TRUE(has_shape(made[i].token, std::string(32, 'x'))) << made[i].token;
    EXPECT_TRUE(has_shape(made[i].created_utc, "9999-99-99T99:99:99Z")) << made[i].created_utc;
    EXPECT_FALSE(made[i].consented_utc);
    tokens.insert(made[i].token);
  }
  EXPECT_EQ(tokens.size(), made.size());

  Store again(db, kStudy, OpenMode::existing);
  EXPECT_EQ(again.progress().participants, 3);
  EXPECT_EQ(again.progress().votes, 1);
  const auto found = again.find_participant(made[2].token);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->number, 2);
  EXPECT_EQ(found->created_utc, made[2].created_utc);
  EXPECT_FALSE(again.find_participant("no-such-token"));
  EXPECT_EQ(again.add_participant().number, 3);  // numbering continues
  ASSERT_EQ(again.participants().size(), 4U);
  EXPECT_EQ(again.participants()[1].token, made[1].token);
  EXPECT_EQ(Store::study_id_of(db), kStudy);
}

TEST(Store, SetsWalAndTheSchemaVersion) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  { Store store(db, kStudy); }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &raw), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA journal_mode", -1, &s, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "wal");  // persistent
  sqlite3_finalize(s);
  ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT value FROM meta WHERE key = 'schema_version'", -1, &s,
                               nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), "1");
  sqlite3_finalize(s);
  sqlite3_close(raw);
}

TEST(Store, AnotherStudysDatabaseIsAnInputErrorNamingTheFile) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  { Store store(db, kStudy); }
  const std::string message = test::input_error([&] { Store other(db, "ffffffffffffffffffffffffffffffff"); });
  EXPECT_THAT(message, AllOf(HasSubstr(db.string()), HasSubstr(kStudy),
                             HasSubstr("ffffffffffffffffffffffffffffffff")));
  // and the database is untouched
  EXPECT_EQ(Store::study_id_of(db), kStudy);
}

TEST(Store, MissingFileWithOpenModeExisting) {
  test::TempDir dir;
  const fs::path db = dir / "absent.sqlite";
  EXPECT_THAT(test::input_error([&] { Store s(db, kStudy, OpenMode::existing); }),
              AllOf(HasSubstr(db.string()), HasSubstr("no such")));
  EXPECT_FALSE(fs::exists(db));
  EXPECT_THAT(test::input_error([&] { Store::study_id_of(db); }), HasSubstr(db.string()));
}

TEST(Store, NotAnSqliteFile) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  test::write_text(db, std::string(4096, 'x'));
  EXPECT_THAT(test::input_error([&] { Store s(db, kStudy); }),
              AllOf(HasSubstr(db.string()), HasSubstr("not a database")));
  EXPECT_EQ(test::read_text(db), std::string(4096, 'x'));
}

TEST(Store, AnSqliteDatabaseOfSomethingElse) {
  test::TempDir dir;
  const fs::path db = dir / "other.sqlite";
  raw_sql(db, "CREATE TABLE songs(title TEXT)");
  EXPECT_THAT(test::input_error([&] { Store s(db, kStudy); }),
              AllOf(HasSubstr(db.string()), HasSubstr("not a keypose study database")));
  const fs::path empty = dir / "empty.sqlite";
  raw_sql(empty, "PRAGMA user_version = 0");
  EXPECT_THAT(test::input_error([&] { Store s(empty, kStudy, OpenMode::existing); }),
              AllOf(HasSubstr(empty.string()), HasSubstr("empty")));
}

TEST(Store, AnotherSchemaVersion) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  { Store store(db, kStudy); }
  raw_sql(db, "UPDATE meta SET value = '2' WHERE key = 'schema_version'");
  EXPECT_THAT(test::input_error([&] { Store s(db, kStudy); }),
              AllOf(HasSubstr(db.string()), HasSubstr("schema version 2")));
}

TEST(Store, EmptyStudyId) {
  test::TempDir dir;
  EXPECT_THROW(Store(dir / "votes.sqlite", ""), InputError);
}

TEST(Store, SameAnswerTwiceIsIdempotentADifferentOneIsRefused) {
  test::TempDir dir;
  Store store(dir / "votes.sqlite", kStudy);
  const Participant p = store.add_participant();
  Vote v = make_vote(p.token, 4, "B");
  v.confidence = 4;
  v.comment = "smoother";
  v.answered_utc = "2026-12-12T23:10:00Z";
  EXPECT_EQ(store.record_vote(v), VoteOutcome::recorded);

  Vote again = v;
  again.answered_utc = "2026-12-12T23:11:00Z";  // a retry later: the time does not matter
  EXPECT_EQ(store.record_vote(again), VoteOutcome::duplicate_same_answer);

  Vote other_choice = v;
  other_choice.choice = "A";
  EXPECT_EQ(store.record_vote(other_choice), VoteOutcome::conflicting_answer);
  Vote other_confidence = v;
  other_confidence.confidence = 5;
  EXPECT_EQ(store.record_vote(other_confidence), VoteOutcome::conflicting_answer);
  Vote no_confidence = v;
  no_confidence.confidence.reset();
  EXPECT_EQ(store.record_vote(no_confidence), VoteOutcome::conflicting_answer);
  Vote other_comment = v;
  other_comment.comment = "smoother!";
  EXPECT_EQ(store.record_vote(other_comment), VoteOutcome::conflicting_answer);
  Vote other_dance = v;
  other_dance.dance_id = "d9";
  EXPECT_EQ(store.record_vote(other_dance), VoteOutcome::conflicting_answer);

  const auto votes = store.votes_of(p.token);
  ASSERT_EQ(votes.size(), 1U);  // the first answer, unchanged
  EXPECT_EQ(votes[0].choice, "B");
  EXPECT_EQ(votes[0].chosen_condition, "uniform");  // derived from the choice
  EXPECT_EQ(votes[0].confidence, 4);
  EXPECT_EQ(votes[0].comment, "smoother");
  EXPECT_EQ(votes[0].answered_utc, "2026-12-12T23:10:00Z");
  EXPECT_EQ(votes[0].participant_number, 0);
  EXPECT_EQ(store.progress().votes, 1);
  EXPECT_STREQ(to_string(VoteOutcome::conflicting_answer), "conflicting_answer");
}

TEST(Store, VotesReadBackInOrderWithEveryField) {
  test::TempDir dir;
  Store store(dir / "votes.sqlite", kStudy);
  const Participant p0 = store.add_participant();
  const Participant p1 = store.add_participant();
  for (const std::int64_t t : {2, 0, 1}) {
    ASSERT_EQ(store.record_vote(make_vote(p1.token, t, "A", t == 1)), VoteOutcome::recorded);
  }
  Vote full = make_vote(p0.token, 0, "B", true);
  full.chosen_condition = "keypose";  // given and right
  full.comment = "A, then \"B\"\nsecond line — é";
  full.confidence = 1;
  ASSERT_EQ(store.record_vote(full), VoteOutcome::recorded);
  Vote empty_comment = make_vote(p0.token, 1);
  empty_comment.comment = "";
  ASSERT_EQ(store.record_vote(empty_comment), VoteOutcome::recorded);

  const auto mine = store.votes_of(p1.token);
  ASSERT_EQ(mine.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(mine[i].trial, static_cast<std::int64_t>(i));
  EXPECT_EQ(mine[1].condition_a, "uniform");
  EXPECT_EQ(mine[1].chosen_condition, "uniform");
  EXPECT_EQ(mine[0].chosen_condition, "keypose");
  EXPECT_FALSE(mine[0].confidence);
  EXPECT_FALSE(mine[0].comment);
  EXPECT_TRUE(has_shape(mine[0].answered_utc, "9999-99-99T99:99:99Z")) << mine[0].answered_utc;  // stamped

  const auto all = store.all_votes();
  ASSERT_EQ(all.size(), 5U);
  EXPECT_EQ(all[0].participant_number, 0);
  EXPECT_EQ(all[0].comment, full.comment);
  EXPECT_EQ(all[0].confidence, 1);
  EXPECT_EQ(all[0].dance_id, "d0");
  EXPECT_EQ(all[0].condition_a, "uniform");
  EXPECT_EQ(all[0].condition_b, "keypose");
  EXPECT_EQ(all[0].choice, "B");
  EXPECT_EQ(all[0].chosen_condition, "keypose");
  EXPECT_FALSE(all[1].comment);  // "" is stored as none
  EXPECT_EQ(all[2].participant_number, 1);
  EXPECT_EQ(all[2].trial, 0);
  EXPECT_EQ(all[4].trial, 2);
  EXPECT_TRUE(store.votes_of("unknown").empty());
}

TEST(Store, Consent) {
  test::TempDir dir;
  Store store(dir / "votes.sqlite", kStudy);
  const Participant p = store.add_participant();
  const Participant c = store.record_consent(p.token);
  ASSERT_TRUE(c.consented_utc);
  EXPECT_EQ(store.record_consent(p.token).consented_utc, c.consented_utc);  // kept
  EXPECT_EQ(store.find_participant(p.token)->consented_utc, c.consented_utc);
  EXPECT_THAT(test::input_error([&] { store.record_consent("nobody"); }),
              AllOf(HasSubstr("votes.sqlite"), HasSubstr("unknown participant"), HasSubstr("nobody")));

  const Participant given = store.add_participant(Consent::given);
  ASSERT_TRUE(given.consented_utc);
  EXPECT_EQ(*given.consented_utc, given.created_utc);
  EXPECT_EQ(given.number, 1);
  EXPECT_EQ(store.find_participant(given.token)->consented_utc, given.consented_utc);
  EXPECT_FALSE(store.add_participant().consented_utc);
}

TEST(Store, MalformedVotesAreClearErrors) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  Store store(db, kStudy);
  const Participant p = store.add_participant();
  const auto expect_error = [&](Vote v, const std::string& what) {
    SCOPED_TRACE(what);
    EXPECT_THAT(test::input_error([&] { store.record_vote(v); }),
                AllOf(HasSubstr(db.string()), HasSubstr("trial " + std::to_string(v.trial)),
                      HasSubstr(what)));
  };
  Vote v = make_vote(p.token, 3);
  for (const char* choice : {"C", "a", "", "AB", "B "}) {
    v.choice = choice;
    expect_error(v, "the choice must be \"A\" or \"B\"");
  }
  v = make_vote(p.token, 3);
  for (const int confidence : {0, 6, -1, 100}) {
    v.confidence = confidence;
    expect_error(v, "the confidence must be 1 … 5, got " + std::to_string(confidence));
  }
  v = make_vote(p.token, 3);
  v.comment = std::string(Store::kMaxCommentCharacters + 1, 'x');
  expect_error(v, "the comment has 2001 characters, at most 2000");
  v.comment = std::string("bad \xC3\x28 utf-8");
  expect_error(v, "the comment is not valid UTF-8");
  v.comment = std::string("over\xC0\xAFlong");
  expect_error(v, "the comment is not valid UTF-8");
  v.comment = std::string("cut \xE2\x82");
  expect_error(v, "the comment is not valid UTF-8");
  v.comment = std::string("nul\0byte", 8);
  expect_error(v, "the comment is not valid UTF-8");
  v = make_vote("0000000000000000000000000000dead", 3);
  expect_error(v, "unknown participant token");
  v = make_vote(p.token, -1);
  expect_error(v, "the trial must be ≥ 0");
  v = make_vote(p.token, 3);
  v.dance_id = "";
  expect_error(v, "dance_id is empty");
  v = make_vote(p.token, 3);
  v.condition_b = "keypose";
  expect_error(v, "condition_a and condition_b are both 'keypose'");
  v = make_vote(p.token, 3);
  v.chosen_condition = "uniform";  // side A is keypose
  expect_error(v, "chosen_condition 'uniform' is not the condition of side A");
  EXPECT_EQ(store.progress().votes, 0);  // nothing of it stored

  // The limits themselves are accepted: 2000 characters of two bytes each, confidence 1 and 5.
  std::string long_comment;
  for (std::size_t i = 0; i < Store::kMaxCommentCharacters; ++i) long_comment += "é";
  v = make_vote(p.token, 3);
  v.comment = long_comment;
  v.confidence = 5;
  EXPECT_EQ(store.record_vote(v), VoteOutcome::recorded);
  v = make_vote(p.token, 4);
  v.confidence = 1;
  EXPECT_EQ(store.record_vote(v), VoteOutcome::recorded);
  EXPECT_EQ(store.votes_of(p.token).at(0).comment, long_comment);
}

// A database of the study kStudy in `dir` holding one participant and their vote on trial 0.
fs::path db_with_one_vote(const test::TempDir& dir) {
  const fs::path db = dir / "votes.sqlite";
  Store store(db, kStudy);
  const Participant p = store.add_participant();
  EXPECT_EQ(store.record_vote(make_vote(p.token, 0)), VoteOutcome::recorded);
  return db;
}

// FuzzRegression (study_db): text the Store did not write — bytes that are not UTF-8, put in by
// another program — is an InputError naming the database and the column, not an exception from
// the JSON made of it later (`keypose study results --format json` ended in std::terminate).
TEST(Store, TextThatIsNotUtf8IsAnInputErrorNamingTheColumn) {
  test::TempDir dir;
  const fs::path db = db_with_one_vote(dir);
  raw_sql(db, "UPDATE votes SET dance_id = CAST(X'9B64' AS TEXT)");
  const Store store(db, kStudy, OpenMode::existing);
  const std::string e = test::input_error([&] { (void)store.all_votes(); });
  EXPECT_THAT(e, HasSubstr(db.string()));
  EXPECT_THAT(e, HasSubstr("column dance_id holds text that is not valid UTF-8"));
}

// FuzzRegression (study_db): a vote whose conditions are not two different names (one empty
// here, put in by another program) is an InputError naming the database, the participant and
// the trial; `keypose study results` gave an OptionError about its own conditions (std::terminate
// in the fuzzer).
TEST(Store, AVoteWithoutTwoDifferentConditionsIsAnInputError) {
  test::TempDir dir;
  const fs::path db = db_with_one_vote(dir);
  raw_sql(db, "UPDATE votes SET condition_b = ''");
  const Store store(db, kStudy, OpenMode::existing);
  std::string e = test::input_error([&] { (void)store.all_votes(); });
  EXPECT_THAT(e, HasSubstr(db.string()));
  EXPECT_THAT(e, HasSubstr("the vote of participant 0, trial 0: conditions 'keypose' and '': "
                           "expected two different names"));
  raw_sql(db, "UPDATE votes SET condition_b = condition_a");
  e = test::input_error([&] { (void)store.all_votes(); });
  EXPECT_THAT(e, HasSubstr("conditions 'keypose' and 'keypose': expected two different names"));
  // The names are another program's text: quoted cut short, as tokens are.
  raw_sql(db,
          "UPDATE votes SET condition_a = '', condition_b = replace(hex(zeroblob(50)), '0', 'x')");
  e = test::input_error([&] { (void)store.all_votes(); });
  EXPECT_THAT(e, HasSubstr("conditions '' and '" + std::string(40, 'x') + "…': expected"));
}

// SQLite failing on a call (a trigger here, as a full disk or an I/O error would) is a
// StoreError naming the database with SQLite's code; the vote's transaction is rolled back.
TEST(Store, ADatabaseFailureIsAStoreErrorAndNothingIsStored) {
  test::TempDir dir;
  const fs::path path = dir / "votes.sqlite";
  Store store(path, kStudy);
  const Participant p = store.add_participant();
  raw_sql(path,
          "CREATE TRIGGER no_votes BEFORE INSERT ON votes "
          "BEGIN SELECT RAISE(ABORT, 'no room (test)'); END");
  try {
    store.record_vote(make_vote(p.token, 0));
    ADD_FAILURE() << "no StoreError";
  } catch (const StoreError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(path.string()), HasSubstr("no room (test)")));
    EXPECT_EQ(e.sqlite_code(), SQLITE_CONSTRAINT_TRIGGER);
    EXPECT_FALSE(e.busy());
  }
  EXPECT_EQ(store.progress().votes, 0);
  raw_sql(path, "DROP TRIGGER no_votes");
  EXPECT_EQ(store.record_vote(make_vote(p.token, 0)), VoteOutcome::recorded);

  EXPECT_TRUE(StoreError("x", SQLITE_BUSY).busy());
  EXPECT_TRUE(StoreError("x", SQLITE_BUSY_SNAPSHOT).busy());
  EXPECT_TRUE(StoreError("x", SQLITE_LOCKED_SHAREDCACHE).busy());
  EXPECT_FALSE(StoreError("x", SQLITE_IOERR_FSYNC).busy());
}

// 8 threads share one Store: each adds a participant and records 200 votes, sending every 10th
// twice. Every vote is recorded exactly once, the numbers are 0 … 7.
TEST(Store, ConcurrentThreadsOnOneStore) {
  constexpr int kThreads = 8;
  constexpr int kVotes = 200;
  test::TempDir dir;
  Store store(dir / "votes.sqlite", kStudy);
  std::atomic<int> recorded{0};
  std::atomic<int> duplicates{0};
  std::atomic<int> failures{0};
  std::vector<std::string> tokens(kThreads);
  std::vector<std::int64_t> numbers(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      try {
        const Participant p = store.add_participant();
        tokens[static_cast<std::size_t>(t)] = p.token;
        numbers[static_cast<std::size_t>(t)] = p.number;
        for (int i = 0; i < kVotes; ++i) {
          const Vote v = make_vote(p.token, i, i % 2 == 0 ? "A" : "B", i % 3 == 0);
          if (store.record_vote(v) == VoteOutcome::recorded) ++recorded;
          if (i % 10 == 0 && store.record_vote(v) == VoteOutcome::duplicate_same_answer) ++duplicates;
          if (i % 50 == 0) (void)store.progress();
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(recorded, kThreads * kVotes);
  EXPECT_EQ(duplicates, kThreads * kVotes / 10);
  std::vector<std::int64_t> sorted = numbers;
  std::sort(sorted.begin(), sorted.end());
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(sorted[static_cast<std::size_t>(t)], t);
  const auto all = store.all_votes();
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kThreads * kVotes));
  std::set<std::pair<std::string, std::int64_t>> keys;
  for (const Vote& v : all) keys.emplace(v.token, v.trial);
  EXPECT_EQ(keys.size(), all.size());
  for (int t = 0; t < kThreads; ++t) {
    EXPECT_EQ(store.votes_of(tokens[static_cast<std::size_t>(t)]).size(), static_cast<std::size_t>(kVotes));
  }
}

// 4 threads each with its own Store (its own connection) on the same file: SQLite's locking,
// BEGIN IMMEDIATE and the busy timeout keep the participant numbers distinct and lose no vote.
TEST(Store, ConcurrentConnectionsOnOneFile) {
  constexpr int kThreads = 4;
  constexpr int kVotes = 50;
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  { Store create(db, kStudy); }
  std::atomic<int> recorded{0};
  std::atomic<int> failures{0};
  std::vector<std::int64_t> numbers(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      try {
        Store mine(db, kStudy, OpenMode::existing);
        for (int round = 0; round < 3; ++round) {
          const Participant p = mine.add_participant();
          if (round == 0) numbers[static_cast<std::size_t>(t)] = p.number;
          for (int i = 0; i < kVotes; ++i) {
            if (mine.record_vote(make_vote(p.token, i)) == VoteOutcome::recorded) ++recorded;
          }
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(recorded, kThreads * 3 * kVotes);
  Store check(db, kStudy, OpenMode::existing);
  const auto people = check.participants();
  ASSERT_EQ(people.size(), static_cast<std::size_t>(kThreads * 3));
  for (std::size_t i = 0; i < people.size(); ++i) EXPECT_EQ(people[i].number, static_cast<std::int64_t>(i));
  EXPECT_EQ(check.progress().votes, kThreads * 3 * kVotes);
}

TEST(Store, MovedStoreKeepsWorking) {
  test::TempDir dir;
  Store a(dir / "votes.sqlite", kStudy);
  Store b = std::move(a);
  const Participant p = b.add_participant();
  EXPECT_EQ(b.record_vote(make_vote(p.token, 0)), VoteOutcome::recorded);
  EXPECT_EQ(b.progress().votes, 1);
}

// A child process records votes and acknowledges each through a pipe once record_vote returned;
// it is killed with SIGKILL mid-stream. Every acknowledged vote must be in the database when it
// is reopened, and at most one more (committed, not yet acknowledged).
TEST(Store, EveryAcknowledgedVoteSurvivesSigkill) {
  test::TempDir dir;
  const fs::path db = dir / "votes.sqlite";
  std::string token;
  {
    Store store(db, kStudy);
    token = store.add_participant().token;
  }  // no connection open across fork
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    try {
      Store store(db, kStudy, OpenMode::existing);
      for (std::int64_t trial = 0; trial < 1000000; ++trial) {
        if (store.record_vote(make_vote(token, trial)) != VoteOutcome::recorded) ::_exit(2);
        if (::write(fds[1], &trial, sizeof trial) != static_cast<ssize_t>(sizeof trial)) ::_exit(3);
      }
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  constexpr std::int64_t kAcksBeforeKill = 40;
  std::vector<std::int64_t> acknowledged;
  const auto read_ack = [&] {
    std::int64_t trial = 0;
    std::size_t got = 0;
    while (got < sizeof trial) {
      const ssize_t r = ::read(fds[0], reinterpret_cast<char*>(&trial) + got, sizeof trial - got);
      if (r <= 0) return false;
      got += static_cast<std::size_t>(r);
    }
    acknowledged.push_back(trial);
    return true;
  };
  while (static_cast<std::int64_t>(acknowledged.size()) < kAcksBeforeKill && read_ack()) {
  }
  ::kill(child, SIGKILL);
  while (read_ack()) {  // acknowledgements already in the pipe
  }
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the child ended otherwise (status " << status << ") after " << acknowledged.size()
      << " votes";
  ASSERT_GE(static_cast<std::int64_t>(acknowledged.size()), kAcksBeforeKill);

  Store store(db, kStudy, OpenMode::existing);
  const auto votes = store.votes_of(token);
  std::set<std::int64_t> stored;
  for (const Vote& v : votes) stored.insert(v.trial);
  for (const std::int64_t t : acknowledged) EXPECT_TRUE(stored.count(t) == 1) << "lost trial " << t;
  EXPECT_LE(stored.size(), acknowledged.size() + 1);
  // The trials are 0, 1, 2, … without a hole.
  ASSERT_FALSE(stored.empty());
  EXPECT_EQ(*stored.rbegin(), static_cast<std::int64_t>(stored.size()) - 1);
  // and the store still takes votes
  EXPECT_EQ(store.record_vote(make_vote(token, static_cast<std::int64_t>(stored.size()))),
            VoteOutcome::recorded);
}

}  // namespace
}  // namespace keypose::study
