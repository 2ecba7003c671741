// `keypose study create`: STUDY.json and the dances' player data from analysis folders.

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/json_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/study/study.hpp"
#include "core/base64_internal.hpp"
#include "report/track_internal.hpp"
#include "study/study_internal.hpp"

namespace keypose::study {

namespace fs = std::filesystem;
using detail::Checker;
using detail::Json;

const char* const kDefaultInstructions =
    "In each trial you will see three figures dance the same dance to its music: the one in the "
    "middle is the dance as it was recorded, the ones on either side, A and B, are two "
    "reproductions of it. Play, pause and replay as often as you like, then answer the question: "
    "which of A and B moves more naturally? You must choose one of the two, even when they look "
    "alike; go by your impression. There is no right or wrong answer. Please wear headphones (or "
    "turn the sound on): the music belongs to the dance.";

namespace {

constexpr std::size_t kMaxQuestionLength = 1000;
constexpr std::size_t kMaxInstructionsLength = 20000;
constexpr const char* kDataOpen = "<script type=\"application/json\" id=\"keypose-data\">";
constexpr const char* kDancesFolder = "dances";
// Most bytes one track array of a player may hold (a terabyte: far beyond any real dance), so that
// the sizes frames and points imply are computed without wrapping around.
constexpr std::uint64_t kMaxTrackBytes = std::uint64_t{1} << 40;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// ---- ids, times, seeds -----------------------------------------------------------------------

std::uint64_t random_u64() {
  std::random_device rd;
  return (std::uint64_t{rd()} << 32) ^ std::uint64_t{rd()};
}

std::string random_study_id() {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  for (int w = 0; w < 2; ++w) {
    std::uint64_t v = random_u64();
    for (int i = 0; i < 16; ++i, v >>= 4) id += kHex[v & 15];
  }
  return id;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// ---- the analysis folders --------------------------------------------------------------------

struct Source {
  fs::path dir;      // absolute, normal, no trailing separator
  std::string name;  // the folder's name
};

fs::path absolute_folder(const std::string& dir) {
  fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
  if (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

std::vector<Source> resolve_sources(const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw OptionError("study create: give at least one ANALYSIS_DIR");
  std::vector<Source> out;
  std::set<fs::path> seen;
  for (const std::string& d : dirs) {
    Source s;
    s.dir = absolute_folder(d);
    std::error_code ec;
    if (!fs::exists(s.dir, ec))
      throw InputError(s.dir.string() + ": no such folder (an analysis folder)");
    if (!fs::is_directory(s.dir, ec)) {
      throw InputError(s.dir.string() +
                       ": not a folder (expected an analysis folder written by keypose analyze)");
    }
    const fs::path canonical = fs::weakly_canonical(s.dir, ec);
    if (!seen.insert(ec ? s.dir : canonical).second) {
      throw OptionError("study create: the analysis folder " + s.dir.string() + " is given twice");
    }
    s.name = s.dir.filename().string();
    out.push_back(std::move(s));
  }
  return out;
}

// The report's JSON data block (docs/report.md): between the data <script> tag and the first
// "</script" after it (the JSON has every '<' escaped, so nothing in it can end the element).
Json read_data_block(const fs::path& html) {
  const std::string file = html.string();
  std::error_code ec;
  if (!fs::exists(html, ec)) {
    throw InputError(file + ": no such file (analyse with `keypose analyze … --report html`)");
  }
  const std::string page = ::keypose::detail::read_file(html, ::keypose::detail::kPageLimit);
  const std::size_t open = page.find(kDataOpen);
  if (open == std::string::npos) {
    throw InputError(file +
                     ": no data block <script type=\"application/json\" id=\"keypose-data\"> "
                     "(not a keypose report?)");
  }
  const std::size_t begin = open + std::strlen(kDataOpen);
  const std::size_t end = page.find("</script", begin);
  if (end == std::string::npos) {
    throw InputError(file + ": byte " + std::to_string(begin) +
                     ": the data block never ends (truncated?)");
  }
  Json data;
  try {
    data = Json::parse(std::string_view(page).substr(begin, end - begin));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file + ": byte " + std::to_string(begin + (e.byte > 0 ? e.byte - 1 : 0)) +
                     ": the data block is not valid JSON (" + e.what() + ")");
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond a double's range ("1e999"): nlohmann names no byte, so find it.
    const std::size_t at =
        ::keypose::detail::json_error_byte(std::string_view(page).substr(begin, end - begin));
    throw InputError(file + ": byte " + std::to_string(begin + (at > 0 ? at - 1 : 0)) +
                     ": the data block is not valid JSON (" + e.what() + ")");
  }
  const Checker c(file + " (data block)");
  if (!data.is_object()) c.expected("", "a JSON object", data);
  const std::string schema = c.string(data, "", "schema");
  if (schema != "keypose-report/1")
    c.fail("schema", "expected \"keypose-report/1\", found \"" + schema + "\"");
  return data;
}

// The parts of PlayerData that the study relies on, checked; each track's arrays have the sizes
// that frames and points say.
struct PlayerFacts {
  std::size_t frames = 0;  // display frames
  std::size_t points = 0;  // drawn points
  std::size_t step = 1;
  std::vector<std::string> track_ids;
  std::map<std::string, std::size_t> track_index;  // id → index into player.tracks
};

void check_typed(const Checker& c, const Json& track, const std::string& where, const char* key,
                 const char* prefix, std::size_t bytes) {
  const std::string s = c.string(track, where, key);
  const std::size_t n = std::strlen(prefix);
  if (s.compare(0, n, prefix) != 0) {
    c.fail(Checker::at(where, key), "expected a \"" + std::string(prefix) + "…\" array");
  }
  if (s.size() - n != ::keypose::detail::base64_length(bytes)) {
    c.fail(Checker::at(where, key),
           "expected " + std::to_string(bytes) +
               " bytes (base64: " + std::to_string(::keypose::detail::base64_length(bytes)) +
               " characters), found " + std::to_string(s.size() - n) + " characters");
  }
}

PlayerFacts check_player(const Checker& c, const Json& player) {
  PlayerFacts f;
  const std::string w = "player";
  f.frames = c.unsigned_integer(player, w, "frames");
  f.points = c.unsigned_integer(player, w, "points");
  f.step = c.unsigned_integer(player, w, "step");
  if (f.step == 0) c.fail("player.step", "expected an integer ≥ 1, found 0");
  // origin: frames × 3 floats; offsets_mm: frames × points × 3 int16.
  if (f.frames > kMaxTrackBytes / 12) {
    c.fail("player.frames", "expected at most " + std::to_string(kMaxTrackBytes / 12) +
                                " display frames, found " + std::to_string(f.frames));
  }
  if (f.frames > 0 && f.points > kMaxTrackBytes / 6 / f.frames) {
    c.fail("player.points", "expected at most " + std::to_string(kMaxTrackBytes / 6 / f.frames) +
                                " points for " + std::to_string(f.frames) +
                                " display frames, found " + std::to_string(f.points));
  }
  for (const char* key : {"rate_hz", "source_rate_hz"}) {
    const Json& r = c.member(player, w, key);
    if (!r.is_number() || !(r.get<double>() > 0))
      c.expected(Checker::at(w, key), "a rate > 0 (Hz)", r);
  }
  const Json& bones = c.member(player, w, "bones");
  if (!bones.is_array()) c.expected("player.bones", "an array", bones);
  const Json& tracks = c.member(player, w, "tracks");
  if (!tracks.is_array() || tracks.empty())
    c.expected("player.tracks", "a non-empty array", tracks);
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const std::string where = "player.tracks[" + std::to_string(i) + "]";
    const Json& t = tracks[i];
    if (!t.is_object()) c.expected(where, "an object", t);
    const std::string id = c.string(t, where, "id", true);
    if (!f.track_index.emplace(id, i).second)
      c.fail(where + ".id", "\"" + id + "\" is the id of an earlier track");
    f.track_ids.push_back(id);
    check_typed(c, t, where, "origin", "b64:f32:", f.frames * 3 * 4);
    check_typed(c, t, where, "offsets_mm", "b64:i16:", f.frames * f.points * 3 * 2);
  }
  if (!f.track_index.contains(kOriginalTrack)) {
    c.fail("player.tracks", "no track \"original\" (it has: " + join(f.track_ids) + ")");
  }
  const Json& audio = c.member(player, w, "audio");
  if (!audio.is_null()) {
    if (!audio.is_object()) c.expected("player.audio", "an object or null", audio);
    c.string(audio, "player.audio", "src", true);
    const Json& offset = c.member(audio, "player.audio", "offset_s");
    if (!offset.is_number()) c.expected("player.audio.offset_s", "a number (s)", offset);
  }
  return f;
}

// ---- the song --------------------------------------------------------------------------------

std::string extension_of_mime(const std::string& mime) {
  const std::string m = lower(mime);
  if (m == "audio/mpeg" || m == "audio/mp3") return ".mp3";
  if (m == "audio/wav" || m == "audio/wave" || m == "audio/x-wav") return ".wav";
  if (m == "audio/ogg") return ".ogg";
  if (m == "audio/flac" || m == "audio/x-flac") return ".flac";
  if (m == "audio/mp4" || m == "audio/aac") return ".m4a";
  if (m == "audio/aiff" || m == "audio/x-aiff") return ".aiff";
  if (m == "audio/webm") return ".webm";
  return ".bin";
}

struct Song {
  std::string extension;  // ".mp3"
  std::string bytes;
};

// The song the report's player plays: a data: URI decoded, or a file beside report.html read.
Song read_song(const Checker& c, const fs::path& dir, const std::string& src) {
  Song song;
  if (src.rfind("data:", 0) == 0) {
    const std::size_t comma = src.find(',');
    if (comma == std::string::npos) c.fail("player.audio.src", "a data: URI without ','");
    const std::string head = src.substr(5, comma - 5);  // "audio/mpeg;base64"
    if (head.size() < 7 || head.compare(head.size() - 7, 7, ";base64") != 0) {
      c.fail("player.audio.src", "expected a base64 data: URI, found \"data:" + head + ",…\"");
    }
    const std::string mime = head.substr(0, head.find(';'));
    std::size_t bad = 0;
    auto bytes = ::keypose::detail::base64_decode(std::string_view(src).substr(comma + 1), bad);
    if (!bytes) {
      c.fail("player.audio.src",
             "character " + std::to_string(comma + 1 + bad) + " of the data: URI is not base64");
    }
    song.extension = extension_of_mime(mime);
    song.bytes = std::move(*bytes);
    return song;
  }
  // A linked song: a bare file name beside report.html.
  if (!detail::is_inside_relative(src) || src.find('/') != std::string::npos ||
      src.find(':') != std::string::npos) {
    c.fail("player.audio.src",
           "expected a data: URI or the name of a file beside report.html, found \"" + src + "\"");
  }
  const fs::path file = dir / src;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw InputError(file.string() + ": no such file (the song report.html links to)");
  }
  song.extension = lower(fs::path(src).extension().string());
  if (song.extension.empty()) song.extension = ".bin";
  song.bytes = ::keypose::detail::read_file(file, ::keypose::detail::kSongFileLimit);
  return song;
}

// ---- extra tracks ----------------------------------------------------------------------------

// What the player's skeleton is made of: the real points, then midpoints of two of them.
struct DrawnSkeleton {
  std::size_t real_points = 0;
  std::vector<std::array<std::size_t, 2>> midpoints;
  std::size_t drawn() const { return real_points + midpoints.size(); }
};

// From the report's skeleton: names of drawn points beyond the real ones are "(A + B) / 2"
// (src/report/html.cpp, display_skeleton).
DrawnSkeleton drawn_skeleton(const Checker& c, const Json& data) {
  const Json& skeleton = c.object(data, "", "skeleton");
  DrawnSkeleton s;
  s.real_points = c.unsigned_integer(skeleton, "skeleton", "real_points");
  const Json& names_json = c.member(skeleton, "skeleton", "names");
  if (!names_json.is_array()) c.expected("skeleton.names", "an array of names", names_json);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < names_json.size(); ++i) {
    if (!names_json[i].is_string())
      c.expected("skeleton.names[" + std::to_string(i) + "]", "a name", names_json[i]);
    names.push_back(names_json[i].get<std::string>());
  }
  if (names.size() < s.real_points) {
    c.fail("skeleton.names", std::to_string(names.size()) + " names for " +
                                 std::to_string(s.real_points) + " points");
  }
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < s.real_points; ++i) index.emplace(names[i], i);
  for (std::size_t i = s.real_points; i < names.size(); ++i) {
    const std::string& n = names[i];
    bool found = false;
    static const std::string kSuffix = ") / 2";
    if (n.size() > kSuffix.size() + 4 && n.front() == '(' &&
        n.compare(n.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0) {
      const std::string inner = n.substr(1, n.size() - 1 - kSuffix.size());
      for (std::size_t at = inner.find(" + "); at != std::string::npos && !found;
           at = inner.find(" + ", at + 1)) {
        const auto a = index.find(inner.substr(0, at));
        const auto b = index.find(inner.substr(at + 3));
        if (a != index.end() && b != index.end()) {
          s.midpoints.push_back({a->second, b->second});
          found = true;
        }
      }
    }
    if (!found) {
      c.fail("skeleton.names[" + std::to_string(i) + "]",
             "expected the midpoint of two points, \"(A + B) / 2\", found \"" + n + "\"");
    }
  }
  return s;
}

// One player track from world positions (frames × real points × 3, metres), encoded as the
// report encodes its own (report/track_internal.hpp).
Json make_track(const std::string& id, const std::string& label, std::span<const double> positions,
                std::size_t frames, const DrawnSkeleton& skeleton, std::size_t step) {
  const report::detail::EncodedTrack t = report::detail::encode_track(
      frames, step, skeleton.drawn(), [&](std::size_t f, std::vector<double>& frame) {
        const double* in = positions.data() + f * skeleton.real_points * 3;
        frame.assign(in, in + skeleton.real_points * 3);
        for (const auto& m : skeleton.midpoints) {
          for (std::size_t k = 0; k < 3; ++k) frame.push_back(0.5 * (in[m[0] * 3 + k] + in[m[1] * 3 + k]));
        }
      });
  return {{"id", id},
          {"label", label},
          {"origin", report::detail::typed_array("f32", t.origin)},
          {"offsets_mm", report::detail::typed_array("i16", t.offsets_mm)}};
}

std::string substitute_name(std::string file, const std::string& name) {
  static const std::string kKey = "{name}";
  for (std::size_t at = file.find(kKey); at != std::string::npos;
       at = file.find(kKey, at + name.size())) {
    file.replace(at, kKey.size(), name);
  }
  return file;
}

// An extra track (`--track ID=FILE`) for one analysis: the file read and prepared with default
// options, checked against the analysis's frames and points.
Json extra_track(const Checker& c, const Json& data, const PlayerFacts& facts,
                 const std::string& id, const std::string& file_pattern, const Source& source) {
  const std::string file = substitute_name(file_pattern, source.name);
  const Json& result = c.object(data, "", "result");
  const std::size_t frames = c.unsigned_integer(result, "result", "frames");
  const Json& input = c.object(result, "result", "input");
  const Json& motion_facts = c.object(input, "result.input", "motion");
  const std::size_t markers = c.unsigned_integer(motion_facts, "result.input.motion", "markers");
  const DrawnSkeleton skeleton = drawn_skeleton(c, data);
  if (skeleton.real_points != markers) {
    c.fail("skeleton.real_points", std::to_string(skeleton.real_points) +
                                       " points, but result.input.motion.markers is " +
                                       std::to_string(markers));
  }
  if (skeleton.drawn() != facts.points) {
    c.fail("player.points", std::to_string(facts.points) +
                                " drawn points, but the skeleton names " +
                                std::to_string(skeleton.drawn()));
  }
  if ((frames + facts.step - 1) / facts.step != facts.frames) {
    c.fail("player.frames", std::to_string(facts.frames) + " display frames, but " +
                                std::to_string(frames) + " frames at step " +
                                std::to_string(facts.step) + " give " +
                                std::to_string((frames + facts.step - 1) / facts.step));
  }
  const motion::Clip clip = motion::prepare(io::read_motion(file));
  if (clip.frames() != frames || clip.markers() != markers) {
    throw InputError(file + ": track \"" + id + "\" has " + std::to_string(clip.frames()) +
                     " frames of " + std::to_string(clip.markers()) +
                     " points (after preparation), but the analysis " + source.dir.string() +
                     " has " + std::to_string(frames) + " frames of " + std::to_string(markers) +
                     " points");
  }
  const std::string label = id + " (" + fs::path(file).filename().string() + ")";
  return make_track(id, label, clip.positions_m(), frames, skeleton, facts.step);
}

// ---- writing ---------------------------------------------------------------------------------

// A folder beside STUDY.json into which everything is written before it is moved into place.
class Staging {
 public:
  Staging(const fs::path& folder, const std::string& out_name) {
    static std::atomic<unsigned> counter{0};
    path_ = ::keypose::detail::staging_sibling(folder / ("." + out_name));
    path_ += "-" + std::to_string(counter++);
    std::error_code ec;
    fs::remove_all(path_, ec);
    fs::create_directories(path_ / kDancesFolder, ec);
    if (ec) throw InputError(path_.string() + ": cannot create a staging folder: " + ec.message());
  }
  ~Staging() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;

