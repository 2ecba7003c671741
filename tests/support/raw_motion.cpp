#include "support/raw_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace keypose::test {

std::array<double, 3> point(const motion::RawMotion& m, std::size_t frame, std::size_t p) {
  const double* x = m.positions.data() + (frame * m.names.size() + p) * 3;
  return {x[0], x[1], x[2]};
}

void expect_point(const motion::RawMotion& m, std::size_t frame, std::size_t p,
                  std::array<double, 3> expected, double tolerance) {
  const auto got = point(m, frame, p);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(got[k], expected[k], tolerance) << m.names[p] << " frame " << frame << " axis "
                                                << "xyz"[k];
  }
}

double distance(const motion::RawMotion& m, std::size_t frame, std::size_t a, std::size_t b) {
  const auto pa = point(m, frame, a);
  const auto pb = point(m, frame, b);
  return std::hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]);
}

std::string fact(const motion::RawMotion& m, const std::string& key) {
  for (const auto& [k, v] : m.facts) {
    if (k == key) return v;
  }
  return "<no fact " + key + ">";
}

std::size_t index_of(const motion::RawMotion& m, const std::string& name) {
  for (std::size_t i = 0; i < m.names.size(); ++i) {
    if (m.names[i] == name) return i;
  }
  ADD_FAILURE() << "no point named " << name;
  return 0;
}

}  // namespace keypose::test
