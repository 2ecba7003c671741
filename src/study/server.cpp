// `keypose study serve` (docs/study.md, "Serving the study"): cpp-httplib routes over the Store.
#include "keypose/study/server.hpp"

#include <httplib.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "core/markup_internal.hpp"
#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"
#include "report/assets_internal.hpp"
#include "study/random_internal.hpp"
#include "study/token_internal.hpp"

namespace keypose::study {
namespace {

using Json = nlohmann::json;

constexpr const char* kCookieName = "kp_token";
constexpr std::size_t kTokenHexDigits = 32;
constexpr std::size_t kMinAdminTokenCharacters = 16;

bool looks_like_token(std::string_view t) {
  if (t.size() != kTokenHexDigits) return false;
  for (const char c : t) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

// Compares without an early exit, so that timing tells nothing of the admin token.
bool same_secret(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0U : 1U;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned>(static_cast<unsigned char>(a[i]) ^
                                  static_cast<unsigned char>(b.empty() ? 0 : b[i % b.size()]));
  }
  return diff == 0U;
}

std::string mime_of(const std::string& name) {
  const auto dot = name.rfind('.');
  const std::string ext = dot == std::string::npos ? std::string() : name.substr(dot);
  if (ext == ".mp3") return "audio/mpeg";
  if (ext == ".wav") return "audio/wav";
  if (ext == ".ogg") return "audio/ogg";
  if (ext == ".flac") return "audio/flac";
  if (ext == ".m4a") return "audio/mp4";
  if (ext == ".aiff") return "audio/aiff";
  if (ext == ".webm") return "audio/webm";
  return "application/octet-stream";
}

// The JSON text of a trial's player data up to its audio, with the ids of the tracks under "A"
// and "B" left out: text = parts[0] id(labels[0]) parts[1] id(labels[1]) … parts[n], each id a
// quoted trial_track_id. Built once per dance and side order; per request only the ids (and the
// song's token) are spliced in.
struct TrialText {
  std::vector<std::string> parts;
  std::vector<char> labels;  // 'A' or 'B', one per gap between parts
};

// The placeholders of the ids while the text is made: '@' is in no base64 text, number or key.
constexpr const char* kIdPlaceholderA = "@A@";
constexpr const char* kIdPlaceholderB = "@B@";

// One dance as served: the player data with only what the page needs, and the song's bytes.
struct DanceMedia {
  // User-provided, so not implicitly noexcept: an empty Json may allocate.
  DanceMedia() {}                      // NOLINT(modernize-use-equals-default)
  Json base;                           // PlayerData without tracks, order and audio
  std::map<std::string, Json> tracks;  // id → {origin, offsets_mm}
  std::optional<Json> audio;           // {offset_s, duration_s?}; src set per request
  std::string audio_text;              // audio's JSON text up to the token in its src
  std::string song_name;               // "<dance id>.<ext>" under /media/, empty without a song
  std::string song_bytes;
  std::string song_mime;
};

// "<dance id>.<ext>": the song's name under /media/.
std::string song_name_of(const Dance& dance) {
  const auto dot = dance.song->rfind('.');
  const auto slash = dance.song->rfind('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return dance.id + (has_ext ? dance.song->substr(dot) : std::string());
}

std::unique_ptr<const DanceMedia> load_dance(const Study& study, const Dance& dance) {
  const std::string path = study_file(study, dance.player);
  const Json player = Json::parse(::keypose::detail::read_file(path, ::keypose::detail::kPlayerFileLimit), nullptr, false);
  if (player.is_discarded() || !player.is_object())
    throw InputError(path + ": not a JSON object (PlayerData)");
  auto owned = std::make_unique<DanceMedia>();
  DanceMedia& m = *owned;
  m.base = Json::object();
  // Not keyposes_s: the keypose times are the method's own output, a cue to where one of the two
  // reconstructions is best (the paper's viewers saw no marks).
  for (const char* key : {"rate_hz", "step", "source_rate_hz", "frames", "points", "bones"}) {
    if (const auto it = player.find(key); it != player.end()) m.base[key] = *it;
  }
  m.base["locked"] = true;  // the player cannot reorder, relabel or blind the views
  const auto tracks = player.find("tracks");
  if (tracks == player.end() || !tracks->is_array())
    throw InputError(path + ": tracks: expected an array");
  for (const Json& t : *tracks) {
    if (!t.is_object() || !t.contains("id") || !t["id"].is_string()) {
      throw InputError(path + ": tracks[]: expected objects with a string id");
    }
    Json kept = Json::object();
    for (const char* key : {"origin", "offsets_mm"}) {
      if (const auto it = t.find(key); it != t.end()) kept[key] = *it;
    }
    m.tracks[t["id"].get<std::string>()] = kept;
  }
  for (const std::string& id :
       {study.conditions[0], study.conditions[1], std::string(kOriginalTrack)}) {
    if (m.tracks.count(id) == 0) throw InputError(path + ": tracks: no track \"" + id + "\"");
  }
  const auto audio = player.find("audio");
  if (audio != player.end() && audio->is_object() && dance.song) {
    Json a = Json::object();
    if (const auto it = audio->find("offset_s"); it != audio->end()) a["offset_s"] = *it;
    if (const auto it = audio->find("duration_s"); it != audio->end()) a["duration_s"] = *it;
    m.audio = a;
    m.song_name = song_name_of(dance);
    m.audio_text = a.dump();  // {…}: "src" goes last, its value open for the token
    m.audio_text.pop_back();
    if (m.audio_text.size() > 1) m.audio_text += ',';
    const std::string name = Json(m.song_name).dump();  // quoted and escaped
    m.audio_text += "\"src\":\"/media/" + name.substr(1, name.size() - 2) + "?token=";
    const std::string song_path = study_file(study, *dance.song);
    m.song_bytes = ::keypose::detail::read_file(song_path, ::keypose::detail::kSongFileLimit);
    m.song_mime = mime_of(m.song_name);
  }
  return owned;
}

// The state of one participant's session, recomputed from the Store on every request (the
// database is the only state: a restart resumes everyone where they were).
struct Session {
  Participant participant;
  std::vector<Trial> trials;
  std::vector<bool> answered;
  std::size_t next = 0;  // first unanswered trial; trials.size() when done
};

// A request's JSON body, discarded (is_discarded()) when it is not JSON or an object holds a key
// twice: RFC 8259 leaves which one counts to the parser, and a vote must mean one thing (nlohmann
// keeps the last: {"choice": "A", "choice": "B"} would be a vote for B).
Json parse_body(const std::string& text) {
  std::vector<std::set<std::string>> open;  // the keys of each object being read
  bool repeated = false;
  Json body = Json::parse(
      text,
      [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
        if (event == Json::parse_event_t::object_start) {
          open.emplace_back();
        } else if (event == Json::parse_event_t::object_end) {
          if (!open.empty()) open.pop_back();
        } else if (event == Json::parse_event_t::key && !open.empty() && parsed.is_string() &&
                   !open.back().insert(parsed.get<std::string>()).second) {
          repeated = true;
        }
        return true;
      },
      false);
  return repeated ? Json(Json::value_t::discarded) : body;
}

void send_json(httplib::Response& res, int status, const Json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(), "application/json; charset=utf-8");
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, status, Json{{"error", message}, {"status", status}});
}

// One request in memory and its response: the connection of Server::respond.
class MemoryStream final : public httplib::Stream {
 public:
  explicit MemoryStream(std::string_view request) : request_(request) {}
  bool is_readable() const override { return position_ < request_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, request_.size() - position_);
    std::copy_n(request_.data() + position_, n, ptr);
    position_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    response_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 0;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 0;
  }
  socket_t socket() const override { return INVALID_SOCKET; }
  std::string take_response() { return std::move(response_); }

