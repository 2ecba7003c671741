// Animation files of the animators' tools, read through assimp (Debian's libassimp-dev): FBX,
// glTF 2.0 (.gltf, .glb) and Collada (.dae). One animation (take) of the skeleton, its joints as
// world points by forward kinematics, and the same skeleton as a BVH document.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

struct BvhDocument;  // keypose/io/bvh.hpp

/// How an animation file is read.
struct AnimationOptions {
  /// The animation (take) by its name as `keypose info` lists it; "" = the first that moves a
  /// skeleton.
  std::string take;
  /// Sampling rate, Hz. 0 = the keys' own rate when every key lies on one uniform grid (the
  /// FBX frame rate, else the smallest step between keys); keys off any grid are sampled at
  /// 30 Hz with a warning. Range 0 or (0, 10000].
  double rate_hz = 0.0;
};

/// One animation of a file, as `keypose info` lists it.
struct AnimationTake {
  std::string name;           ///< as the file names it; "take N" (from 1) when it has no name
  double duration_s = 0.0;    ///< first to last key of its node channels
  std::size_t channels = 0;   ///< node channels (morph and mesh channels not counted)
  std::size_t keys = 0;       ///< position, rotation and scaling keys of those channels
};

/// The file's animations, in file order. Throws InputError as read_animation.
std::vector<AnimationTake> list_takes(const std::string& path);

/// Reads one animation of an FBX, glTF 2.0 or Collada file as world points.
///
/// Skeleton: the nodes the take animates and the nodes a mesh uses as bones, less nodes that
/// hold a mesh, a camera or a light; the nodes between them; and below them the leaf nodes that
/// hold nothing (end sites, "Bone_end"). A top node that is no bone and never moves in the
/// world (Blender's armature object, a static BVH root) is dropped while it has one child in the
/// skeleton. Points: these nodes in depth-first order (parents first), at the translation of
/// their world transform; bones: parent → child.
///
/// Sampling: from the first to the last key of the take, at AnimationOptions::rate_hz.
/// Between keys, positions and scales are linear, rotations spherical-linear (quaternions, the
/// shorter way); before the first and after the last key, the nearest key holds. A node's
/// missing position, rotation or scaling keys are its rest transform's.
///
/// Units: FBX lengths are UnitScaleFactor centimetres (1 when the file states none, with a
/// warning); glTF is in metres; Collada's <unit> and <up_axis> are applied by assimp (metres,
/// y up). Up axis: FBX's UpAxis and UpAxisSign, glTF and Collada y (stated).
///
/// Throws InputError naming the file for what assimp cannot read (its message), a file over
/// 512 MiB, a scene over the limits (100 000 nodes, 10 000 animations, 100 000 channels,
/// 50 000 000 keys, 2^28 sampled coordinates), a --take that names no animation (the takes are
/// listed), and a file with no skeletal animation (saying what it holds: meshes, cameras,
/// lights, and what its animations move). OptionError for a rate outside its range.
motion::RawMotion read_animation(const std::string& path, const AnimationOptions& options = {});

/// The skeleton and take of read_animation as a BVH document, for `keypose convert X.bvh` and
/// `keypose retime`: one joint per point, in the same order and with the same names (a name
/// with blanks, braces or control characters gets '_' for them; a repeated one "_2", "_3" …).
/// Lengths in centimetres with y up (the file's up axis turned onto y); each joint's OFFSET is
/// its translation in its parent's frame at the first frame; position channels where that
/// translation changes (always on the root), ZXY rotation channels on every joint but the leaves
/// (End Sites). bvh_motion() of the document gives read_animation's points back (to rounding).
/// Throws InputError as read_animation, and for a skeleton of more than one top joint (BVH has
/// one root).
BvhDocument animation_to_bvh(const std::string& path, const AnimationOptions& options = {});

/// assimp's version, "5.2.4".
std::string assimp_version();

}  // namespace keypose::io
