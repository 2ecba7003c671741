// libFuzzer target: the ASF/AMC reader. One input holds both files, the ASF first, then
// kFileSeparator, then the AMC (without a separator the whole input is the AMC and the ASF is
// empty); read with the ASF given explicitly, at 120 Hz, then prepared.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "motion_fuzz_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace keypose::fuzz;
  const auto parts = split_files(bytes(data, size), 2);
  const std::string asf = write_scratch("input.asf", parts.size() == 2 ? parts[0] : "");
  const std::string amc = write_scratch("input.amc", parts.back());
  keypose::io::ReadOptions options;
  options.rate_hz = 120.0;
  options.asf_path = asf;
  read_and_prepare(amc, options);
  return 0;
}
