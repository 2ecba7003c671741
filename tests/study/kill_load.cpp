// The study server's reliability under load and SIGKILL (docs/study.md, "Reliability"): many
// participants answer a study concurrently on loopback while `keypose study serve` is killed with
// SIGKILL and restarted, again and again; at the end every vote the server acknowledged must be
// in the database, and every stored vote must be the answer its participant sent.
//
// Usage: keypose_study_kill_load --cli KEYPOSE --study STUDY.json --db VOTES.sqlite
//          [--participants 60] [--kills 5] [--max-seconds 120] [--seed 1]
//
// Each of --participants threads is one participant at a time, as the page is: GET /api/trial,
// then POST /api/vote of that trial (with the ids of the tracks it was given under A and B), until
// the study is done; then the next participant. When a
// request finds no server (killed), the thread waits for the new one and asks for its trial
// again, as a reload of the page does. A vote cut by the kill may have been stored before the
// answer was lost: the server then shows the next trial, or answers "duplicate" to the same vote
// sent again; both are counted. The killer lets each server live 150 … 600 ms (seeded), kills
// it, restarts it on a new port, --kills times; the load goes on 500 ms after the last restart,
// then every thread finishes its participant. The run is bounded by --max-seconds.
//
// Prints the figures (participants, kills, downtime, votes acknowledged and stored, latencies)
// and exits 0 when no acknowledged vote is missing and no stored vote differs from what was
// sent; 1 otherwise; 2 on bad usage.
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"

namespace {

using Json = nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string cli;
  std::string study;
  std::string db;
  int participants = 60;
  int kills = 5;
  double max_seconds = 120;
  std::uint64_t seed = 1;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "keypose_study_kill_load: %s\n"
               "usage: keypose_study_kill_load --cli KEYPOSE --study STUDY.json --db VOTES.sqlite "
               "[--participants N ≥ 1] [--kills K ≥ 1] [--max-seconds S] [--seed N]\n",
               why.c_str());
  std::exit(2);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage(flag + ": expected a value");
    const std::string value = argv[++i];
    try {
      if (flag == "--cli") {
        o.cli = value;
      } else if (flag == "--study") {
        o.study = value;
      } else if (flag == "--db") {
        o.db = value;
      } else if (flag == "--participants") {
        o.participants = std::stoi(value);
      } else if (flag == "--kills") {
        o.kills = std::stoi(value);
      } else if (flag == "--max-seconds") {
        o.max_seconds = std::stod(value);
      } else if (flag == "--seed") {
        o.seed = std::stoull(value);
      } else {
        usage("unknown option " + flag);
      }
    } catch (const std::logic_error&) {
      usage(flag + ": not a number: " + value);
    }
  }
  if (o.cli.empty() || o.study.empty() || o.db.empty())
    usage("--cli, --study and --db are required");
  if (o.participants < 1 || o.participants > 1000) usage("--participants: expected 1 … 1000");
  if (o.kills < 1) usage("--kills: expected at least 1");
  if (!(o.max_seconds > 0)) usage("--max-seconds: expected a positive number");
  return o;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// `keypose study serve STUDY --db DB --port 0` in a child process; its port read from what it
// prints.
struct ServerProcess {
  pid_t pid = -1;
  int port = -1;
};

