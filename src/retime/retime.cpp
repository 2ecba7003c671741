// retime(): the dance's beats, the new song's, the time map and the resampled motion.

#include "keypose/retime/retime.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/json_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/sync/level.hpp"
#include "pipeline/recorded_internal.hpp"
#include "retime/resample_internal.hpp"

namespace keypose::retime {

namespace fs = std::filesystem;
using nlohmann::json;

void Options::validate() const {
  if (to_song.empty() == (tempo_bpm == 0.0)) {
    throw OptionError(to_song.empty() ? "retime: give the new song (--to SONG) or a tempo (--tempo-bpm B)"
                                      : "retime: --to and --tempo-bpm exclude each other (give one)");
  }
  if (tempo_bpm != 0.0 && !(std::isfinite(tempo_bpm) && tempo_bpm >= kMinTempoBpm && tempo_bpm <= kMaxTempoBpm)) {
    throw OptionError("--tempo-bpm: must be a tempo from 30 to 300 BPM, got " + ::keypose::detail::to_text(tempo_bpm));
  }
  if (start_beat && *start_beat < 0) {
    throw OptionError("--start-beat: must be a beat of the new song, 0 (its first) or later, got " +
                      std::to_string(*start_beat));
  }
  if (!(rate_hz == 0.0 || (std::isfinite(rate_hz) && rate_hz >= 1.0 && rate_hz <= 1000.0))) {
    throw OptionError("--out-rate-hz: must be 0 (the input's rate) or a rate from 1 to 1000 Hz, got " +
                      ::keypose::detail::to_text(rate_hz));
  }
}

namespace {

double median_interval(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

std::string seconds(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f s", s);
  return buf;
}

pipeline::AnalyzeResult analyse(const std::string& motion, const pipeline::AnalyzeSettings& settings) {
  const pipeline::AnalyzeOptions base = settings.options();
  base.validate();
  pipeline::Inputs in = pipeline::load_inputs(motion, base);
  const pipeline::AnalyzeOptions o = settings.options_for(in.clip);
  return pipeline::analyze(std::move(in.clip), o, std::move(in.song));
}

// The new song's beats at the dance's level: the same level (name and phase) among the new
// song's metrical levels, else its own beats.
std::vector<double> target_beats(const std::string& song, const pipeline::AnalyzeResult& r,
                                 double& music_bpm, std::vector<std::string>& warnings) {
  beat::BeatResult music = beat::track_file(song, r.options.beat);
  music_bpm = music.tempo_bpm;
  for (const auto& w : music.warnings) warnings.push_back(song + ": " + w);
  if (music.beats_s.size() < 2) {
    throw InputError(song + ": " + std::to_string(music.beats_s.size()) +
                     " beats found (silence, or no pulse the tracker can follow): a dance needs beats to "
                     "land on");
  }
  const sync::Level& chosen = r.level.levels.at(std::min(r.level.chosen, r.level.levels.size() - 1));
  if (chosen.factor == 1.0) return music.beats_s;
  sync::LevelOptions lo;
  lo.min_bpm = r.options.beat.min_bpm;
  lo.max_bpm = r.options.beat.max_bpm;
  lo.keypose_window_s = r.options.keypose.window_s;
  for (const sync::Level& level : sync::metrical_levels(music, lo)) {
    if (level.name == chosen.name && level.phase == chosen.phase && level.beats_s.size() >= 2) {
      return level.beats_s;
    }
  }
  warnings.push_back(song + ": its beats at the dance's level (" + chosen.name + ") are not available; its own beats are used");
  return music.beats_s;
}

}  // namespace

Result retime(const std::string& input, const Options& options) {
  options.validate();
  Result out;
  std::string motion_path = input;
  pipeline::AnalyzeSettings settings = options.analysis;
  std::error_code ec;
  if (fs::is_directory(input, ec) && !io::is_dance_folder(input) && fs::exists(fs::path(input) / "result.json", ec)) {
    const pipeline::AnalyzeSettings recorded =
        pipeline::detail::settings_of_analysis(input, motion_path, out.warnings);
    settings = recorded;
  }
  out.input = motion_path;
  out.format = io::detect_format(motion_path);
  if (!options.to_song.empty() && !fs::is_regular_file(options.to_song, ec)) {
    throw InputError(options.to_song + (fs::exists(options.to_song, ec) ? ": is not a file (a song file is needed)"
                                                                        : ": no such song file"));
  }

  // A skeleton whose channels cannot be resampled as rotations is refused before the analysis.
  std::optional<io::BvhDocument> doc;
  if (out.format == io::MotionFormat::bvh || out.format == io::MotionFormat::amc ||
      io::is_animation_format(out.format)) {
    doc = io::read_as_bvh(motion_path, settings.options().read);
    (void)io::resample_bvh(*doc, {0.0}, doc->frame_time_s);
  }

  // The dance: its analysis (beats, keyposes, the clock) and its motion as stored.
  const pipeline::AnalyzeResult r = analyse(motion_path, settings);
  if (r.keyposes.keyposes.empty()) {
    throw InputError(motion_path + ": no keyposes (" + std::to_string(r.beats_motion_s.size()) + " beats, " +
                     std::to_string(r.pauses.candidates.size()) +
                     " pause candidates): nothing would land on the new beats");
  }
  const motion::RawMotion raw = io::read_motion(motion_path, settings.options().read);
  if (raw.frames != r.clip.frames()) {
    throw InputError(motion_path + ": read " + std::to_string(raw.frames) + " frames but prepared " +
                     std::to_string(r.clip.frames()));
  }
  // Motion time on the input's own clock (frame / its read rate), from the analysis's clock (after
  // the sync): the same frame index.
  const double read_rate = raw.rate_hz;
  out.source_rate_hz = read_rate;
  const double to_read_clock = r.clip.rate_hz() / read_rate;
  std::vector<double> dance;  // the dance's beats, motion time on its own clock
  for (double b : r.beats_motion_s) dance.push_back(b * to_read_clock);
  if (dance.size() < 2) {
    throw InputError(motion_path + ": " + std::to_string(dance.size()) +
                     " beat inside the motion: a time map needs two");
  }
  const double dance_first_song_s = r.beats_motion_s.front() + r.audio.offset_s;
  out.beat_level = r.level.levels.empty() ? "×1" : r.level.level;

  // The new song's beats.
  std::vector<double> target;
  if (!options.to_song.empty()) {
    double music_bpm = 0.0;
    target = target_beats(options.to_song, r, music_bpm, out.warnings);
    out.song = options.to_song;
  } else {
    const double period = 60.0 / options.tempo_bpm;
    const std::size_t k0 = options.start_beat ? static_cast<std::size_t>(*options.start_beat)
                                              : static_cast<std::size_t>(std::max(0.0, std::round(dance_first_song_s / period)));
    if (static_cast<double>(k0) * period > kMaxTempoSongS) {
      throw InputError("--start-beat " + std::to_string(k0) + " at " + ::keypose::detail::to_text(options.tempo_bpm) +
                       " BPM is at song time " + seconds(static_cast<double>(k0) * period) +
                       ": a tempo's song is written up to one hour");
    }
    for (std::size_t k = 0; k < k0 + dance.size() + 1; ++k) target.push_back(static_cast<double>(k) * period);
  }

  // K, and the beats that are paired.
  long k = 0;
  if (options.start_beat) {
    k = *options.start_beat;
  } else {
    const auto nearest = std::min_element(target.begin(), target.end(), [&](double a, double b) {
      return std::abs(a - dance_first_song_s) < std::abs(b - dance_first_song_s);
    });
    k = static_cast<long>(nearest - target.begin());
  }
  if (static_cast<std::size_t>(k) >= target.size()) {
    throw InputError("--start-beat " + std::to_string(k) + " is past the new song's last beat: " +
                     (out.song.empty() ? std::string("the tempo grid") : out.song) + " has " +
                     std::to_string(target.size()) + " beats (0 to " + std::to_string(target.size() - 1) + ")");
  }
  out.start_beat = k;
  std::size_t pairs = dance.size();
  const std::size_t available = target.size() - static_cast<std::size_t>(k);
  bool cut = false;
  if (available < pairs) {
    if (!options.truncate) {
      throw InputError(out.song + ": has " + std::to_string(available) + " beats from beat " + std::to_string(k) +
                       " on, the dance " + std::to_string(pairs) + " (its beats from " + seconds(dance.front()) +
                       " to " + seconds(dance.back()) +
                       "); --truncate cuts the dance after the new song's last beat");
    }
    if (available < 2) {
      throw InputError(out.song + ": has " + std::to_string(available) + " beat from beat " + std::to_string(k) +
                       " on: a time map needs two");
    }
    pairs = available;
    cut = true;
    out.warnings.push_back("the new song has " + std::to_string(available) + " beats from beat " + std::to_string(k) +
                           " on for the dance's " + std::to_string(dance.size()) + ": the dance is cut after its beat " +
                           std::to_string(pairs - 1) + " (--truncate)");
  }
  std::vector<double> src(dance.begin(), dance.begin() + static_cast<std::ptrdiff_t>(pairs));
  std::vector<double> dst(target.begin() + k, target.begin() + k + static_cast<std::ptrdiff_t>(pairs));
  for (std::size_t j = 0; j < pairs; ++j) out.knots.push_back({src[j], dst[j]});
  const TimeMap map(dst, src);

  out.tempo_bpm_source = 60.0 / median_interval(src);
  out.tempo_bpm_target = 60.0 / median_interval(dst);
  out.tempo_ratio = out.tempo_bpm_target / out.tempo_bpm_source;
  if (!(out.tempo_ratio >= kMinTempoRatio && out.tempo_ratio <= kMaxTempoRatio)) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "tempo ratio %.3f (%.1f → %.1f BPM) is outside [%.1f, %.1f]: the retimed dance will look "
                  "wrong (sped up, steps become hops; slowed down, holds become freezes)",
                  out.tempo_ratio, out.tempo_bpm_source, out.tempo_bpm_target, kMinTempoRatio, kMaxTempoRatio);
    out.warnings.push_back(buf);
  }

