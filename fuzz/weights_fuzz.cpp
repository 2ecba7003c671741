// libFuzzer target: a marker-weights file (pause::read_weights, `--weights FILE`) against a fixed
// list of marker names, some of them repeated in spirit (case, punctuation) to tempt the matcher.
// A file it accepts must give one finite, non-negative weight per marker.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "keypose/error.hpp"
#include "keypose/pause/weights.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> kNames = {"LFHD", "RFHD", "C7",    "LWRA", "RWRA", "LANK",
                                                  "RANK", "lfhd", "R.Heel", "Hips", "hips ", ""};
  const std::string path =
      keypose::fuzz::write_scratch("weights.txt", keypose::fuzz::bytes(data, size));
  try {
    const std::vector<double> w = keypose::pause::read_weights(path, kNames);
    if (w.size() != kNames.size()) {
      std::fprintf(stderr, "read_weights: %zu weights for %zu names\n", w.size(), kNames.size());
      std::abort();
    }
    for (double x : w) {
      if (!std::isfinite(x) || x < 0.0) {
        std::fprintf(stderr, "read_weights accepted the weight %g\n", x);
        std::abort();
      }
    }
  } catch (const keypose::InputError&) {
  }
  return 0;
}
