// write_retime(): the retimed motion in the input's kind, its analysis on the new song, retime.json.

#include "keypose/retime/write.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "demo/music_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/sync/level.hpp"

namespace keypose::retime {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

constexpr double kSongRateHz = 44100.0;
constexpr double kSongTailS = 1.0;
constexpr std::uint64_t kSongSeed = 20101;

const char* extension_of(io::MotionFormat f) {
  switch (f) {
    case io::MotionFormat::c3d: return ".c3d";
    case io::MotionFormat::trc: return ".trc";
    case io::MotionFormat::csv: return ".csv";
    case io::MotionFormat::bvh:
    case io::MotionFormat::amc:
    case io::MotionFormat::fbx:
    case io::MotionFormat::gltf:
    case io::MotionFormat::collada: return ".bvh";  // a skeleton is written as the BVH it converts to
    case io::MotionFormat::dance_folder: return "";
  }
  return "";
}

// Writes the motion into `dir` under its final name; returns that path.
std::string write_motion_into(const Result& r, const fs::path& dir, const std::string& song) {
  if (r.format == io::MotionFormat::dance_folder) {
    const fs::path folder = dir / "motion";
    const auto& m = r.motion;
    std::vector<double> cm(m.positions.size());
    const double scale = motion::metres_per(m.unit) / 0.01;
    for (std::size_t i = 0; i < cm.size(); ++i) {
      if (!std::isfinite(m.positions[i])) {
        throw InputError(r.input + ": frame " + std::to_string(i / (m.names.size() * 3)) +
                         " of the retimed dance has a missing sample, which a dance folder cannot hold");
      }
      cm[i] = m.positions[i] * scale;
    }
    const auto start = static_cast<long>(std::llround(r.audio_offset_s * io::kDanceFolderRateHz));
    io::write_dance_folder(folder.string(), cm, m.frames, start, start + static_cast<long>(m.frames));
    std::string ext = fs::path(song).extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext != ".mp3" && ext != ".wav" && ext != ".flac" && ext != ".ogg") {
      throw InputError(song + ": a dance folder's song is audio.mp3, .wav, .flac or .ogg; convert it to one of those");
    }
    std::error_code ec;
    fs::copy_file(song, folder / ("audio" + ext), fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(song + ": cannot be copied into " + folder.string() + ": " + ec.message());
    return folder.string();
  }
  if (r.bvh) {
    const fs::path file = dir / "motion.bvh";
    io::write_bvh(file.string(), *r.bvh);
    return file.string();
  }
  const fs::path file = dir / (std::string("motion") + extension_of(r.format));
  io::write_motion(file.string(), r.motion);
  return file.string();
}

bool holds_only_a_retime(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (fs::is_empty(dir, ec)) return true;
  return fs::exists(dir / "retime.json", ec);
}

}  // namespace

std::string retime_json(const Result& r, const std::string& motion_written, const std::string& song_written) {
  ordered_json knots = ordered_json::array();
  for (const auto& k : r.knots) knots.push_back({{"source_s", num(k.source_s)}, {"target_s", num(k.target_s)}});
  ordered_json keyposes = ordered_json::array();
  for (const auto& k : r.keyposes) {
    const double exact = (k.target_s - r.audio_offset_s) * r.rate_hz;
    const double frame = std::round(exact);
    keyposes.push_back({{"source_s", num(k.source_s)},
                        {"target_s", num(k.target_s)},
                        {"frame", static_cast<long long>(frame)},
                        {"frame_offset", num(frame - exact)}});
  }
  double min_step = 0.0, max_step = 0.0;
  for (std::size_t i = 1; i < r.source_frames.size(); ++i) {
    const double step = r.source_frames[i] - r.source_frames[i - 1];
    if (i == 1 || step < min_step) min_step = step;
    if (i == 1 || step > max_step) max_step = step;
  }
  const ordered_json doc = {
      {"keypose_version", ::keypose::version()},
      {"input", r.input},
      {"format", io::to_string(r.format)},
      {"motion", motion_written},
      {"song", song_written},
      {"beat_level", r.beat_level},
      {"tempo_bpm_source", num(r.tempo_bpm_source)},
      {"tempo_bpm_target", num(r.tempo_bpm_target)},
      {"tempo_ratio", num(r.tempo_ratio)},
      {"start_beat", r.start_beat},
      {"rate_hz", num(r.rate_hz)},
      {"frames", r.source_frames.size()},
      {"audio_offset_s", num(r.audio_offset_s)},
      {"source_frames_per_frame", {{"min", num(min_step)}, {"max", num(max_step)}}},
      {"knots", knots},
      {"keyposes", keyposes},
      {"warnings", r.warnings}};
  return doc.dump(2) + "\n";
}