  // The output frames: rate, first frame's song time, count.
  const bool folder = out.format == io::MotionFormat::dance_folder;
  if (folder && options.rate_hz > 0.0 && options.rate_hz != io::kDanceFolderRateHz) {
    throw OptionError("--out-rate-hz: a dance folder is written at its format's 25 Hz, got " +
                      ::keypose::detail::to_text(options.rate_hz) + " (convert the input to .c3d, .trc or .csv for another rate)");
  }
  out.rate_hz = options.rate_hz > 0.0 ? options.rate_hz : folder ? io::kDanceFolderRateHz : read_rate;
  const double last_source_s = static_cast<double>(raw.frames - 1) / read_rate;
  double start_song_s = map.target_at(0.0);
  double end_song_s = map.target_at(last_source_s);
  if (cut) {
    // The rest of the last paired beat: up to the next dance beat's image, or the motion's end.
    const double next = pairs < dance.size() ? map.target_at(dance[pairs]) : end_song_s;
    end_song_s = std::min(end_song_s, next);
  }
  if (folder) {
    // A dance folder says its start in 25-Hz song frames.
    double n0 = std::round(start_song_s * io::kDanceFolderRateHz);
    if (n0 < 0.0) {
      out.warnings.push_back("the dance's first " + seconds(-start_song_s) +
                             " would play before the new song starts (a dance folder starts at song time 0 or "
                             "later): cut");
      n0 = 0.0;
    }
    start_song_s = n0 / io::kDanceFolderRateHz;
  }
  const double span = (end_song_s - start_song_s) * out.rate_hz;
  if (!(span >= 1.0)) {
    throw InputError(motion_path + ": the retimed dance would last under two frames at " + ::keypose::detail::to_text(out.rate_hz) + " Hz");
  }
  if (options.to_song.empty() && end_song_s > kMaxTempoSongS) {
    throw InputError("--start-beat " + std::to_string(k) + " at " + ::keypose::detail::to_text(options.tempo_bpm) +
                     " BPM puts the dance's end at song time " + seconds(end_song_s) +
                     ": a tempo's song is written up to one hour");
  }
  const auto frames = static_cast<std::size_t>(std::floor(span + 1e-6)) + 1;
  out.audio_offset_s = start_song_s;
  out.source_frames.resize(frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const double song_s = start_song_s + static_cast<double>(i) / out.rate_hz;
    out.source_frames[i] = std::clamp(map.source_at(song_s) * read_rate, 0.0, static_cast<double>(raw.frames - 1));
  }