 private:
  std::string_view request_;
  std::size_t position_ = 0;
  std::string response_;
};

// httplib's server with one more way in: a request from memory answered into memory by httplib's
// own per-request path (process_request: parsing, limits, routes, error and exception handlers),
// so that Server::respond answers exactly as a connection would be answered.
class HttpServer final : public httplib::Server {
 public:
  std::string respond(std::string_view request) {
    MemoryStream stream(request);
    bool connection_closed = false;
    process_request(stream, /*close_connection=*/true, connection_closed, [](httplib::Request&) {});
    return stream.take_response();
  }
};

std::string cookie_token(const httplib::Request& req) {
  const std::string cookies = req.get_header_value("Cookie");
  std::size_t start = 0;
  while (start < cookies.size()) {
    std::size_t end = cookies.find(';', start);
    if (end == std::string::npos) end = cookies.size();
    std::string_view part(cookies.data() + start, end - start);
    while (!part.empty() && part.front() == ' ') part.remove_prefix(1);
    const std::string prefix = std::string(kCookieName) + "=";
    if (part.substr(0, prefix.size()) == prefix) return std::string(part.substr(prefix.size()));
    start = end + 1;
  }
  return {};
}

}  // namespace

void ServeOptions::validate() const {
  if (host.empty()) throw OptionError("--host: expected an address to bind, got an empty one");
  if (port < 0 || port > 65535)
    throw OptionError("--port: expected 0 … 65535, got " + std::to_string(port));
  if (!admin_token.empty() && admin_token.size() < kMinAdminTokenCharacters) {
    throw OptionError("--admin-token: expected at least " +
                      std::to_string(kMinAdminTokenCharacters) + " characters, got " +
                      std::to_string(admin_token.size()));
  }
  for (const char c : admin_token) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7f)
      throw OptionError("--admin-token: expected printable ASCII without spaces");
  }
  if (max_body_bytes < 1024) throw OptionError("max_body_bytes: expected at least 1024");
  if (threads < 1 || threads > 4096) throw OptionError("threads: expected 1 … 4096");
}

