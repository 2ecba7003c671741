#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

#include "beat/hmm_internal.hpp"

namespace keypose::beat::detail {

HmmBeats decode_beats(std::span<const float> activation, const HmmOptions& o) {
  assert(o.min_period >= 2 && o.max_period >= o.min_period);
  HmmBeats out;
  const std::size_t frames = activation.size();
  if (frames == 0) return out;
  const std::size_t periods = o.max_period - o.min_period + 1;
  assert(periods <= std::numeric_limits<std::uint16_t>::max());

  // State s = offset[i] + φ for period τ_i = min_period + i and position φ ∈ [0, τ_i).
  std::vector<std::size_t> offset(periods + 1, 0);
  std::vector<std::size_t> beat_positions(periods);  // φ < τ/λ_obs are beat states
  for (std::size_t i = 0; i < periods; ++i) {
    const std::size_t tau = o.min_period + i;
    offset[i + 1] = offset[i] + tau;
    beat_positions[i] = std::max<std::size_t>(
        1, static_cast<std::size_t>(std::ceil(static_cast<double>(tau) / o.observation_lambda)));
  }
  const std::size_t states = offset[periods];

  // log P(τ_j | τ_i) at a beat, each row normalised.
  std::vector<double> log_transition(periods * periods);
  for (std::size_t i = 0; i < periods; ++i) {
    double sum = 0.0;
    for (std::size_t j = 0; j < periods; ++j) {
      const double ratio = static_cast<double>(o.min_period + j) / static_cast<double>(o.min_period + i);
      sum += std::exp(-o.transition_lambda * std::abs(ratio - 1.0));
    }
    for (std::size_t j = 0; j < periods; ++j) {
      const double ratio = static_cast<double>(o.min_period + j) / static_cast<double>(o.min_period + i);
      log_transition[i * periods + j] = -o.transition_lambda * std::abs(ratio - 1.0) - std::log(sum);
    }
  }

  // No frame is certain to hold no beat: an activation of 0 in a beat state costs log(1e-3)
  // per frame, not log(0). (A sharp onset fills one frame of a beat region several frames
  // long; with 1e-6 the path would rather skip the first click of a metronome.)
  constexpr double kFloor = 1e-3;
  // Every renormalisation interval, the scores are shifted so that the best is 0 (only
  // differences matter; without it they drift down without bound on long songs).
  constexpr std::size_t kRenormaliseFrames = 512;
  const double other_share = 1.0 / (o.observation_lambda - 1.0);

  // The scores of period j live in a ring of τ_j slots: at frame t, position φ sits in slot
  // (t − φ) mod τ_j, so advancing every position by one frame costs nothing; only the slot of
  // the new position 0 (which held the last position, τ_j − 1) is rewritten. Every state gets
  // the non-beat observation log((1 − a)/(λ − 1)) at every frame: a constant common to all
  // states, left out; beat states get the difference to the beat observation.
  std::vector<double> ring(states, -std::log(static_cast<double>(states)));
  std::vector<double> last(periods);
  std::vector<std::uint16_t> back(frames * periods);  // at position 0: the previous period
  for (std::size_t t = 0; t < frames; ++t) {
    const double a = std::clamp(static_cast<double>(activation[t]), 0.0, 1.0);
    const double beat_gain = std::log(a + kFloor) - std::log((1.0 - a) * other_share + kFloor);
    for (std::size_t j = 0; j < periods; ++j) {
      const std::size_t tau = o.min_period + j;
      last[j] = ring[offset[j] + t % tau];
    }
    for (std::size_t j = 0; j < periods; ++j) {
      double best = -std::numeric_limits<double>::infinity();
      std::size_t from = 0;
      const double* column = log_transition.data() + j;
      for (std::size_t i = 0; i < periods; ++i) {
        const double v = last[i] + column[i * periods];
        if (v > best) {
          best = v;
          from = i;
        }
      }
      const std::size_t tau = o.min_period + j;
      const std::size_t pos = t % tau;
      double* r = ring.data() + offset[j];
      r[pos] = best;
      back[t * periods + j] = static_cast<std::uint16_t>(from);
      for (std::size_t k = 0; k < beat_positions[j]; ++k) r[(pos + tau - k) % tau] += beat_gain;
    }
    if (t % kRenormaliseFrames == kRenormaliseFrames - 1 || t + 1 == frames) {
      const double top = *std::max_element(ring.begin(), ring.end());
      for (double& v : ring) v -= top;
      out.log_likelihood += top;
    }
  }

  // The final state: the best slot, and its position at the last frame.
  const std::size_t best_slot =
      static_cast<std::size_t>(std::max_element(ring.begin(), ring.end()) - ring.begin());
  std::size_t j =
      static_cast<std::size_t>(std::upper_bound(offset.begin(), offset.end(), best_slot) - offset.begin()) - 1;
  const std::size_t tau_final = o.min_period + j;
  const std::size_t slot = best_slot - offset[j];
  std::size_t phi = ((frames - 1) % tau_final + tau_final - slot) % tau_final;
  // Back-track: within a period the position only decreases by one per frame.
  std::vector<std::uint8_t> in_beat(frames, 0);
  std::vector<std::uint16_t> period_at(frames, 0);
  for (std::size_t t = frames; t-- > 0;) {
    in_beat[t] = phi < beat_positions[j] ? 1 : 0;
    period_at[t] = static_cast<std::uint16_t>(j);
    if (t == 0) break;
    if (phi > 0) {
      --phi;
    } else {
      j = back[t * periods + j];
      phi = o.min_period + j - 1;
    }
  }
  // One beat per run of beat states, at its strongest activation.
  for (std::size_t t = 0; t < frames;) {
    if (in_beat[t] == 0) {
      ++t;
      continue;
    }
    std::size_t u = t;
    std::size_t best = t;
    while (u < frames && in_beat[u] != 0) {
      if (activation[u] > activation[best]) best = u;
      ++u;
    }
    out.frames.push_back(best);
    out.periods.push_back(o.min_period + period_at[t]);
    t = u;
  }
  return out;
}

}  // namespace keypose::beat::detail
