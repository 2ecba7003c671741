// libFuzzer target: the animation reader (FBX, glTF 2.0, Collada through assimp: read_motion,
// then prepare; and the same file as a BVH document, read_as_bvh). The input's first byte picks
// the file's extension (0 .fbx, 1 .glb, 2 .gltf, 3 .dae, modulo 4), the rest is the file. assimp
// parses the bytes: a crash inside assimp is a crash of this target too (docs/fuzzing.md).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/motion_file.hpp"
#include "motion_fuzz_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static constexpr std::array<const char*, 4> kExtensions = {"fbx", "glb", "gltf", "dae"};
  const std::string name = std::string("input.") + kExtensions[data[0] % kExtensions.size()];
  const std::string path = keypose::fuzz::write_scratch(name, keypose::fuzz::bytes(data + 1, size - 1));
  keypose::fuzz::read_and_prepare(path);
  try {
    (void)keypose::io::read_as_bvh(path);
  } catch (const keypose::InputError&) {
    // A refusal naming the file.
  }
  return 0;
}
