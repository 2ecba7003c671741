#include "keypose/report/html.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cctype>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/base64_internal.hpp"
#include "core/markup_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"
#include "report/assets_internal.hpp"
#include "report/track_internal.hpp"

namespace keypose::report {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

std::string f32(const std::vector<float>& v) { return detail::typed_array("f32", v); }
std::string i16(const std::vector<std::int16_t>& v) { return detail::typed_array("i16", v); }
std::string u8(const std::vector<std::uint8_t>& v) { return detail::typed_array("u8", v); }

float to_f32(double v) { return static_cast<float>(v); }  // NaN stays NaN

// A number for JSON: null when not finite.
ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

std::size_t ceil_div(std::size_t a, std::size_t b) { return (a + b - 1) / b; }

// The points the page draws: the clip's, then one per bone end that is the midpoint of two points
// (the dance folder's pelvis and shoulders), so that every bone joins two drawn points.
struct DisplaySkeleton {
  std::size_t points = 0;                              // real points
  std::vector<std::array<std::size_t, 2>> midpoints;   // drawn points points, points + 1, …
  std::vector<std::array<std::size_t, 2>> bones;       // indices into the drawn points
  std::vector<std::string> names;
  std::size_t drawn() const { return points + midpoints.size(); }
};

DisplaySkeleton display_skeleton(const motion::Clip& clip) {
  DisplaySkeleton s;
  s.points = clip.markers();
  s.names = clip.names();
  auto end_point = [&](const motion::BoneEnd& e) {
    if (e.a == e.b) return e.a;
    const std::array<std::size_t, 2> key{std::min(e.a, e.b), std::max(e.a, e.b)};
    const auto it = std::find(s.midpoints.begin(), s.midpoints.end(), key);
    if (it != s.midpoints.end()) return s.points + static_cast<std::size_t>(it - s.midpoints.begin());
    s.midpoints.push_back(key);
    s.names.push_back("(" + clip.names()[key[0]] + " + " + clip.names()[key[1]] + ") / 2");
    return s.points + s.midpoints.size() - 1;
  };
  for (const auto& b : clip.bones()) s.bones.push_back({end_point(b.from), end_point(b.to)});
  return s;
}

ordered_json bones_json(const DisplaySkeleton& s) {
  ordered_json bones = ordered_json::array();
  for (const auto& b : s.bones) bones.push_back({b[0], b[1]});
  return bones;
}

// The drawn points of one frame (3 · points values in) → 3 · drawn values.
void drawn_points(const DisplaySkeleton& s, const double* in, std::vector<double>& out) {
  out.assign(in, in + s.points * 3);
  for (const auto& m : s.midpoints) {
    for (std::size_t k = 0; k < 3; ++k) out.push_back(0.5 * (in[m[0] * 3 + k] + in[m[1] * 3 + k]));
  }
}

// One track of the player (report/track_internal.hpp) from frames × points × 3 positions.
ordered_json player_track(const char* id, const char* label, std::span<const double> positions,
                          std::size_t frames, const DisplaySkeleton& skeleton, std::size_t step) {
  const detail::EncodedTrack t = detail::encode_track(
      frames, step, skeleton.drawn(), [&](std::size_t f, std::vector<double>& out) {
        drawn_points(skeleton, positions.data() + f * skeleton.points * 3, out);
      });
  return {{"id", id}, {"label", label}, {"origin", f32(t.origin)}, {"offsets_mm", i16(t.offsets_mm)}};
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// The MIME type a browser plays the song by.
std::string audio_mime(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".mp3") return "audio/mpeg";
  if (ext == ".wav" || ext == ".wave") return "audio/wav";
  if (ext == ".ogg" || ext == ".oga" || ext == ".opus") return "audio/ogg";
  if (ext == ".flac") return "audio/flac";
  if (ext == ".m4a" || ext == ".mp4" || ext == ".aac") return "audio/mp4";
  if (ext == ".aif" || ext == ".aiff") return "audio/aiff";
  return "application/octet-stream";
}

// Large strings kept out of the JSON serialiser (a song is megabytes): the JSON holds a token in
// each one's place, swapped for the string as the page is written (script_block). Only for
// strings that JSON writes as they are and that hold no '<' (base64 data URLs). The tokens carry
// a random nonce, so no string from the input can be taken for one.
class Splices {
 public:
  Splices() {
    std::random_device device;
    const std::uint64_t nonce = (static_cast<std::uint64_t>(device()) << 32) | device();
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(nonce));
    prefix_ = std::string("keypose-splice-") + hex + "-";
  }
  /// The token that stands for `payload` in the JSON.
  std::string hold(std::string payload) {
    assert(payload.find_first_of("<\\\"") == std::string::npos);
    bytes_ += payload.size();
    payloads_.push_back(std::move(payload));
    return prefix_ + std::to_string(payloads_.size() - 1);
  }
  const std::string& prefix() const noexcept { return prefix_; }
  const std::string& payload(std::size_t i) const { return payloads_.at(i); }
  std::size_t bytes() const noexcept { return bytes_; }

