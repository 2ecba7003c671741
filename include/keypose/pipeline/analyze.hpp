// The whole method on one dance: motion + song → energies, beats, keyposes, PCA bases.
#pragma once

#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/keypose/evidence.hpp"
#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/reduce/pca.hpp"
#include "keypose/score/alignment.hpp"
#include "keypose/sync/level.hpp"
#include "keypose/sync/sync.hpp"
#include "keypose/vocab/vocabulary.hpp"

namespace keypose::pipeline {

struct AnalyzeOptions {
  io::ReadOptions read;  ///< how the motion file is read (rate, AMC skeleton)
  motion::PrepareOptions prepare;
  pause::Options pause;
  beat::TrackOptions beat;
  keypose::Options keypose;
  /// The clock between motion and song: measured always, estimated and applied when the evidence
  /// supports it (sync::Mode::automatic, the default; docs/method.md "Sync").
  sync::Options sync;
  /// The beat level the motion supports (sync::LevelMode::automatic, the default; the tempo
  /// range is the tracker's). A tempo hint (beat.tempo_hint_bpm) keeps the music's level.
  sync::LevelMode beat_level = sync::LevelMode::automatic;
  /// Centre the keypose window on the dancer's own mean lead or lag (measured on the pauses at
  /// the sync used) instead of on the beat (keypose.centre_s is then set by the analysis).
  bool window_on_dancer = false;
  reduce::Options reduce;
  /// The alignment scores (BAS, FACT and Bailando): their rate, 60 Hz by default
  /// (docs/method.md, "Alignment scores").
  score::Options score;
  /// The pose vocabulary of the keyposes (docs/method.md §8): classes 0 = chosen from the data.
  vocab::Options vocabulary;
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
  double offset_s = 0.0;  ///< song time of motion frame 0, as used (after the sync)
};

struct AnalyzeResult {
  motion::Clip clip;  ///< on the clock used (its rate is the effective one, after the sync)
  double read_rate_hz = 0.0;  ///< the motion's rate as read (time_base), before the sync
  AudioFacts audio;
  pause::Result pauses;
  /// The beats used (song time): the music's, or the level the motion supports (`level`); its
  /// tempo_bpm is the chosen one. The music-only tempo is level.tempo_music_bpm.
  beat::BeatResult beats;
  std::vector<double> beats_motion_s;  ///< beats in motion time inside the motion, ascending
  sync::Result sync;                   ///< the clock between motion and song, and how it was found
  sync::LevelChoice level;             ///< the beat level and why
  keypose::Result keyposes;
  keypose::Evidence evidence;              ///< are the keyposes beat-locked beyond chance?
  std::vector<keypose::Strength> strengths;  ///< one per keypose
  reduce::Result reduction;
  /// The Beat Align Scores of the prepared motion (world positions of every point, on the clock
  /// used) against `beats` in motion time.
  score::Alignment alignment;
  /// How close each keypose's nearest justifying pause candidate is to its beat's frame.
  score::CandidateShare keypose_candidates;
  /// The keyposes' poses in the PCA's pose space and their beats (what the vocabulary clusters,
  /// written to result.json for `keypose vocabulary`), and the vocabulary found.
  vocab::Input vocabulary_input;
  vocab::Result vocabulary;
  AnalyzeOptions options;
  std::vector<std::string> warnings;  ///< every stage's warnings, prefixed by the stage
};

/// Reads any supported motion (io::read_motion: dance folder, C3D, BVH, ASF/AMC, TRC, CSV) and
/// prepares it. Returns the prepared clip.
motion::Clip load_motion(const std::string& path, const io::ReadOptions& read,
                         const motion::PrepareOptions& prepare = {});
/// The same with default read options.
motion::Clip load_motion(const std::string& path, const motion::PrepareOptions& options = {});

/// A song tracked ahead of analyze(): its path, the options it was tracked with, and its beats or
/// what tracking threw (kept for analyze() to report in its place).
struct TrackedSong {
  std::string path;
  beat::TrackOptions options;
  std::optional<beat::BeatResult> beats;
  std::exception_ptr error;
};

/// A prepared clip, and its song already tracked when the song was known before reading.
struct Inputs {
  motion::Clip clip;
  std::optional<TrackedSong> song;
};

/// load_motion, and meanwhile the song: when the song is known before the motion is read
/// (`options.audio_path`, else the song of a dance folder), the motion is read and prepared on a
/// second thread while this one decodes and tracks the song with `options.beat` — on a 4-minute
/// dance, decoding the song is the floor of the whole run (docs/performance.md). Motion errors
/// are thrown here; the song's wait for analyze(), so errors come in the same order as when the
/// stages run one after the other.
Inputs load_inputs(const std::string& motion_path, const AnalyzeOptions& options);

/// Runs the method end to end. Throws InputError / OptionError before anything is written.
AnalyzeResult analyze(const std::string& motion_path, const AnalyzeOptions& options = {});

/// Runs the method on a prepared clip.
AnalyzeResult analyze(motion::Clip clip, const AnalyzeOptions& options = {});

/// The same with the song tracked ahead (load_inputs): used when its path and options are those
/// the analysis would track with, else the song is tracked again.
AnalyzeResult analyze(motion::Clip clip, const AnalyzeOptions& options,
                      std::optional<TrackedSong> song);

}  // namespace keypose::pipeline