  void write(const std::string& relative, std::string_view content) {
    ::keypose::detail::write_file_atomically(path_ / relative, content);
    written_.push_back(relative);
  }
  // Moves the files into `folder`, in the order written.
  void move_into(const fs::path& folder) {
    for (const std::string& relative : written_) {
      const fs::path target = folder / relative;
      std::error_code ec;
      fs::create_directories(target.parent_path(), ec);
      if (ec)
        throw InputError(target.parent_path().string() + ": cannot create folder: " + ec.message());
      fs::rename(path_ / relative, target, ec);
      if (ec) throw InputError(target.string() + ": cannot move into place: " + ec.message());
    }
  }
  const std::vector<std::string>& written() const { return written_; }

 private:
  fs::path path_;
  std::vector<std::string> written_;
};

// With --force: our own dance files of an earlier study ("d<N>.…" in dances/) that this one did
// not write.
void remove_stale(const fs::path& folder, const std::vector<std::string>& written) {
  const std::set<std::string> keep(written.begin(), written.end());
  std::error_code ec;
  const fs::path dances = folder / kDancesFolder;
  if (!fs::is_directory(dances, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(dances, ec)) {
    const std::string name = entry.path().filename().string();
    const std::size_t dot = name.find('.');
    if (name.size() < 2 || name[0] != 'd' || dot == std::string::npos || dot < 2) continue;
    if (!std::all_of(name.begin() + 1, name.begin() + static_cast<std::ptrdiff_t>(dot),
                     [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)) != 0; })) {
      continue;
    }
    if (!keep.contains(std::string(kDancesFolder) + "/" + name) && entry.is_regular_file(ec))
      stale.push_back(entry.path());
  }
  for (const auto& p : stale) fs::remove(p, ec);
}

