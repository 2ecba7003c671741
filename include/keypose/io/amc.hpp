// ASF/AMC (Acclaim; CMU's motion database): skeleton file + motion file, forward kinematics.
#pragma once

#include <string>

#include "keypose/io/bvh.hpp"
#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// Reads an AMC file with its skeleton.
///
/// The skeleton is `asf_path`, or else, beside the AMC, the .asf named like the AMC without its
/// last "_NN" part (CMU's convention: 05_02.amc → 05.asf, cmu_05_02.amc → cmu_05.asf), or else
/// the .asf named exactly like the AMC, or else the only .asf in the folder; none of these is an
/// InputError saying what was looked for.
///
/// ASF: :version, :name, :units (mass, length, angle deg|rad), :documentation, :root (order,
/// axis, position, orientation), :bonedata (begin … end blocks: id, name, direction, length,
/// axis with its order, dof — any subset of rx ry rz tx ty tz l in any order —, limits),
/// :hierarchy (begin … end). AMC: header keywords (:FULLY-SPECIFIED, :DEGREES, :RADIANS), then
/// frames: a frame number, then one "bone value…" line per bone with dofs, values in the order
/// of its dof line (the root's in the order of :root order).
///
/// Forward kinematics (column vectors): C = the bone's axis rotation, its letters in the order
/// applied ("XYZ" → C = Rz·Ry·Rx); M = the bone's AMC rotations about the same axes in the same
/// order; world rotation R = R_parent · C · M · C⁻¹; end = parent end + R_parent · C · (tx, ty, tz)
/// + R · direction · (length + l). Root: rotation = O · M_root (O: :root orientation; M_root: its
/// AMC rotations applied in the order :root order lists them), position = :root position +
/// (tx, ty, tz). Points: "root", then each bone's end named by the bone, in :bonedata order;
/// bones follow the hierarchy; body centre the root; heading pair lhipjoint/rhipjoint (else
/// lfemur/rfemur).
///
/// Units: angles as the AMC says (else as the ASF says). Lengths: ":units length L" means a
/// length of x inches is written x·L, so one ASF unit is 0.0254 / L m (CMU: L = 0.45, one unit
/// 0.0564444 m; no :units length means L = 1, inches, with a warning). LengthUnit has no such
/// unit, so the reader converts positions to metres (unit = metre; the factor is in facts
/// "metres_per_unit"). Up axis y (up_axis_stated = false). `rate_hz` (AMC stores none): CMU is
/// 120 Hz, subjects 60/61 appear to be 60 Hz; 0 means 120; said in facts "rate_hz". Frame numbers
/// must count up by one; first_time_s = (first frame number − 1) / rate_hz.
///
/// Throws InputError naming the file (AMC or ASF) and line for every malformed part (unbalanced
/// begin/end, unknown bones, value counts that disagree with the dofs, values that are not
/// numbers, a frame lacking a bone, frame numbers that skip); OptionError for a rate_hz outside
/// [0, 10000] Hz.
motion::RawMotion read_amc(const std::string& path, double rate_hz = 120.0,
                           const std::string& asf_path = "");

/// The AMC take (with its skeleton, found as read_amc finds it) as an equivalent BVH document:
/// read_bvh of it gives the same world positions as read_amc (docs/formats.md, "AMC → BVH").
///
/// Joints: ROOT "root" (OFFSET :root position; channels Xposition Yposition Zposition and three
/// rotations, the :root order's in reverse, e.g. "RX RY RZ" → Zrotation Yrotation Xrotation),
/// then one JOINT per bone, depth first in :hierarchy order, named by the bone, at its parent
/// bone's end (OFFSET = parent direction · length, rest pose); a bone with children ends where
/// they start, a leaf in an End Site (OFFSET = direction · length). A bone with rotation dofs
/// gets three rotation channels in its axis order reversed ("axis … XYZ" → Zrotation Yrotation
/// Xrotation), valued so that their rotation is the bone's C · M · C⁻¹ (read_amc's terms),
/// each angle the 360°-equivalent nearest the previous frame's; a bone without dofs gets
/// "CHANNELS 0". The root's rotation channels state O · M_root. So the AMC point "root" is the
/// BVH joint root, and the AMC point of bone b (its end) is the first child of BVH joint b
/// (a joint, or the End Site "b_end").
/// Lengths stay in ASF units (BVH states none; a warning says the metres per unit), angles in
/// degrees; Frame Time 1 / rate_hz.
///
/// Throws what read_amc throws, and InputError (naming the ASF and the bone's line) for a bone
/// with a translation or length dof (tx, ty, tz, l): refused rather than approximated.
BvhDocument amc_to_bvh(const std::string& path, double rate_hz = 120.0, const std::string& asf_path = "");

}  // namespace keypose::io
