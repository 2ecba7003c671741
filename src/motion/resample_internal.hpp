// Resampling a uniformly sampled signal at fractional frame positions: the one 1-D cubic that
// the retime uses for every translation (BVH position channels, marker coordinates).
#pragma once

#include <cstddef>

namespace keypose::motion::detail {

/// The cubic Hermite interpolant of n uniform samples at fractional frame `frame_pos`
/// (uniform Catmull-Rom): sample k is samples[k · stride]; between frames i and i + 1, with
/// h = frame_pos − i,
///   p(h) = (2h³ − 3h² + 1) p_i + (h³ − 2h² + h) m_i + (−2h³ + 3h²) p_{i+1} + (h³ − h²) m_{i+1},
/// tangents (per frame) m_i = (p_{i+1} − p_{i−1}) / 2 inside, one-sided at the ends
/// (m_0 = p_1 − p_0, m_{n−1} = p_{n−1} − p_{n−2}). C1; exact for straight lines; equals p_i at
/// frame_pos = i (to the last bit). frame_pos is clamped to [0, n − 1]; n = 1 gives p_0.
/// Preconditions (asserted): samples != nullptr, n ≥ 1, stride ≥ 1, frame_pos not NaN.
/// Samples are not checked: a non-finite sample spreads to the frames beside it.
double cubic_at(const double* samples, std::size_t stride, std::size_t n, double frame_pos) noexcept;

/// The segment of `frame_pos` among n uniform frames: i in [0, n − 2] (0 when n = 1) and
/// h in [0, 1], with frame_pos clamped to [0, n − 1] (i = n − 2, h = 1 at the last frame).
struct Segment {
  std::size_t i = 0;
  double h = 0.0;
};
Segment segment_at(std::size_t n, double frame_pos) noexcept;

}  // namespace keypose::motion::detail
