// libFuzzer target: a beat-annotation file (beat::read_beat_annotations, `keypose beats --eval`),
// then scored against itself and against a fixed beat grid as `--eval` scores it. What the reader
// accepts must be finite times the evaluation takes.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "keypose/beat/evaluate.hpp"
#include "keypose/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      keypose::fuzz::write_scratch("beats.txt", keypose::fuzz::bytes(data, size));
  try {
    const std::vector<double> beats = keypose::beat::read_beat_annotations(path);
    std::vector<double> grid;
    for (int i = 0; i < 64; ++i) grid.push_back(0.5 * i);
    (void)keypose::beat::evaluate_beats(beats, beats);
    (void)keypose::beat::evaluate_beats(beats, grid);
    (void)keypose::beat::evaluate_beats(grid, beats);
  } catch (const keypose::InputError&) {
  }
  return 0;
}
