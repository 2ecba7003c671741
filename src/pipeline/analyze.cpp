#include "keypose/pipeline/analyze.hpp"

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

void AnalyzeOptions::validate() const {
  read.validate();
  prepare.validate();
  beat.validate();
  keypose.validate();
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
  for (double b : r.beats.beats_s) {
    const double t = b - r.audio.offset_s;
    if (t >= 0.0 && t <= clip.last_frame_s()) r.beats_motion_s.push_back(t);
  }

  r.pauses = pause::find_pauses(clip, options.pause);
  for (const auto& w : r.pauses.warnings) r.warnings.push_back("pause: " + w);
  r.keyposes = keypose::select_keyposes(clip, r.beats_motion_s, r.pauses.candidates, options.keypose);

  std::vector<std::size_t> frames;
  frames.reserve(r.keyposes.keyposes.size());
  for (const auto& k : r.keyposes.keyposes) frames.push_back(k.frame);
  r.reduction = reduce::reduce(clip, frames, options.reduce);
  for (const auto& w : r.reduction.warnings) r.warnings.push_back("reduce: " + w);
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
