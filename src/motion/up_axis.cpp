#include "motion/up_axis_internal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace keypose::motion::detail {

std::size_t axis_index(UpAxis a) noexcept {
  switch (a) {
    case UpAxis::x:
    case UpAxis::minus_x: return 0;
    case UpAxis::y:
    case UpAxis::minus_y: return 1;
    case UpAxis::z:
    case UpAxis::minus_z: return 2;
  }
  return 1;
}

double axis_sign(UpAxis a) noexcept {
  return a == UpAxis::minus_x || a == UpAxis::minus_y || a == UpAxis::minus_z ? -1.0 : 1.0;
}

UpAxis make_up_axis(std::size_t index, bool positive) noexcept {
  switch (index) {
    case 0: return positive ? UpAxis::x : UpAxis::minus_x;
    case 2: return positive ? UpAxis::z : UpAxis::minus_z;
    default: return positive ? UpAxis::y : UpAxis::minus_y;
  }
}

void rotate_to_y_up(std::span<double> p, UpAxis up) noexcept {
  // Each map sends the file's up direction to +y and has determinant +1:
  //   +z: (x, y, z) → (x, z, −y)    −90° about x
  //   −z: (x, y, z) → (x, −z, y)    +90° about x
  //   +x: (x, y, z) → (−y, x, z)    +90° about z
  //   −x: (x, y, z) → (y, −x, z)    −90° about z
  //   −y: (x, y, z) → (x, −y, −z)   180° about x
  if (up == UpAxis::y) return;
  for (std::size_t i = 0; i + 2 < p.size(); i += 3) {
    const double x = p[i], y = p[i + 1], z = p[i + 2];
    switch (up) {
      case UpAxis::z: p[i + 1] = z; p[i + 2] = -y; break;
      case UpAxis::minus_z: p[i + 1] = -z; p[i + 2] = y; break;
      case UpAxis::x: p[i] = -y; p[i + 1] = x; break;
      case UpAxis::minus_x: p[i] = y; p[i + 1] = -x; break;
      case UpAxis::minus_y: p[i + 1] = -y; p[i + 2] = -z; break;
      case UpAxis::y: break;
    }
  }
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

UpAxisEvidence detect_up_axis(std::span<const double> positions, std::size_t frames,
                              std::size_t points, std::span<const BodyPart> parts) {
  UpAxisEvidence e;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Per usable frame: the lowest and highest coordinate along each axis.
  std::vector<std::array<double, 3>> lo, hi;
  std::vector<std::size_t> frame_of;
  std::vector<bool> complete;  // every point seen
  for (std::size_t f = 0; f < frames; ++f) {
    std::array<double, 3> l{kInf, kInf, kInf}, h{-kInf, -kInf, -kInf};
    std::size_t seen = 0;
    const double* p = positions.data() + f * points * 3;
    for (std::size_t j = 0; j < points; ++j) {
      const double* q = p + j * 3;
      if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) continue;
      ++seen;
      for (std::size_t k = 0; k < 3; ++k) {
        l[k] = std::min(l[k], q[k]);
        h[k] = std::max(h[k], q[k]);
      }
    }
    if (seen < kUpAxisMinPoints) continue;
    lo.push_back(l);
    hi.push_back(h);
    frame_of.push_back(f);
    complete.push_back(seen == points);
  }
  e.frames_used = lo.size();
  if (lo.empty()) return e;

  std::vector<double> ext(lo.size());
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < lo.size(); ++i) ext[i] = hi[i][k] - lo[i][k];
    e.median_extent[k] = median(ext);
  }
  std::array<std::size_t, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return e.median_extent[a] > e.median_extent[b]; });
  const double first = e.median_extent[order[0]], second = e.median_extent[order[1]];
  e.long_ratio = second > 0.0 ? first / second : (first > 0.0 ? kInf : 0.0);
  if (!(first > 0.0) || e.long_ratio < kUpAxisLongMargin) return e;
  const std::size_t axis = order[0];
  e.long_axis = axis;

  // How much each end moves: mean |change| between consecutive usable frames (a slow drift of
  // the whole capture volume barely counts; limbs swinging at the top, or a foot lifting while
  // the other stays down, do). A point dropping out moves an extreme as much as a step does, so
  // only frames that see every point count, when there are enough of them (a tenth).
  const auto n_complete = static_cast<std::size_t>(std::count(complete.begin(), complete.end(), true));
  const bool only_complete = n_complete >= 2 && n_complete * 10 >= lo.size();
  double low = 0.0, high = 0.0;
  std::size_t steps = 0;
  for (std::size_t i = 1; i < lo.size(); ++i) {
    if (frame_of[i] != frame_of[i - 1] + 1) continue;
    if (only_complete && !(complete[i] && complete[i - 1])) continue;
    low += std::abs(lo[i][axis] - lo[i - 1][axis]);
    high += std::abs(hi[i][axis] - hi[i - 1][axis]);
    ++steps;
  }
  if (steps > 0) {
    e.low_end_motion = low / static_cast<double>(steps);
    e.high_end_motion = high / static_cast<double>(steps);
  }
  std::optional<bool> floor_says_positive;
  if (e.high_end_motion > 0.0 && e.high_end_motion >= kUpAxisFloorMargin * e.low_end_motion) {
    floor_says_positive = true;  // the floor is at the low end
  } else if (e.low_end_motion > 0.0 &&
             e.low_end_motion >= kUpAxisFloorMargin * e.high_end_motion) {
    floor_says_positive = false;
  }

  std::optional<bool> names_say_positive;
  if (parts.size() == points) {
    std::vector<double> diffs;
    for (std::size_t f : frame_of) {
      const double* p = positions.data() + f * points * 3;
      double head = 0.0, foot = 0.0;
      std::size_t heads = 0, feet = 0;
      for (std::size_t j = 0; j < points; ++j) {
        const double v = p[j * 3 + axis];
        if (!std::isfinite(v)) continue;
        if (parts[j] == BodyPart::head) {
          head += v;
          ++heads;
        } else if (parts[j] == BodyPart::foot) {
          foot += v;
          ++feet;
        }
      }
      if (heads > 0 && feet > 0) {
        diffs.push_back(head / static_cast<double>(heads) - foot / static_cast<double>(feet));
      }
    }
    if (!diffs.empty()) {
      e.head_above_feet = median(std::move(diffs));
      if (std::abs(e.head_above_feet) >= 0.25 * first) names_say_positive = e.head_above_feet > 0.0;
    }
  }

  e.floor_clear = floor_says_positive.has_value();
  e.names_clear = names_say_positive.has_value();
  if (floor_says_positive && names_say_positive && *floor_says_positive != *names_say_positive) {
    e.cues_disagree = true;
    return e;
  }
  if (floor_says_positive) {
    e.up = make_up_axis(axis, *floor_says_positive);
  } else if (names_say_positive) {
    e.up = make_up_axis(axis, *names_say_positive);
  }
  return e;
}

}  // namespace keypose::motion::detail
