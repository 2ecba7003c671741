// A long synthetic capture for the motion benchmarks: N markers on a body that travels, turns and
// stops on a beat. Not a dance anyone would watch — sizes and the shape of the work are what
// matter here (every marker moves, pauses exist, a centre and a heading pair are known).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::bench {

/// `seconds` of capture at `rate_hz` with `markers` markers (≥ 4): markers 0 and 1 are the hips
/// (the heading pair, their midpoint the centre). The body stops for 0.1 s every 0.5 s beat.
inline motion::RawMotion synthetic_capture(double seconds, double rate_hz, std::size_t markers) {
  motion::RawMotion raw;
  raw.source = "synthetic";
  raw.format = "synthetic";
  raw.rate_hz = rate_hz;
  raw.frames = static_cast<std::size_t>(std::llround(seconds * rate_hz));
  raw.names = {"LHip", "RHip"};
  for (std::size_t i = 2; i < markers; ++i) raw.names.push_back(std::string("m").append(std::to_string(i)));
  raw.centre_points = {0, 1};
  raw.heading_pair = std::array<std::size_t, 2>{0, 1};
  raw.positions.resize(raw.frames * markers * 3);
  constexpr double kTau = 2.0 * std::numbers::pi;
  double phase = 0.0;  // motion phase: advances except in pauses
  std::uint64_t noise = 0x9e3779b97f4a7c15ULL;  // ±0.5 mm of marker jitter (xorshift64)
  auto jitter = [&noise] {
    noise ^= noise << 13;
    noise ^= noise >> 7;
    noise ^= noise << 17;
    return (static_cast<double>(noise >> 11) * 0x1.0p-53 - 0.5) * 1e-3;
  };
  for (std::size_t f = 0; f < raw.frames; ++f) {
    const double t = static_cast<double>(f) / rate_hz;
    const double in_beat = std::fmod(t, 0.5);
    if (in_beat > 0.1) phase += 1.0 / rate_hz;
    const double heading = 0.05 * phase;
    const double cx = 2.0 * std::sin(0.01 * kTau * phase), cz = 2.0 * std::cos(0.013 * kTau * phase);
    double* row = raw.positions.data() + f * markers * 3;
    for (std::size_t i = 0; i < markers; ++i) {
      const double di = static_cast<double>(i);
      // Body-frame offset: hips fixed, the rest on limbs that swing with their own rates.
      double bx = 0.0, by = 1.0, bz = 0.0;
      if (i < 2) {
        bx = i == 0 ? -0.15 : 0.15;
      } else {
        const double r = 0.2 + 0.6 * std::fmod(di * 0.37, 1.0);
        const double a = kTau * (0.4 + 0.05 * std::fmod(di, 7.0)) * phase + di;
        bx = r * std::cos(di * 1.3) + 0.1 * std::sin(a);
        by = 0.2 + 1.5 * std::fmod(di * 0.61, 1.0) + 0.1 * std::cos(a);
        bz = r * std::sin(di * 1.3) + 0.1 * std::sin(1.7 * a);
      }
      const double c = std::cos(heading), s = std::sin(heading);
      row[i * 3 + 0] = cx + c * bx + s * bz + jitter();
      row[i * 3 + 1] = by + jitter();
      row[i * 3 + 2] = cz - s * bx + c * bz + jitter();
    }
  }
  return raw;
}

}  // namespace keypose::bench
