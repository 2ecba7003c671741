// The vote store over SQLite (docs/study.md, "The vote store"). One connection per Store, its
// calls serialised by a mutex; every write is one BEGIN IMMEDIATE … COMMIT transaction, durable
// when it returns (WAL + synchronous = FULL).
#include "keypose/study/store.hpp"

#include <sqlite3.h>

#include <array>
#include <cassert>
#include <chrono>
#include <cstring>
#include <ctime>
#include <mutex>
#include <utility>

#include "keypose/error.hpp"
#include "study/token_internal.hpp"

namespace keypose::study {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE participants(
  token TEXT PRIMARY KEY,
  number INTEGER UNIQUE NOT NULL,
  study_id TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  consented_utc TEXT);
CREATE TABLE votes(
  token TEXT NOT NULL REFERENCES participants(token),
  trial INTEGER NOT NULL CHECK (trial >= 0),
  dance_id TEXT NOT NULL,
  condition_a TEXT NOT NULL,
  condition_b TEXT NOT NULL,
  choice TEXT NOT NULL CHECK (choice IN ('A', 'B')),
  chosen_condition TEXT NOT NULL,
  confidence INTEGER CHECK (confidence BETWEEN 1 AND 5),
  comment TEXT CHECK (length(comment) <= 2000),
  answered_utc TEXT NOT NULL,
  PRIMARY KEY (token, trial));
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT);
)sql";

constexpr const char* kVoteColumns =
    "v.token, v.trial, v.dance_id, v.condition_a, v.condition_b, v.choice, v.chosen_condition, "
    "v.confidence, v.comment, v.answered_utc, p.number";

/// The current time, "YYYY-MM-DDTHH:MM:SSZ".
std::string now_utc() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  const std::size_t n = std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return {buf.data(), n};
}

/// The number of code points of `text` if it is valid UTF-8 without NUL (shortest forms, no
/// surrogates, ≤ U+10FFFF); nullopt otherwise.
std::optional<std::size_t> utf8_length(std::string_view text) {
  std::size_t count = 0;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    std::size_t extra = 0;
    std::uint32_t cp = 0;
    if (c == 0) return std::nullopt;
    if (c < 0x80) {
      cp = c;
    } else if ((c & 0xE0U) == 0xC0U) {
      extra = 1;
      cp = c & 0x1FU;
    } else if ((c & 0xF0U) == 0xE0U) {
      extra = 2;
      cp = c & 0x0FU;
    } else if ((c & 0xF8U) == 0xF0U) {
      extra = 3;
      cp = c & 0x07U;
    } else {
      return std::nullopt;
    }
    if (extra > text.size() - i - 1) return std::nullopt;  // cut short
    for (std::size_t j = 1; j <= extra; ++j) {
      const auto cc = static_cast<unsigned char>(text[i + j]);
      if ((cc & 0xC0U) != 0x80U) return std::nullopt;
      cp = (cp << 6U) | (cc & 0x3FU);
    }
    static constexpr std::array<std::uint32_t, 4> kMin = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return std::nullopt;
    i += extra + 1;
    ++count;
  }
  return count;
}

/// A prepared statement, finalised when it dies.
class Statement {
 public:
  Statement(sqlite3* db, const fs::path& path, const char* sql) : db_(db), path_(path) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail("preparing a query");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&&) = delete;
  Statement& operator=(Statement&&) = delete;

  void bind(int i, std::string_view text) {
    check(sqlite3_bind_text(stmt_, i, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT));
  }
  void bind(int i, std::int64_t value) { check(sqlite3_bind_int64(stmt_, i, value)); }
  void bind_null(int i) { check(sqlite3_bind_null(stmt_, i)); }

  /// Steps once: true for a row, false when done. Throws on an error.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("executing a query");
  }

  /// Column i as text. Everything keypose stores is UTF-8 (record_vote checks it); text that is
  /// not was written by something else, and is refused rather than passed on to the JSON, CSV
  /// and tables made from it.
  std::string text(int i) const {
    const auto* p = sqlite3_column_text(stmt_, i);
    if (p == nullptr) return {};
    std::string t(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i)));
    if (!utf8_length(t)) {
      const char* column = sqlite3_column_name(stmt_, i);
      throw InputError(path_.string() + ": column " + (column != nullptr ? column : "?") +
                       " holds text that is not valid UTF-8 (or holds a NUL): not written by keypose");
    }
    return t;
  }
  std::optional<std::string> optional_text(int i) const {
    if (sqlite3_column_type(stmt_, i) == SQLITE_NULL) return std::nullopt;
    return text(i);
  }
  std::int64_t int64(int i) const { return sqlite3_column_int64(stmt_, i); }
  bool is_null(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
  const fs::path& path() const { return path_; }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail("binding a query parameter");
  }
  [[noreturn]] void fail(const char* what) const {
    throw StoreError(path_.string() + ": " + what + ": " + sqlite3_errmsg(db_),
                     sqlite3_extended_errcode(db_));
  }

  sqlite3* db_;
  const fs::path& path_;
  sqlite3_stmt* stmt_ = nullptr;
};