Study write_study(const std::vector<Source>& sources, const CreateOptions& options,
                  const fs::path& out);

}  // namespace

void CreateOptions::validate() const {
  if (out.empty()) throw OptionError("--out: the STUDY.json to write is required");
  if (question.empty() || question.size() > kMaxQuestionLength) {
    throw OptionError("--question: expected 1 to " + std::to_string(kMaxQuestionLength) +
                      " characters, got " + std::to_string(question.size()));
  }
  if (instructions.size() > kMaxInstructionsLength) {
    throw OptionError("--instructions: expected at most " + std::to_string(kMaxInstructionsLength) +
                      " characters, got " + std::to_string(instructions.size()));
  }
  if (trials > kMaxTrialsPerParticipant) {
    throw OptionError("--trials: expected 0 (every dance once) to " +
                      std::to_string(kMaxTrialsPerParticipant) + ", got " + std::to_string(trials));
  }
  for (const std::string& c : conditions) {
    if (!detail::is_track_id(c)) {
      throw OptionError("--conditions: expected two track ids (letters, digits, '_', '-'), got \"" +
                        c + "\"");
    }
    if (c == kOriginalTrack) throw OptionError("--conditions: the original cannot be a condition");
  }
  if (conditions[0] == conditions[1]) {
    throw OptionError("--conditions: expected two different tracks, got \"" + conditions[0] +
                      "\" twice");
  }
  std::set<std::string> ids;
  for (const auto& [id, file] : extra_tracks) {
    if (!detail::is_track_id(id)) {
      throw OptionError(
          "--track: expected ID=FILE with an id of letters, digits, '_', '-', got \"" + id + "\"");
    }
    if (id == kOriginalTrack) throw OptionError("--track: \"original\" is the original's id");
    if (!ids.insert(id).second) throw OptionError("--track: the id \"" + id + "\" is given twice");
    if (file.empty()) {
      throw OptionError("--track " + id + ": expected ID=FILE, the file is missing");
    }
    if (id != conditions[0] && id != conditions[1]) {
      throw OptionError("--track " + id + ": not one of --conditions " + conditions[0] + "," +
                        conditions[1] + " (the study shows only the conditions and the original)");
    }
  }
}

