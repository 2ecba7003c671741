#include "keypose/pipeline/settings.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/pause/weights.hpp"

namespace keypose::pipeline {

namespace {

// Throws OptionError unless `value` is one of `allowed`: "--energy: expected speed or vector, got \"x\"".
void require_one_of(const char* option, const std::string& value,
                    std::initializer_list<std::string_view> allowed) {
  if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return;
  std::string list;
  std::size_t i = 0;
  for (std::string_view a : allowed) {
    if (i > 0) list += i + 1 == allowed.size() ? " or " : ", ";
    list += a;
    ++i;
  }
  throw OptionError(std::string(option) + ": expected " + list + ", got \"" + value + "\"");
}

}  // namespace

std::vector<std::string> split_names(const std::string& list) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    std::string name = list.substr(start, comma - start);
    const auto b = name.find_first_not_of(' ');
    const auto e = name.find_last_not_of(' ');
    out.push_back(b == std::string::npos ? std::string() : name.substr(b, e - b + 1));
    start = comma + 1;
  }
  return out;
}

AnalyzeOptions AnalyzeSettings::options() const {
  require_one_of("--pose", pose, {"world", "relative", "heading"});
  require_one_of("--energy", energy, {"speed", "vector"});
  require_one_of("--gap-fill", gap_fill, {"none", "linear", "cubic"});
  require_one_of("--dance-clock", dance_clock, {"span", "nominal"});
  require_one_of("--sync", sync, {"auto", "off"});
  require_one_of("--beat-level", beat_level, {"auto", "music"});
  require_one_of("--window-centre", window_centre, {"beat", "dancer"});
  if (!up_axis.empty()) {
    require_one_of("--up-axis", up_axis, {"x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z"});
  }
  if (!weights_preset.empty()) {
    const auto& presets = pause::weight_presets();
    if (std::find(presets.begin(), presets.end(), weights_preset) == presets.end()) {
      std::string list;
      for (std::size_t i = 0; i < presets.size(); ++i) {
        list += (i == 0 ? "" : i + 1 == presets.size() ? " or " : ", ") + presets[i];
      }
      throw OptionError("--weights-preset: expected " + list + ", got \"" + weights_preset + "\"");
    }
    if (!weights.empty()) throw OptionError("--weights-preset: excludes --weights (give one of them)");
  }

  if (!(std::isfinite(default_weight) && default_weight >= 0.0)) {
    // Checked even without --weights: a weight that could never be used is a mistake all the same.
    throw OptionError("default_weight: must be a finite weight ≥ 0, got " + detail::to_text(default_weight));
  }
  AnalyzeOptions o;
  o.audio_path = audio;
  o.audio_offset_s = audio_offset_s;
  o.reduce.space = reduce::parse_pose_space(pose);
  o.reduce.dim = dim;
  o.vocabulary.classes = classes;
  o.keypose.window_s = window_s;
  o.window_on_dancer = window_centre == "dancer";
  o.sync.mode = sync::parse_mode(sync);
  o.sync.search_s = sync_search_s;
  o.sync.max_drift = sync_max_drift;
  o.beat_level = sync::parse_level_mode(beat_level);
  o.read.dance_clock = io::parse_dance_clock(dance_clock);
  o.beat.min_bpm = min_bpm;
  o.beat.max_bpm = max_bpm;
  o.beat.tempo_hint_bpm = tempo_hint_bpm;
  if (constant_tempo) o.beat.mode = beat::TempoMode::constant;
  o.pause.form = energy == "vector" ? pause::EnergyForm::vector_sum : pause::EnergyForm::speed_sum;
  o.pause.threshold_quantile = threshold_quantile;
  if (threshold_m_s != 0.0) {  // 0 = unset; a negative or NaN speed is refused by validate()
    o.pause.threshold_mode = pause::ThresholdMode::absolute;
    o.pause.threshold_m_s = threshold_m_s;
  }
  o.pause.velocity_window_s = velocity_window_s;
  o.pause.minimum_half_window_s = minimum_half_window_s;
  o.prepare.frozen_min_frames = frozen_min_frames;
  o.read.rate_hz = rate_hz;
  o.read.asf_path = asf;
  o.read.take = take;
  if (!up_axis.empty()) o.prepare.up_axis = motion::parse_up_axis(up_axis);
  o.prepare.gap_fill = motion::parse_gap_fill(gap_fill);
  o.prepare.max_gap_s = max_gap_s;
  o.prepare.lowpass_hz = lowpass_hz;
  if (!centre.empty()) o.prepare.centre_names = split_names(centre);
  if (!heading.empty()) {
    o.prepare.heading_names = split_names(heading);
    if (o.prepare.heading_names.size() != 2) {
      throw OptionError("--heading: expected LEFT,RIGHT (two point names), got \"" + heading + "\"");
    }
  }
  return o;
}

AnalyzeOptions AnalyzeSettings::options_for(const motion::Clip& clip) const {
  AnalyzeOptions o = options();
  if (!weights.empty()) {
    o.pause.weights = pause::read_weights(weights, clip.names(), default_weight);
  } else if (!weights_preset.empty()) {
    o.pause.weights = pause::preset_weights(weights_preset, clip.names());
  }
  return o;
}

}  // namespace keypose::pipeline