 private:
  std::string prefix_;
  std::vector<std::string> payloads_;
  std::size_t bytes_ = 0;
};

ordered_json audio_json(const pipeline::AnalyzeResult& r, ReportAudio mode, Splices& splices) {
  if (mode == ReportAudio::none || r.audio.path.empty()) return nullptr;
  std::string src, embedded;
  if (mode == ReportAudio::link) {
    src = linked_song_name(r);
  } else {
    // Uncompressed and lossless songs are embedded as MP3 (a tenth of the size; the page is for
    // listening, the numbers come from the original); compressed ones as they are.
    const std::string ext = lower_extension(r.audio.path);
    std::optional<std::string> mp3;
    if (ext == ".wav" || ext == ".wave" || ext == ".aif" || ext == ".aiff" || ext == ".flac") {
      mp3 = audio::encode_mp3(r.audio.path);
    }
    const std::string bytes = mp3 ? std::move(*mp3) : ::keypose::detail::read_file(r.audio.path, ::keypose::detail::kSongFileLimit);
    src = splices.hold("data:" + (mp3 ? std::string("audio/mpeg") : audio_mime(r.audio.path)) +
                       ";base64," + ::keypose::detail::base64_encode(bytes));
    embedded = mp3 ? "MP3 made from the song" : "the song file as it is";
  }
  ordered_json a = {{"src", src}, {"offset_s", r.audio.offset_s}, {"duration_s", r.audio.duration_s}};
  if (!embedded.empty()) a["embedded"] = embedded;
  return a;
}

ordered_json timeline_json(const pipeline::AnalyzeResult& r) {
  const motion::Clip& clip = r.clip;
  std::vector<float> eg(clip.frames(), std::numeric_limits<float>::quiet_NaN());
  std::vector<float> el = eg;
  for (std::size_t f = 0; f < clip.frames() && f < r.pauses.energy_global_m_s.size(); ++f) {
    eg[f] = to_f32(r.pauses.energy_global_m_s[f]);
  }
  for (std::size_t f = 0; f < clip.frames() && f < r.pauses.energy_local_m_s.size(); ++f) {
    el[f] = to_f32(r.pauses.energy_local_m_s[f]);
  }
  std::vector<std::uint8_t> valid(clip.frames());
  for (std::size_t f = 0; f < clip.frames(); ++f) valid[f] = clip.valid(f) ? 1 : 0;
  ordered_json candidates = ordered_json::array();
  for (const auto& c : r.pauses.candidates) {
    candidates.push_back({{"frame", c.frame}, {"time_s", c.time_s}, {"source", pause::to_string(c.source)}});
  }
  ordered_json keyposes = ordered_json::array();
  for (const auto& k : r.keyposes.keyposes) {
    keyposes.push_back({{"frame", k.frame}, {"time_s", k.time_s}, {"beat_s", k.beat_s}});
  }
  return {{"rate_hz", clip.rate_hz()},
          {"frames", clip.frames()},
          {"energy_global", f32(eg)},
          {"energy_local", f32(el)},
          {"valid", u8(valid)},
          {"threshold_global", num(r.pauses.threshold_global_m_s)},
          {"threshold_local", num(r.pauses.threshold_local_m_s)},
          {"beats_s", r.beats_motion_s},
          {"candidates", candidates},
          {"keyposes", keyposes}};
}

ordered_json skeleton_json(const DisplaySkeleton& s) {
  return {{"names", s.names}, {"real_points", s.points}, {"bones", bones_json(s)}};
}

// The keyposes root-relative with the heading removed (all facing +z): one consistent view.
ordered_json gallery_json(const pipeline::AnalyzeResult& r, const DisplaySkeleton& skeleton) {
  const motion::Clip& clip = r.clip;
  ordered_json frames = ordered_json::array(), times = ordered_json::array();
  std::vector<float> poses;
  if (!r.keyposes.keyposes.empty()) {
    const reduce::PoseFrames heading = reduce::pose_frames(clip, reduce::PoseSpace::heading);
    for (const auto& k : r.keyposes.keyposes) {
      frames.push_back(k.frame);
      times.push_back(k.time_s);
      std::vector<double> frame;
      drawn_points(skeleton, heading.row(k.frame).data(), frame);
      for (const double v : frame) poses.push_back(to_f32(v));
    }
  }
  return {{"frames", frames}, {"times_s", times}, {"poses", f32(poses)}};
}

