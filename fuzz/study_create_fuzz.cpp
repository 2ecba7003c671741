// libFuzzer target: `keypose study create` on one analysis folder whose report.html is the input:
// the report's JSON data block (its player: frames, points, typed arrays in base64, tracks, the
// song as a base64 data: URI or a file beside the report), then STUDY.json, the dance's player
// file and its song written (in the scratch folder, replaced on every input). A song.wav beside the
// report is always there for a linked song.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/error.hpp"
#include "keypose/study/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace keypose;
  static const bool song_written = [] {
    fuzz::write_scratch("create/analysis/song.wav", "RIFF\x24\0\0\0WAVEfmt ");
    return true;
  }();
  (void)song_written;
  fuzz::write_scratch("create/analysis/report.html", fuzz::bytes(data, size));
  study::CreateOptions options;
  options.out = (fuzz::scratch_dir() / "create" / "out" / "STUDY.json").string();
  options.seed = 1;
  options.force = true;
  try {
    (void)study::create_study({(fuzz::scratch_dir() / "create" / "analysis").string()}, options);
  } catch (const InputError&) {
    // A refusal naming report.html and the JSON path: the expected answer to a malformed input.
  }
  return 0;
}