struct Server::Impl {
  const Study& study;
  Store& store;
  ServeOptions options;
  std::vector<std::unique_ptr<const DanceMedia>> media;
  std::map<std::string, std::size_t> dance_by_id;
  std::map<std::string, std::size_t> dance_by_song;
  std::map<std::pair<std::size_t, std::string>, TrialText> blind_text;  // (dance, A) → text
  HttpServer http;
  std::thread thread;
  int bound_port = -1;
  int listen_socket = -1;
  std::mutex log_mutex;

  Impl(const Study& s, Store& st, ServeOptions o) : study(s), store(st), options(std::move(o)) {
    options.validate();
    if (options.admin_token.empty()) options.admin_token = detail::random_token();
    if (store.study_id() != study.id) {
      throw InputError(store.path().string() + ": holds the votes of study " + store.study_id() +
                       ", not of " + study.path + " (study " + study.id + ")");
    }
    for (std::size_t i = 0; i < study.dances.size(); ++i) {
      media.push_back(load_dance(study, study.dances[i]));
      dance_by_id[study.dances[i].id] = i;
      if (!media.back()->song_name.empty()) dance_by_song[media.back()->song_name] = i;
      const auto& [first, second] = study.conditions;
      const std::string path = study_file(study, study.dances[i].player);
      blind_text[{i, first}] = blind_text_of(*media.back(), first, second, path);
      blind_text[{i, second}] = blind_text_of(*media.back(), second, first, path);
    }
    routes();
  }

  std::optional<Session> session(const std::string& token) {
    if (!looks_like_token(token)) return std::nullopt;
    std::optional<Participant> p = store.find_participant(token);
    if (!p) return std::nullopt;
    Session s;
    s.participant = std::move(*p);
    s.trials = assign(study, static_cast<std::size_t>(s.participant.number));
    s.answered.assign(s.trials.size(), false);
    for (const Vote& v : store.votes_of(token)) {
      if (v.trial >= 0 && static_cast<std::size_t>(v.trial) < s.answered.size()) {
        s.answered[static_cast<std::size_t>(v.trial)] = true;
      }
    }
    s.next = s.trials.size();
    for (std::size_t i = 0; i < s.answered.size(); ++i) {
      if (!s.answered[i]) {
        s.next = i;
        break;
      }
    }
    return s;
  }

  // The token of a request: ?token=, else the cookie.
  static std::string request_token(const httplib::Request& req) {
    if (req.has_param("token")) return req.get_param_value("token");
    return cookie_token(req);
  }

