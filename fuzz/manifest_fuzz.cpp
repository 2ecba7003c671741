// libFuzzer target: a batch manifest (batch::read_manifest, `keypose batch MANIFEST.csv`). What it
// accepts must survive the round trip through manifest_csv (what `--manifest-out` writes) equal,
// field for field.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "keypose/batch/items.hpp"
#include "keypose/error.hpp"

namespace {
bool same(const keypose::batch::Item& a, const keypose::batch::Item& b) {
  return a.name == b.name && a.motion == b.motion && a.audio == b.audio &&
         a.audio_offset_s == b.audio_offset_s && a.rate_hz == b.rate_hz && a.asf == b.asf;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kb = keypose::batch;
  const std::string path =
      keypose::fuzz::write_scratch("manifest.csv", keypose::fuzz::bytes(data, size));
  std::vector<kb::Item> items;
  try {
    items = kb::read_manifest(path);
  } catch (const keypose::InputError&) {
    return 0;
  }
  const std::string again_path = keypose::fuzz::write_scratch("again.csv", kb::manifest_csv(items));
  std::vector<kb::Item> again;
  try {
    again = kb::read_manifest(again_path);
  } catch (const keypose::InputError& e) {
    std::fprintf(stderr, "manifest_csv wrote what read_manifest refuses: %s\n", e.what());
    std::abort();
  }
  if (again.size() != items.size()) std::abort();
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (!same(items[i], again[i])) {
      std::fprintf(stderr, "manifest round trip changed item %zu (%s)\n", i, items[i].name.c_str());
      std::abort();
    }
  }
  return 0;
}
