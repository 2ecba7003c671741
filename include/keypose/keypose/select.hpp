// Keyposes (paper section 2.3): a pause candidate within a window around a beat makes that beat
// a keypose, at the beat's frame; beats without a candidate are dropped.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"

namespace keypose::keypose {

struct Options {
  /// A candidate at time c justifies the beat at time b when |c − b| ≤ window_s. Default 0.1 s:
  /// the ±70 ms tolerance of beat evaluation plus one frame at 30 Hz — wide enough for a dancer's
  /// timing and the tracker's error, narrow enough (a fifth of a beat at 120 BPM) that a pause
  /// half-way between beats does not count. Range (0, 1] s.
  double window_s = 0.1;
  /// Where the window is centred relative to its beat, seconds: 0 (default) is the paper's
  /// rule; the dancer's own mean lead or lag (`--window-centre dancer`, docs/method.md) centres
  /// it on where this dancer pauses. Range [−0.5, 0.5] s.
  double centre_s = 0.0;
  void validate() const;
};

/// One keypose.
struct Keypose {
  std::size_t frame = 0;        ///< the beat's frame, round(beat_s · rate)
  double time_s = 0.0;          ///< frame / rate (motion time)
  double beat_s = 0.0;          ///< the beat time (motion time) it snapped to
  /// Indices into the candidate list of the candidates within window_s of beat_s, ascending. A
  /// beat that falls on the frame of the keypose before it adds none (beats_sharing_a_frame).
  std::vector<std::size_t> candidates;
};

struct Result {
  std::vector<Keypose> keyposes;  ///< ascending frame, at most one per frame
  double window_s = 0.0;
  std::size_t beats_in_motion = 0;         ///< beats inside the motion's time span
  std::size_t beats_without_candidate = 0;
  std::size_t beats_on_invalid_frames = 0; ///< beats whose frame is invalid (e.g. frozen)
  std::size_t beats_sharing_a_frame = 0;   ///< beats that fell on a frame already taken
};

/// `beats_s` in motion time (song time − audio offset), s; `candidates` as find_pauses gives them.
/// Either may come in any order: both are taken in time order (sorted copies; a candidate keeps
/// its index into `candidates`). Beats and candidates whose time is not finite are ignored, and so
/// are beats outside [0, clip.last_frame_s()].
Result select_keyposes(const motion::Clip& clip, const std::vector<double>& beats_s,
                       const std::vector<pause::Candidate>& candidates, const Options& options = {});

}  // namespace keypose::keypose
