// BVH (Biovision hierarchy): skeleton + per-frame channels, turned into world joint positions;
// the document as the file states it, written back, and resampled in time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// One channel of a BVH joint, as CHANNELS names it.
enum class BvhChannel : std::uint8_t {
  x_position,
  y_position,
  z_position,
  x_rotation,
  y_rotation,
  z_rotation,
};

/// "Xposition" … "Zrotation", as BVH writes it.
const char* to_string(BvhChannel channel) noexcept;
/// True for the three rotation channels.
bool is_rotation(BvhChannel channel) noexcept;
/// 0 for x, 1 for y, 2 for z.
int axis_of(BvhChannel channel) noexcept;

/// A ROOT, JOINT or End Site of the hierarchy.
struct BvhJoint {
  /// As the file names it (a name repeated in the file gets "_2", "_3" …; the reader joins a
  /// name written with blanks by one blank). End Sites have no name in the file: "<parent>_end".
  std::string name;
  /// Index of the parent in BvhDocument::joints (always earlier); -1 for the root.
  std::ptrdiff_t parent = -1;
  bool end_site = false;
  /// OFFSET, file units.
  std::array<double, 3> offset{};
  /// CHANNELS in file order (none for an End Site). Angles in degrees; local transform
  /// T(t) · R_1 · R_2 · R_3 with the rotations in this order (see read_bvh).
  std::vector<BvhChannel> channels;
};

/// A BVH file as it states it: the hierarchy and the frames' channel values, unconverted.
struct BvhDocument {
  std::string source;  ///< the file read ("" for a document built in code)
  /// Every ROOT, JOINT and End Site in file order: the root first, each parent before its
  /// children, and the list a depth-first walk of the braces (the writer's nesting).
  std::vector<BvhJoint> joints;
  std::size_t frames = 0;
  /// frames × channel_count() values, frame-major, each frame in file order of the channels
  /// (file units and degrees).
  std::vector<double> values;
  /// Frame Time, seconds (> 0).
  double frame_time_s = 0.0;
  /// The Frame Time token as the file wrote it (".0083333"): read_bvh snaps the rate to a
  /// whole number of Hz by its digits. "" in a document built in code: shortest(frame_time_s).
  std::string frame_time_text;
  /// What "Frames:" said (the frame lines decide `frames`); 0 in a document built in code.
  std::size_t frames_stated = 0;
  /// What the reader noticed (a "Frames:" count that disagrees, repeated names).
  std::vector<std::string> warnings;

  /// Sum of the channel counts: the values on one frame line.
  std::size_t channel_count() const noexcept;
  /// The frame rate read_bvh gives (1 / Frame Time, snapped as described there).
  double rate_hz() const;
};

/// Reads a BVH file: HIERARCHY (one ROOT; JOINT and End Site nested in braces; OFFSET; CHANNELS
/// with 0 to 6 channels on any joint, in any order, none listed twice), MOTION ("Frames:",
/// "Frame Time:") and one frame line per frame.
///
/// Frames: the frame lines there are (blank lines skipped); a "Frames:" count that disagrees is a
/// warning, and nothing is allocated from it. LF, CRLF or CR line ends; blanks or tabs between
/// tokens.
///
/// Throws InputError "FILE: line N: expected X, found Y" for every malformed or truncated part
/// (unbalanced braces, CHANNELS counts that disagree with the names, a channel listed twice,
/// frame lines with the wrong number of values, values that are not finite numbers, a missing
/// OFFSET, MOTION or Frame Time, a hierarchy with no channel at all, no frame line).
BvhDocument read_bvh_document(const std::string& path);

/// Reads a BVH file (read_bvh_document) and turns it into world points (bvh_motion).
motion::RawMotion read_bvh(const std::string& path);

