// Gap filling of one sampled scalar track: linear, or shape-preserving piecewise cubic Hermite
// (PCHIP) with Fritsch–Carlson slopes.
#pragma once

#include <cstddef>

#include "keypose/motion/clip.hpp"

namespace keypose::motion::detail {

struct GapCount {
  std::size_t filled_gaps = 0;
  std::size_t filled_samples = 0;
  std::size_t left_gaps = 0;     ///< too long, or at an end of the track
  std::size_t left_samples = 0;
};

/// Fills the gaps of a track of `n` samples, one every `stride` doubles from `data` (sample i is
/// data[i · stride], frame i, unit spacing). A gap is a run of non-finite samples. Runs of at most
/// `max_run` samples with finite samples on both sides are filled by `method`; longer runs and
/// runs touching either end are left (and counted). Slopes of the cubic come from the finite
/// samples of the stretch between two long gaps only: a sample across a gap left open never
/// shapes a fill. `GapFill::none` only counts.
GapCount fill_gaps(double* data, std::size_t n, std::size_t stride, std::size_t max_run,
                   GapFill method);

}  // namespace keypose::motion::detail
