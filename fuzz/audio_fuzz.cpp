// libFuzzer target: the audio path on in-memory bytes written as a .wav (libsndfile goes by the
// content, so every container it knows is reached): probe, the song decoded to mono at another
// rate through the streaming resampler (`--analysis-rate-hz`), and the beat tracker on the file
// as `keypose beats` runs it (decoder at the file's own rate, onset function, tempo, beats).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"

namespace {
// A rate the onset options allow (4000–192000 Hz) and that most files do not have.
constexpr double kResampledRateHz = 22050.0;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace keypose;
  const std::string path = fuzz::write_scratch("input.wav", fuzz::bytes(data, size));
  try {
    (void)audio::probe(path);
    (void)audio::read_mono(path, kResampledRateHz);
    (void)beat::track_file(path);
  } catch (const InputError&) {
    // A refusal naming the file: the expected answer to a malformed input.
  }
  return 0;
}