// First three latent coordinates (0 beyond d) of rows `rows` of a basis's latent matrix.
std::vector<float> latent3(const reduce::BasisResult& b, const std::vector<std::size_t>& rows) {
  std::vector<float> out;
  out.reserve(rows.size() * 3);
  for (const std::size_t f : rows) {
    for (std::size_t k = 0; k < 3; ++k) out.push_back(k < b.dim ? to_f32(b.latent[f * b.dim + k]) : 0.0f);
  }
  return out;
}

ordered_json latent_json(const pipeline::AnalyzeResult& r, const HtmlOptions& o) {
  const motion::Clip& clip = r.clip;
  const std::size_t step = std::max<std::size_t>(1, ceil_div(clip.frames(), std::max<std::size_t>(1, o.max_latent_rows)));
  std::vector<std::size_t> rows;
  std::vector<std::uint8_t> valid;
  for (std::size_t f = 0; f < clip.frames(); f += step) {
    rows.push_back(f);
    valid.push_back(clip.valid(f) ? 1 : 0);
  }
  std::vector<std::size_t> keyframes;
  for (const auto& k : r.keyposes.keyposes) keyframes.push_back(k.frame);
  const reduce::BasisResult* kb = r.reduction.keypose.get();
  const reduce::BasisResult* ub = r.reduction.uniform.get();
  return {{"dim", r.reduction.dim},
          {"step", step},
          {"frames", rows.size()},
          {"valid", u8(valid)},
          {"keypose", kb != nullptr ? ordered_json(f32(latent3(*kb, rows))) : ordered_json(nullptr)},
          {"uniform", ub != nullptr ? ordered_json(f32(latent3(*ub, rows))) : ordered_json(nullptr)},
          {"keyposes", kb != nullptr ? ordered_json(f32(latent3(*kb, keyframes))) : ordered_json(nullptr)}};
}

ordered_json player_json(const pipeline::AnalyzeResult& r, const DisplaySkeleton& skeleton,
                         const HtmlOptions& o, Splices& splices) {
  const motion::Clip& clip = r.clip;
  const std::size_t points = skeleton.drawn();
  const std::size_t budget = std::max<std::size_t>(1, o.max_player_point_frames);
  const std::size_t step = std::max<std::size_t>(1, ceil_div(clip.frames() * points, budget));
  const std::size_t shown = ceil_div(clip.frames(), step);
  ordered_json tracks = ordered_json::array();
  ordered_json order = ordered_json::array();
  std::string note;
  const reduce::BasisResult* kb = r.reduction.keypose.get();
  const reduce::BasisResult* ub = r.reduction.uniform.get();
  const bool have = kb != nullptr && ub != nullptr && !kb->reconstruction_m.empty() &&
                    !ub->reconstruction_m.empty();
  if (have) {
    tracks.push_back(player_track("keypose", "Keypose-based reconstruction", kb->reconstruction_m,
                                  clip.frames(), skeleton, step));
    order.push_back("keypose");
  }
  tracks.push_back(player_track("original", "Original", clip.positions_m(), clip.frames(), skeleton, step));
  order.push_back("original");
  if (have) {
    tracks.push_back(player_track("uniform", "Uniform reconstruction", ub->reconstruction_m,
                                  clip.frames(), skeleton, step));
    order.push_back("uniform");
  } else if (kb == nullptr) {
    note = "No reconstructions: fewer than 2 keyposes, so there is no keypose or uniform basis.";
  } else {
    note = "No reconstructions: the analysis did not keep them.";
  }
  ordered_json keyposes_s = ordered_json::array();
  for (const auto& k : r.keyposes.keyposes) keyposes_s.push_back(k.time_s);
  ordered_json p = {{"rate_hz", clip.rate_hz() / static_cast<double>(step)},
                    {"step", step},
                    {"source_rate_hz", clip.rate_hz()},
                    {"frames", shown},
                    {"points", points},
                    {"bones", bones_json(skeleton)},
                    {"tracks", tracks},
                    {"order", order},
                    {"keyposes_s", keyposes_s},
                    {"audio", audio_json(r, o.audio, splices)}};
  if (!note.empty()) p["note"] = note;
  return p;
}