/// World points of a BVH document.
///
/// Forward kinematics (column vectors, angles in degrees):
///   local(j) = T(t_j) · R_1 · R_2 · R_3, the rotation channels in the order CHANNELS lists them
///   (e.g. "Zrotation Xrotation Yrotation" → Rz · Rx · Ry); t_j = OFFSET, each axis replaced by
///   the joint's position channel when it has one; world(j) = world(parent) · local(j).
/// Points: every joint and End Site in file order, at the translation of its world transform;
/// an End Site is named "<parent>_end". Bones: parent → child for every joint and End Site.
///
/// rate_hz = 1 / Frame Time, or the whole number n when Frame Time is 1/n rounded to the digits
/// it prints (".0083333" → 120 Hz). Units: BVH states none (unit_stated = false, with a warning):
/// the unit is the one among m, cm, mm, inches and CMU units (inches / 0.45) that puts the
/// skeleton's standing height (median over frames of the vertical extent) nearest 1.7 m; inches
/// and CMU units have no motion::LengthUnit, so they are converted to metres (unit = metre; facts
/// "length_unit", "metres_per_unit"). Up axis y (up_axis_stated = false). Body centre: the root;
/// when the root never moves, the joint named Hips/Hip/Pelvis, else the first joint that moves.
/// Heading pair: LeftUpLeg/RightUpLeg, LeftHip/RightHip, LHip/RHip, UpperLeg_L/UpperLeg_R … when
/// present.
///
/// Throws InputError (naming doc.source) for a document that is not well formed (see write_bvh)
/// or whose frames × points exceed the readers' limit.
motion::RawMotion bvh_motion(const BvhDocument& doc);

/// Writes `doc` as a BVH file: HIERARCHY with ROOT / JOINT / End Site nested in braces, one TAB
/// per level, OFFSET and "CHANNELS n …" in the document's order; MOTION, "Frames: n",
/// "Frame Time: t", one line of values per frame. Numbers in the shortest form that reads back
/// to the same double; LF line ends. Written to a temporary name and renamed: all or nothing.
///
/// Refuses (InputError naming `path` and what) anything a BVH file cannot state faithfully:
/// no joints or a first joint that is not a root, a second root, a parent that is not an
/// enclosing earlier joint (the list is not a depth-first walk), an End Site with channels or
/// children, a joint with more than 6 channels or a channel type listed twice (BVH readers,
/// ours included, take each of the six once), a name that is empty or holds blanks, braces or
/// control characters, zero frames, values.size() ≠ frames × channel_count(), a non-finite
/// offset or value, a Frame Time that is not finite and > 0, or no channel at all.
void write_bvh(const std::string& path, const BvhDocument& doc);

/// The document resampled in time: output frame i shows the source at time source_times_s[i]
/// (seconds from the first frame; clamped to [0, (frames − 1) · frame_time_s]); the output's
/// Frame Time is `frame_time_s`. Same hierarchy, channels and rotation orders.
///
/// Rotations: each joint's rotation channels (in its order, degrees) → a unit quaternion,
/// interpolated between the source frames with squad (Shoemake 1987: C1, through every key,
/// and exactly the geodesic slerp when the rotation turns at a constant rate; mirrored keys at
/// the ends, so the first and last segments turn at a constant rate), keys made
/// hemisphere-consistent (q or −q, whichever is nearer the previous frame's) first; back to
/// angles in the same order, each the 360°-equivalent nearest the previous output frame (the
/// first frame: nearest the source frame nearest its time), and of the two Euler solutions the
/// one nearer; at gimbal lock (|cos of the middle angle| < 1e-10) the first angle keeps the
/// previous frame's value. Nothing is interpolated as Euler angles. Position channels: cubic
/// Hermite with central-difference tangents (Catmull-Rom). A time within 1e-9 frames of a
/// source frame is that frame.
///
/// Throws OptionError for an empty `source_times_s`, a time that is not finite, or a
/// `frame_time_s` that is not finite and > 0; InputError (naming doc.source) for a document
/// that is not well formed (as write_bvh refuses) or a joint with exactly two rotation channels
/// (the rotation between two of its poses is in general not one it can state).
BvhDocument resample_bvh(const BvhDocument& doc, const std::vector<double>& source_times_s,
                         double frame_time_s);

}  // namespace keypose::io
