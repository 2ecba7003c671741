// A beat grid as a clock: the fractional beat index of a song time, and back.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

namespace keypose::sync::detail {

class Grid {
 public:
  /// `beats` ascending (song time); the span must outlive the grid.
  explicit Grid(std::span<const double> beats) noexcept : b_(beats) {}

  std::size_t size() const noexcept { return b_.size(); }

  /// k + (s − b_k) / (b_{k+1} − b_k) for b_k ≤ s < b_{k+1}; NaN outside [b_0, b_last).
  /// `cursor` is a hint kept between calls: calls with ascending s cost O(1) each.
  double index(double s, std::size_t& cursor) const noexcept {
    const std::size_t n = b_.size();
    if (n < 2 || !(s >= b_[0]) || !(s < b_[n - 1])) return kNaN;
    if (cursor >= n - 1 || b_[cursor] > s) cursor = 0;
    std::size_t k = cursor;
    // Walk a few beats, then jump.
    for (int steps = 0; k + 1 < n && b_[k + 1] <= s; ++steps) {
      if (steps == 8) {
        k = upper(s);
        break;
      }
      ++k;
    }
    cursor = k;
    const double w = b_[k + 1] - b_[k];
    if (!(w > 0.0)) return kNaN;  // two beats at one time: no phase between them
    return static_cast<double>(k) + (s - b_[k]) / w;
  }

  /// b_{k+1} − b_k (k + 1 < size()).
  double interval(std::size_t k) const noexcept { return b_[k + 1] - b_[k]; }

  /// The song time of fractional beat index u (linear between beats, and beyond the ends at the
  /// first or last beat period).
  double time_of(double u) const noexcept {
    const std::size_t n = b_.size();
    if (n < 2 || !std::isfinite(u)) return kNaN;
    const double last = static_cast<double>(n - 1);
    if (u <= 0.0) return b_[0] + u * (b_[1] - b_[0]);
    if (u >= last) return b_[n - 1] + (u - last) * (b_[n - 1] - b_[n - 2]);
    const auto k = static_cast<std::size_t>(u);
    return b_[k] + (u - static_cast<double>(k)) * (b_[k + 1] - b_[k]);
  }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  // The k with b_k ≤ s < b_{k+1} (b_0 ≤ s < b_last), by bisection.
  std::size_t upper(double s) const noexcept {
    std::size_t lo = 0;
    std::size_t hi = b_.size() - 1;
    while (hi - lo > 1) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (b_[mid] <= s) lo = mid; else hi = mid;
    }
    return lo;
  }

  std::span<const double> b_;
};

}  // namespace keypose::sync::detail
