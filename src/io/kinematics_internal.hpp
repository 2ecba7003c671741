// Helpers shared by the skeleton readers (BVH, ASF/AMC): lines and tokens of a text file with
// their numbers, whole-token number parsing, error messages that name the file and line, and
// rotation matrices.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace keypose::io::detail {

/// One line of a text file: its number (from 1) and its text without the line break.
struct Line {
  std::size_t number = 0;
  std::string_view text;
};

/// Splits a text into lines at LF, CRLF or a lone CR, without copying. A last line without a
/// break is still a line; an empty text has no lines.
class LineSplitter {
 public:
  explicit LineSplitter(std::string_view text) noexcept : text_(text) {}
  /// The next line; false at the end of the text.
  bool next(Line& line) noexcept;
  /// Number of the last line returned (0 before the first).
  std::size_t number() const noexcept { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

/// Splits `line` into tokens separated by any of `separators` (default: blanks and tabs).
void split_tokens(std::string_view line, std::vector<std::string_view>& out,
                  std::string_view separators = " \t\v\f");

/// Parses a whole token as a finite decimal number: "1", "-0.5", ".0083333", "+2", "1.5e-05".
/// False for anything else (text, "1.0.0", "nan", "inf", out-of-range magnitudes).
bool parse_number(std::string_view token, double& out) noexcept;

/// Parses a whole token of decimal digits (no sign, no exponent) not above `max`.
bool parse_count(std::string_view token, std::size_t& out, std::size_t max) noexcept;

/// A token as an error message shows it: in single quotes, cut to 40 characters, bytes outside
/// printable ASCII as \xNN.
std::string shown(std::string_view token);

/// Throws InputError "FILE: line N: WHAT".
[[noreturn]] void fail_at_line(const std::string& file, std::size_t line, const std::string& what);

/// Right-handed rotation by `radians` about axis 0 (x), 1 (y) or 2 (z): counter-clockwise when
/// seen from the positive axis, acting on column vectors (p' = R p).
Eigen::Matrix3d axis_rotation(int axis, double radians);

/// A joint name as the landmark search compares it: lower case, without a namespace prefix
/// ("mixamorig:Hips" → "hips") and without '_', '-', '.' and blanks.
std::string normalized_joint_name(std::string_view name);

/// Where a skeleton's body centre and heading are, found from its joints' names.
struct Landmarks {
  std::size_t centre = 0;  ///< the point whose motion is the body's
  std::optional<std::array<std::size_t, 2>> heading_pair;  ///< (left, right) hip joints
};

/// The landmarks of a skeleton's points (`names`, parents before children, the root first;
/// `end_site` 1 for a leaf that is no joint of its own; `positions` frames × points × 3).
/// Centre: the root, unless the root never moves and a joint named Hips/Hip/Pelvis (else the
/// first joint that moves) carries the trajectory. Heading: the hip joints across the pelvis by
/// their usual names (LeftUpLeg/RightUpLeg, LeftHip/RightHip, LHip/RHip, UpperLeg_L/UpperLeg_R,
/// LeftThigh/RightThigh, lfemur/rfemur …), none when no pair is found.
Landmarks skeleton_landmarks(const std::vector<std::string>& names, const std::vector<std::uint8_t>& end_site,
                             const std::vector<double>& positions, std::size_t frames);

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadiansPerDegree = kPi / 180.0;

}  // namespace keypose::io::detail
