#include "keypose/io/dance_folder.hpp"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/atomic_file_internal.hpp"
#include "core/json_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::io {

namespace fs = std::filesystem;
using nlohmann::json;

const std::array<const char*, kDanceFolderPoints>& dance_folder_point_names() {
  static const std::array<const char*, kDanceFolderPoints> names = {
      "left_head",     "right_head",     "mid_torso",   "left_shoulder", "left_elbow",
      "left_forearm",  "left_wrist",     "left_waist",  "left_knee",     "left_ankle",
      "left_heel",     "left_toe",       "right_shoulder", "right_elbow", "right_forearm",
      "right_wrist",   "right_waist",    "right_knee",  "right_ankle",   "right_heel",
      "right_toe",     "right_arm_extra", "left_hand_extra"};
  return names;
}

std::vector<motion::Bone> dance_folder_bones() {
  using motion::Bone;
  using motion::BoneEnd;
  auto p = [](std::size_t a) { return BoneEnd{a, a}; };
  auto mid = [](std::size_t a, std::size_t b) { return BoneEnd{a, b}; };
  const BoneEnd neck = mid(3, 12);
  return {
      Bone{p(0), p(1)},          Bone{mid(0, 1), neck},     Bone{p(3), neck},
      Bone{p(12), neck},         Bone{p(3), p(4)},          Bone{p(4), p(5)},
      Bone{p(5), p(6)},          Bone{p(12), p(13)},        Bone{p(13), p(14)},
      Bone{p(14), p(15)},        Bone{p(2), neck},          Bone{p(2), p(7)},
      Bone{p(7), p(8)},          Bone{p(8), p(9)},          Bone{p(9), mid(10, 11)},
      Bone{p(10), p(11)},        Bone{p(2), p(16)},         Bone{p(16), p(17)},
      Bone{p(17), p(18)},        Bone{p(18), mid(19, 20)},  Bone{p(19), p(20)},
  };
}

bool is_dance_folder(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::is_regular_file(fs::path(dir) / "skeletons.json", ec);
}

namespace {

const char* type_name(const json& j) { return j.type_name(); }

json parse_json_file(const fs::path& path) {
  const std::string text = detail::read_file(path, detail::kDanceJsonLimit);
  if (text.empty()) throw InputError(path.string() + ": file is empty, expected a JSON object");
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann's message already says what was expected and what was found at which byte.
    std::ostringstream ss;
    ss << path.string() << ": byte " << e.byte << ": malformed JSON";
    if (e.byte >= text.size()) ss << " (the file ends early: truncated?)";
    ss << ": " << e.what();
    throw InputError(ss.str());
  } catch (const json::out_of_range& e) {
    // A number beyond a double's range ("1e999"): nlohmann names no byte, so find it.
    throw InputError(path.string() + ": byte " +
                     std::to_string(::keypose::detail::json_error_byte(text)) +
                     ": malformed JSON: " + e.what());
  }
}

[[noreturn]] void fail_at(const fs::path& file, const std::string& where, const std::string& what) {
  throw InputError(file.string() + ": " + where + ": " + what);
}

const json& member(const fs::path& file, const json& obj, const char* key) {
  if (!obj.is_object()) {
    fail_at(file, "top level", std::string("expected a JSON object, found ") + type_name(obj));
  }
  const auto it = obj.find(key);
  if (it == obj.end()) fail_at(file, "top level", std::string("missing key \"") + key + "\"");
  return *it;
}

long integer_member(const fs::path& file, const json& obj, const char* key) {
  const json& v = member(file, obj, key);
  if (v.is_number_integer()) return v.get<long>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e15) return static_cast<long>(d);
  }
  fail_at(file, key, std::string("expected an integer, found ") + type_name(v) + " " + v.dump());
}

// Reads one [x, y, z] triple.
void read_xyz(const fs::path& file, const json& v, const std::string& where, double* out) {
  if (!v.is_array() || v.size() != 3) {
    fail_at(file, where,
            std::string("expected [x, y, z], found ") +
                (v.is_array() ? "an array of " + std::to_string(v.size()) + " values"
                              : std::string(type_name(v))));
  }
  for (std::size_t k = 0; k < 3; ++k) {
    const json& c = v[k];
    if (!c.is_number()) {
      fail_at(file, where + "[" + std::to_string(k) + "]",
              std::string("expected a number, found ") + type_name(c) + " " + c.dump());
    }
    out[k] = c.get<double>();
  }
}

}  // namespace