ServerProcess start_server(const Options& o) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  ServerProcess s;
  s.pid = ::fork();
  if (s.pid < 0) throw std::runtime_error("fork failed");
  if (s.pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl(o.cli.c_str(), o.cli.c_str(), "study", "serve", o.study.c_str(), "--db", o.db.c_str(),
            "--port", "0", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[512];
  // The address line comes first, the admin line after it: read until the admin line is whole.
  for (;;) {
    const auto admin = out.find("admin");
    if (admin != std::string::npos && out.find('\n', admin) != std::string::npos) break;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);  // the server ignores SIGPIPE: its later lines are dropped
  const auto at = out.find("http://127.0.0.1:");
  if (at == std::string::npos) {
    ::kill(s.pid, SIGKILL);
    ::waitpid(s.pid, nullptr, 0);
    throw std::runtime_error("the server did not start:\n" + out);
  }
  s.port = std::stoi(out.substr(at + 17));
  return s;
}

// The answer participant `token` gives to trial `index`: a function of both, so that a vote
// stored without its acknowledgement can still be checked against what was sent.
std::string choice_of(const std::string& token, std::int64_t index) {
  return (std::hash<std::string>{}(token) + static_cast<std::size_t>(index)) % 2 == 0 ? "A" : "B";
}

struct Acked {
  std::string token;
  std::int64_t trial = 0;
  std::string choice;
  bool duplicate = false;  ///< acknowledged as "duplicate": stored before a kill, sent again
};

struct Shared {
  const Options& options;
  std::atomic<int> port{-1};
  std::atomic<bool> stop{false};
  std::atomic<bool> deadline_passed{false};
  std::mutex mutex;
  std::vector<Acked> acked;
  std::set<std::string> tokens;  ///< every token a participant received
  std::vector<double> latency_ms;
  std::int64_t failed_requests = 0;     ///< requests that found no server or were cut
  std::int64_t stored_without_ack = 0;  ///< the next trial showed up after a vote's answer was lost
  std::int64_t unexpected = 0;          ///< answers that a correct server never gives
  std::string first_unexpected;
  Clock::time_point start = Clock::now();

  explicit Shared(const Options& o) : options(o) {}

  void fail(const std::string& what) {
    const std::lock_guard<std::mutex> lock(mutex);
    if (unexpected++ == 0) first_unexpected = what;
  }
  void failed_request() {
    const std::lock_guard<std::mutex> lock(mutex);
    ++failed_requests;
  }
  bool out_of_time() {
    if (seconds_since(start) > options.max_seconds) deadline_passed = true;
    return deadline_passed.load();
  }
};

// A client of the current server; a new one when the server has moved to another port.
class Connection {
 public:
  explicit Connection(Shared& shared) : shared_(shared) {}
  httplib::Client& get() {
    const int port = shared_.port.load();
    if (!client_ || port != port_) {
      port_ = port;
      client_ = std::make_unique<httplib::Client>("127.0.0.1", port);
      client_->set_connection_timeout(2);
      client_->set_read_timeout(15);
    }
    return *client_;
  }
  // After a failed request: wait a little for the server to come back.
  void lost() {
    shared_.failed_request();
    client_.reset();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

 private:
  Shared& shared_;
  std::unique_ptr<httplib::Client> client_;
  int port_ = -1;
};

// One participant from consent to the end of the study (or the deadline).
void participant(Shared& shared, Connection& c) {
  std::string token;
  while (token.empty()) {
    if (shared.out_of_time()) return;
    const auto r = c.get().Post("/api/participants", R"({"consent": true})", "application/json");
    if (!r) {
      c.lost();  // the participant may exist without us knowing its token: an orphan
      continue;
    }
    if (r->status != 201) return shared.fail("POST /api/participants: " + r->body);
    token = Json::parse(r->body).at("token").get<std::string>();
  }
  {
    const std::lock_guard<std::mutex> lock(shared.mutex);
    shared.tokens.insert(token);
  }
  std::int64_t pending = -1;  // the trial of a vote sent whose answer was lost, if any
  for (;;) {
    if (shared.out_of_time()) return;
    const auto t = c.get().Get(("/api/trial?token=" + token).c_str());
    if (!t) {
      c.lost();
      continue;
    }
    if (t->status != 200)
      return shared.fail("GET /api/trial: " + std::to_string(t->status) + " " + t->body);
    // The trial's place and its tracks' ids and labels: the motion (a megabyte) is skipped.
    const Json trial = Json::parse(t->body, [](int, Json::parse_event_t event, Json& parsed) {
      return !(event == Json::parse_event_t::key && (parsed == "origin" || parsed == "offsets_mm"));
    });
    const bool done = trial.at("done").get<bool>();
    const std::int64_t index = done ? -1 : trial.at("index").get<std::int64_t>();
    if (pending >= 0 && (done || index > pending)) {
      const std::lock_guard<std::mutex> lock(shared.mutex);
      ++shared.stored_without_ack;
    }
    pending = -1;
    if (done) return;
    const std::string choice = choice_of(token, index);
    Json shown = Json::object();
    for (const Json& track : trial.at("player").at("tracks")) {
      if (track.at("label") != "Original")
        shown[track.at("label").get<std::string>()] = track.at("id");
    }
    const Json body = {{"token", token}, {"trial", index}, {"choice", choice}, {"shown", shown}};
    const auto sent = Clock::now();
    const auto v = c.get().Post("/api/vote", body.dump(), "application/json");
    const double ms = seconds_since(sent) * 1000;
    if (!v) {
      pending = index;
      c.lost();
      continue;
    }
    if (v->status != 200)
      return shared.fail("POST /api/vote: " + std::to_string(v->status) + " " + v->body);
    const std::string status = Json::parse(v->body).at("status").get<std::string>();
    if (status != "recorded" && status != "duplicate")
      return shared.fail("POST /api/vote: " + v->body);
    const std::lock_guard<std::mutex> lock(shared.mutex);
    shared.acked.push_back({token, index, choice, status == "duplicate"});
    shared.latency_ms.push_back(ms);
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p / 100 * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

int run(const Options& o) {
  namespace st = keypose::study;
  const st::Study study = st::read_study(o.study);
  Shared shared(o);
  ServerProcess server = start_server(o);
  shared.port = server.port;

  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(o.participants));
  for (int k = 0; k < o.participants; ++k) {
    threads.emplace_back([&shared] {
      Connection c(shared);
      while (!shared.stop.load() && !shared.out_of_time()) participant(shared, c);
    });
  }

  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<int> lifetime_ms(150, 600);
  std::vector<double> downtime_ms;
  int kills = 0;
  for (; kills < o.kills && !shared.out_of_time(); ++kills) {
    std::this_thread::sleep_for(std::chrono::milliseconds(lifetime_ms(rng)));
    const auto killed = Clock::now();
    ::kill(server.pid, SIGKILL);
    int status = 0;
    ::waitpid(server.pid, &status, 0);
    if (!(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)) {
      shared.fail("the server exited before it was killed (status " + std::to_string(status) + ")");
    }
    server = start_server(o);
    shared.port = server.port;
    downtime_ms.push_back(seconds_since(killed) * 1000);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  shared.stop = true;
  for (auto& t : threads) t.join();
  const double wall = seconds_since(shared.start);
  ::kill(server.pid, SIGTERM);
  int status = 0;
  ::waitpid(server.pid, &status, 0);
  const bool clean_stop = WIFEXITED(status) && WEXITSTATUS(status) == 0;

  // The database against what the participants were told.
  const st::Store store(o.db, study.id, st::OpenMode::existing);
  std::map<std::pair<std::string, std::int64_t>, std::string> stored;
  for (const st::Vote& v : store.all_votes()) stored[{v.token, v.trial}] = v.choice;
  std::int64_t missing = 0;
  std::int64_t duplicates = 0;
  for (const Acked& a : shared.acked) {
    const auto it = stored.find({a.token, a.trial});
    if (it == stored.end() || it->second != a.choice) ++missing;
    if (a.duplicate) ++duplicates;
  }
  std::int64_t wrong = 0;
  std::int64_t of_unknown_tokens = 0;
  for (const auto& [key, choice] : stored) {
    if (shared.tokens.count(key.first) == 0) {
      ++of_unknown_tokens;
    } else if (choice != choice_of(key.first, key.second)) {
      ++wrong;
    }
  }
  const std::int64_t participants_in_db = store.progress().participants;
  const auto orphans = participants_in_db - static_cast<std::int64_t>(shared.tokens.size());

  std::printf("load      %d concurrent participants, %zu trials each, on loopback\n",
              o.participants, study.trials_per_participant);
  std::printf(
      "kills     %d SIGKILLs of the server, each restarted; downtime median %.0f ms, max %.0f ms\n",
      kills, percentile(downtime_ms, 50), percentile(downtime_ms, 100));
  std::printf("time      %.1f s in all\n", wall);
  std::printf("people    %zu participants received a token; %" PRId64 " in the database (%" PRId64
              " created when a kill cut the answer)\n",
              shared.tokens.size(), participants_in_db, orphans);
  std::printf("votes     %zu acknowledged (%" PRId64
              " of them \"duplicate\": stored before a kill, sent again), "
              "%zu in the database, %.0f acknowledged per second\n",
              shared.acked.size(), duplicates, stored.size(),
              static_cast<double>(shared.acked.size()) / wall);
  std::printf("cut       %" PRId64 " requests found no server or were cut; %" PRId64
              " votes stored whose answer the kill lost\n",
              shared.failed_requests, shared.stored_without_ack);
  std::printf("latency   acknowledged votes: median %.1f ms, p99 %.1f ms, max %.1f ms\n",
              percentile(shared.latency_ms, 50), percentile(shared.latency_ms, 99),
              percentile(shared.latency_ms, 100));
  std::printf("lost      %" PRId64 " acknowledged votes missing or different in the database\n",
              missing);
  std::printf("wrong     %" PRId64 " stored votes differ from what was sent; %" PRId64
              " belong to no participant of the run\n",
              wrong, of_unknown_tokens);

  bool ok = true;
  auto require = [&ok](bool condition, const std::string& what) {
    if (!condition) {
      std::printf("FAIL: %s\n", what.c_str());
      ok = false;
    }
  };
  require(missing == 0, "acknowledged votes are missing from the database");
  require(wrong == 0 && of_unknown_tokens == 0, "the database holds votes nobody sent");
  require(shared.unexpected == 0, std::to_string(shared.unexpected) +
                                      " unexpected answers; the first: " + shared.first_unexpected);
  require(!shared.deadline_passed, "the run did not finish within --max-seconds");
  require(kills == o.kills, "fewer kills than asked");
  require(clean_stop, "the last server did not stop cleanly on SIGTERM");
  require(!shared.acked.empty(), "no vote was acknowledged");
  if (ok) std::printf("PASS: every acknowledged vote survived %d SIGKILLs under load\n", kills);
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "keypose_study_kill_load: %s\n", e.what());
    return 1;
  }
}