// The data element: JSON inside <script>, where "</script" would end the element early and "<!--"
// would change how the rest is parsed; every '<' written as the JSON escape "\u003c" (the same
// string) rules both out. A '<' only ever appears inside JSON strings, so the escape is always
// valid. The splices' tokens are replaced by their strings on the way.
std::string script_block(const std::string& json, const Splices& splices) {
  static constexpr std::string_view kOpen = "<script type=\"application/json\" id=\"keypose-data\">";
  static constexpr std::string_view kClose = "</script>";
  std::string out;
  out.reserve(kOpen.size() + json.size() + splices.bytes() + kClose.size());
  out.append(kOpen);
  const std::string& prefix = splices.prefix();
  std::size_t done = 0;
  std::size_t lt = json.find('<'), token = json.find(prefix);
  while (lt != std::string::npos || token != std::string::npos) {
    if (lt < token) {
      out.append(json, done, lt - done);
      out.append("\\u003c");
      done = lt + 1;
      lt = json.find('<', done);
    } else {
      out.append(json, done, token - done);
      std::size_t end = token + prefix.size(), index = 0;
      for (; end < json.size() && json[end] >= '0' && json[end] <= '9'; ++end) {
        index = index * 10 + static_cast<std::size_t>(json[end] - '0');
      }
      out.append(splices.payload(index));
      done = end;
      token = json.find(prefix, done);
    }
  }
  out.append(json, done);
  out.append(kClose);
  return out;
}

// Fills the template's placeholders, each found once in the template itself (so that nothing
// inserted — a script, the data — is ever searched for them).
std::string fill_template(std::string_view page,
                          const std::vector<std::pair<std::string_view, std::string_view>>& fills) {
  std::vector<std::pair<std::size_t, std::size_t>> at;  // (position, fill index)
  for (std::size_t i = 0; i < fills.size(); ++i) {
    const std::size_t pos = page.find(fills[i].first);
    if (pos == std::string_view::npos || page.find(fills[i].first, pos + 1) != std::string_view::npos) {
      throw std::logic_error("report template: the placeholder " + std::string(fills[i].first) +
                             " must appear exactly once");
    }
    at.emplace_back(pos, i);
  }
  std::sort(at.begin(), at.end());
  std::size_t size = page.size();
  for (const auto& fill : fills) size += fill.second.size();
  std::string out;
  out.reserve(size);
  std::size_t done = 0;
  for (const auto& [pos, i] : at) {
    out.append(page.substr(done, pos - done));
    out.append(fills[i].second);
    done = pos + fills[i].first.size();
  }
  out.append(page.substr(done));
  return out;
}

}  // namespace

const char* to_string(ReportAudio audio) noexcept {
  switch (audio) {
    case ReportAudio::embed: return "embed";
    case ReportAudio::link: return "link";
    case ReportAudio::none: return "none";
  }
  return "?";
}

ReportAudio parse_report_audio(std::string_view text) {
  if (text == "embed") return ReportAudio::embed;
  if (text == "link") return ReportAudio::link;
  if (text == "none") return ReportAudio::none;
  throw OptionError("report audio: expected embed, link or none, got \"" + std::string(text) + "\"");
}

std::string linked_song_name(const pipeline::AnalyzeResult& result) {
  if (result.audio.path.empty()) return "";
  return "song" + lower_extension(result.audio.path);
}

std::string report_html(const pipeline::AnalyzeResult& r, const HtmlOptions& o) {
  const DisplaySkeleton skeleton = display_skeleton(r.clip);
  Splices splices;
  ordered_json data = {{"schema", "keypose-report/1"},
                       {"title", fs::path(r.clip.source()).filename().string()},
                       {"result", ordered_json::parse(result_json(r))},
                       {"timeline", timeline_json(r)},
                       {"skeleton", skeleton_json(skeleton)},
                       {"gallery", gallery_json(r, skeleton)},
                       {"latent", latent_json(r, o)},
                       {"player", player_json(r, skeleton, o, splices)},
                       {"report_options",
                        {{"audio", to_string(o.audio)},
                         {"max_player_point_frames", o.max_player_point_frames},
                         {"max_latent_rows", o.max_latent_rows}}}};
  const std::string block = script_block(
      data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), splices);
  const std::string title = ::keypose::detail::xml_escape("keypose — " + data["title"].get<std::string>());
  return fill_template(detail::report_template(), {{"{{TITLE}}", title},
                                                   {"/*KEYPOSE_CSS*/", detail::report_css()},
                                                   {"/*KEYPOSE_PLAYER_JS*/", detail::player_js()},
                                                   {"/*KEYPOSE_REPORT_JS*/", detail::report_js()},
                                                   {"<!--KEYPOSE_DATA-->", block}});
}

}  // namespace keypose::report
