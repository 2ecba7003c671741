// Marker positions at fractional frames: cubic Hermite with Catmull-Rom slopes.

#include <cassert>
#include <cmath>
#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <limits>

#include "motion/pchip_internal.hpp"
#include "retime/resample_internal.hpp"

namespace keypose::retime::detail {

namespace {

// Sample of one coordinate track at fractional frame p: y(f) = data[f · stride], n frames.
double cubic_at(const double* data, std::size_t stride, std::size_t n, double p) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  assert(n > 0 && p >= 0.0 && p <= static_cast<double>(n - 1));
  auto y = [&](std::size_t f) { return data[f * stride]; };
  const auto i = static_cast<std::size_t>(std::floor(p));
  const double t = p - static_cast<double>(i);
  const double y0 = y(i);
  if (t == 0.0 || i + 1 >= n) return y0;
  const double y1 = y(i + 1);
  if (!std::isfinite(y0) || !std::isfinite(y1)) return nan;
  const double before = i > 0 ? y(i - 1) : nan;
  const double after = i + 2 < n ? y(i + 2) : nan;
  // Central differences where both neighbours are there, else the one-sided difference.
  const double m0 = std::isfinite(before) ? 0.5 * (y1 - before) : y1 - y0;
  const double m1 = std::isfinite(after) ? 0.5 * (after - y0) : y1 - y0;
  return motion::detail::hermite(y0, m0, y1, m1, 1.0, t);
}

}  // namespace

motion::RawMotion resample_positions(const motion::RawMotion& raw, const std::vector<double>& source_frames,
                                     double rate_hz) {
  motion::RawMotion out = raw;
  const std::size_t points = raw.names.size();
  const std::size_t stride = points * 3;
  out.rate_hz = rate_hz;
  out.time_base = motion::TimeBase{};
  out.time_base.nominal_rate_hz = rate_hz;
  out.frames = source_frames.size();
  out.first_time_s = 0.0;
  out.positions.assign(out.frames * stride, 0.0);
  out.reader_frozen.clear();
  for (std::size_t i = 0; i < out.frames; ++i) {
    const double p = source_frames[i];
    for (std::size_t c = 0; c < stride; ++c) {
      out.positions[i * stride + c] = cubic_at(raw.positions.data() + c, stride, raw.frames, p);
    }
  }
  if (!raw.reader_frozen.empty()) {
    out.reader_frozen.assign(out.frames, 0);
    for (std::size_t i = 0; i < out.frames; ++i) {
      const auto lo = static_cast<std::size_t>(std::floor(source_frames[i]));
      const std::size_t hi = std::min(lo + 1, raw.frames - 1);
      out.reader_frozen[i] = static_cast<std::uint8_t>(raw.reader_frozen[lo] != 0 && raw.reader_frozen[hi] != 0);
    }
  }
  out.warnings.clear();
  return out;
}

}  // namespace keypose::retime::detail
