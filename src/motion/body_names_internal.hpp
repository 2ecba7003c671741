// Finding body parts by point name: the pelvis (body centre), the hip pair (heading), and the
// extremities (weight presets). Marker sets and skeletons name the same places differently
// (Vicon Plug-in Gait LASI, CMU markers LFWT, OpenSim L.ASIS, BVH LeftUpLeg, ASF lhipjoint,
// OpenPose LHip), so names are compared in a normal form.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace keypose::motion::detail {

/// Normal form of a point name: the part after the last ':' or '|' (subject or namespace
/// prefixes such as "vskvsk:LFHD", "mixamorig:Hips"), lower case, without '.', '_', '-' and
/// spaces. "vsk:L.ASIS" → "lasis", "left_waist" → "leftwaist".
std::string normalize_name(std::string_view name);

/// The words of a name: the prefix stripped as above, split at separators and at case changes
/// ("RBigToe" → r, big, toe; "LeftHandIndex1" → left, hand, index1; "LFHD" → lfhd), lower case.
std::vector<std::string> name_words(std::string_view name);

/// Index of the first point whose normal form equals `normal` (already normalised).
std::optional<std::size_t> find_normalized(const std::vector<std::string>& normals,
                                           std::string_view normal);

/// Body centre found by name: the pelvis markers (LASI/RASI, L.ASIS/R.ASIS or pLeftASI/pRightASI
/// with both PSIS or the sacrum; LFWT/RFWT with LBWT/RBWT), else one pelvis joint (Hips, pelvis,
/// PELV, MidHip, waist, hip, root), else a
/// pair of hip joints (lhipjoint/rhipjoint, LeftUpLeg/RightUpLeg, LHip/RHip, left_waist/
/// right_waist, …). Empty when none is found.
std::vector<std::size_t> centre_by_names(const std::vector<std::string>& names);

/// Heading pair (left, right) found by name: LASI/RASI, L.ASIS/R.ASIS, LFWT/RFWT, LeftUpLeg/
/// RightUpLeg, lhipjoint/rhipjoint, LHip/RHip, left_waist/right_waist, LeftHip/RightHip, ….
std::optional<std::array<std::size_t, 2>> heading_by_names(const std::vector<std::string>& names);

enum class BodyPart { head, hand, foot, other };

/// Which extremity a point is, by the words of its name (a side prefix "l"/"r"/"left"/"right"
/// glued to a word is removed: "LFHD" → fhd → head, "RANK" → ank → foot, "lhand" → hand).
BodyPart body_part(std::string_view name);

}  // namespace keypose::motion::detail
