// Retiming (beyond the paper): a dance moved onto other music, beat for beat, so that each
// keypose lands on the beat of the new song that takes its beat's place (docs/retime.md,
// docs/method.md "Retiming").
//
//   dance beats b_j (motion time)  ─┐
//   new song beats n_k (song time) ─┴─► knots (n_{j+K}, b_j) ─► time map g: song time → motion
//   time, monotone and C1 (PCHIP through the knots, straight lines beyond them) ─► output frame i
//   at song time T0 + i / rate shows the dance at motion time g(T0 + i / rate)
//
// The dance's beats are those its keyposes were chosen on (the analysis's beat level), the new
// song's are the same metrical level of its own beats, so that a dance whose keyposes sit on every
// other beat keeps them on every other beat.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "keypose/io/bvh.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/pipeline/settings.hpp"

namespace keypose::retime {

/// A monotone C1 map from the new song's time to the dance's motion time: the piecewise cubic
/// Hermite interpolant through the knots with Fritsch–Carlson slopes (PCHIP, shape-preserving: it
/// never runs backwards between increasing knots), and beyond the first and the last knot the
/// straight line with the end slope.
class TimeMap {
 public:
  /// Knots (target_s[k], source_s[k]), both strictly increasing, finite, at least two. Throws
  /// InputError otherwise (the message says which knot).
  TimeMap(std::vector<double> target_s, std::vector<double> source_s);
  /// g(t): motion time shown at song time t.
  double source_at(double target_s) const;
  /// g′(t): motion seconds per song second (> 0 everywhere).
  double slope_at(double target_s) const;
  /// g⁻¹(s): the song time at which motion time s is shown.
  double target_at(double source_s) const;
  const std::vector<double>& target_knots() const noexcept { return target_; }
  const std::vector<double>& source_knots() const noexcept { return source_; }

 private:
  std::size_t segment(double target_s) const;
  std::vector<double> target_;
  std::vector<double> source_;
  std::vector<double> slope_;  ///< at each knot
};

/// A warning about the tempo ratio outside [kMinTempoRatio, kMaxTempoRatio]: a dance sped up or
/// slowed down that much changes its character (steps become hops, holds become freezes).
inline constexpr double kMinTempoRatio = 0.7;
inline constexpr double kMaxTempoRatio = 1.4;
/// The new song's tempo when there is no song (`tempo_bpm`), range.
inline constexpr double kMinTempoBpm = 30.0;
inline constexpr double kMaxTempoBpm = 300.0;
/// The song written for a tempo (the demo's groove, 44.1 kHz stereo WAV) lasts at most this, s.
inline constexpr double kMaxTempoSongS = 3600.0;

struct Options {
  /// The new song; "" with tempo_bpm (the demo's groove at that tempo is written as the song).
  std::string to_song;
  /// > 0: no song, beats every 60 / tempo_bpm s from song time 0. Range [30, 300] BPM.
  double tempo_bpm = 0.0;
  /// K: the beat of the new song (0 = its first) on which the dance's first beat lands. Unset:
  /// the beat nearest the song time at which the dance's first beat played in its own song.
  std::optional<long> start_beat;
  /// A new song with fewer beats (after K) than the dance: false refuses, true cuts the dance
  /// after the new song's last beat (plus the rest of that beat).
  bool truncate = false;
  /// Output frame rate, Hz; 0 = the input's (a dance folder: 25 Hz, its format's). Range 0 or
  /// [1, 1000].
  double rate_hz = 0.0;
  /// The analysis of the input (and of the result): how it is read, its beats, its sync.
  pipeline::AnalyzeSettings analysis;
  void validate() const;
};

/// One knot of the time map.
struct Knot {
  double source_s = 0.0;  ///< the dance's beat, motion time
  double target_s = 0.0;  ///< its new beat, new song's time
};

/// What retime() decided, and the motion it made.
struct Result {
  std::string input;            ///< the motion (or the analysis folder's motion)
  io::MotionFormat format = io::MotionFormat::c3d;
  std::string song;             ///< the new song ("" until written for tempo_bpm)
  double tempo_bpm_source = 0.0;  ///< the dance's beat level, BPM (60 / median interval)
  double tempo_bpm_target = 0.0;  ///< the new song's, the same level
  double tempo_ratio = 1.0;     ///< tempo_bpm_target / tempo_bpm_source (> 1: faster)
  long start_beat = 0;          ///< K as used
  std::string beat_level;       ///< the level's name ("×1", "×½" …)
  std::vector<Knot> knots;
  /// The input's keyposes: each one's beat (motion time on the input's clock) and the new song
  /// time it lands on (the map's image; a knot's exactly). Those past a --truncate cut are left out.
  std::vector<Knot> keyposes;
  double source_rate_hz = 0.0;  ///< the input's rate as read (its frames: motion time · this)
  double rate_hz = 0.0;         ///< of the output
  double audio_offset_s = 0.0;  ///< new song time of output frame 0
  /// Per output frame, the input frame (fractional) it shows: motion time · input clock rate.
  std::vector<double> source_frames;
  motion::RawMotion motion;     ///< the retimed motion as stored (the input's units and axes)
  /// A BVH input (or an AMC, as io::amc_to_bvh turns it into one): the retimed document, its
  /// joint rotations resampled as quaternions (io::resample_bvh); `motion` is its world points.
  std::optional<io::BvhDocument> bvh;
  std::vector<std::string> warnings;
};

/// Reads and analyses the input (a motion with its song, or an analysis folder holding
/// result.json), tracks the new song's beats, builds the time map and resamples the motion.
/// Throws InputError / OptionError before anything is written: a new song without beats, a
/// motion without beats or keyposes, a start beat past the end, too few beats without truncate.
Result retime(const std::string& input, const Options& options);

}  // namespace keypose::retime
