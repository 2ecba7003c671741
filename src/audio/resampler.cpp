#include <samplerate.h>

#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include "audio/resampler_internal.hpp"

namespace keypose::audio::detail {

namespace {

SRC_STATE* as_state(void* p) noexcept { return static_cast<SRC_STATE*>(p); }

int converter_of(ResampleQuality quality) noexcept {
  switch (quality) {
    case ResampleQuality::fastest: return SRC_SINC_FASTEST;
    case ResampleQuality::medium: return SRC_SINC_MEDIUM_QUALITY;
  }
  return SRC_SINC_FASTEST;
}

}  // namespace

bool Resampler::supports(double from_rate_hz, double to_rate_hz) noexcept {
  if (!(from_rate_hz > 0.0) || !(to_rate_hz > 0.0) || !std::isfinite(from_rate_hz) ||
      !std::isfinite(to_rate_hz)) {
    return false;
  }
  return src_is_valid_ratio(to_rate_hz / from_rate_hz) != 0;
}

Resampler::Resampler(double from_rate_hz, double to_rate_hz, ResampleQuality quality) {
  if (!supports(from_rate_hz, to_rate_hz)) {
    throw std::invalid_argument("cannot resample from " + std::to_string(from_rate_hz) + " Hz to " +
                                std::to_string(to_rate_hz) + " Hz");
  }
  ratio_ = to_rate_hz / from_rate_hz;
  int error = 0;
  state_ = src_new(converter_of(quality), 1, &error);
  if (state_ == nullptr) {
    throw std::runtime_error(std::string("libsamplerate: ") + src_strerror(error));
  }
}

Resampler::~Resampler() {
  if (state_ != nullptr) src_delete(as_state(state_));
}

Resampler::Step Resampler::process(std::span<const float> in, std::span<float> out,
                                   bool end_of_input) {
  assert(!out.empty());
  SRC_DATA data{};
  data.data_in = in.data();
  data.input_frames = static_cast<long>(in.size());
  data.data_out = out.data();
  data.output_frames = static_cast<long>(out.size());
  data.end_of_input = end_of_input ? 1 : 0;
  data.src_ratio = ratio_;
  if (const int error = src_process(as_state(state_), &data); error != 0) {
    throw std::runtime_error(std::string("libsamplerate: ") + src_strerror(error));
  }
  return {static_cast<std::size_t>(data.input_frames_used),
          static_cast<std::size_t>(data.output_frames_gen)};
}

}  // namespace keypose::audio::detail