  // The trial's player data, blind: tracks labelled "A", "Original", "B" with the ids
  // trial_track_id(token, trial, 'A'), "original", trial_track_id(…, 'B'), never the condition
  // ids. As JSON text: the tracks are most of a trial's bytes (a megabyte for a few minutes of
  // dance), so the text is built once per dance and side order (blind_text) and only the two
  // track ids and the song's address, which carries the participant's token, are spliced in per
  // request.
  std::string blind_player(const Trial& t, const std::string& token) const {
    const DanceMedia& m = *media[t.dance];
    const TrialText& blind = blind_text.at({t.dance, t.condition_a});
    const std::string id_a = trial_track_id(token, static_cast<std::int64_t>(t.index), 'A');
    const std::string id_b = trial_track_id(token, static_cast<std::int64_t>(t.index), 'B');
    std::size_t size = 64 + (m.audio ? m.audio_text.size() + token.size() : 0);
    for (const std::string& part : blind.parts) size += part.size() + id_a.size() + 2;
    std::string text;
    text.reserve(size);
    for (std::size_t i = 0; i < blind.parts.size(); ++i) {
      text += blind.parts[i];
      if (i < blind.labels.size()) {
        text += '"';
        text += blind.labels[i] == 'A' ? id_a : id_b;  // hex digits: nothing to escape
        text += '"';
      }
    }
    text += ",\"audio\":";
    if (m.audio) {
      text += m.audio_text;
      text += token;
      text += "\"}";
    } else {
      text += "null";
    }
    text += '}';
    return text;
  }

  // The text of blind_player without its audio and its closing brace, cut where the ids of the
  // tracks under A and B go.
  static TrialText blind_text_of(const DanceMedia& m, const std::string& condition_a,
                                 const std::string& condition_b, const std::string& path) {
    Json p = m.base;
    Json a = m.tracks.at(condition_a);
    a["id"] = kIdPlaceholderA;
    a["label"] = "A";
    Json o = m.tracks.at(kOriginalTrack);
    o["id"] = "original";
    o["label"] = "Original";
    Json b = m.tracks.at(condition_b);
    b["id"] = kIdPlaceholderB;
    b["label"] = "B";
    p["tracks"] = Json::array({a, o, b});
    p["order"] = Json::array({kIdPlaceholderA, "original", kIdPlaceholderB});
    std::string text = p.dump();  // never "{}": it has tracks
    text.pop_back();
    const std::string quoted_a = std::string("\"") + kIdPlaceholderA + '"';
    const std::string quoted_b = std::string("\"") + kIdPlaceholderB + '"';
    TrialText out;
    std::size_t from = 0;
    for (;;) {
      const std::size_t at_a = text.find(quoted_a, from);
      const std::size_t at_b = text.find(quoted_b, from);
      const std::size_t at = std::min(at_a, at_b);
      if (at == std::string::npos) break;
      out.parts.push_back(text.substr(from, at - from));
      out.labels.push_back(at == at_a ? 'A' : 'B');
      from = at + quoted_a.size();  // both placeholders have the same length
    }
    out.parts.push_back(text.substr(from));
    // Each id twice (the track and the order), and nothing of the file looks like a placeholder.
    if (std::count(out.labels.begin(), out.labels.end(), 'A') != 2 ||
        std::count(out.labels.begin(), out.labels.end(), 'B') != 2) {
      throw InputError(path + ": holds the text \"" + kIdPlaceholderA + "\" or \"" +
                       kIdPlaceholderB + "\", which the server uses for the track ids");
    }
    return out;
  }

  // Why a vote's shown ids are not those of its trial, or "" when they are.
  static std::string shown_mismatch(const std::string& token, std::int64_t trial,
                                    const std::string& shown_a, const std::string& shown_b) {
    const std::string want_a = trial_track_id(token, trial, 'A');
    const std::string want_b = trial_track_id(token, trial, 'B');
    if (shown_a == want_a && shown_b == want_b) return {};
    const auto what = [&](const std::string& id) -> std::string {
      if (id == want_a) return "its A";
      if (id == want_b) return "its B";
      if (id == kOriginalTrack) return "the original";
      return "no track of this trial";
    };
    std::string message =
        "shown: the figures named do not match trial " + std::to_string(trial) + " (";
    if (shown_a != want_a) message += "under A: " + what(shown_a);
    if (shown_a != want_a && shown_b != want_b) message += "; ";
    if (shown_b != want_b) message += "under B: " + what(shown_b);
    return message + "): the vote is not stored";
  }

  // One line to the operator, one at a time.
  void log(const std::string& line) {
    const std::lock_guard<std::mutex> lock(log_mutex);
    if (options.log) {
      options.log(line);
    } else {
      std::fprintf(stderr, "keypose study serve: %s\n", line.c_str());
    }
  }

