// Piecewise cubic Hermite pieces with Fritsch–Carlson slopes (PCHIP), shared by gap filling
// (motion/gap_fill.cpp) and the retiming's time map (retime/time_map.cpp).
#pragma once

#include <cmath>

namespace keypose::motion::detail {

/// Fritsch–Carlson slope at an interior knot from the secants on either side (widths h0, h1):
/// 0 at a local extremum or a flat side (no overshoot), else the weighted harmonic mean of the
/// secants (Fritsch & Butland's weights), which keeps each piece monotone (it is at most three
/// times either secant).
inline double pchip_interior_slope(double h0, double d0, double h1, double d1) {
  if (d0 == 0.0 || d1 == 0.0 || (d0 > 0.0) != (d1 > 0.0)) return 0.0;
  const double w0 = 2.0 * h1 + h0;
  const double w1 = h1 + 2.0 * h0;
  return (w0 + w1) / (w0 / d0 + w1 / d1);
}

/// Slope at an end knot: the one-sided three-point estimate, limited so that the end piece stays
/// shape-preserving. h0, d0 is the interval at the end, h1, d1 the next one.
inline double pchip_end_slope(double h0, double d0, double h1, double d1) {
  double s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
  if ((s > 0.0) != (d0 > 0.0) || s == 0.0 || d0 == 0.0) return 0.0;
  if ((d0 > 0.0) != (d1 > 0.0) && std::abs(s) > std::abs(3.0 * d0)) s = 3.0 * d0;
  return s;
}

/// The cubic Hermite piece on an interval of `width` from (y0, slope m0) to (y1, slope m1), at
/// t ∈ [0, 1] of the way.
inline double hermite(double y0, double m0, double y1, double m1, double width, double t) {
  const double t2 = t * t, t3 = t2 * t;
  const double h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
  const double h10 = t3 - 2.0 * t2 + t;
  const double h01 = -2.0 * t3 + 3.0 * t2;
  const double h11 = t3 - t2;
  return h00 * y0 + h10 * width * m0 + h01 * y1 + h11 * width * m1;
}

/// Its derivative with respect to the abscissa (not t).
inline double hermite_slope(double y0, double m0, double y1, double m1, double width, double t) {
  const double t2 = t * t;
  const double d00 = 6.0 * t2 - 6.0 * t;
  const double d10 = 3.0 * t2 - 4.0 * t + 1.0;
  const double d01 = -6.0 * t2 + 6.0 * t;
  const double d11 = 3.0 * t2 - 2.0 * t;
  return (d00 * y0 + d01 * y1) / width + d10 * m0 + d11 * m1;
}

}  // namespace keypose::motion::detail
