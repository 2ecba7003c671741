// Feeding a GotoOnset with blocks of any length (the decoder's, the resampler's).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "keypose/beat/tracker.hpp"

namespace keypose::beat::detail {

/// Cuts a stream of samples at the analysis rate into hops for a GotoOnset and collects D(t).
/// Only D (one float per hop) grows; nothing else is allocated after construction.
class OnsetStream {
 public:
  OnsetStream(const OnsetOptions& options, double rate_hz);

  double value_rate_hz() const noexcept { return onset_.value_rate_hz(); }
  double time_offset_s() const noexcept { return onset_.time_offset_s(); }

  /// Appends samples (any count).
  void write(std::span<const float> samples);
  /// Zero-pads the last partial hop, flushes the onset function and returns D. Call once, last.
  std::vector<float> finish();

  std::size_t samples_written() const noexcept { return written_; }

 private:
  GotoOnset onset_;
  std::vector<float> hop_;
  std::size_t fill_ = 0;
  std::size_t written_ = 0;
  std::vector<float> values_;
};

}  // namespace keypose::beat::detail
