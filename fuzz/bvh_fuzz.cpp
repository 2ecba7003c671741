// libFuzzer target: the BVH reader (io::read_motion on a .bvh file), then prepare.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "motion_fuzz_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path =
      keypose::fuzz::write_scratch("input.bvh", keypose::fuzz::bytes(data, size));
  keypose::fuzz::read_and_prepare(path);
  return 0;
}
