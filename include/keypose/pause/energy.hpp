// Motion energy and pause candidates (paper section 2.1, eqs. 2–3).
//
//   v_i(t)  velocity of marker i: smoothed derivative (Savitzky–Golay, see marker_velocities)
//   E_G(t)  global energy, eq. 2
//   E_L(t)  local energy, eq. 3, with v_c(t) the velocity of the body centre
//   candidates: local minima of E_G or E_L below a threshold (the text of section 2.1)
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::pause {

/// How the per-marker velocities are combined into one energy.
enum class EnergyForm {
  /// E_G = Σ w_i |v_i|, E_L = Σ w_i |v_i − v_c| (default): a weighted mean speed. Limbs that
  /// move in opposite directions add up instead of cancelling (docs/method.md, "Energy").
  speed_sum,
  /// E_G = |Σ w_i v_i|, E_L = |Σ w_i (v_i − v_c)|: the paper's formula read literally (the norm
  /// of the weighted momentum), kept for comparison.
  vector_sum,
};
const char* to_string(EnergyForm form) noexcept;

/// How the threshold below which a local minimum becomes a candidate is set.
enum class ThresholdMode {
  /// The `threshold_quantile` quantile of the function's own values over the frames where it is
  /// defined (finite: not within h frames of an end or of an invalid frame) (default).
  relative,
  /// A fixed speed, `threshold_m_s`, for both functions.
  absolute,
};
const char* to_string(ThresholdMode mode) noexcept;

struct Options {
  /// Length of the Savitzky–Golay differentiation window; half-width = max(1, round(window ·
  /// rate / 2)) frames. Default 0.2 s: short against a beat (0.4–0.7 s), long enough to average
  /// out marker noise. Range [0, 2] s (0 → the minimal ±1-frame central difference).
  double velocity_window_s = 0.2;
  EnergyForm form = EnergyForm::speed_sum;
  /// Per-marker weights w_i (≥ 0, not all 0), normalised to sum 1 so that energies are in m/s.
  /// Empty = uniform.
  std::vector<double> weights;
  ThresholdMode threshold_mode = ThresholdMode::relative;
  /// Relative mode: quantile of each function's valid values, (0, 1]. Default 0.5 (median):
  /// a pause is a moment where the body moves less than it does half the time.
  double threshold_quantile = 0.5;
  /// Absolute mode: threshold in m/s, > 0.
  double threshold_m_s = 0.1;
  /// A local minimum is the smallest value within ± this half-window. Default 0.1 s (a quarter
  /// of a fast beat): closer minima are one pause, not two. Range [0, 1] s (0 → ±1 frame).
  double minimum_half_window_s = 0.1;
  /// Throws OptionError naming the option and its range; `markers` checks the weights' size.
  void validate(std::size_t markers) const;
};

/// Which energy function fired for a candidate.
enum class Source : unsigned { global = 1, local = 2, both = 3 };
const char* to_string(Source source) noexcept;

/// A pause candidate.
struct Candidate {
  std::size_t frame = 0;
  double time_s = 0.0;
  Source source = Source::global;
  double energy_global_m_s = 0.0;
  double energy_local_m_s = 0.0;
};

/// Energies, thresholds and candidates; the diagnostics the report shows.
struct Result {
  /// E_G and E_L per frame, m/s. NaN where undefined: where the differentiation window reaches
  /// outside the clip or touches an invalid frame.
  std::vector<double> energy_global_m_s;
  std::vector<double> energy_local_m_s;
  double threshold_global_m_s = 0.0;
  double threshold_local_m_s = 0.0;
  std::size_t velocity_half_window_frames = 0;
  std::size_t minimum_half_window_frames = 0;
  std::size_t minima_global = 0;  ///< local minima of E_G below its threshold
  std::size_t minima_local = 0;   ///< local minima of E_L below its threshold
  std::vector<Candidate> candidates;  ///< union of both, ascending frame, one per frame
  std::vector<std::string> warnings;
};

/// Velocities of every marker, m/s, frames × markers × 3. Savitzky–Golay first derivative of a
/// quadratic fit over 2h+1 frames: v(t) = rate · Σ_k k x(t+k) / Σ_k k², k = −h..h.
/// NaN where the window leaves the clip or touches an invalid frame.
std::vector<double> marker_velocities(const motion::Clip& clip, std::size_t half_window_frames);

/// Computes E_G, E_L (eqs. 2–3) and the pause candidates.
Result find_pauses(const motion::Clip& clip, const Options& options = {});

/// Local minima of `values`: value[t] ≤ threshold, value[t] < every value in [t−h, t) and
/// ≤ every value in (t, t+h] (so a flat bottom yields its first frame). The whole ±h window must
/// lie inside the signal and be finite: a minimum next to undefined energy is not confirmed.
std::vector<std::size_t> local_minima(const std::vector<double>& values, std::size_t half_window,
                                      double threshold);

/// The q-quantile (linear interpolation) of the finite values; NaN if there are none.
double quantile(std::vector<double> values, double q);

}  // namespace keypose::pause
