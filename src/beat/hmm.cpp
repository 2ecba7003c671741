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
  const double other_share = 1.0 / (o.observation_lambda - 1.0);
  std::vector<double> delta(states, -std::log(static_cast<double>(states)));
  std::vector<double> next(states);
  std::vector<std::uint16_t> back(frames * periods);  // at the first position: the previous period
  for (std::size_t t = 0; t < frames; ++t) {
    const double a = std::clamp(static_cast<double>(activation[t]), 0.0, 1.0);
    const double log_beat = std::log(a + kFloor);
    const double log_other = std::log((1.0 - a) * other_share + kFloor);
    // Position φ > 0 comes from φ − 1 of the same period; φ = 0 from the last position of any.
    for (std::size_t j = 0; j < periods; ++j) {
      const std::size_t first = offset[j];
      std::copy(delta.begin() + static_cast<std::ptrdiff_t>(first),
                delta.begin() + static_cast<std::ptrdiff_t>(offset[j + 1] - 1),
                next.begin() + static_cast<std::ptrdiff_t>(first + 1));
      double best = -std::numeric_limits<double>::infinity();
      std::size_t from = 0;
      for (std::size_t i = 0; i < periods; ++i) {
        const double v = delta[offset[i + 1] - 1] + log_transition[i * periods + j];
        if (v > best) {
          best = v;
          from = i;
        }
      }
      next[first] = best;
      back[t * periods + j] = static_cast<std::uint16_t>(from);
      for (std::size_t k = 0; k < beat_positions[j]; ++k) next[first + k] += log_beat;
      for (std::size_t k = beat_positions[j]; k < offset[j + 1] - first; ++k) next[first + k] += log_other;
    }
    const double top = *std::max_element(next.begin(), next.end());
    for (double& v : next) v -= top;  // normalise: only differences matter
    out.log_likelihood += top;
    delta.swap(next);
  }

  // Back-track: within a period the position only decreases by one per frame.
  std::size_t s = static_cast<std::size_t>(std::max_element(delta.begin(), delta.end()) - delta.begin());
  std::size_t j = static_cast<std::size_t>(std::upper_bound(offset.begin(), offset.end(), s) - offset.begin()) - 1;
  std::size_t phi = s - offset[j];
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