  // A database failure: the whole message (it names the database file) to the log, a short one
  // to the participant — 503 when the database was busy (retrying later may succeed), else 500.
  void database_failed(const httplib::Request& req, httplib::Response& res, const StoreError& e,
                       const std::string& to_participant) {
    log(req.method + " " + req.path + ": " + e.what());
    send_json(res, e.busy() ? 503 : 500,
              Json{{"status", "not_recorded"},
                   {"error", to_participant + " (" +
                                 (e.busy() ? "the database was busy" : "a database error") +
                                 ", described in the server's log)"}});
  }

  void routes() {
    // httplib's default sets SO_REUSEPORT, which would let a second server share the port
    // silently; SO_REUSEADDR alone allows a restart while old connections linger. The socket is
    // kept so that start() can widen httplib's listen backlog of 5 (many participants arrive at
    // once).
    http.set_socket_options([this](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
      listen_socket = sock;
    });
    http.new_task_queue = [n = options.threads] { return new httplib::ThreadPool(n); };
    http.set_payload_max_length(options.max_body_bytes);
    http.set_keep_alive_timeout(2);
    http.set_default_headers(
        {{"X-Content-Type-Options", "nosniff"},
         {"Referrer-Policy", "no-referrer"},
         {"X-Frame-Options", "DENY"},
         {"Content-Security-Policy",
          "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: "
          "blob:; media-src 'self' blob: data:; frame-ancestors 'none'"}});
    http.set_error_handler(httplib::Server::HandlerWithResponse([this](const httplib::Request&,
                                                                       httplib::Response& res) {
      if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
      std::string message = "HTTP error " + std::to_string(res.status);
      if (res.status == 413) {
        message =
            "request body too large (at most " + std::to_string(options.max_body_bytes) + " bytes)";
      } else if (res.status == 404) {
        message = "not found";
      } else if (res.status == 400) {
        message = "bad request";
      } else if (res.status == 405) {
        message = "method not allowed";
      } else if (res.status == 414) {
        message = "URI too long";
      }
      send_error(res, res.status, message);
      return httplib::Server::HandlerResponse::Handled;
    }));
    http.set_exception_handler(
        [this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
          try {
            if (ep) std::rethrow_exception(ep);
            send_error(res, 500, "internal error");
          } catch (const StoreError& e) {
            database_failed(req, res, e, "the study's database failed: nothing was changed");
          } catch (const InputError& e) {
            send_error(res, 400, e.what());
          } catch (const std::exception& e) {
            log(req.method + " " + req.path + ": internal error: " + e.what());
            send_error(res, 500, "internal error (described in the server's log)");
          } catch (...) {
            log(req.method + " " + req.path + ": internal error");
            send_error(res, 500, "internal error");
          }
        });

    // Pages and their scripts (compiled in).
    http.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(std::string(report::detail::study_html()), "text/html; charset=utf-8");
    });
    http.Get("/static/player.js", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(report::detail::player_js()), "text/javascript; charset=utf-8");
    });
    http.Get("/static/study.js", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(report::detail::study_js()), "text/javascript; charset=utf-8");
    });
    http.Get("/static/report.css", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(report::detail::report_css()), "text/css; charset=utf-8");
    });

    http.Get("/api/study", [this](const httplib::Request&, httplib::Response& res) {
      send_json(res, 200,
                Json{{"question", study.question},
                     {"instructions", study.instructions},
                     {"total", study.trials_per_participant}});
    });

    http.Post("/api/participants", [this](const httplib::Request& req, httplib::Response& res) {
      if (!req.body.empty()) {
        const Json body = parse_body(req.body);
        if (body.is_discarded() || !body.is_object())
          return send_error(res, 400, "malformed JSON: expected an object, each key once");
        const auto c = body.find("consent");
        if (c != body.end() && !(c->is_boolean() && c->get<bool>())) {
          return send_error(res, 400, "consent: expected true");
        }
      }
      // One transaction: a participant is never stored without the consent that created it.
      const Participant p = store.add_participant(Consent::given);
      res.set_header("Set-Cookie", std::string(kCookieName) + "=" + p.token +
                                       "; Path=/; HttpOnly; SameSite=Strict; Max-Age=31536000");
      send_json(res, 201, Json{{"token", p.token}, {"total", study.trials_per_participant}});
    });

    // Whether the request's token (URL or cookie) is a participant's: the page asks first, so
    // that a new visitor sees the consent page without a failed request.
    http.Get("/api/session", [this](const httplib::Request& req, httplib::Response& res) {
      const std::optional<Session> s = session(request_token(req));
      if (!s) return send_json(res, 200, Json{{"participant", false}});
      send_json(res, 200,
                Json{{"participant", true},
                     {"answered", std::count(s->answered.begin(), s->answered.end(), true)},
                     {"total", s->trials.size()}});
    });

    http.Get("/api/trial", [this](const httplib::Request& req, httplib::Response& res) {
      const std::string token = request_token(req);
      const std::optional<Session> s = session(token);
      if (!s) return send_error(res, 403, "unknown participant token");
      if (s->next >= s->trials.size()) {
        return send_json(res, 200, Json{{"done", true}, {"total", s->trials.size()}});
      }
      const Trial& t = s->trials[s->next];
      std::string text = Json{
          {"done", false},
          {"index", t.index},
          {"total", s->trials.size()},
          {"answered", std::count(s->answered.begin(), s->answered.end(), true)},
          {"question",
           study.question}}.dump();
      text.pop_back();
      text += ",\"player\":" + blind_player(t, token) + '}';
      res.status = 200;
      res.set_header("Cache-Control", "no-store");
      res.set_content(std::move(text), "application/json; charset=utf-8");
    });

    http.Post("/api/vote", [this](const httplib::Request& req, httplib::Response& res) {
      const Json body = parse_body(req.body);
      if (body.is_discarded() || !body.is_object())
        return send_error(res, 400, "malformed JSON: expected an object, each key once");
      std::string token;
      if (const auto it = body.find("token"); it != body.end()) {
        if (!it->is_string()) return send_error(res, 400, "token: expected a string");
        token = it->get<std::string>();
      } else {
        token = request_token(req);
      }
      const auto trial = body.find("trial");
      if (trial == body.end() || !trial->is_number_integer()) {
        return send_error(res, 400, "trial: expected an integer");
      }
      const auto choice = body.find("choice");
      if (choice == body.end() || !choice->is_string() || (*choice != "A" && *choice != "B")) {
        return send_error(res, 400, "choice: expected \"A\" or \"B\"");
      }
      std::optional<int> confidence;
      if (const auto it = body.find("confidence"); it != body.end() && !it->is_null()) {
        if (!it->is_number_integer() || it->get<std::int64_t>() < 1 ||
            it->get<std::int64_t>() > 5) {
          return send_error(res, 400, "confidence: expected an integer 1 … 5 or null");
        }
        confidence = it->get<int>();
      }
      std::optional<std::string> comment;
      if (const auto it = body.find("comment"); it != body.end() && !it->is_null()) {
        if (!it->is_string()) return send_error(res, 400, "comment: expected a string or null");
        if (!it->get<std::string>().empty()) comment = it->get<std::string>();
      }
      // shown: the ids of the tracks the page drew under the labels A and B.
      const auto shown = body.find("shown");
      if (shown == body.end() || !shown->is_object() || shown->size() != 2 ||
          !shown->contains("A") || !shown->contains("B") || !(*shown)["A"].is_string() ||
          !(*shown)["B"].is_string()) {
        return send_error(res, 400,
                          "shown: expected {\"A\": id, \"B\": id}, the ids (strings) of the "
                          "tracks the page showed under the labels A and B, and nothing else");
      }
      const std::optional<Session> s = session(token);
      if (!s) return send_error(res, 403, "unknown participant token");
      const std::int64_t index = trial->get<std::int64_t>();
      if (index < 0 || static_cast<std::size_t>(index) >= s->trials.size()) {
        return send_error(res, 404,
                          "unknown trial " + std::to_string(index) +
                              " (this participant has trials 0 … " +
                              std::to_string(s->trials.size() - 1) + ")");
      }
      const auto i = static_cast<std::size_t>(index);
      if (!s->answered[i] && i != s->next) {
        return send_error(res, 409,
                          "trial " + std::to_string(i) +
                              " has not been shown yet: the current trial is " +
                              std::to_string(s->next));
      }
      // The figures the page drew must be the trial's: else the choice would name the condition
      // of a figure that was not under that label (nothing is stored).
      const std::string shown_a = (*shown)["A"].get<std::string>();
      const std::string shown_b = (*shown)["B"].get<std::string>();
      if (const std::string wrong = shown_mismatch(token, index, shown_a, shown_b);
          !wrong.empty()) {
        return send_json(res, 409, Json{{"status", "mismatch"}, {"error", wrong}});
      }
      const Trial& t = s->trials[i];
      Vote v;
      v.token = token;
      v.trial = index;
      v.dance_id = t.dance_id;
      v.condition_a = t.condition_a;
      v.condition_b = t.condition_b;
      v.choice = choice->get<std::string>();
      v.confidence = confidence;
      v.comment = comment;
      VoteOutcome outcome{};
      try {
        outcome = store.record_vote(v);  // committed before we answer
      } catch (const StoreError& e) {
        return database_failed(req, res, e,
                               "the vote may not have been stored: please send it again (a vote "
                               "already stored is not counted twice)");
      } catch (const InputError& e) {
        return send_error(res, 400, std::string("invalid vote: ") + e.what());
      }
      const auto answered_before =
          static_cast<std::size_t>(std::count(s->answered.begin(), s->answered.end(), true));
      switch (outcome) {
        case VoteOutcome::recorded:
          return send_json(res, 200,
                           Json{{"status", "recorded"},
                                {"trial", i},
                                {"done", answered_before + 1 == s->trials.size()}});
        case VoteOutcome::duplicate_same_answer:
          return send_json(res, 200, Json{{"status", "duplicate"}, {"trial", i}});
        case VoteOutcome::conflicting_answer:
          return send_json(
              res, 409,
              Json{{"status", "conflict"},
                   {"error", "trial " + std::to_string(i) +
                                 " was already answered differently; the first answer stands"}});
      }
      send_error(res, 500, "internal error: unknown vote outcome");
    });

    // Songs, by name under /media/; nothing else of the file system is reachable.
    http.Get(R"(/media/([A-Za-z0-9_.\-]+))",
             [this](const httplib::Request& req, httplib::Response& res) {
               const std::string name = req.matches[1];
               if (!session(request_token(req)))
                 return send_error(res, 403, "unknown participant token");
               const auto it = dance_by_song.find(name);
               if (it == dance_by_song.end()) return send_error(res, 404, "not found");
               const DanceMedia& m = *media[it->second];
               res.set_header("Cache-Control", "private, max-age=3600");
               res.set_content(m.song_bytes, m.song_mime);
             });

    http.Get("/api/admin/progress", [this](const httplib::Request& req, httplib::Response& res) {
      if (!same_secret(req.get_param_value("token"), options.admin_token)) {
        return send_error(res, 403, "wrong admin token");
      }
      send_json(res, 200, progress_json());
    });
    http.Get("/admin", [this](const httplib::Request& req, httplib::Response& res) {
      if (!same_secret(req.get_param_value("token"), options.admin_token)) {
        return send_error(res, 403, "wrong admin token");
      }
      res.set_header("Cache-Control", "no-store");
      res.set_content(admin_html(progress_json()), "text/html; charset=utf-8");
    });
  }

  Json progress_json() const {
    const std::vector<Participant> people = store.participants();
    const std::vector<Vote> votes = store.all_votes();
    std::map<std::string, std::int64_t> per_token;
    std::map<std::string, std::int64_t> per_dance;
    for (const Vote& v : votes) {
      ++per_token[v.token];
      ++per_dance[v.dance_id];
    }
    const auto total = static_cast<std::int64_t>(study.trials_per_participant);
    std::int64_t complete = 0;
    Json list = Json::array();
    for (const Participant& p : people) {
      const std::int64_t n = per_token.count(p.token) ? per_token[p.token] : 0;
      if (n >= total) ++complete;
      list.push_back(Json{{"number", p.number}, {"answered", n}, {"created_utc", p.created_utc}});
    }
    Json dances = Json::array();
    for (const Dance& d : study.dances) {
      dances.push_back(Json{
          {"id", d.id}, {"name", d.name}, {"votes", per_dance.count(d.id) ? per_dance[d.id] : 0}});
    }
    return Json{{"study_id", study.id},
                {"trials_per_participant", total},
                {"participants", static_cast<std::int64_t>(people.size())},
                {"complete", complete},
                {"votes", static_cast<std::int64_t>(votes.size())},
                {"dances", dances},
                {"by_participant", list}};
  }

  static std::string admin_html(const Json& p) {
    std::string h =
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta "
        "http-equiv=\"refresh\" "
        "content=\"10\"><title>keypose study: progress</title><link rel=\"stylesheet\" "
        "href=\"/static/report.css\"></head><body><main class=\"wrap\"><h1>Study progress</h1>";
    h += "<p>Study " + ::keypose::detail::xml_escape(p["study_id"].get<std::string>()) + ": " +
         std::to_string(p["participants"].get<std::int64_t>()) + " participants, " +
         std::to_string(p["complete"].get<std::int64_t>()) + " complete, " +
         std::to_string(p["votes"].get<std::int64_t>()) + " votes (" +
         std::to_string(p["trials_per_participant"].get<std::int64_t>()) +
         " trials each). This page refreshes every 10 s.</p>";
    h += "<table><thead><tr><th>dance</th><th>name</th><th>votes</th></tr></thead><tbody>";
    for (const Json& d : p["dances"]) {
      h += "<tr><td>" + ::keypose::detail::xml_escape(d["id"].get<std::string>()) + "</td><td>" +
           ::keypose::detail::xml_escape(d["name"].get<std::string>()) + "</td><td>" +
           std::to_string(d["votes"].get<std::int64_t>()) + "</td></tr>";
    }
    h += "</tbody></table><table><thead><tr><th>participant</th><th>answered</th><th>arrived "
         "(UTC)</th></tr>"
         "</thead><tbody>";
    for (const Json& q : p["by_participant"]) {
      h += "<tr><td>" + std::to_string(q["number"].get<std::int64_t>()) + "</td><td>" +
           std::to_string(q["answered"].get<std::int64_t>()) + "</td><td>" +
           ::keypose::detail::xml_escape(q["created_utc"].get<std::string>()) + "</td></tr>";
    }
    h += "</tbody></table></main></body></html>\n";
    return h;
  }
};

