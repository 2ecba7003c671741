#include "motion/gap_fill_internal.hpp"

#include <cassert>
#include <cmath>
#include <vector>

#include "motion/pchip_internal.hpp"

namespace keypose::motion::detail {

namespace {

// Fills the short gaps between the finite samples at `knots` (frame indices, ascending; every gap
// between two consecutive knots is fillable).
void fill_stretch(double* data, std::size_t stride, const std::vector<std::size_t>& knots,
                  GapFill method) {
  const std::size_t k = knots.size();
  if (k < 2 || method == GapFill::none) return;
  auto y = [&](std::size_t i) { return data[knots[i] * stride]; };
  auto h = [&](std::size_t i) { return static_cast<double>(knots[i + 1] - knots[i]); };
  auto secant = [&](std::size_t i) { return (y(i + 1) - y(i)) / h(i); };

  auto slope = [&](std::size_t i) {
    if (k == 2) return secant(0);
    if (i == 0) return pchip_end_slope(h(0), secant(0), h(1), secant(1));
    if (i == k - 1) return pchip_end_slope(h(k - 2), secant(k - 2), h(k - 3), secant(k - 3));
    return pchip_interior_slope(h(i - 1), secant(i - 1), h(i), secant(i));
  };

  for (std::size_t i = 0; i + 1 < k; ++i) {
    if (knots[i + 1] - knots[i] < 2) continue;  // no gap here
    const double y0 = y(i), y1 = y(i + 1), width = h(i);
    if (method == GapFill::linear) {
      for (std::size_t f = knots[i] + 1; f < knots[i + 1]; ++f) {
        const double t = static_cast<double>(f - knots[i]) / width;
        data[f * stride] = y0 + t * (y1 - y0);
      }
      continue;
    }
    const double m0 = slope(i), m1 = slope(i + 1);
    for (std::size_t f = knots[i] + 1; f < knots[i + 1]; ++f) {
      const double t = static_cast<double>(f - knots[i]) / width;
      data[f * stride] = hermite(y0, m0, y1, m1, width, t);
    }
  }
}

}  // namespace

GapCount fill_gaps(double* data, std::size_t n, std::size_t stride, std::size_t max_run,
                   GapFill method) {
  assert(stride > 0);
  GapCount count;
  std::vector<std::size_t> knots;  // finite samples of the current stretch
  bool seen_finite = false;
  std::size_t i = 0;
  while (i < n) {
    if (std::isfinite(data[i * stride])) {
      knots.push_back(i);
      seen_finite = true;
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < n && !std::isfinite(data[end * stride])) ++end;
    const std::size_t run = end - i;
    const bool fillable = seen_finite && end < n && run <= max_run && method != GapFill::none;
    if (fillable) {
      ++count.filled_gaps;
      count.filled_samples += run;
    } else {
      ++count.left_gaps;
      count.left_samples += run;
      // A gap left open ends the stretch: the samples beyond it never shape a fill before it.
      fill_stretch(data, stride, knots, method);
      knots.clear();
    }
    i = end;
  }
  fill_stretch(data, stride, knots, method);
  return count;
}

}  // namespace keypose::motion::detail
