// The tracker's metrical comb, for the beat level's choice (src/sync/level.cpp).
#pragma once

#include <span>
#include <vector>

namespace keypose::beat::detail {

/// s(L) = a(L) + a(2L) + a(3L) + a(4L) of the onset function D (minus its mean, smoothed as the
/// tracker's step 1 smooths it; a(·) the biased autocorrelation, linear between whole lags) at
/// each lag (onset values; lags below 1 give 0). The same comb as the tracker's period search,
/// without its tempo prior (docs/beat.md, "Step 1").
std::vector<double> comb_scores(std::span<const float> d, std::span<const double> lags);

}  // namespace keypose::beat::detail
