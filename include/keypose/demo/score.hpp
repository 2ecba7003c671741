// Scoring detected keyposes against a known truth (the built-in example, synthetic tests).
#pragma once

#include <cstddef>
#include <vector>

namespace keypose::demo {

struct Score {
  std::size_t truth = 0;       ///< keyposes in the truth
  std::size_t detected = 0;    ///< keyposes found
  std::size_t matched = 0;     ///< one-to-one matches within the tolerance
  double precision = 0.0;      ///< matched / detected (1 when nothing was detected and nothing is true)
  double recall = 0.0;         ///< matched / truth (1 when the truth is empty)
  double f_measure = 0.0;
};

/// Greedy one-to-one matching of ascending frame lists: a detection matches the nearest unmatched
/// truth frame within ± tolerance_frames.
Score score_frames(const std::vector<std::size_t>& truth, const std::vector<std::size_t>& detected,
                   std::size_t tolerance_frames);

}  // namespace keypose::demo
