#include "keypose/pipeline/analyze.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <future>
#include <optional>
#include <sstream>

#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"

namespace keypose::pipeline {

namespace fs = std::filesystem;

namespace {

/// Makes `beats` the beats of `level` (a level other than the music's own): times, tempo, period,
/// phase and a tempo curve of one point per beat (60 / the centred inter-beat interval).
void use_level(beat::BeatResult& beats, const sync::Level& level) {
  beats.beats_s = level.beats_s;
  const std::vector<double>& b = beats.beats_s;
  std::vector<double> intervals;
  for (std::size_t i = 1; i < b.size(); ++i) intervals.push_back(b[i] - b[i - 1]);
  if (!intervals.empty()) {
    std::vector<double> sorted = intervals;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                     sorted.end());
    beats.period_s = sorted[sorted.size() / 2];
    beats.tempo_bpm = 60.0 / beats.period_s;
  }
  beats.phase_s = b.empty() ? 0.0 : b.front();
  beats.tempo_curve.clear();
  for (std::size_t i = 0; i < b.size() && b.size() >= 2; ++i) {
    const std::size_t lo = i == 0 ? 0 : i - 1;
    const std::size_t hi = i + 1 < b.size() ? i + 1 : i;
    const double ibi = (b[hi] - b[lo]) / static_cast<double>(hi - lo);
    beats.tempo_curve.push_back({b[i], 60.0 / ibi});
  }
  beats.downbeats_s.clear();
  beats.beats_per_bar = 0;
}

/// What the CLI, the report and the batch summary say when the keyposes are not beat-locked.
std::string not_locked_advice(const AnalyzeResult& r) {
  std::ostringstream ss;
  ss.precision(2);
  const keypose::Evidence& e = r.evidence;
  if (r.pauses.candidates.empty()) {
    return "no pause candidates at all, so no keypose can be beat-locked: the motion never falls "
           "below the energy threshold (try a higher --threshold-quantile or --threshold-m-s)";
  }
  if (e.beats == 0) {
    return "no beats on the motion's valid frames, so no keypose can be beat-locked: the song is "
           "silent, too short, or does not overlap the motion (check --audio and --audio-offset-s)";
  }
  ss << "not beat-locked beyond chance: " << static_cast<int>(std::lround(100.0 * e.observed_share))
     << " % of the beats have a pause within ±" << e.window_s << " s, and "
     << static_cast<int>(std::lround(100.0 * e.chance_share)) << " % would by chance (p "
     << e.p_value << ")";
  const sync::Measure& m = r.sync.measure;
  if (m.bar.p_value < sync::kStrongP && m.bar.lock > m.beat.lock) {
    ss << "; the motion follows a bar of " << m.bar.beats_per_cycle << " beats (lock " << m.bar.lock
       << ") rather than the beat (lock " << m.beat.lock
       << "): read these keyposes as moments of the bar, not of the beat";
  }
  ss << ". Try: check the song and its offset (--audio, --audio-offset-s; --sync auto estimates "
        "them), --window-centre dancer (the window on this dancer's own timing), or a wider "
        "--window-s";
  return ss.str();
}

}  // namespace

void AnalyzeOptions::validate() const {
  read.validate();
  prepare.validate();
  beat.validate();
  keypose.validate();
  sync.validate();
  score.validate();
  vocabulary.validate();
  if (audio_offset_s && !std::isfinite(*audio_offset_s)) {
    throw OptionError("audio_offset_s: must be a finite number of seconds");
  }
  // pause and reduce options depend on the clip (marker count): validated in their stages.
}

motion::Clip load_motion(const std::string& path, const io::ReadOptions& read,
                         const motion::PrepareOptions& prepare) {
  read.validate();
  prepare.validate();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file or folder");
  return motion::prepare(io::read_motion(path, read), prepare);
}

motion::Clip load_motion(const std::string& path, const motion::PrepareOptions& options) {
  return load_motion(path, io::ReadOptions{}, options);
}

AnalyzeResult analyze(motion::Clip clip, const AnalyzeOptions& options) {
  return analyze(std::move(clip), options, std::nullopt);
}

