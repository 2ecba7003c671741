// Small synthetic clips for unit tests.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::test {

/// Position of `marker` at `frame`, metres, y up.
using PositionFn = std::function<std::array<double, 3>(std::size_t frame, std::size_t marker)>;

/// A raw motion in metres with markers m0, m1, … built from `fn`. Centre = markers in `centre`.
inline motion::RawMotion make_raw(std::size_t frames, std::size_t markers, double rate_hz,
                                  const PositionFn& fn, std::vector<std::size_t> centre = {}) {
  motion::RawMotion raw;
  raw.source = "synthetic";
  raw.format = "test";
  raw.rate_hz = rate_hz;
  raw.frames = frames;
  raw.unit = motion::LengthUnit::metre;
  for (std::size_t m = 0; m < markers; ++m) raw.names.push_back("m" + std::to_string(m));
  raw.positions.reserve(frames * markers * 3);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < markers; ++m) {
      const auto p = fn(f, m);
      raw.positions.insert(raw.positions.end(), p.begin(), p.end());
    }
  }
  raw.centre_points = std::move(centre);
  return raw;
}

inline motion::Clip make_clip(std::size_t frames, std::size_t markers, double rate_hz,
                              const PositionFn& fn, std::vector<std::size_t> centre = {}) {
  return motion::prepare(make_raw(frames, markers, rate_hz, fn, std::move(centre)));
}

/// Rotates every point of a raw motion (metres, y up) by `angle_rad` about the vertical axis
/// through the origin, then translates it by (dx, 0, dz).
inline void rotate_raw_about_y(motion::RawMotion& raw, double angle_rad, double dx = 0.0,
                               double dz = 0.0) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (std::size_t i = 0; i + 2 < raw.positions.size(); i += 3) {
    const double x = raw.positions[i], z = raw.positions[i + 2];
    raw.positions[i] = c * x + s * z + dx;
    raw.positions[i + 2] = -s * x + c * z + dz;
  }
}

}  // namespace keypose::test
