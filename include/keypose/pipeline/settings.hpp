// The options of `keypose analyze` as the command line spells them: one field per long option
// (`--max-gap-s` → `max_gap_s`), with the command line's defaults. The CLI binds its flags to these
// fields and the Python module (`keypose.analyze(**options)`, docs/python.md) its keyword
// arguments, so both turn the same words into the same AnalyzeOptions.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"
#include "keypose/pipeline/analyze.hpp"

namespace keypose::pipeline {

struct AnalyzeSettings {
  // Reading the motion.
  double rate_hz = io::ReadOptions{}.rate_hz;  ///< --rate-hz: frame rate, Hz; 0 = the file's
  std::string asf;                             ///< --asf: AMC skeleton; "" = beside the .amc
  std::string take;                            ///< --take: FBX/glTF/Collada animation; "" = the first
  std::string dance_clock = io::to_string(io::DanceClock::span);  ///< --dance-clock: span | nominal
  // The song.
  std::string audio;                     ///< --audio: song file; "" = the one beside the motion
  std::optional<double> audio_offset_s;  ///< --audio-offset-s: song time of frame 0, s; unset = the files'
  std::string sync = sync::to_string(sync::Options{}.mode);  ///< --sync: auto | off
  double sync_search_s = sync::Options{}.search_s;  ///< --sync-search-s, s; 0 = ± one beat
  double sync_max_drift = sync::Options{}.max_drift;  ///< --sync-max-drift: ratio; 0.03 = ±3 %
  // Preparation.
  std::size_t frozen_min_frames = motion::PrepareOptions{}.frozen_min_frames;  ///< --frozen-min-frames
  std::string up_axis;  ///< --up-axis: x | y | z | -x | -y | -z; "" = the file's, checked against the data
  std::string gap_fill = motion::to_string(motion::PrepareOptions{}.gap_fill);  ///< --gap-fill
  double max_gap_s = motion::PrepareOptions{}.max_gap_s;    ///< --max-gap-s, s
  double lowpass_hz = motion::PrepareOptions{}.lowpass_hz;  ///< --lowpass-hz, Hz; 0 = off
  std::string centre;   ///< --centre: NAME[,NAME…]; "" = the reader's, else found by name
  std::string heading;  ///< --heading: LEFT,RIGHT; "" = the reader's, else found by name
  // Energies and pause candidates.
  std::string energy = "speed";  ///< --energy: speed | vector
  double threshold_quantile = pause::Options{}.threshold_quantile;  ///< --threshold-quantile
  /// --threshold-m-s, m/s: 0 = unset (the quantile); any other value replaces the quantile and
  /// must be in (0, 1000] (AnalyzeOptions::validate refuses a negative or NaN one).
  double threshold_m_s = 0.0;
  double velocity_window_s = pause::Options{}.velocity_window_s;          ///< --velocity-window-s
  double minimum_half_window_s = pause::Options{}.minimum_half_window_s;  ///< --minimum-half-window-s
  std::string weights;         ///< --weights: marker weights file ("name,weight" lines)
  std::string weights_preset;  ///< --weights-preset: uniform | extremities
  double default_weight = 1.0;  ///< --default-weight: of markers the weights file does not list
  // Beats.
  double min_bpm = beat::TrackOptions{}.min_bpm;                ///< --min-bpm, BPM
  double max_bpm = beat::TrackOptions{}.max_bpm;                ///< --max-bpm, BPM
  double tempo_hint_bpm = beat::TrackOptions{}.tempo_hint_bpm;  ///< --tempo-hint-bpm, BPM; 0 = none
  bool constant_tempo = false;                                  ///< --constant-tempo
  std::string beat_level = sync::to_string(sync::LevelMode::automatic);  ///< --beat-level: auto | music
  // Keyposes and PCA.
  double window_s = keypose::Options{}.window_s;  ///< --window-s, s
  std::string window_centre = "beat";  ///< --window-centre: beat | dancer
  std::string pose = reduce::to_string(reduce::Options{}.space);  ///< --pose: world | relative | heading
  std::size_t dim = reduce::Options{}.dim;  ///< --dim
  std::size_t classes = 0;  ///< --classes: pose vocabulary classes; 0 = chosen from the data

  /// Calls f(name, field) for every field above, in that order, `field` a const reference: the one
  /// list of the settings by name (the batch's record and resume fingerprint, docs/batch.md).
  template <typename F>
  void for_each(F&& f) const {
    f("rate_hz", rate_hz);
    f("asf", asf);
    f("take", take);
    f("dance_clock", dance_clock);
    f("audio", audio);
    f("audio_offset_s", audio_offset_s);
    f("sync", sync);
    f("sync_search_s", sync_search_s);
    f("sync_max_drift", sync_max_drift);
    f("frozen_min_frames", frozen_min_frames);
    f("up_axis", up_axis);
    f("gap_fill", gap_fill);
    f("max_gap_s", max_gap_s);
    f("lowpass_hz", lowpass_hz);
    f("centre", centre);
    f("heading", heading);
    f("energy", energy);
    f("threshold_quantile", threshold_quantile);
    f("threshold_m_s", threshold_m_s);
    f("velocity_window_s", velocity_window_s);
    f("minimum_half_window_s", minimum_half_window_s);
    f("weights", weights);
    f("weights_preset", weights_preset);
    f("default_weight", default_weight);
    f("min_bpm", min_bpm);
    f("max_bpm", max_bpm);
    f("tempo_hint_bpm", tempo_hint_bpm);
    f("constant_tempo", constant_tempo);
    f("beat_level", beat_level);
    f("window_s", window_s);
    f("window_centre", window_centre);
    f("pose", pose);
    f("dim", dim);
    f("classes", classes);
  }

  /// The library's options (weights excepted: they need the motion's marker names, see
  /// options_for). Throws OptionError naming the option by its long name (`--energy`) for a word
  /// outside its set, for --weights with --weights-preset, and for a --heading that is not two
  /// names; ranges are checked by AnalyzeOptions::validate() and the stages.
  AnalyzeOptions options() const;
  /// options() plus the marker weights of `clip` from --weights (read_weights: InputError naming
  /// the file and line) or --weights-preset (preset_weights).
  AnalyzeOptions options_for(const motion::Clip& clip) const;
};

/// "a, b,c" → {"a", "b", "c"}: a comma-separated list of point names, spaces around names dropped.
std::vector<std::string> split_names(const std::string& list);

}  // namespace keypose::pipeline
