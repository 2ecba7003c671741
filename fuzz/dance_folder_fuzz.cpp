// libFuzzer target: the dance folder reader. One input holds skeletons.json, then
// kFileSeparator, then config.json (without a separator config.json is absent); the folder is
// read by io::read_motion, then prepared.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "motion_fuzz_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace keypose::fuzz;
  const auto parts = split_files(bytes(data, size), 2);
  const std::string skeletons = write_scratch("dance/skeletons.json", parts[0]);
  if (parts.size() == 2) {
    write_scratch("dance/config.json", parts[1]);
  } else {
    remove_scratch("dance/config.json");
  }
  read_and_prepare((scratch_dir() / "dance").string());
  return 0;
}
