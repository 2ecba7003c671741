// The retiming's time map: PCHIP through the beat knots, straight lines beyond them.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "keypose/error.hpp"
#include "keypose/retime/retime.hpp"
#include "motion/pchip_internal.hpp"

namespace keypose::retime {

namespace {

std::string knot_text(std::size_t k, double target_s, double source_s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "knot %zu (song %.6g s, motion %.6g s)", k, target_s, source_s);
  return buf;
}

}  // namespace

TimeMap::TimeMap(std::vector<double> target_s, std::vector<double> source_s)
    : target_(std::move(target_s)), source_(std::move(source_s)) {
  if (target_.size() != source_.size()) {
    throw InputError("time map: " + std::to_string(target_.size()) + " song times for " +
                     std::to_string(source_.size()) + " motion times");
  }
  if (target_.size() < 2) {
    throw InputError("time map: needs at least two beats, got " + std::to_string(target_.size()));
  }
  for (std::size_t k = 0; k < target_.size(); ++k) {
    if (!std::isfinite(target_[k]) || !std::isfinite(source_[k])) {
      throw InputError("time map: " + knot_text(k, target_[k], source_[k]) + " is not finite");
    }
    if (k > 0 && (target_[k] <= target_[k - 1] || source_[k] <= source_[k - 1])) {
      throw InputError("time map: " + knot_text(k, target_[k], source_[k]) +
                       " does not come after " + knot_text(k - 1, target_[k - 1], source_[k - 1]));
    }
  }
  const std::size_t n = target_.size();
  auto h = [&](std::size_t i) { return target_[i + 1] - target_[i]; };
  auto secant = [&](std::size_t i) { return (source_[i + 1] - source_[i]) / h(i); };
  slope_.resize(n);
  // The ends take the end interval's secant: with every knot increasing the Fritsch–Butland
  // interior slopes lie within (0, 3] times either neighbouring secant, and the end ones at 1 time
  // theirs, so every piece is monotone (inside Fritsch and Carlson's square 0 ≤ α, β ≤ 3) and the
  // straight lines beyond the ends keep a positive slope.
  slope_.front() = secant(0);
  slope_.back() = secant(n - 2);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    slope_[i] = motion::detail::pchip_interior_slope(h(i - 1), secant(i - 1), h(i), secant(i));
  }
}

std::size_t TimeMap::segment(double target_s) const {
  // The piece [target_[i], target_[i + 1]] holding target_s (the first or last beyond the ends).
  const auto it = std::upper_bound(target_.begin(), target_.end(), target_s);
  const auto i = static_cast<std::size_t>(it - target_.begin());
  return std::clamp<std::size_t>(i == 0 ? 0 : i - 1, 0, target_.size() - 2);
}

double TimeMap::source_at(double target_s) const {
  if (target_s <= target_.front()) return source_.front() + slope_.front() * (target_s - target_.front());
  if (target_s >= target_.back()) return source_.back() + slope_.back() * (target_s - target_.back());
  const std::size_t i = segment(target_s);
  const double width = target_[i + 1] - target_[i];
  const double t = (target_s - target_[i]) / width;
  return motion::detail::hermite(source_[i], slope_[i], source_[i + 1], slope_[i + 1], width, t);
}

double TimeMap::slope_at(double target_s) const {
  if (target_s <= target_.front()) return slope_.front();
  if (target_s >= target_.back()) return slope_.back();
  const std::size_t i = segment(target_s);
  const double width = target_[i + 1] - target_[i];
  const double t = (target_s - target_[i]) / width;
  return motion::detail::hermite_slope(source_[i], slope_[i], source_[i + 1], slope_[i + 1], width, t);
}

double TimeMap::target_at(double source_s) const {
  if (source_s <= source_.front()) return target_.front() + (source_s - source_.front()) / slope_.front();
  if (source_s >= source_.back()) return target_.back() + (source_s - source_.back()) / slope_.back();
  // The piece holding source_s, then bisection on it (monotone): 60 halvings reach a double's
  // resolution of any interval.
  const auto it = std::upper_bound(source_.begin(), source_.end(), source_s);
  const auto i = static_cast<std::size_t>(it - source_.begin()) - 1;
  double lo = target_[i], hi = target_[i + 1];
  for (int step = 0; step < 60 && lo < hi; ++step) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (source_at(mid) < source_s ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace keypose::retime