AnalyzeResult analyze(motion::Clip clip, const AnalyzeOptions& options,
                      std::optional<TrackedSong> song) {
  options.validate();
  options.pause.validate(clip.markers());
  options.reduce.validate(clip.markers());
  AnalyzeResult r;
  r.options = options;
  r.read_rate_hz = clip.rate_hz();
  for (const auto& w : clip.warnings()) r.warnings.push_back("motion: " + w);

  // Song and its alignment.
  const std::string audio_path = options.audio_path.empty() ? clip.audio_path() : options.audio_path;
  if (audio_path.empty()) {
    throw InputError(clip.source() + ": no song found beside the motion; give one with --audio FILE");
  }
  const audio::FileInfo info = audio::probe(audio_path);
  r.audio.path = audio_path;
  r.audio.format = info.format;
  r.audio.rate_hz = info.rate_hz;
  r.audio.channels = info.channels;
  r.audio.offset_s = options.audio_offset_s.value_or(clip.audio_offset_s());
  if (info.duration_s > 0.0 && r.audio.offset_s >= info.duration_s) {
    std::ostringstream ss;
    ss << audio_path << ": the audio offset " << r.audio.offset_s
       << " s is past the end of the song (" << info.duration_s << " s)";
    throw InputError(ss.str());
  }

  if (song && song->path == audio_path && song->options == options.beat) {
    if (song->error) std::rethrow_exception(song->error);  // where tracking would have thrown
    r.beats = std::move(*song->beats);
  } else {
    r.beats = beat::track_file(audio_path, options.beat);
  }
  r.audio.duration_s = r.beats.duration_s > 0 ? r.beats.duration_s : info.duration_s;
  if (r.audio.offset_s >= r.audio.duration_s) {
    std::ostringstream ss;
    ss << audio_path << ": the audio offset " << r.audio.offset_s
       << " s is past the end of the song (" << r.audio.duration_s << " s)";
    throw InputError(ss.str());
  }
  for (const auto& w : r.beats.warnings) r.warnings.push_back("beats: " + w);
  const double song_end_motion_s = r.audio.duration_s - r.audio.offset_s;
  if (song_end_motion_s < clip.last_frame_s()) {
    std::ostringstream ss;
    ss << "the song ends at motion time " << song_end_motion_s << " s, before the motion ends ("
       << clip.last_frame_s() << " s): beats only where there is music";
    r.warnings.push_back("audio: " + ss.str());
  }
  if (r.audio.offset_s < 0.0) {
    std::ostringstream ss;
    ss << "the motion starts " << -r.audio.offset_s << " s before the song: no beats there";
    r.warnings.push_back("audio: " + ss.str());
  }
  r.pauses = pause::find_pauses(clip, options.pause);

  // The metrical levels the music offers (the sync also tries the pauses on them).
  sync::LevelOptions level_options;
  level_options.mode = options.beat.tempo_hint_bpm > 0.0 ? sync::LevelMode::music : options.beat_level;
  level_options.min_bpm = options.beat.min_bpm;
  level_options.max_bpm = options.beat.max_bpm;
  level_options.keypose_window_s = options.keypose.window_s;
  std::vector<sync::Level> levels = sync::metrical_levels(r.beats, level_options);
  std::vector<std::vector<double>> other_grids;
  for (std::size_t i = 1; i < levels.size(); ++i) {
    if (levels[i].allowed) other_grids.push_back(levels[i].beats_s);
  }

  // One clock for motion and song: measure, estimate, apply what the evidence supports.
  sync::Options sync_options = options.sync;
  sync_options.keypose_window_s = options.keypose.window_s;
  const sync::Alignment given{r.audio.offset_s, 1.0};
  r.sync = sync::synchronise(clip, r.pauses, r.beats.beats_s, given, sync_options, other_grids);
  if (r.sync.applied) {
    const double rate_hz = clip.rate_hz() * r.sync.used.rate_ratio;
    std::string rule = clip.time_base().rule;
    clip = motion::restamped(std::move(clip), rate_hz, r.sync.used.offset_s, std::move(rule));
    r.audio.offset_s = r.sync.used.offset_s;
    r.pauses = pause::find_pauses(clip, options.pause);  // the energies are speeds: the clock counts
  }
  for (const auto& w : r.sync.warnings) r.warnings.push_back("sync: " + w);
  const sync::Alignment used{r.audio.offset_s, 1.0};

  // The beat level the motion supports.
  r.level = sync::choose_level(clip, r.pauses, r.beats, std::move(levels), used, level_options);
  if (options.beat.tempo_hint_bpm > 0.0) {
    r.level.reason = "the music's level: a tempo hint was given (--tempo-hint-bpm)";
  }
  if (r.level.chosen != 0) use_level(r.beats, r.level.levels[r.level.chosen]);
  r.sync.measure = sync::measure(sync::motion_signal(clip, r.pauses), r.beats.beats_s, used,
                                 sync_options.window_s);

  for (double b : r.beats.beats_s) {
    const double t = b - r.audio.offset_s;
    if (t >= 0.0 && t <= clip.last_frame_s()) r.beats_motion_s.push_back(t);
  }

  for (const auto& w : r.pauses.warnings) r.warnings.push_back("pause: " + w);
  keypose::Options keypose_options = options.keypose;
  if (options.window_on_dancer && std::isfinite(r.sync.measure.lag_s)) {
    keypose_options.centre_s = std::clamp(r.sync.measure.lag_s, -0.5, 0.5);
  }
  r.options.keypose = keypose_options;
  r.keyposes = keypose::select_keyposes(clip, r.beats_motion_s, r.pauses.candidates, keypose_options);
  r.evidence = keypose::keypose_evidence(clip, r.beats_motion_s, r.pauses.candidates,
                                         keypose_options.window_s, keypose_options.centre_s);
  r.strengths = keypose::keypose_strengths(r.keyposes, r.pauses, keypose_options.centre_s);
  if (!r.evidence.locked) r.warnings.push_back("keyposes: " + not_locked_advice(r));
  r.keypose_candidates = score::candidate_share(r.keyposes, r.pauses.candidates);

  // The papers' alignment scores, on every beat of the song in motion time (the scores keep the
  // beats whose frame lies on the motion).
  std::vector<double> beats_all_motion_s;
  beats_all_motion_s.reserve(r.beats.beats_s.size());
  for (double b : r.beats.beats_s) beats_all_motion_s.push_back(b - r.audio.offset_s);
  try {
    r.alignment = score::beat_align(clip, beats_all_motion_s, options.score);
  } catch (const InputError& e) {  // a point never seen (drop_unseen off): no scores, say why
    r.alignment = {};
    r.alignment.warnings.push_back(std::string("no alignment scores: ") + e.what());
  }
  for (const auto& w : r.alignment.warnings) r.warnings.push_back("score: " + w);

  std::vector<std::size_t> frames;
  frames.reserve(r.keyposes.keyposes.size());
  for (const auto& k : r.keyposes.keyposes) frames.push_back(k.frame);
  r.reduction = reduce::reduce(clip, frames, options.reduce);
  for (const auto& w : r.reduction.warnings) r.warnings.push_back("reduce: " + w);
  r.vocabulary_input = vocab::input_from(clip, r.keyposes, r.pauses.candidates, r.beats_motion_s,
                                         r.sync.measure.bar.beats_per_cycle, options.reduce.space);
  r.vocabulary = vocab::build(r.vocabulary_input, options.vocabulary);
  for (const auto& w : r.vocabulary.warnings) r.warnings.push_back("vocabulary: " + w);
  r.clip = std::move(clip);
  return r;
}

Inputs load_inputs(const std::string& motion_path, const AnalyzeOptions& options) {
  options.validate();
  std::error_code ec;
  const std::string song = !options.audio_path.empty()          ? options.audio_path
                           : fs::is_directory(motion_path, ec) ? io::dance_folder_song(motion_path)
                                                                : std::string();
  if (song.empty()) return {load_motion(motion_path, options.read, options.prepare), std::nullopt};
  auto motion = std::async(std::launch::async, [&] {
    return load_motion(motion_path, options.read, options.prepare);
  });
  TrackedSong tracked{song, options.beat, std::nullopt, nullptr};
  try {
    tracked.beats = beat::track_file(song, options.beat);
  } catch (...) {
    tracked.error = std::current_exception();
  }
  return {motion.get(), std::move(tracked)};  // a motion error first
}

AnalyzeResult analyze(const std::string& motion_path, const AnalyzeOptions& options) {
  Inputs in = load_inputs(motion_path, options);
  return analyze(std::move(in.clip), options, std::move(in.song));
}

}  // namespace keypose::pipeline