const char* to_string(DanceClock clock) noexcept {
  switch (clock) {
    case DanceClock::span: return "span";
    case DanceClock::nominal: return "nominal";
  }
  return "?";
}

DanceClock parse_dance_clock(std::string_view text) {
  if (text == "span") return DanceClock::span;
  if (text == "nominal") return DanceClock::nominal;
  throw OptionError("--dance-clock: expected span or nominal, got \"" + std::string(text) + "\"");
}

motion::RawMotion read_dance_folder(const std::string& dir_string, DanceClock clock) {
  const fs::path dir(dir_string);
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir.string() + ": no such folder");
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir.string() + ": expected a dance folder (skeletons.json, config.json, audio)");
  }
  const fs::path skel_path = dir / "skeletons.json";
  const fs::path config_path = dir / "config.json";
  if (!fs::exists(skel_path, ec)) {
    throw InputError(dir.string() + ": not a dance folder: skeletons.json is missing");
  }
  if (!fs::exists(config_path, ec)) {
    throw InputError(dir.string() +
                     ": config.json is missing (it gives the audio offset: start_position)");
  }

  motion::RawMotion raw;
  raw.source = dir.string();
  raw.format = "dance-folder";
  raw.rate_hz = kDanceFolderRateHz;
  raw.unit = motion::LengthUnit::centimetre;
  raw.up_axis = motion::UpAxis::y;

  const json doc = parse_json_file(skel_path);
  const long length = integer_member(skel_path, doc, "length");
  const json& center = member(skel_path, doc, "center");
  const json& skeletons = member(skel_path, doc, "skeletons");
  if (!center.is_array()) {
    fail_at(skel_path, "center", std::string("expected an array of frames, found ") + type_name(center));
  }
  if (!skeletons.is_array()) {
    fail_at(skel_path, "skeletons",
            std::string("expected an array of frames, found ") + type_name(skeletons));
  }
  if (center.size() != skeletons.size()) {
    fail_at(skel_path, "center/skeletons",
            "mismatched lengths: center holds " + std::to_string(center.size()) +
                " frames, skeletons " + std::to_string(skeletons.size()));
  }
  const std::size_t frames = skeletons.size();
  if (frames == 0) fail_at(skel_path, "skeletons", "holds no frames");
  if (length < 0 || static_cast<std::size_t>(length) != frames) {
    fail_at(skel_path, "length",
            "says " + std::to_string(length) + " frames, but center and skeletons hold " +
                std::to_string(frames));
  }
  if (!skeletons[0].is_array() || skeletons[0].empty()) {
    fail_at(skel_path, "skeletons[0]", "expected an array of [x, y, z] points");
  }
  const std::size_t points = skeletons[0].size();

  std::vector<double> centre(frames * 3);
  std::vector<double> skel(frames * points * 3);
  for (std::size_t i = 0; i < frames; ++i) {
    read_xyz(skel_path, center[i], "center[" + std::to_string(i) + "]", &centre[i * 3]);
    const json& frame = skeletons[i];
    const std::string where = "skeletons[" + std::to_string(i) + "]";
    if (!frame.is_array()) {
      fail_at(skel_path, where, std::string("expected an array of points, found ") + type_name(frame));
    }
    if (frame.size() != points) {
      fail_at(skel_path, where,
              "holds " + std::to_string(frame.size()) + " points, frame 0 holds " +
                  std::to_string(points));
    }
    for (std::size_t j = 0; j < points; ++j) {
      read_xyz(skel_path, frame[j], where + "[" + std::to_string(j) + "]",
               &skel[(i * points + j) * 3]);
    }
  }

  raw.frames = frames;
  raw.positions.resize(frames * points * 3);
  for (std::size_t i = 0; i < frames; ++i) {
    for (std::size_t j = 0; j < points; ++j) {
      for (std::size_t k = 0; k < 3; ++k) {
        raw.positions[(i * points + j) * 3 + k] = skel[(i * points + j) * 3 + k] + centre[i * 3 + k];
      }
    }
  }
  // The two streams can freeze independently (the root track often longer than the pose):
  // a frame where either repeats bit for bit is not a real capture.
  const auto frozen_centre = motion::find_frozen_runs(centre, 3, 2);
  const auto frozen_skel = motion::find_frozen_runs(skel, points * 3, 2);
  raw.reader_frozen.assign(frames, 0);
  for (std::size_t i = 0; i < frames; ++i) {
    raw.reader_frozen[i] = static_cast<std::uint8_t>(frozen_centre[i] | frozen_skel[i]);
  }

  if (points == kDanceFolderPoints) {
    const auto& names = dance_folder_point_names();
    raw.names.assign(names.begin(), names.end());
    raw.bones = dance_folder_bones();
    raw.centre_points = {kDanceLeftWaist, kDanceRightWaist};
    raw.heading_pair = std::array<std::size_t, 2>{kDanceLeftWaist, kDanceRightWaist};
  } else {
    for (std::size_t j = 0; j < points; ++j) raw.names.push_back("p" + std::to_string(j));
    raw.warnings.push_back("frames hold " + std::to_string(points) + " points, not the format's " +
                           std::to_string(kDanceFolderPoints) +
                           ": no point names, bones or waist; the body centre is the centroid");
  }

  const json config = parse_json_file(config_path);
  const long start = integer_member(config_path, config, "start_position");
  const long end = integer_member(config_path, config, "end_position");
  if (start < 0) {
    fail_at(config_path, "start_position", "must be ≥ 0, found " + std::to_string(start));
  }
  if (end < start) {
    fail_at(config_path, "end_position",
            "must be ≥ start_position (" + std::to_string(start) + "), found " + std::to_string(end));
  }
  raw.audio_offset_s = static_cast<double>(start) / kDanceFolderRateHz;
  const auto span = static_cast<std::size_t>(end - start);
  if (frames > span) {
    raw.warnings.push_back("the motion holds " + std::to_string(frames) +
                           " frames, more than end_position − start_position = " +
                           std::to_string(span));
  }
  raw.time_base.nominal_rate_hz = kDanceFolderRateHz;
  raw.time_base.span_start_s = static_cast<double>(start) / kDanceFolderRateHz;
  raw.time_base.span_end_s = static_cast<double>(end) / kDanceFolderRateHz;
  raw.time_base.rule = to_string(DanceClock::nominal);
  if (clock == DanceClock::span) {
    const double span_rate = span > 0 ? kDanceFolderRateHz * static_cast<double>(frames) /
                                            static_cast<double>(span)
                                      : 0.0;
    if (span > 0 && std::abs(span_rate / kDanceFolderRateHz - 1.0) <= kDanceSpanMaxDeviation) {
      raw.rate_hz = span_rate;
      raw.time_base.rule = to_string(DanceClock::span);
    } else {
      std::ostringstream ss;
      ss << config_path.string() << ": the span " << start << "–" << end << " ("
         << span << " frames at 25 Hz) does not fit the " << frames
         << " frames of skeletons.json (its rate would be " << span_rate
         << " Hz): the frames are timed at the nominal 25 Hz";
      raw.warnings.push_back(ss.str());
    }
  }

  raw.audio_path = dance_folder_song(dir_string);
  return raw;
}

