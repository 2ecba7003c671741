#include "keypose/demo/score.hpp"

#include <cstdlib>
#include <limits>

namespace keypose::demo {

Score score_frames(const std::vector<std::size_t>& truth, const std::vector<std::size_t>& detected,
                   std::size_t tolerance_frames) {
  Score s;
  s.truth = truth.size();
  s.detected = detected.size();
  std::vector<bool> used(truth.size(), false);
  for (std::size_t d : detected) {
    std::size_t best = truth.size();
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (used[i]) continue;
      const std::size_t dist = d > truth[i] ? d - truth[i] : truth[i] - d;
      if (dist <= tolerance_frames && dist < best_distance) {
        best = i;
        best_distance = dist;
      }
    }
    if (best < truth.size()) {
      used[best] = true;
      ++s.matched;
    }
  }
  const auto m = static_cast<double>(s.matched);
  s.precision = s.detected == 0 ? (s.truth == 0 ? 1.0 : 0.0) : m / static_cast<double>(s.detected);
  s.recall = s.truth == 0 ? 1.0 : m / static_cast<double>(s.truth);
  s.f_measure = (s.precision + s.recall) > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0.0;
  return s;
}

}  // namespace keypose::demo
