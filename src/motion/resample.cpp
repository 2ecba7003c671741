#include "motion/resample_internal.hpp"

#include <cassert>
#include <cmath>

namespace keypose::motion::detail {

Segment segment_at(std::size_t n, double frame_pos) noexcept {
  assert(n >= 1 && !std::isnan(frame_pos));
  if (n == 1) return Segment{0, 0.0};
  const auto last = static_cast<double>(n - 1);
  const double pos = std::fmin(std::fmax(frame_pos, 0.0), last);
  if (pos >= last) return Segment{n - 2, 1.0};
  const double whole = std::floor(pos);
  return Segment{static_cast<std::size_t>(whole), pos - whole};
}

double cubic_at(const double* samples, std::size_t stride, std::size_t n, double frame_pos) noexcept {
  assert(samples != nullptr && n >= 1 && stride >= 1);
  if (n == 1) return samples[0];
  const Segment s = segment_at(n, frame_pos);
  const std::size_t i = s.i;
  const double h = s.h;
  const double p0 = samples[i * stride];
  const double p1 = samples[(i + 1) * stride];
  if (h == 0.0) return p0;
  if (h == 1.0) return p1;
  const double before = i > 0 ? samples[(i - 1) * stride] : p0;
  const double after = i + 2 < n ? samples[(i + 2) * stride] : p1;
  const double m0 = i > 0 ? 0.5 * (p1 - before) : p1 - p0;
  const double m1 = i + 2 < n ? 0.5 * (after - p0) : p1 - p0;
  const double h2 = h * h;
  const double h3 = h2 * h;
  return (2.0 * h3 - 3.0 * h2 + 1.0) * p0 + (h3 - 2.0 * h2 + h) * m0 + (-2.0 * h3 + 3.0 * h2) * p1 +
         (h3 - h2) * m1;
}

}  // namespace keypose::motion::detail