/// Runs SQL without results (possibly several statements).
void exec(sqlite3* db, const fs::path& path, const char* sql, const char* what) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    std::string text = message != nullptr ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
    throw StoreError(path.string() + ": " + what + ": " + text, sqlite3_extended_errcode(db));
  }
}

/// BEGIN IMMEDIATE (the write lock up front, waiting up to the busy timeout) … commit(); rolled
/// back when left without commit().
class Transaction {
 public:
  Transaction(sqlite3* db, const fs::path& path) : db_(db), path_(path) {
    exec(db_, path_, "BEGIN IMMEDIATE", "starting a transaction");
  }
  ~Transaction() {
    if (open_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  Transaction(Transaction&&) = delete;
  Transaction& operator=(Transaction&&) = delete;
  void commit() {
    exec(db_, path_, "COMMIT", "committing");
    open_ = false;
  }

 private:
  sqlite3* db_;
  const fs::path& path_;
  bool open_ = true;
};

/// An open connection, closed when it dies.
struct Connection {
  sqlite3* db = nullptr;
  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Connection(Connection&&) = delete;
  Connection& operator=(Connection&&) = delete;
  ~Connection() { sqlite3_close(db); }
};

/// Opens `path` (the file must exist unless `create`) with the busy timeout and extended error
/// codes.
void open_connection(Connection& c, const fs::path& path, bool create) {
  std::error_code ec;
  if (!create && !fs::exists(path, ec)) {
    throw InputError(path.string() + ": no such vote database");
  }
  const int flags = SQLITE_OPEN_READWRITE | (create ? SQLITE_OPEN_CREATE : 0) | SQLITE_OPEN_NOMUTEX;
  if (sqlite3_open_v2(path.c_str(), &c.db, flags, nullptr) != SQLITE_OK) {
    throw InputError(path.string() + ": cannot open the vote database: " +
                     (c.db != nullptr ? sqlite3_errmsg(c.db) : "out of memory"));
  }
  sqlite3_extended_result_codes(c.db, 1);
  sqlite3_busy_timeout(c.db, Store::kBusyTimeoutMs);
}

/// The value of meta[key], or nullopt.
std::optional<std::string> meta_value(sqlite3* db, const fs::path& path, const char* key) {
  Statement s(db, path, "SELECT value FROM meta WHERE key = ?");
  s.bind(1, std::string_view(key));
  if (!s.step()) return std::nullopt;
  return s.optional_text(0);
}

/// Whether the database has a table `name`.
bool has_table(sqlite3* db, const fs::path& path, const char* name) {
  Statement s(db, path, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = ?");
  s.bind(1, std::string_view(name));
  s.step();
  return s.int64(0) > 0;
}

/// Checks that an opened database is a keypose study database of the current schema version
/// and returns its study id.
std::string checked_study_id(sqlite3* db, const fs::path& path) {
  if (!has_table(db, path, "meta")) {
    throw InputError(path.string() + ": not a keypose study database (it has no meta table)");
  }
  const auto version = meta_value(db, path, "schema_version");
  if (!version) {
    throw InputError(path.string() + ": not a keypose study database (no schema_version in meta)");
  }
  if (*version != std::to_string(Store::kSchemaVersion)) {
    throw InputError(path.string() + ": vote database schema version " + *version +
                     ", this keypose reads version " + std::to_string(Store::kSchemaVersion));
  }
  auto id = meta_value(db, path, "study_id");
  if (!id || id->empty()) {
    throw InputError(path.string() + ": not a keypose study database (no study_id in meta)");
  }
  return *id;
}

/// A token or a name for a message: user-supplied, so cut short.
std::string quoted_token(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string t(token.substr(0, kMax));
  if (token.size() > kMax) t += "…";
  return "'" + t + "'";
}

Participant read_participant(const Statement& s) {
  Participant p;
  p.token = s.text(0);
  p.number = s.int64(1);
  p.created_utc = s.text(2);
  p.consented_utc = s.optional_text(3);
  return p;
}

Vote read_vote(const Statement& s) {
  Vote v;
  v.token = s.text(0);
  v.trial = s.int64(1);
  v.dance_id = s.text(2);
  v.condition_a = s.text(3);
  v.condition_b = s.text(4);
  v.choice = s.text(5);
  v.chosen_condition = s.text(6);
  if (!s.is_null(7)) v.confidence = static_cast<int>(s.int64(7));
  v.comment = s.optional_text(8);
  v.answered_utc = s.text(9);
  v.participant_number = s.int64(10);
  // The server stores the study's two conditions, different and named; a vote on anything else
  // cannot be counted (results would compare a condition with itself or with no name).
  if (v.condition_a.empty() || v.condition_b.empty() || v.condition_a == v.condition_b) {
    throw InputError(s.path().string() + ": the vote of participant " +
                     std::to_string(v.participant_number) + ", trial " + std::to_string(v.trial) +
                     ": conditions " + quoted_token(v.condition_a) + " and " +
                     quoted_token(v.condition_b) + ": expected two different names");
  }
  return v;
}

}  // namespace

bool StoreError::busy() const noexcept {
  const int primary = sqlite_code_ & 0xFF;
  return primary == SQLITE_BUSY || primary == SQLITE_LOCKED;
}

const char* to_string(VoteOutcome outcome) noexcept {
  switch (outcome) {
    case VoteOutcome::recorded: return "recorded";
    case VoteOutcome::duplicate_same_answer: return "duplicate_same_answer";
    case VoteOutcome::conflicting_answer: return "conflicting_answer";
  }
  return "?";
}

struct Store::Impl {
  fs::path path;
  std::string study_id;
  Connection connection;
  mutable std::mutex mutex;

  sqlite3* db() const { return connection.db; }

  /// "<db>: vote for trial T: " — the start of a message about a vote.
  std::string vote_context(const Vote& v) const {
    return path.string() + ": vote for trial " + std::to_string(v.trial) + " of participant " +
           quoted_token(v.token) + ": ";
  }

  /// Checks a vote's fields and completes it (chosen_condition, answered_utc, empty comment).
  Vote validated(const Vote& in) const {
    Vote v = in;
    const auto bad = [&](const std::string& what) { return InputError(vote_context(in) + what); };
    if (v.trial < 0) throw bad("the trial must be ≥ 0");
    const auto check_text = [&](const char* field, const std::string& value) {
      if (value.empty()) throw bad(std::string(field) + " is empty");
      if (!utf8_length(value)) throw bad(std::string(field) + " is not valid UTF-8 text");
    };
    check_text("the token", v.token);
    check_text("dance_id", v.dance_id);
    check_text("condition_a", v.condition_a);
    check_text("condition_b", v.condition_b);
    if (v.condition_a == v.condition_b) {
      throw bad("condition_a and condition_b are both '" + v.condition_a + "'");
    }
    if (v.choice != "A" && v.choice != "B") {
      throw bad("the choice must be \"A\" or \"B\", got \"" + v.choice.substr(0, 20) + "\"");
    }
    const std::string& chosen = v.choice == "A" ? v.condition_a : v.condition_b;
    if (v.chosen_condition.empty()) {
      v.chosen_condition = chosen;
    } else if (v.chosen_condition != chosen) {
      throw bad("chosen_condition '" + v.chosen_condition + "' is not the condition of side " +
                v.choice + " ('" + chosen + "')");
    }
    if (v.confidence && (*v.confidence < 1 || *v.confidence > 5)) {
      throw bad("the confidence must be 1 … 5, got " + std::to_string(*v.confidence));
    }
    if (v.comment) {
      if (v.comment->empty()) {
        v.comment.reset();
      } else {
        const auto length = utf8_length(*v.comment);
        if (!length) throw bad("the comment is not valid UTF-8 text");
        if (*length > kMaxCommentCharacters) {
          throw bad("the comment has " + std::to_string(*length) + " characters, at most " +
                    std::to_string(kMaxCommentCharacters) + " are allowed");
        }
      }
    }
    if (v.answered_utc.empty()) {
      v.answered_utc = now_utc();
    } else if (!utf8_length(v.answered_utc)) {
      throw bad("answered_utc is not valid UTF-8 text");
    }
    return v;
  }
};

Store::Store(const fs::path& path, std::string_view study_id, OpenMode mode)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.study_id = std::string(study_id);
  if (study_id.empty() || !utf8_length(study_id)) {
    throw InputError(path.string() + ": the study id is empty or not UTF-8 text");
  }
  const bool create = mode == OpenMode::create_if_missing;
  open_connection(m.connection, path, create);
  sqlite3* db = m.db();
  // journal_mode is the first statement that reads the file: a file that is not SQLite fails here.
  {
    sqlite3_stmt* raw = nullptr;
    int rc = sqlite3_prepare_v2(db, "PRAGMA journal_mode = WAL", -1, &raw, nullptr);
    std::string journal;
    if (rc == SQLITE_OK) {
      rc = sqlite3_step(raw);
      if (rc == SQLITE_ROW) {
        const auto* text = sqlite3_column_text(raw, 0);
        journal = text != nullptr ? reinterpret_cast<const char*>(text) : "";
        rc = SQLITE_OK;
      }
    }
    const std::string message = sqlite3_errmsg(db);
    sqlite3_finalize(raw);
    if (rc != SQLITE_OK) {
      throw InputError(path.string() + ": cannot read the vote database: " + message);
    }
    if (journal != "wal") {
      throw InputError(path.string() + ": cannot switch the vote database to WAL journal mode (" +
                       journal + ")");
    }
  }
  exec(db, path, "PRAGMA synchronous = FULL", "setting synchronous = FULL");
  exec(db, path, "PRAGMA foreign_keys = ON", "enabling foreign keys");

  Transaction tx(db, path);
  if (!has_table(db, path, "meta")) {
    Statement count(db, path, "SELECT count(*) FROM sqlite_master");
    count.step();
    if (count.int64(0) > 0) {
      throw InputError(path.string() + ": not a keypose study database (it has no meta table)");
    }
    if (!create) {
      throw InputError(path.string() + ": not a keypose study database (it is empty)");
    }
    exec(db, path, kSchema, "creating the vote database");
    Statement insert(db, path, "INSERT INTO meta(key, value) VALUES (?, ?), (?, ?), (?, ?)");
    insert.bind(1, std::string_view("schema_version"));
    insert.bind(2, std::string_view(std::to_string(kSchemaVersion)));
    insert.bind(3, std::string_view("study_id"));
    insert.bind(4, study_id);
    insert.bind(5, std::string_view("created_utc"));
    insert.bind(6, std::string_view(now_utc()));
    insert.step();
  }
  const std::string stored = checked_study_id(db, path);
  if (stored != m.study_id) {
    throw InputError(path.string() + ": this vote database belongs to study " + stored +
                     ", not to study " + m.study_id);
  }
  tx.commit();
}

Store::~Store() = default;
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;

std::string Store::study_id_of(const fs::path& path) {
  Connection c;
  open_connection(c, path, false);
  return checked_study_id(c.db, path);
}

const fs::path& Store::path() const noexcept { return impl_->path; }
const std::string& Store::study_id() const noexcept { return impl_->study_id; }

Participant Store::add_participant(Consent consent) {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db();
  const fs::path& path = impl_->path;
  Participant p;
  p.token = detail::random_token();
  p.created_utc = now_utc();
  if (consent == Consent::given) p.consented_utc = p.created_utc;
  Transaction tx(db, path);
  {
    Statement next(db, path, "SELECT COALESCE(MAX(number) + 1, 0) FROM participants");
    next.step();
    p.number = next.int64(0);
  }
  Statement insert(db, path,
                   "INSERT INTO participants(token, number, study_id, created_utc, consented_utc) "
                   "VALUES (?, ?, ?, ?, ?)");
  insert.bind(1, std::string_view(p.token));
  insert.bind(2, p.number);
  insert.bind(3, std::string_view(impl_->study_id));
  insert.bind(4, std::string_view(p.created_utc));
  if (p.consented_utc) {
    insert.bind(5, std::string_view(*p.consented_utc));
  } else {
    insert.bind_null(5);
  }
  insert.step();
  tx.commit();
  return p;
}

std::optional<Participant> Store::find_participant(std::string_view token) const {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db(), impl_->path,
              "SELECT token, number, created_utc, consented_utc FROM participants WHERE token = ?");
  s.bind(1, token);
  if (!s.step()) return std::nullopt;
  return read_participant(s);
}