std::string dance_folder_song(const std::string& dir_string) {
  const fs::path dir(dir_string);
  std::error_code ec;
  for (const char* name : {"audio.mp3", "audio.wav", "audio.flac", "audio.ogg"}) {
    if (fs::is_regular_file(dir / name, ec)) return (dir / name).string();
  }
  return "";
}

void write_dance_folder(const std::string& dir_string, const std::vector<double>& world_cm,
                        std::size_t frames, long start_position, long end_position) {
  const std::size_t n = kDanceFolderPoints;
  if (world_cm.size() != frames * n * 3) {
    throw InputError(dir_string + ": write_dance_folder needs frames × 23 × 3 coordinates");
  }
  const fs::path dir(dir_string);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create folder: " + ec.message());

  json center = json::array();
  json skeletons = json::array();
  for (std::size_t i = 0; i < frames; ++i) {
    const double* w = world_cm.data() + i * n * 3;
    std::array<double, 3> c{};
    for (std::size_t k = 0; k < 3; ++k) {
      c[k] = 0.5 * (w[kDanceLeftWaist * 3 + k] + w[kDanceRightWaist * 3 + k]);
    }
    center.push_back({c[0], c[1], c[2]});
    json frame = json::array();
    for (std::size_t j = 0; j < n; ++j) {
      frame.push_back({w[j * 3] - c[0], w[j * 3 + 1] - c[1], w[j * 3 + 2] - c[2]});
    }
    skeletons.push_back(std::move(frame));
  }
  const json doc = {{"length", frames}, {"center", std::move(center)}, {"skeletons", std::move(skeletons)}};
  detail::write_file_atomically(dir / "skeletons.json", doc.dump());
  const json config = {{"start_position", start_position}, {"end_position", end_position}};
  detail::write_file_atomically(dir / "config.json", config.dump());
}

}  // namespace keypose::io