Study create_study(const std::vector<std::string>& analysis_dirs, const CreateOptions& options) {
  options.validate();
  const std::vector<Source> sources = resolve_sources(analysis_dirs);

  const fs::path out = fs::absolute(fs::path(options.out)).lexically_normal();
  if (out.filename().empty())
    throw OptionError("--out: expected a file name (STUDY.json), got " + options.out);
  const fs::path folder = out.parent_path();
  std::error_code ec;
  if (fs::is_directory(out, ec))
    throw OptionError("--out: " + out.string() + " is a folder; expected STUDY.json");
  if (fs::exists(out, ec) && !options.force) {
    throw OptionError("--out: " + out.string() +
                      " exists (a study whose votes would no longer match); --force replaces it");
  }
  // The folders this run creates, deepest first: removed again (when empty) if it fails.
  std::vector<fs::path> created;
  for (fs::path p = folder; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(folder, ec);
  if (ec) throw InputError(folder.string() + ": cannot create folder: " + ec.message());
  try {
    return write_study(sources, options, out);
  } catch (...) {
    for (const fs::path& p : created) fs::remove(p, ec);
    throw;
  }
}

namespace {

Study write_study(const std::vector<Source>& sources, const CreateOptions& options,
                  const fs::path& out) {
  const fs::path folder = out.parent_path();
  Study study;
  study.id = random_study_id();
  study.created_utc = utc_now();
  study.question = options.question;
  study.instructions = options.instructions;
  study.trials_per_participant = options.trials == 0 ? sources.size() : options.trials;
  study.randomisation.seed =
      options.seed ? *options.seed : (random_u64() & ((std::uint64_t{1} << 53) - 1));
  study.conditions = options.conditions;
  study.path = out.string();

  Staging staging(folder, out.filename().string());
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const Source& source = sources[i];
    Dance dance;
    dance.id = "d" + std::to_string(i + 1);
    dance.name = source.name;
    dance.analysis = source.dir.string();

    const fs::path html = source.dir / "report.html";
    Json data = read_data_block(html);
    const Checker c(html.string() + " (data block)");
    const Json& player = c.object(data, "", "player");
    const PlayerFacts facts = check_player(c, player);

    std::map<std::string, Json> tracks;
    for (const auto& [id, index] : facts.track_index)
      tracks.emplace(id, player.at("tracks").at(index));
    for (const auto& [id, file] : options.extra_tracks) {
      if (tracks.contains(id)) {
        throw OptionError("--track " + id + ": " + source.dir.string() + " already has a track \"" +
                          id + "\" (it has: " + join(facts.track_ids) + ")");
      }
      tracks.emplace(id, extra_track(c, data, facts, id, file, source));
    }
    for (const std::string& condition : options.conditions) {
      if (!tracks.contains(condition)) {
        std::vector<std::string> have = facts.track_ids;
        for (const auto& extra : options.extra_tracks) have.push_back(extra.first);
        std::string why;
        if (const auto note = player.find("note"); note != player.end() && note->is_string()) {
          why = " — " + note->get<std::string>();
        }
        throw InputError(source.dir.string() + ": the player has no track \"" + condition +
                         "\" (it has: " + join(have) + ")" + why +
                         "; a reconstruction of your own: --track " + condition + "=FILE");
      }
    }

    // The study's PlayerData: the two conditions either side of the original, the song linked.
    Json out_player = player;
    out_player.erase("note");
    out_player["tracks"] = Json::array({tracks.at(options.conditions[0]), tracks.at(kOriginalTrack),
                                        tracks.at(options.conditions[1])});
    out_player["order"] =
        Json::array({options.conditions[0], kOriginalTrack, options.conditions[1]});
    const Json& audio = player.at("audio");
    if (!audio.is_null()) {
      Song song = read_song(c, source.dir, audio.at("src").get<std::string>());
      dance.song = std::string(kDancesFolder) + "/" + dance.id + song.extension;
      Json a = {{"src", *dance.song}, {"offset_s", audio.at("offset_s")}};
      if (const auto d = audio.find("duration_s"); d != audio.end()) a["duration_s"] = *d;
      out_player["audio"] = a;
      staging.write(*dance.song, song.bytes);
    }
    dance.player = std::string(kDancesFolder) + "/" + dance.id + ".player.json";
    staging.write(dance.player,
                  out_player.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    data = Json();  // the next report's block replaces this one's
    study.dances.push_back(std::move(dance));
  }
  staging.write(out.filename().string(), study_json(study));
  staging.move_into(folder);  // STUDY.json last
  if (options.force) {
    remove_stale(folder, staging.written());
  }
  return study;
}

}  // namespace

}  // namespace keypose::study
