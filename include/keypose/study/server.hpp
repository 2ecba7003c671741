// `keypose study serve`: the perceptual study over HTTP (docs/study.md, "Serving the study").
//
//   STUDY.json ─► read_study ─► Study ─┐
//   votes.sqlite ─► Store ─────────────┴─► Server ─► consent page, trials (the report's player,
//                                                     blind A | original | B), votes, admin page
//
// The server reads every player file and song of the study once, at construction, and serves
// only those (by dance id: no path from a request ever reaches the file system). A trial's player
// data is locked (the page's player cannot reorder or relabel it) and has its tracks labelled "A",
// "Original", "B", with ids of the trial's own (trial_track_id): the condition ids are never sent
// to a participant. A vote names the ids the page drew under A and B and is refused (409) when they
// are not the trial's. Every vote is committed (Store::record_vote) before the answer is sent.
//
// Threads: start() listens on a background thread pool; stop() (or the destructor) closes the
// socket, lets requests in flight finish and joins. The Store must outlive the Server.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "keypose/study/store.hpp"
#include "keypose/study/study.hpp"

namespace keypose::study {

/// Options of `keypose study serve`.
struct ServeOptions {
  std::string host = "127.0.0.1";  ///< address to bind; loopback unless told otherwise
  int port = 8080;                 ///< [0, 65535]; 0 = any free port (Server::port() tells which)
  /// The admin page's token (/admin?token=…). Empty = a random one (32 hex digits), drawn at
  /// construction; Server::admin_token() tells it. At least 16 characters when given.
  std::string admin_token;
  std::size_t max_body_bytes =
      std::size_t{64} * 1024;  ///< larger request bodies are refused with 413
  std::size_t threads = 64;    ///< worker threads (each keep-alive connection holds one)
  /// Where the server reports its own failures (a database error behind a 500 or 503: the full
  /// message, naming the database; participants get a short one). Empty = standard error. Called
  /// from worker threads, one call at a time.
  std::function<void(const std::string&)> log;
  /// Throws OptionError naming the option and its allowed range.
  void validate() const;
};

class Server {
 public:
  /// Loads the study's player files and songs (InputError naming a file that cannot be read or
  /// is not PlayerData with the original and both conditions). Does not listen yet.
  Server(const Study& study, Store& store, ServeOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds (InputError naming host and port when it cannot) and serves on background threads.
  void start();
  /// Stops listening, waits for requests in flight, joins. Idempotent.
  void stop();
  /// Answers one HTTP/1.1 request given as its bytes (request line, headers, body) in this process,
  /// without a socket, exactly as a connection is answered (limits, routes, error pages), and
  /// returns the response's bytes (status line, headers, body); "" when the request line cannot
  /// be read at all. Works whether or not start() was called; safe to call from several threads
  /// like served requests. For tests and the fuzzer (fuzz/server_fuzz.cpp).
  std::string respond(std::string_view request);
  /// The port bound (after start()); the actual one when ServeOptions::port was 0.
  int port() const noexcept;
  const std::string& admin_token() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The id of the track that trial `trial` (0 … T−1) of the participant with `token` shows under
/// the label `label` ('A' or 'B'; std::invalid_argument otherwise) in its player data: "t" and 16
/// hex digits, a function of these three only — never of the condition behind the label, so it
/// tells nothing of it — that differs between the two labels and, but for a 2^-64 chance, between
/// trials and participants, and is the same after a restart. A vote's `shown` must name these ids
/// (docs/study.md, "Votes").
std::string trial_track_id(std::string_view token, std::int64_t trial, char label);

/// Serves until `*stop` becomes true (polled every 100 ms; set it from a signal handler), then
/// shuts down gracefully. `on_started` (may be null) is called once listening, with the server.
void serve(const Study& study, Store& store, const ServeOptions& options,
           const std::atomic<bool>* stop, void (*on_started)(const Server&) = nullptr);

}  // namespace keypose::study
