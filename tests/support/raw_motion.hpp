// Looking into a RawMotion in the readers' tests: a point, a fact, a distance.
#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "keypose/motion/clip.hpp"

namespace keypose::test {

/// Point `p` of frame `frame`, as the reader stored it (metres).
std::array<double, 3> point(const motion::RawMotion& m, std::size_t frame, std::size_t p);

/// Expects point `p` of `frame` to be `expected` within `tolerance` on each axis; a failure names
/// the point, the frame and the axis.
void expect_point(const motion::RawMotion& m, std::size_t frame, std::size_t p,
                  std::array<double, 3> expected, double tolerance);

/// The distance between points `a` and `b` in `frame`.
double distance(const motion::RawMotion& m, std::size_t frame, std::size_t a, std::size_t b);

/// The value of the header fact `key`, or "<no fact KEY>".
std::string fact(const motion::RawMotion& m, const std::string& key);

/// The index of the point named `name` (a test failure and 0 when there is none).
std::size_t index_of(const motion::RawMotion& m, const std::string& name);

}  // namespace keypose::test
