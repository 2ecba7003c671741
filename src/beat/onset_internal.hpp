// Feeding a GotoOnset with blocks of any length (the decoder's, the resampler's).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "beat/halfband_internal.hpp"
#include "keypose/beat/tracker.hpp"

namespace keypose::beat::detail {

/// Where the values of an onset function stand for a signal at `input_rate_hz`.
struct OnsetTiming {
  std::size_t halvings = 0;   ///< 2:1 half-band stages before the analysis
  double analysis_rate_hz = 0.0;
  double value_rate_hz = 0.0;
  double start_s = 0.0;       ///< value i is at start_s + i / value_rate_hz (input time)
};
OnsetTiming onset_timing(const OnsetOptions& options, double input_rate_hz);

/// Cuts a stream of samples at `input_rate_hz` into hops for a GotoOnset and collects D(t),
/// halving the rate first where OnsetOptions::halvings says so. Only D (one float per hop)
/// grows; the working buffers grow to the largest block written, then stay.
class OnsetStream {
 public:
  OnsetStream(const OnsetOptions& options, double input_rate_hz);

  double value_rate_hz() const noexcept { return timing_.value_rate_hz; }
  double time_offset_s() const noexcept { return timing_.start_s; }

  /// Appends samples (any count).
  void write(std::span<const float> samples);
  /// Zero-pads the last partial hop, flushes the onset function and returns D. Call once, last.
  std::vector<float> finish();

  std::size_t samples_written() const noexcept { return written_; }

 private:
  void write_analysis(std::span<const float> samples);

  OnsetTiming timing_;
  GotoOnset onset_;
  std::vector<HalfBand> halvers_;
  std::vector<float> stage_a_, stage_b_;
  std::vector<float> hop_;
  std::size_t fill_ = 0;
  std::size_t written_ = 0;
  std::vector<float> values_;
};

}  // namespace keypose::beat::detail
