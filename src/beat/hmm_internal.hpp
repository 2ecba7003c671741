// Beat tracking as a hidden Markov model over (beat period, position in the beat), decoded with
// Viterbi — the state space of Krebs, Böck & Widmer (2015, "An efficient state-space model for
// joint tempo and meter tracking"), reduced to one beat per cycle.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace keypose::beat::detail {

struct HmmOptions {
  std::size_t min_period = 0;  ///< shortest beat period, onset values (≥ 2)
  std::size_t max_period = 0;  ///< longest beat period, onset values (≥ min_period)
  /// Tempo changes between consecutive beats cost exp(−λ |τ'/τ − 1|) (madmom's default 100).
  double transition_lambda = 100.0;
  /// The first 1/λ of every beat period is "beat"; the rest "no beat" (madmom's default 16).
  double observation_lambda = 16.0;
};

struct HmmBeats {
  std::vector<std::size_t> frames;   ///< onset-value index of each beat, ascending
  std::vector<std::size_t> periods;  ///< the beat period at each beat, onset values
  double log_likelihood = 0.0;       ///< of the decoded path (up to the per-frame normalisation)
};

/// Decodes the most likely beat sequence from an activation in [0, 1] (one value per onset
/// value): P(a | beat state) = a, P(a | other state) = (1 − a) / (λ_obs − 1). Each beat is placed
/// at the strongest activation inside its run of beat states. Memory: one back-pointer per frame
/// and period (2 bytes each) plus the states (Σ periods doubles).
HmmBeats decode_beats(std::span<const float> activation, const HmmOptions& options);

}  // namespace keypose::beat::detail