  for (const auto& kp : r.keyposes.keyposes) {
    const double source_s = kp.beat_s * to_read_clock;
    const double target_s = map.target_at(source_s);
    if (target_s < start_song_s - 0.5 / out.rate_hz || target_s > end_song_s + 0.5 / out.rate_hz) continue;
    out.keyposes.push_back({source_s, target_s});
  }
  // A keypose's own beat is a knot: land it there exactly, not to the bisection's last bit.
  for (auto& kp : out.keyposes) {
    for (const auto& knot : out.knots) {
      if (std::abs(knot.source_s - kp.source_s) < 1e-9) kp.target_s = knot.target_s;
    }
  }

  if (out.format == io::MotionFormat::bvh || out.format == io::MotionFormat::amc ||
      io::is_animation_format(out.format)) {
    // A skeleton: its channels resampled (rotations as quaternions), its points from them.
    std::vector<double> times(out.source_frames.size());
    for (std::size_t i = 0; i < times.size(); ++i) times[i] = out.source_frames[i] * doc->frame_time_s;
    out.bvh = io::resample_bvh(*doc, times, 1.0 / out.rate_hz);
    out.bvh->source.clear();
    out.motion = io::bvh_motion(*out.bvh);
    out.motion.source = motion_path;
    out.motion.audio_offset_s = out.audio_offset_s;
    out.motion.audio_path = out.song;
    return out;
  }
  out.motion = detail::resample_positions(raw, out.source_frames, out.rate_hz);
  out.motion.audio_offset_s = out.audio_offset_s;
  out.motion.audio_path = out.song;
  return out;
}

}  // namespace keypose::retime
