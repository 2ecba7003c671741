// The vote store of a perceptual study: one SQLite database per study (docs/study.md, "The vote
// store"). Participants arrive, get an unguessable token and a number p in order of arrival;
// each answers trials 0 … T−1, and each answer is committed durably before the call returns.
//
// Durability: WAL journal with synchronous = FULL, so a vote whose record_vote() returned is in
// the database even if the process is killed or the machine loses power right after.
//
// Threads: a Store is safe to share between threads. It holds one connection, and a mutex
// serialises its calls (a vote is a few hundred microseconds plus one fsync; a study's server
// needs no more). Several Stores — in threads or processes — may also open the same file: every
// write transaction takes SQLite's write lock up front (BEGIN IMMEDIATE) and waits for it up to
// Store::kBusyTimeoutMs.
//
// Errors: InputError naming the database file, for a file that cannot be opened or is not this
// study's database, for a malformed vote and for an unknown participant token; StoreError (an
// InputError) when SQLite itself fails on a call (I/O error, full disk, the write lock not had
// within Store::kBusyTimeoutMs, a corrupt page, a constraint): the call's transaction is rolled
// back.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/error.hpp"

namespace keypose::study {

/// SQLite failed on a call: its message, naming the database file, and its extended result
/// code. The call's transaction was rolled back; when the failure was at COMMIT, the write may
/// or may not have reached the file (an idempotent retry tells).
class StoreError : public InputError {
 public:
  StoreError(const std::string& message, int sqlite_code)
      : InputError(message), sqlite_code_(sqlite_code) {}
  /// SQLite's extended result code (sqlite3_extended_errcode).
  int sqlite_code() const noexcept { return sqlite_code_; }
  /// The database was busy or locked by another connection: a later retry may succeed.
  bool busy() const noexcept;

 private:
  int sqlite_code_;
};

/// One participant (a row of `participants`).
struct Participant {
  std::string token;          ///< 32 lowercase hex digits: 128 random bits from the kernel
  std::int64_t number = 0;    ///< p: 0, 1, 2, … in order of arrival (study::assign's argument)
  std::string created_utc;    ///< "YYYY-MM-DDTHH:MM:SSZ"
  std::optional<std::string> consented_utc;  ///< when they consented, if recorded
};

/// One answered trial (a row of `votes`, plus the participant's number when read back).
struct Vote {
  std::string token;             ///< the participant's
  std::int64_t trial = 0;        ///< position in the participant's sequence: 0 … T−1 (≥ 0 here)
  std::string dance_id;          ///< STUDY.json's dances[].id; not empty
  std::string condition_a;       ///< the condition shown as A; not empty
  std::string condition_b;       ///< the condition shown as B; not empty, ≠ condition_a
  std::string choice;            ///< "A" or "B"
  /// The chosen side's condition. record_vote() derives it from `choice` when empty and
  /// refuses a value that disagrees.
  std::string chosen_condition;
  std::optional<int> confidence;  ///< optional, 1 … 5
  /// Optional free text, at most Store::kMaxCommentCharacters characters (code points) of valid
  /// UTF-8. An empty comment is stored as none.
  std::optional<std::string> comment;
  /// "YYYY-MM-DDTHH:MM:SSZ"; record_vote() stamps the current time when empty.
  std::string answered_utc;
  /// The participant's number. Filled when read back (votes_of, all_votes); ignored by
  /// record_vote().
  std::int64_t participant_number = -1;
};

/// What record_vote() did.
enum class VoteOutcome {
  recorded,               ///< a new answer, committed
  duplicate_same_answer,  ///< this trial was answered with the same answer before: nothing changed
  conflicting_answer,     ///< this trial was answered differently before: refused, nothing changed
};

/// Counts for an admin page.
struct Progress {
  std::int64_t participants = 0;
  std::int64_t votes = 0;
};

/// Whether opening may create the database.
enum class OpenMode {
  create_if_missing,  ///< a missing (or empty) file becomes a new database of this study
  existing,           ///< the file must already be this study's database
};

/// Whether a new participant has consented already (the study page asks before it creates one).
enum class Consent {
  not_yet,  ///< record_consent() later
  given,    ///< recorded with the participant
};

/// "recorded", "duplicate_same_answer" or "conflicting_answer".
const char* to_string(VoteOutcome outcome) noexcept;

class Store {
 public:
  static constexpr int kSchemaVersion = 1;                 ///< meta.schema_version
  static constexpr std::size_t kMaxCommentCharacters = 2000;
  static constexpr int kBusyTimeoutMs = 10000;              ///< wait for another writer's lock

  /// Opens (or, with create_if_missing, creates) the database at `path` for the study `study_id`
  /// (STUDY.json's id; not empty). Sets WAL, synchronous = FULL, foreign keys and the busy
  /// timeout. A new database gets the schema and its meta rows in one transaction. Throws
  /// InputError naming `path` when it cannot be opened, is not an SQLite database, is not a
  /// keypose study database, has another schema version, or belongs to another study.
  Store(const std::filesystem::path& path, std::string_view study_id,
        OpenMode mode = OpenMode::create_if_missing);
  ~Store();
  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// The study id stored in an existing database (without opening it as a Store). Throws
  /// InputError naming `path` when it is missing or not a keypose study database.
  static std::string study_id_of(const std::filesystem::path& path);

  const std::filesystem::path& path() const noexcept;
  const std::string& study_id() const noexcept;

  /// A new participant of this study: a fresh random token and the next number (0 for the
  /// first), chosen and inserted in one transaction (so concurrent arrivals get distinct,
  /// consecutive numbers). With Consent::given, the consent is recorded (at the creation time)
  /// in the same transaction.
  Participant add_participant(Consent consent = Consent::not_yet);

  /// The participant with this token, if any.
  std::optional<Participant> find_participant(std::string_view token) const;

  /// Records the participant's consent (now) unless already recorded; returns the participant.
  /// Throws InputError for an unknown token.
  Participant record_consent(std::string_view token);

  /// Records one answer in one transaction. Idempotent per (token, trial): the same answer
  /// again (dance, conditions, choice, confidence and comment equal; the time may differ) is
  /// duplicate_same_answer, a different one conflicting_answer; neither changes the stored
  /// vote. Throws InputError (naming the database, the trial and the field) for an unknown
  /// token, a negative trial, an empty dance or condition, equal conditions, a choice other
  /// than "A"/"B", a chosen_condition that disagrees with the choice, a confidence outside
  /// 1 … 5, or a comment that is not UTF-8 or longer than kMaxCommentCharacters.
  VoteOutcome record_vote(const Vote& vote);

  /// The participant's votes, by trial. Empty for an unknown token.
  std::vector<Vote> votes_of(std::string_view token) const;

  /// Every vote, by participant number then trial.
  std::vector<Vote> all_votes() const;

  /// Every participant, by number.
  std::vector<Participant> participants() const;

  Progress progress() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace keypose::study
