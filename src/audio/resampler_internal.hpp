// Streaming sample-rate conversion of a mono signal, behind one small interface (libsamplerate).
//
// Private to the library: the decoder (audio stage) and onset_function (beat stage) use it.
#pragma once

#include <cstddef>
#include <span>

namespace keypose::audio::detail {

/// libsamplerate's converters that the library may use.
enum class ResampleQuality {
  /// SRC_SINC_FASTEST: band-limited sinc, 80 % pass band, ~97 dB SNR. The default: see
  /// docs/beat.md ("Resampler") for why it is enough for onset detection.
  fastest,
  /// SRC_SINC_MEDIUM_QUALITY: band-limited sinc, 90 % pass band, ~97 dB SNR, slower.
  medium,
};

/// Converts a mono stream from one rate to another. Allocates in the constructor only.
class Resampler {
 public:
  /// Throws std::invalid_argument when the ratio to_rate_hz / from_rate_hz is outside what
  /// libsamplerate supports (1/256 … 256) or a rate is not positive.
  Resampler(double from_rate_hz, double to_rate_hz,
            ResampleQuality quality = ResampleQuality::fastest);
  ~Resampler();
  Resampler(const Resampler&) = delete;
  Resampler& operator=(const Resampler&) = delete;

  /// True when libsamplerate can convert from `from_rate_hz` to `to_rate_hz`.
  static bool supports(double from_rate_hz, double to_rate_hz) noexcept;

  struct Step {
    std::size_t used = 0;       ///< input samples consumed
    std::size_t generated = 0;  ///< output samples written
  };

  /// Converts as much of `in` as fits into `out`. With `end_of_input`, `in` is the last input:
  /// keep calling (with the rest of `in`, then an empty span) until it generates nothing.
  Step process(std::span<const float> in, std::span<float> out, bool end_of_input);

  double ratio() const noexcept { return ratio_; }

 private:
  void* state_ = nullptr;  // SRC_STATE*, kept opaque so that <samplerate.h> stays in the .cpp
  double ratio_ = 1.0;
};

/// Resamples all of `in` and hands each converted block to `sink(std::span<const float>)`.
/// With `end_of_input`, also drains the converter. `scratch` is the output buffer (non-empty).
template <class Sink>
void resample_into(Resampler& resampler, std::span<const float> in, bool end_of_input,
                   std::span<float> scratch, Sink&& sink) {
  for (;;) {
    const Resampler::Step step = resampler.process(in, scratch, end_of_input);
    in = in.subspan(step.used);
    if (step.generated > 0) sink(std::span<const float>(scratch.data(), step.generated));
    if (in.empty() && (!end_of_input || step.generated == 0)) return;
  }
}

}  // namespace keypose::audio::detail
