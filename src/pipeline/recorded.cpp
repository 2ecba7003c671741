#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/json_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"
#include "pipeline/recorded_internal.hpp"

namespace keypose::pipeline::detail {

namespace fs = std::filesystem;
using nlohmann::json;

bool is_analysis_folder(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec) && !io::is_dance_folder(path) &&
         fs::exists(fs::path(path) / "result.json", ec);
}

// The settings an analysis folder's result.json records (its "options" and "input"), as the
// command line would give them.
AnalyzeSettings settings_of_analysis(const fs::path& dir, std::string& motion,
                                     std::vector<std::string>& warnings) {
  const fs::path file = dir / "result.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot be read");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  json doc = json::parse(text, nullptr, false);
  if (doc.is_discarded()) {
    throw InputError(file.string() + ": byte " +
                     std::to_string(::keypose::detail::json_error_byte(text)) + ": not valid JSON");
  }
  auto at = [&](const json& j, const char* key, const std::string& where) -> const json& {
    if (!j.is_object() || !j.contains(key)) {
      throw InputError(file.string() + ": " + where + key +
                       ": missing (not a result.json of keypose analyze?)");
    }
    return j.at(key);
  };
  const json& input = at(doc, "input", "");
  const json& source = at(at(input, "motion", "input."), "source", "input.motion.");
  if (!source.is_string() || source.get<std::string>().empty()) {
    throw InputError(file.string() + ": input.motion.source: expected the motion's path");
  }
  motion = source.get<std::string>();
  std::error_code ec;
  if (!fs::exists(motion, ec)) {
    throw InputError(file.string() + ": input.motion.source: " + motion +
                     " does not exist (a relative path is taken from the current folder)");
  }
  AnalyzeSettings s;
  const json& audio = at(input, "audio", "input.");
  if (audio.contains("path") && audio["path"].is_string())
    s.audio = audio["path"].get<std::string>();
  if (!s.audio.empty() && !fs::exists(s.audio, ec)) {
    throw InputError(file.string() + ": input.audio.path: " + s.audio +
                     " does not exist (a relative path is taken from the current folder)");
  }
  const json& o = at(doc, "options", "");
  auto num = [&](const char* key, double& field) {
    if (o.contains(key) && o[key].is_number()) field = o[key].get<double>();
  };
  auto word = [&](const char* key, std::string& field) {
    if (o.contains(key) && o[key].is_string()) field = o[key].get<std::string>();
  };
  auto names = [&](const char* key, std::string& field) {
    if (!o.contains(key) || !o[key].is_array()) return;
    std::string list;
    for (const auto& n : o[key]) {
      if (!n.is_string()) continue;
      list += (list.empty() ? "" : ",") + n.get<std::string>();
    }
    field = list;
  };
  num("rate_hz", s.rate_hz);
  word("asf_path", s.asf);
  word("take", s.take);
  word("dance_clock", s.dance_clock);
  word("sync", s.sync);
  num("sync_search_s", s.sync_search_s);
  num("sync_max_drift", s.sync_max_drift);
  if (o.contains("frozen_min_frames") && o["frozen_min_frames"].is_number_unsigned()) {
    s.frozen_min_frames = o["frozen_min_frames"].get<std::size_t>();
  }
  if (o.contains("up_axis") && o["up_axis"].is_string())
    s.up_axis = o["up_axis"].get<std::string>();
  word("gap_fill", s.gap_fill);
  num("max_gap_s", s.max_gap_s);
  num("lowpass_hz", s.lowpass_hz);
  names("centre_names", s.centre);
  names("heading_names", s.heading);
  num("velocity_window_s", s.velocity_window_s);
  if (o.contains("energy_form") && o["energy_form"].is_string()) {
    s.energy = o["energy_form"].get<std::string>() == "vector_sum" ? "vector" : "speed";
  }
  num("threshold_quantile", s.threshold_quantile);
  if (o.contains("threshold_mode") && o["threshold_mode"] == "absolute")
    num("threshold_m_s", s.threshold_m_s);
  num("minimum_half_window_s", s.minimum_half_window_s);
  num("min_bpm", s.min_bpm);
  num("max_bpm", s.max_bpm);
  num("tempo_hint_bpm", s.tempo_hint_bpm);
  if (o.contains("tempo_mode") && o["tempo_mode"] == "constant") s.constant_tempo = true;
  num("window_s", s.window_s);
  word("window_centre", s.window_centre);
  word("beat_level", s.beat_level);
  word("pose", s.pose);
  if (o.contains("dim") && o["dim"].is_number_unsigned()) s.dim = o["dim"].get<std::size_t>();
  if (o.contains("audio_offset_s") && o["audio_offset_s"].is_number()) {
    s.audio_offset_s = o["audio_offset_s"].get<double>();
  }
  if (o.contains("weights") && o["weights"].is_array()) {
    warnings.push_back(file.string() +
                       ": the analysis used marker weights from a file; the retime's analyses "
                       "use uniform weights (give the motion and --weights to keep them)");
  }
  return s;
}

}  // namespace keypose::pipeline::detail
