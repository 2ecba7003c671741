// BVH (Biovision hierarchy): skeleton + per-frame channels, turned into world joint positions.
#pragma once

#include <string>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// Reads a BVH file: HIERARCHY (one ROOT; JOINT and End Site nested in braces; OFFSET; CHANNELS
/// with 0 to 6 channels on any joint, in any order), MOTION ("Frames:", "Frame Time:") and one
/// frame line per frame.
///
/// Forward kinematics (column vectors, angles in degrees):
///   local(j) = T(t_j) · R_1 · R_2 · R_3, the rotation channels in the order CHANNELS lists them
///   (e.g. "Zrotation Xrotation Yrotation" → Rz · Rx · Ry); t_j = OFFSET, each axis replaced by
///   the joint's position channel when it has one; world(j) = world(parent) · local(j).
/// Points: every joint and End Site in file order, at the translation of its world transform;
/// an End Site is named "<parent>_end". Bones: parent → child for every joint and End Site.
///
/// Frames: the frame lines there are (blank lines skipped); a "Frames:" count that disagrees is a
/// warning, and nothing is allocated from it. rate_hz = 1 / Frame Time, or the whole number n when
/// Frame Time is 1/n rounded to the digits it prints (".0083333" → 120 Hz). Units: BVH states
/// none (unit_stated = false, with a warning): the unit is the one among m, cm, mm, inches and CMU
/// units (inches / 0.45) that puts the skeleton's standing height (median over frames of the
/// vertical extent) nearest 1.7 m; inches and CMU units have no motion::LengthUnit, so the reader
/// converts those to metres (unit = metre; facts "length_unit", "metres_per_unit"). Up axis y
/// (up_axis_stated = false). Body centre: the root; when the root never moves, the joint named
/// Hips/Hip/Pelvis, else the first joint that moves. Heading pair: LeftUpLeg/RightUpLeg,
/// LeftHip/RightHip, LHip/RHip, UpperLeg_L/UpperLeg_R … when present.
/// LF, CRLF or CR line ends; blanks or tabs between tokens.
///
/// Throws InputError "FILE: line N: expected X, found Y" for every malformed or truncated part
/// (unbalanced braces, CHANNELS counts that disagree with the names, frame lines with the wrong
/// number of values, values that are not finite numbers, a missing OFFSET, MOTION or Frame Time).
motion::RawMotion read_bvh(const std::string& path);

}  // namespace keypose::io
