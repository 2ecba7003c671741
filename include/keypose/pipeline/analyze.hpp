// The whole method on one dance: motion + song → energies, beats, keyposes, PCA bases.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/reduce/pca.hpp"

namespace keypose::pipeline {

struct AnalyzeOptions {
  io::ReadOptions read;  ///< how the motion file is read (rate, AMC skeleton)
  motion::PrepareOptions prepare;
  pause::Options pause;
  beat::TrackOptions beat;
  keypose::Options keypose;
  reduce::Options reduce;
  /// Song file; empty = the song found beside the motion (a dance folder's audio.*).
  std::string audio_path;
  /// Song time at which motion frame 0 plays; unset = what the motion's files say (0 if nothing).
  std::optional<double> audio_offset_s;
  void validate() const;
};

/// What the song is and how it lines up with the motion.
struct AudioFacts {
  std::string path;
  std::string format;
  double rate_hz = 0.0;
  int channels = 0;
  double duration_s = 0.0;
  double offset_s = 0.0;  ///< song time of motion frame 0
};

struct AnalyzeResult {
  motion::Clip clip;
  AudioFacts audio;
  pause::Result pauses;
  beat::BeatResult beats;            ///< song time
  std::vector<double> beats_motion_s;  ///< beats in motion time inside the motion, ascending
  keypose::Result keyposes;
  reduce::Result reduction;
  AnalyzeOptions options;
  std::vector<std::string> warnings;  ///< every stage's warnings, prefixed by the stage
};

/// Reads any supported motion (io::read_motion: dance folder, C3D, BVH, ASF/AMC, TRC, CSV) and
/// prepares it. Returns the prepared clip.
motion::Clip load_motion(const std::string& path, const io::ReadOptions& read,
                         const motion::PrepareOptions& prepare = {});
/// The same with default read options.
motion::Clip load_motion(const std::string& path, const motion::PrepareOptions& options = {});

/// Runs the method end to end. Throws InputError / OptionError before anything is written.
AnalyzeResult analyze(const std::string& motion_path, const AnalyzeOptions& options = {});

/// Runs the method on a prepared clip.
AnalyzeResult analyze(motion::Clip clip, const AnalyzeOptions& options = {});

}  // namespace keypose::pipeline
