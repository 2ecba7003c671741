// 2:1 decimation with a half-band FIR low-pass, streaming: the cheap way to bring 44.1–192 kHz
// audio down to the band the onset function uses (≤ 11 kHz), where a band-limited sinc
// resampler would cost more than the whole analysis.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace keypose::beat::detail {

class HalfBand {
 public:
  /// Taps of the filter (4k + 3, so that the centre tap sits on an odd sample). The filter
  /// starts on kTaps − 1 zeros: output m is centred at input 2m − (kTaps − 1) / 2, i.e. one
  /// output per two inputs, delayed by (kTaps − 1) / 2 input samples.
  static constexpr std::size_t kTaps = 47;
  static constexpr double delay_input_samples() noexcept { return (kTaps - 1) / 2.0; }

  HalfBand();
  /// Filters `in` and appends every second output sample to `out` (any block sizes; the phase
  /// of the 2:1 carries across calls).
  void process(std::span<const float> in, std::vector<float>& out);

 private:
  std::vector<float> taps_;         // kTaps coefficients, symmetric; even offsets from centre are 0
  std::vector<float> work_;         // inputs not yet consumed (starts with kTaps − 1 zeros)
  std::vector<float> even_, odd_samples_;  // de-interleaved work_ (scratch)
};

}  // namespace keypose::beat::detail