Participant Store::record_consent(std::string_view token) {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db();
  const fs::path& path = impl_->path;
  Transaction tx(db, path);
  {
    Statement u(db, path,
                "UPDATE participants SET consented_utc = ? WHERE token = ? AND consented_utc IS NULL");
    u.bind(1, std::string_view(now_utc()));
    u.bind(2, token);
    u.step();
  }
  Statement s(db, path,
              "SELECT token, number, created_utc, consented_utc FROM participants WHERE token = ?");
  s.bind(1, token);
  if (!s.step()) {
    throw InputError(path.string() + ": consent of an unknown participant token " +
                     quoted_token(token));
  }
  Participant p = read_participant(s);
  tx.commit();
  return p;
}

VoteOutcome Store::record_vote(const Vote& vote) {
  assert(impl_ && "use of a moved-from Store");
  const Vote v = impl_->validated(vote);
  const std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db();
  const fs::path& path = impl_->path;
  Transaction tx(db, path);
  {
    Statement who(db, path, "SELECT number FROM participants WHERE token = ?");
    who.bind(1, std::string_view(v.token));
    if (!who.step()) throw InputError(impl_->vote_context(v) + "unknown participant token");
  }
  {
    Statement old(db, path,
                  "SELECT dance_id, condition_a, condition_b, choice, confidence, comment "
                  "FROM votes WHERE token = ? AND trial = ?");
    old.bind(1, std::string_view(v.token));
    old.bind(2, v.trial);
    if (old.step()) {
      // 0 stands for "none": a valid confidence is 1 … 5.
      const std::int64_t old_confidence = old.is_null(4) ? 0 : old.int64(4);
      const std::int64_t new_confidence = v.confidence.value_or(0);
      const bool same = old.text(0) == v.dance_id && old.text(1) == v.condition_a &&
                        old.text(2) == v.condition_b && old.text(3) == v.choice &&
                        old_confidence == new_confidence && old.optional_text(5) == v.comment;
      return same ? VoteOutcome::duplicate_same_answer : VoteOutcome::conflicting_answer;
    }
  }
  Statement insert(db, path,
                   "INSERT INTO votes(token, trial, dance_id, condition_a, condition_b, choice, "
                   "chosen_condition, confidence, comment, answered_utc) "
                   "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  insert.bind(1, std::string_view(v.token));
  insert.bind(2, v.trial);
  insert.bind(3, std::string_view(v.dance_id));
  insert.bind(4, std::string_view(v.condition_a));
  insert.bind(5, std::string_view(v.condition_b));
  insert.bind(6, std::string_view(v.choice));
  insert.bind(7, std::string_view(v.chosen_condition));
  if (v.confidence) {
    insert.bind(8, static_cast<std::int64_t>(*v.confidence));
  } else {
    insert.bind_null(8);
  }
  if (v.comment) {
    insert.bind(9, std::string_view(*v.comment));
  } else {
    insert.bind_null(9);
  }
  insert.bind(10, std::string_view(v.answered_utc));
  insert.step();
  tx.commit();
  return VoteOutcome::recorded;
}

std::vector<Vote> Store::votes_of(std::string_view token) const {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  const std::string sql = std::string("SELECT ") + kVoteColumns +
                          " FROM votes v JOIN participants p ON p.token = v.token "
                          "WHERE v.token = ? ORDER BY v.trial";
  Statement s(impl_->db(), impl_->path, sql.c_str());
  s.bind(1, token);
  std::vector<Vote> votes;
  while (s.step()) votes.push_back(read_vote(s));
  return votes;
}

std::vector<Vote> Store::all_votes() const {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  const std::string sql = std::string("SELECT ") + kVoteColumns +
                          " FROM votes v JOIN participants p ON p.token = v.token "
                          "ORDER BY p.number, v.trial";
  Statement s(impl_->db(), impl_->path, sql.c_str());
  std::vector<Vote> votes;
  while (s.step()) votes.push_back(read_vote(s));
  return votes;
}

std::vector<Participant> Store::participants() const {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db(), impl_->path,
              "SELECT token, number, created_utc, consented_utc FROM participants ORDER BY number");
  std::vector<Participant> result;
  while (s.step()) result.push_back(read_participant(s));
  return result;
}

Progress Store::progress() const {
  assert(impl_ && "use of a moved-from Store");
  const std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db(), impl_->path,
              "SELECT (SELECT count(*) FROM participants), (SELECT count(*) FROM votes)");
  s.step();
  return {s.int64(0), s.int64(1)};
}

}  // namespace keypose::study
