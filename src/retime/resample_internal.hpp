// Resampling a stored motion at fractional frame positions (the retiming's output frames).
#pragma once

#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::retime::detail {

/// The motion at `source_frames` (fractional input frames, within [0, frames − 1]), rate `rate_hz`:
/// each coordinate by the cubic Hermite interpolant with Catmull-Rom slopes (central differences,
/// one-sided at the ends and beside a missing sample), so that a position at a whole frame is the
/// stored one exactly. A sample between two frames either of which is missing is missing. An output
/// frame between two frames the reader flagged frozen is flagged. Names, unit, axes, bones, centre
/// and heading points are kept; rate, frames, positions and time base are the output's.
motion::RawMotion resample_positions(const motion::RawMotion& raw, const std::vector<double>& source_frames,
                                     double rate_hz);

}  // namespace keypose::retime::detail
