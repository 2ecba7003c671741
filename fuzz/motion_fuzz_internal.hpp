// The body of the motion readers' targets: the file as read (read_motion, then `keypose info`'s
// description), then prepared as `keypose analyze` prepares it, so that whatever a reader lets
// through is also fed to the stage that trusts it.
#pragma once

#include <string>

#include "keypose/error.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/motion/clip.hpp"

namespace keypose::fuzz {

inline void read_and_prepare(const std::string& path, const io::ReadOptions& options = {}) {
  try {
    motion::RawMotion raw = io::read_motion(path, options);
    (void)io::describe_json(raw);
    (void)motion::prepare(std::move(raw));
  } catch (const InputError&) {
    // A refusal naming the file: the expected answer to a malformed input.
  }
}

}  // namespace keypose::fuzz
