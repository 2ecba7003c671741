// Zero-phase Butterworth low-pass: one 2nd-order section designed by the bilinear transform,
// run forwards then backwards (4th order overall, no phase shift), the usual smoothing of marker
// trajectories in biomechanics (Winter, "Biomechanics and Motor Control of Human Movement").
#pragma once

#include <cstddef>
#include <vector>

namespace keypose::motion::detail {

/// y[i] = b0 x[i] + b1 x[i−1] + b2 x[i−2] − a1 y[i−1] − a2 y[i−2].
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
};

/// The section whose forward + backward run has its −3 dB point at `cutoff_hz`: a 2nd-order
/// Butterworth at cutoff / (√2 − 1)^¼ (≈ cutoff / 0.802, the two-pass correction), prewarped.
/// Unit gain at 0 Hz. Requires 0 < cutoff_hz < rate_hz / 2.
Biquad zero_phase_lowpass_section(double cutoff_hz, double rate_hz);

/// The most lowpass_padding() answers (2^52): more than any stretch holds.
inline constexpr double kMaxLowpassPadding = 4503599627370496.0;

/// Samples of reflected padding at each end of a stretch: three periods of the cutoff, enough
/// for the start-up transient (already small: the state starts in its steady state) to die out;
/// at most kMaxLowpassPadding (filter_track cuts it to each stretch).
std::size_t lowpass_padding(double cutoff_hz, double rate_hz);

/// Filters the track of `n` samples (sample i at data[i · stride]) forwards then backwards over
/// each stretch of finite samples separately; non-finite samples stay as they are. Each stretch
/// is padded at both ends by its odd reflection (2·x_end − x_mirror), up to `pad` samples.
/// `scratch` is reused between calls.
void filter_track(const Biquad& section, double* data, std::size_t n, std::size_t stride,
                  std::size_t pad, std::vector<double>& scratch);

}  // namespace keypose::motion::detail
