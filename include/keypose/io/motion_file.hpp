// Any motion file or dance folder, by extension (and content): read, describe, write.
#pragma once

#include <string>

#include "keypose/io/dance_folder.hpp"
#include "keypose/motion/clip.hpp"

namespace keypose::io {

struct BvhDocument;  // keypose/io/bvh.hpp

enum class MotionFormat { dance_folder, c3d, bvh, amc, trc, csv, fbx, gltf, collada };
const char* to_string(MotionFormat format) noexcept;

/// The format of `path`: a folder with skeletons.json is a dance folder; otherwise by
/// extension (.c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb, .dae; case-insensitive). Throws
/// InputError for others.
MotionFormat detect_format(const std::string& path);

struct ReadOptions {
  /// Frame rate where the file stores none (AMC) or to override a wrong one; 0 = the file's
  /// (AMC: 120 Hz, CMU's). Range 0 or (0, 10000].
  double rate_hz = 0.0;
  std::string asf_path;  ///< AMC: the skeleton file; "" = found beside the AMC
  /// FBX, glTF, Collada: the animation to read by name (AnimationOptions::take); "" = the first
  /// that moves a skeleton.
  std::string take;
  /// Dance folder: how its frames are timed against its song (DanceClock::span by default).
  DanceClock dance_clock = DanceClock::span;
  void validate() const;
};

/// True for the formats read through assimp (FBX, glTF, Collada: keypose/io/animation.hpp).
bool is_animation_format(MotionFormat format) noexcept;

/// Reads any supported motion as stored.
motion::RawMotion read_motion(const std::string& path, const ReadOptions& options = {});

/// A motion with a skeleton hierarchy as a BVH document, for writing BVH (`keypose convert X.bvh`):
/// a .bvh as it is (read_bvh_document; options.rate_hz > 0 replaces its Frame Time, with a
/// warning), an .amc with its .asf by amc_to_bvh (rate_hz 0 = 120 Hz), an FBX, glTF or Collada
/// file by animation_to_bvh. Throws InputError for the point formats (dance folder, C3D, TRC,
/// CSV: no hierarchy to write) and OptionError for an asf_path with anything but an .amc or a
/// take with anything but an animation file.
BvhDocument read_as_bvh(const std::string& path, const ReadOptions& options = {});

/// Writes a motion by the extension of `path`: .trc, .c3d or .csv. Throws InputError for others
/// (.bvh included: points have no hierarchy; write_bvh writes a BvhDocument).
/// Returns warnings about what the written format cannot say as the motion does (write_trc).
std::vector<std::string> write_motion(const std::string& path, const motion::RawMotion& motion);

/// `keypose info`: the file as it is, before preparation, as JSON: format, frames, rate_hz,
/// markers (names), units, up_axis, gaps (missing samples per marker), warnings, facts.
std::string describe_json(const motion::RawMotion& motion);

}  // namespace keypose::io