Written write_retime(const Result& r, const std::string& out_dir, const pipeline::AnalyzeSettings& settings,
                     const report::OutputOptions& outputs) {
  if (out_dir.empty()) throw OptionError("--out: an output folder is needed");
  const fs::path dir = fs::absolute(fs::path(out_dir)).lexically_normal();
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(out_dir + ": exists and is not a folder");
  }
  if (!holds_only_a_retime(dir)) {
    throw InputError(out_dir + ": holds files that are not an earlier retime (no retime.json): give an empty or new folder");
  }
  // Everything is written into a staging folder beside DIR, which then takes DIR's place (an
  // earlier retime is moved aside until the new one is complete).
  const std::string tag = "." + dir.filename().string() + ".retime-" + std::to_string(::getpid());
  const fs::path staging = dir.parent_path() / (tag + ".new");
  const fs::path old = dir.parent_path() / (tag + ".old");
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec) throw InputError(staging.string() + ": cannot create folder: " + ec.message());
  bool moved_old = false;
  bool placed = false;
  try {
    Written w;
    std::string song = r.song;
    if (song.empty()) {
      // A tempo without a song: the demo's groove at that tempo, beat k at k · 60 / tempo.
      const double last_s = r.audio_offset_s + static_cast<double>(r.motion.frames) / r.rate_hz;
      const std::vector<float> samples =
          demo::detail::render_song(r.tempo_bpm_target, std::max(last_s, 0.0) + kSongTailS, kSongRateHz, kSongSeed);
      audio::write_wav((staging / "song.wav").string(), samples, demo::detail::kSongChannels, kSongRateHz);
      song = (dir / "song.wav").string();
    }
    const std::string staged_motion = write_motion_into(r, staging, r.song.empty() ? (staging / "song.wav").string() : song);
    const std::string motion = (dir / fs::path(staged_motion).filename()).string();
    report::write_file((staging / "retime.json").string(), retime_json(r, motion, song));

    if (fs::exists(dir, ec)) {
      fs::rename(dir, old, ec);
      if (ec) throw InputError(out_dir + ": cannot be replaced: " + ec.message());
      moved_old = true;
    }
    fs::rename(staging, dir, ec);
    if (ec) throw InputError(out_dir + ": cannot be written: " + ec.message());
    placed = true;

    // The analysis of what was written, on the new song.
    pipeline::AnalyzeSettings s = settings;
    s.audio = r.format == io::MotionFormat::dance_folder ? std::string() : song;
    if (r.format == io::MotionFormat::dance_folder) {
      s.audio_offset_s.reset();
    } else {
      s.audio_offset_s = r.audio_offset_s;
    }
    s.rate_hz = 0.0;
    s.dance_clock = io::to_string(io::DanceClock::span);
    // The beats were paired at the dance's level: when that is the music's own, the result is
    // analysed at its new song's own level too (not a level the dance's own analysis set aside).
    if (r.beat_level == "×1") s.beat_level = sync::to_string(sync::LevelMode::music);
    const pipeline::AnalyzeOptions base = s.options();
    pipeline::Inputs in = pipeline::load_inputs(motion, base);
    pipeline::AnalyzeOptions o = s.options_for(in.clip);
    o.reduce.keep_reconstructions = outputs.html;
    w.result = pipeline::analyze(std::move(in.clip), o, std::move(in.song));
    if (w.result.level.level != r.beat_level) {
      w.result.warnings.push_back("retime: the retimed dance was analysed at the beat level " + w.result.level.level +
                                  " of its new song, the dance's own at " + r.beat_level);
    }
    report::write_analysis(w.result, (dir / "analysis").string(), {}, outputs);

    if (moved_old) fs::remove_all(old, ec);
    w.motion = motion;
    w.song = song;
    w.analysis = (dir / "analysis").string();
    w.retime_json = (dir / "retime.json").string();
    return w;
  } catch (...) {
    if (placed) fs::remove_all(dir, ec);
    fs::remove_all(staging, ec);
    if (moved_old) fs::rename(old, dir, ec);
    throw;
  }
}

}  // namespace keypose::retime
