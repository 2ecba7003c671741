// The animation reader's entry for bytes in memory (the fuzz target: fuzz/animation_fuzz.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "keypose/io/animation.hpp"

namespace keypose::io::detail {

/// read_animation of a file's bytes; `hint` is its extension without the dot ("fbx", "glb",
/// "gltf", "dae"), `name` what the messages call it.
motion::RawMotion read_animation_bytes(std::span<const std::uint8_t> bytes, const std::string& hint,
                                       const std::string& name, const AnimationOptions& options = {});

}  // namespace keypose::io::detail
