// Keypose evidence (beyond the paper, which takes the beat-locking of pauses for granted): are the
// keyposes beat-locked beyond chance? And how strong is each keypose (docs/method.md, "Keypose
// evidence").
//
//   observed share  = beats with a candidate within ±window / beats on valid frames
//   chance share  c = the share of valid frames with a candidate within ±window: the probability
//                     that a beat falling anywhere in the motion, whatever its phase, has one
//   p               = P(X ≥ hits), X ~ Binomial(beats, c): the exact one-sided binomial test
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"

namespace keypose::keypose {

/// The evidence is called "locked" below this p.
inline constexpr double kLockedP = 0.01;

struct Evidence {
  std::size_t beats = 0;        ///< beats inside the motion on valid frames
  std::size_t hits = 0;         ///< of them, those with a candidate within ±window
  double observed_share = 0.0;  ///< hits / beats (0 without beats)
  double chance_share = 0.0;    ///< the share expected if the candidates' phases were uniform
  double p_value = 1.0;         ///< exact binomial P(X ≥ hits | beats, chance_share)
  bool locked = false;          ///< p_value < kLockedP and observed_share > chance_share
  double window_s = 0.0;
  double centre_s = 0.0;        ///< where the windows were centred, relative to the beats
};

/// The evidence of `candidates` against `beats_s` (motion time, any order: beats outside the
/// motion or on invalid frames are left out), with windows [b + centre_s − window_s,
/// b + centre_s + window_s] (the selection's rule when centre_s = 0). Throws OptionError for a
/// window outside (0, 1] s or a centre that is not finite.
Evidence keypose_evidence(const motion::Clip& clip, std::span<const double> beats_s,
                          std::span<const pause::Candidate> candidates, double window_s,
                          double centre_s = 0.0);

/// How strong one keypose is.
struct Strength {
  /// How deep the pause: 1 − E / threshold of the energy that fired (the lower of the two
  /// ratios when both fired), in [0, 1]; 1 is complete stillness.
  double depth = 0.0;
  /// Time of its nearest justifying candidate minus its beat (negative: the dancer arrived
  /// early), seconds.
  double offset_s = 0.0;
  /// How close to the beat: 1 − |offset_s − centre_s| / window_s, in [0, 1].
  double closeness = 0.0;
  /// depth × closeness, in [0, 1].
  double strength = 0.0;
};

/// The strength of every keypose of `keyposes` (one per keypose, in order), from the candidates
/// it lists and the thresholds of `pauses` (whose candidates they index).
std::vector<Strength> keypose_strengths(const Result& keyposes, const pause::Result& pauses,
                                        double centre_s = 0.0);

}  // namespace keypose::keypose