Server::Server(const Study& study, Store& store, ServeOptions options)
    : impl_(std::make_unique<Impl>(study, store, std::move(options))) {}

Server::~Server() { stop(); }

void Server::start() {
  Impl& m = *impl_;
  if (m.thread.joinable()) return;
  if (m.options.port == 0) {
    m.bound_port = m.http.bind_to_any_port(m.options.host);
  } else {
    m.bound_port = m.http.bind_to_port(m.options.host, m.options.port) ? m.options.port : -1;
  }
  if (m.bound_port < 0) {
    throw InputError("cannot listen on " + m.options.host + ":" + std::to_string(m.options.port) +
                     " (address in use, or not an address of this machine)");
  }
  if (m.listen_socket >= 0) ::listen(m.listen_socket, SOMAXCONN);  // again: a wider backlog
  m.thread = std::thread([&m] { m.http.listen_after_bind(); });
}

void Server::stop() {
  if (!impl_) return;
  Impl& m = *impl_;
  if (m.thread.joinable()) {
    m.http.stop();
    m.thread.join();
  }
}

std::string Server::respond(std::string_view request) { return impl_->http.respond(request); }

std::string trial_track_id(std::string_view token, std::int64_t trial, char label) {
  if (label != 'A' && label != 'B') throw std::invalid_argument("trial_track_id: label A or B");
  std::uint64_t h = 0xCBF29CE484222325ULL;  // FNV-1a over the token
  for (const char c : token) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  // mix64 is a bijection: A's and B's ids differ (their inputs differ in the last bits).
  const std::uint64_t z =
      detail::mix64(detail::mix64(h ^ detail::mix64(static_cast<std::uint64_t>(trial))) ^
                    (label == 'A' ? 1U : 2U));
  constexpr char kHex[] = "0123456789abcdef";
  std::string id = "t";
  for (int shift = 60; shift >= 0; shift -= 4) id += kHex[(z >> shift) & 0xFU];
  return id;
}

int Server::port() const noexcept { return impl_->bound_port; }
const std::string& Server::admin_token() const noexcept { return impl_->options.admin_token; }

void serve(const Study& study, Store& store, const ServeOptions& options,
           const std::atomic<bool>* stop, void (*on_started)(const Server&)) {
  Server server(study, store, options);
  server.start();
  if (on_started != nullptr) on_started(server);
  while (stop == nullptr || !stop->load())
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server.stop();
}

}  // namespace keypose::study
