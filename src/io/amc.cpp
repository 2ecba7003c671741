// ASF/AMC reader (Acclaim; the CMU motion database): skeleton file + motion file, forward
// kinematics to the world position of every bone's end.
//
// Conventions (docs/formats.md, "ASF/AMC"), column vectors, p' = R p:
//   C_b      = axis rotation of bone b, its letters in the order applied ("XYZ": C = Rz·Ry·Rx)
//   M_b      = the AMC rotation dofs of b, about the same axes in the same order
//   R_b      = R_parent · C_b · M_b · C_b⁻¹                          (world rotation of bone b)
//   start_b  = end_parent + R_parent · C_b · (tx, ty, tz)             (translation dofs; 0 if none)
//   end_b    = start_b + R_b · direction_b · (length_b + l)
//   root: R_root = O · M_root (O: :root orientation in its axis order; M_root: the AMC root
//   rotations in the order the :root order line lists them), end_root = position + (tx, ty, tz).
#include "keypose/io/amc.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "io/bvh_internal.hpp"
#include "io/kinematics_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::io {

namespace {

namespace fs = std::filesystem;
using detail::fail_at_line;
using detail::shown;
using Eigen::Matrix3d;
using Eigen::Vector3d;

/// Most coordinates a motion may hold (2 GiB of doubles), as in the BVH reader.
constexpr std::size_t kMaxCoordinates = std::size_t{1} << 28;
/// Metres per inch: the Acclaim base length unit. ":units length L" means a length of x inches
/// is written x·L (the spec's example: 2.54 for data in cm), so one file unit is 0.0254 / L m
/// (CMU's L = 0.45: 0.0564444 m).
constexpr double kMetresPerInch = 0.0254;
/// A direction this far from unit length is normalised, with a warning.
constexpr double kDirectionNormTolerance = 1e-4;
/// Most frame numbers a file may count to: 10 days at 1000 Hz (guards std::size_t arithmetic).
constexpr std::size_t kMaxFrameNumber = std::size_t{1} << 40;

/// ASF separators: the spec makes commas and parentheses whitespace.
constexpr std::string_view kAsfSeparators = " \t\v\f,()";

enum class Dof : std::uint8_t { rx, ry, rz, tx, ty, tz, l };

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::optional<Dof> dof_named(std::string_view s) {
  const std::string t = lower(s);
  if (t == "rx") return Dof::rx;
  if (t == "ry") return Dof::ry;
  if (t == "rz") return Dof::rz;
  if (t == "tx") return Dof::tx;
  if (t == "ty") return Dof::ty;
  if (t == "tz") return Dof::tz;
  if (t == "l") return Dof::l;
  return std::nullopt;
}

/// "XYZ" (any case, any permutation) → axis indices in the order applied.
std::optional<std::array<int, 3>> axis_order_named(std::string_view s) {
  if (s.size() != 3) return std::nullopt;
  std::array<int, 3> order{};
  std::array<bool, 3> seen{};
  for (std::size_t k = 0; k < 3; ++k) {
    const int a = std::tolower(static_cast<unsigned char>(s[k])) - 'x';
    if (a < 0 || a > 2 || seen[static_cast<std::size_t>(a)]) return std::nullopt;
    seen[static_cast<std::size_t>(a)] = true;
    order[k] = a;
  }
  return order;
}

/// Rotation by angles (about x, y, z, radians) applied in `order` about fixed axes: the first
/// axis of the order acts first, so "XYZ" gives Rz · Ry · Rx.
Matrix3d ordered_rotation(const Vector3d& radians, const std::array<int, 3>& order) {
  Matrix3d r = Matrix3d::Identity();
  for (const int a : order) r = detail::axis_rotation(a, radians[a]) * r;
  return r;
}

struct AsfBone {
  std::string name;
  std::size_t line = 0;  // its "begin"
  Vector3d direction = Vector3d::Zero();
  double length = 0.0;
  bool has_name = false;
  bool has_direction = false;
  bool has_length = false;
  Vector3d axis = Vector3d::Zero();  // degrees or radians as the ASF says, converted to radians
  std::array<int, 3> axis_order = {0, 1, 2};
  std::vector<Dof> dofs;
  std::size_t limit_values = 0;
  std::size_t limits_line = 0;
  std::ptrdiff_t parent = -2;  // -2 not in the hierarchy, -1 root, else bone index
  std::size_t parent_line = 0;  // the :hierarchy line that gives the parent
  std::vector<std::size_t> children;
  Matrix3d c = Matrix3d::Identity();
  Matrix3d c_inv = Matrix3d::Identity();
};

struct Skeleton {
  std::string path;
  std::string version;
  std::string name;
  double length_multiplier = 1.0;
  bool length_stated = false;
  bool degrees = true;
  bool angle_stated = false;
  bool has_root = false;
  bool has_hierarchy = false;
  std::vector<Dof> root_order;
  std::array<int, 3> root_axis_order = {0, 1, 2};
  Vector3d root_position = Vector3d::Zero();
  Vector3d root_orientation = Vector3d::Zero();  // radians
  std::vector<std::size_t> root_children;
  std::vector<AsfBone> bones;
  std::unordered_map<std::string, std::size_t> index;  // lower-case name → bone
  std::vector<std::size_t> fk_order;                   // parents before children
  std::vector<std::string> warnings;
};

enum class Section { none, version, name, units, documentation, root, bonedata, hierarchy, other };

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& path) : lines_(text), path_(path) {
    sk_.path = path;
  }

  Skeleton parse() {
    detail::Line line;
    while (lines_.next(line)) handle(line);
    const std::size_t end = std::max<std::size_t>(lines_.number(), 1);
    close_section(end, "the end of the file");
    if (!sk_.has_root) fail_at_line(path_, end, "no :root section (the file ends without one)");
    if (!sk_.bones.empty() && !sk_.has_hierarchy) {
      fail_at_line(path_, end, "no :hierarchy section: the bones are not connected");
    }
    finish();
    return std::move(sk_);
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) {
    fail_at_line(path_, line, what);
  }

  double number(std::string_view token, std::size_t line, const std::string& what) {
    double v = 0.0;
    if (!detail::parse_number(token, v)) fail(line, "expected " + what + ", found " + shown(token));
    return v;
  }

  /// Exactly `n` numbers after the keyword, for `what`.
  Vector3d three_numbers(std::size_t line, const std::string& what) {
    if (tokens_.size() < 4) {
      fail(line, "expected three numbers after '" + std::string(tokens_[0]) + "', found " +
                     std::to_string(tokens_.size() - 1));
    }
    Vector3d v;
    for (Eigen::Index k = 0; k < 3; ++k) {
      v[k] = number(tokens_[static_cast<std::size_t>(k) + 1], line, what);
    }
    return v;
  }

  double angle(double v) const { return sk_.degrees ? v * detail::kRadiansPerDegree : v; }

  void handle(const detail::Line& line) {
    std::string_view text = line.text;
    if (section_ == Section::documentation) {
      // Documentation runs to the next line that starts with a keyword.
      const std::size_t first = text.find_first_not_of(" \t");
      if (first == std::string_view::npos || text[first] != ':') return;
    }
    const std::size_t hash = text.find('#');
    if (hash != std::string_view::npos) text = text.substr(0, hash);
    detail::split_tokens(text, tokens_, kAsfSeparators);
    if (tokens_.empty()) return;
    if (tokens_[0].front() == ':') {
      keyword(line.number);
      return;
    }
    switch (section_) {
      case Section::none:
      case Section::version:
      case Section::name:
        fail(line.number, "expected a keyword (:version, :name, :units, :documentation, :root, "
                          ":bonedata, :hierarchy), found " + shown(tokens_[0]));
      case Section::units: units(line.number); break;
      case Section::documentation:
      case Section::other: break;
      case Section::root: root(line.number); break;
      case Section::bonedata: bonedata(line.number); break;
      case Section::hierarchy: hierarchy(line.number); break;
    }
  }

  /// Checks that the section being left is complete.
  void close_section(std::size_t line, const std::string& found) {
    if (in_bone_) {
      fail(line, "expected 'end' closing the bone block begun at line " +
                     std::to_string(sk_.bones.back().line) + ", found " + found +
                     " (unbalanced begin/end)");
    }
    if (section_ == Section::hierarchy && hierarchy_begun_ && !hierarchy_ended_) {
      fail(line, "expected 'end' closing the :hierarchy begun at line " +
                     std::to_string(hierarchy_line_) + ", found " + found +
                     " (unbalanced begin/end)");
    }
  }

  void keyword(std::size_t line) {
    close_section(line, shown(tokens_[0]));
    const std::string kw = lower(tokens_[0]);
    if (kw == ":version") {
      section_ = Section::version;
      if (tokens_.size() > 1) sk_.version = std::string(tokens_[1]);
    } else if (kw == ":name") {
      section_ = Section::name;
      for (std::size_t k = 1; k < tokens_.size(); ++k) {
        sk_.name += (k > 1 ? " " : "") + std::string(tokens_[k]);
      }
    } else if (kw == ":units") {
      section_ = Section::units;
    } else if (kw == ":documentation") {
      section_ = Section::documentation;
    } else if (kw == ":root") {
      if (sk_.has_root) fail(line, "a second :root section");
      section_ = Section::root;
      sk_.has_root = true;
    } else if (kw == ":bonedata") {
      if (bonedata_seen_) fail(line, "a second :bonedata section");
      bonedata_seen_ = true;
      section_ = Section::bonedata;
    } else if (kw == ":hierarchy") {
      if (sk_.has_hierarchy) fail(line, "a second :hierarchy section");
      section_ = Section::hierarchy;
      sk_.has_hierarchy = true;
      hierarchy_line_ = line;
    } else {
      section_ = Section::other;
      sk_.warnings.push_back("line " + std::to_string(line) + ": unknown section " +
                             shown(tokens_[0]) + " ignored");
    }
  }

  void units(std::size_t line) {
    const std::string key = lower(tokens_[0]);
    if (tokens_.size() != 2) {
      fail(line, "expected one value after '" + std::string(tokens_[0]) + "', found " +
                     std::to_string(tokens_.size() - 1));
    }
    if (key == "length") {
      const double v = number(tokens_[1], line, "a length multiplier (a number > 0)");
      if (!(v > 0.0)) fail(line, "expected a length multiplier > 0, found " + shown(tokens_[1]));
      sk_.length_multiplier = v;
      sk_.length_stated = true;
    } else if (key == "angle") {
      const std::string a = lower(tokens_[1]);
      if (a == "deg" || a == "degree" || a == "degrees") {
        sk_.degrees = true;
      } else if (a == "rad" || a == "radian" || a == "radians") {
        sk_.degrees = false;
      } else {
        fail(line, "expected 'deg' or 'rad' after 'angle', found " + shown(tokens_[1]));
      }
      sk_.angle_stated = true;
    } else if (key == "mass") {
      number(tokens_[1], line, "a mass multiplier (a number)");
    } else {
      sk_.warnings.push_back("line " + std::to_string(line) + ": unknown unit " +
                             shown(tokens_[0]) + " ignored");
    }
  }

  void root(std::size_t line) {
    const std::string key = lower(tokens_[0]);
    if (key == "order") {
      std::array<bool, 7> seen{};
      for (std::size_t k = 1; k < tokens_.size(); ++k) {
        const auto d = dof_named(tokens_[k]);
        if (!d || *d == Dof::l) {
          fail(line, "expected a root order token (TX TY TZ RX RY RZ), found " + shown(tokens_[k]));
        }
        if (seen[static_cast<std::size_t>(*d)]) {
          fail(line, "the root order lists " + shown(tokens_[k]) + " twice");
        }
        seen[static_cast<std::size_t>(*d)] = true;
        sk_.root_order.push_back(*d);
      }
      root_order_seen_ = true;
    } else if (key == "axis") {
      if (tokens_.size() != 2) fail(line, "expected one axis order (e.g. XYZ) after 'axis'");
      const auto order = axis_order_named(tokens_[1]);
      if (!order) fail(line, "expected an axis order (XYZ, XZY, YXZ, YZX, ZXY, ZYX), found " + shown(tokens_[1]));
      sk_.root_axis_order = *order;
    } else if (key == "position") {
      sk_.root_position = three_numbers(line, "a root position coordinate (a number)");
    } else if (key == "orientation") {
      const Vector3d o = three_numbers(line, "a root orientation angle (a number)");
      for (Eigen::Index k = 0; k < 3; ++k) sk_.root_orientation[k] = angle(o[k]);
    } else {
      fail(line, "expected order, axis, position or orientation in :root, found " + shown(tokens_[0]));
    }
  }

  void bonedata(std::size_t line) {
    const std::string key = lower(tokens_[0]);
    if (!in_bone_) {
      if (key == "begin" && tokens_.size() == 1) {
        in_bone_ = true;
        in_limits_ = false;
        AsfBone b;
        b.line = line;
        sk_.bones.push_back(std::move(b));
        return;
      }
      fail(line, "expected 'begin' (a bone block) in :bonedata, found " + shown(tokens_[0]) +
                     (key == "end" ? " without 'begin' (unbalanced begin/end)" : ""));
    }
    AsfBone& b = sk_.bones.back();
    // Continuation lines of "limits": more (min max) pairs.
    double probe = 0.0;
    if (in_limits_ && (detail::parse_number(tokens_[0], probe) || is_infinity(tokens_[0]))) {
      limits(line, 0);
      return;
    }
    in_limits_ = false;
    if (key == "begin") {
      fail(line, "expected 'end' closing the bone block begun at line " + std::to_string(b.line) +
                     ", found 'begin' (unbalanced begin/end)");
    } else if (key == "end") {
      end_bone(line);
    } else if (key == "id") {
      if (tokens_.size() != 2) fail(line, "expected one value after 'id'");
      number(tokens_[1], line, "a bone id (a number)");
    } else if (key == "name") {
      if (tokens_.size() != 2) fail(line, "expected one bone name after 'name'");
      b.name = std::string(tokens_[1]);
      b.has_name = true;
    } else if (key == "direction") {
      b.direction = three_numbers(line, "a direction coordinate (a number)");
      b.has_direction = true;
    } else if (key == "length") {
      if (tokens_.size() != 2) fail(line, "expected one value after 'length'");
      b.length = number(tokens_[1], line, "a bone length (a number ≥ 0)");
      if (b.length < 0.0) fail(line, "expected a bone length ≥ 0, found " + shown(tokens_[1]));
      b.has_length = true;
    } else if (key == "axis") {
      const Vector3d a = three_numbers(line, "an axis angle (a number)");
      for (Eigen::Index k = 0; k < 3; ++k) b.axis[k] = angle(a[k]);
      if (tokens_.size() > 5) fail(line, "expected three angles and an order after 'axis'");
      if (tokens_.size() == 5) {
        const auto order = axis_order_named(tokens_[4]);
        if (!order) {
          fail(line, "expected an axis order (XYZ, XZY, YXZ, YZX, ZXY, ZYX), found " +
                         shown(tokens_[4]));
        }
        b.axis_order = *order;
      }
    } else if (key == "dof") {
      std::array<bool, 7> seen{};
      for (std::size_t k = 1; k < tokens_.size(); ++k) {
        const auto d = dof_named(tokens_[k]);
        if (!d) fail(line, "expected a dof (rx ry rz tx ty tz l), found " + shown(tokens_[k]));
        if (seen[static_cast<std::size_t>(*d)]) {
          fail(line, "the dof line lists " + shown(tokens_[k]) + " twice");
        }
        seen[static_cast<std::size_t>(*d)] = true;
        b.dofs.push_back(*d);
      }
    } else if (key == "limits") {
      b.limits_line = line;
      limits(line, 1);
      in_limits_ = true;
    } else if (key == "bodymass" || key == "cofmass") {
      // Physical data, not needed for positions.
    } else {
      sk_.warnings.push_back("line " + std::to_string(line) + ": unknown bone field " +
                             shown(tokens_[0]) + " ignored");
    }
  }

  static bool is_infinity(std::string_view t) {
    const std::string s = lower(t);
    return s == "inf" || s == "-inf" || s == "+inf";
  }

  void limits(std::size_t line, std::size_t first) {
    AsfBone& b = sk_.bones.back();
    for (std::size_t k = first; k < tokens_.size(); ++k) {
      double v = 0.0;
      if (!is_infinity(tokens_[k]) && !detail::parse_number(tokens_[k], v)) {
        fail(line, "expected a limit (a number or inf), found " + shown(tokens_[k]));
      }
      ++b.limit_values;
    }
  }

  void end_bone(std::size_t line) {
    AsfBone& b = sk_.bones.back();
    const std::string block = "the bone block begun at line " + std::to_string(b.line);
    if (!b.has_name) fail(line, block + " has no 'name'");
    if (!b.has_direction) fail(line, "bone " + b.name + ": " + block + " has no 'direction'");
    if (!b.has_length) fail(line, "bone " + b.name + ": " + block + " has no 'length'");
    if (b.limits_line != 0 && b.limit_values != 2 * b.dofs.size()) {
      fail(b.limits_line, "bone " + b.name + " has " + std::to_string(b.dofs.size()) +
                              " dofs, so expected " + std::to_string(2 * b.dofs.size()) +
                              " limit values, found " + std::to_string(b.limit_values));
    }
    const std::string key = lower(b.name);
    if (key == "root") fail(line, "a bone may not be named 'root' (the root is implicit)");
    const std::size_t idx = sk_.bones.size() - 1;
    if (!sk_.index.emplace(key, idx).second) {
      fail(b.line, "bone name " + shown(b.name) + " is used twice (also at line " +
                       std::to_string(sk_.bones[sk_.index[key]].line) + ")");
    }
    const double norm = b.direction.norm();
    if (!(norm > 0.0)) fail(b.line, "bone " + b.name + ": direction must not be the zero vector");
    if (std::abs(norm - 1.0) > kDirectionNormTolerance) {
      sk_.warnings.push_back("bone " + b.name + ": direction is not a unit vector (length " +
                             keypose::detail::to_text(norm) + "): normalised");
    }
    b.direction /= norm;
    in_bone_ = false;
    in_limits_ = false;
  }

  void hierarchy(std::size_t line) {
    const std::string key = lower(tokens_[0]);
    if (!hierarchy_begun_) {
      if (key == "begin" && tokens_.size() == 1) {
        hierarchy_begun_ = true;
        return;
      }
      fail(line, "expected 'begin' opening the :hierarchy, found " + shown(tokens_[0]));
    }
    if (hierarchy_ended_) {
      fail(line, "expected a keyword after the :hierarchy's 'end', found " + shown(tokens_[0]));
    }
    if (key == "end" && tokens_.size() == 1) {
      hierarchy_ended_ = true;
      return;
    }
    if (key == "begin") fail(line, "a second 'begin' in the :hierarchy (unbalanced begin/end)");
    std::ptrdiff_t parent = -1;
    if (key != "root") {
      const auto it = sk_.index.find(key);
      if (it == sk_.index.end()) {
        fail(line, "expected a bone name or 'root' as parent, found " + shown(tokens_[0]) +
                       " (not in :bonedata)");
      }
      parent = static_cast<std::ptrdiff_t>(it->second);
    }
    for (std::size_t k = 1; k < tokens_.size(); ++k) {
      const std::string child = lower(tokens_[k]);
      const auto it = sk_.index.find(child);
      if (it == sk_.index.end()) {
        fail(line, "expected a child bone name, found " + shown(tokens_[k]) +
                       (child == "root" ? " (the root has no parent)" : " (not in :bonedata)"));
      }
      AsfBone& b = sk_.bones[it->second];
      if (b.parent != -2) {
        fail(line, "bone " + b.name + " has a second parent (its first is given at line " +
                       std::to_string(b.parent_line) + ")");
      }
      b.parent = parent;
      b.parent_line = line;
      (parent < 0 ? sk_.root_children : sk_.bones[static_cast<std::size_t>(parent)].children)
          .push_back(it->second);
    }
  }

  void finish() {
    if (!root_order_seen_) {
      sk_.root_order = {Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz};
      sk_.warnings.emplace_back(":root has no order line: TX TY TZ RX RY RZ assumed");
    }
    if (!sk_.length_stated) {
      sk_.warnings.emplace_back(
          ":units states no length: multiplier 1 assumed (lengths in inches, the Acclaim base)");
    }
    if (!sk_.angle_stated) sk_.warnings.emplace_back(":units states no angle: degrees assumed");
    for (const AsfBone& b : sk_.bones) {
      if (b.parent == -2) {
        fail_at_line(path_, b.line, "bone " + b.name + " is not in the :hierarchy");
      }
    }
    // Parents before children, breadth first from the root; a bone not reached is in a cycle.
    std::vector<std::size_t> queue = sk_.root_children;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      for (const std::size_t c : sk_.bones[queue[head]].children) queue.push_back(c);
    }
    if (queue.size() != sk_.bones.size()) {
      std::vector<bool> reached(sk_.bones.size(), false);
      for (const std::size_t i : queue) reached[i] = true;
      for (std::size_t i = 0; i < sk_.bones.size(); ++i) {
        if (!reached[i]) {
          fail_at_line(path_, hierarchy_line_,
                       "bone " + sk_.bones[i].name +
                           " is not connected to the root (a cycle in the :hierarchy)");
        }
      }
    }
    sk_.fk_order = std::move(queue);
    for (AsfBone& b : sk_.bones) {
      b.c = ordered_rotation(b.axis, b.axis_order);
      b.c_inv = b.c.transpose();
    }
  }

  detail::LineSplitter lines_;
  const std::string& path_;
  Skeleton sk_;
  Section section_ = Section::none;
  std::vector<std::string_view> tokens_;
  bool in_bone_ = false;
  bool in_limits_ = false;
  bool bonedata_seen_ = false;
  bool root_order_seen_ = false;
  bool hierarchy_begun_ = false;
  bool hierarchy_ended_ = false;
  std::size_t hierarchy_line_ = 0;
};

/// The ASF of an AMC: `asf_path`, else <stem without its last "_NN">.asf, else <stem>.asf,
/// else the only .asf in the folder.
fs::path find_asf(const fs::path& amc, const std::string& asf_path) {
  std::error_code ec;
  if (!asf_path.empty()) {
    if (!fs::is_regular_file(asf_path, ec)) {
      throw InputError(asf_path + ": no such skeleton file (the ASF given for " + amc.string() + ")");
    }
    return asf_path;
  }
  const fs::path dir = amc.has_parent_path() ? amc.parent_path() : fs::path(".");
  const std::string stem = amc.stem().string();
  std::vector<fs::path> tried;
  auto try_stem = [&](const std::string& s) -> std::optional<fs::path> {
    for (const char* ext : {".asf", ".ASF"}) {
      const fs::path p = dir / (s + ext);
      if (fs::is_regular_file(p, ec)) return p;
    }
    tried.push_back(dir / (s + ".asf"));
    return std::nullopt;
  };
  const std::size_t underscore = stem.rfind('_');
  if (underscore != std::string::npos && underscore > 0 && underscore + 1 < stem.size() &&
      std::all_of(stem.begin() + static_cast<std::ptrdiff_t>(underscore) + 1, stem.end(),
                  [](char c) { return c >= '0' && c <= '9'; })) {
    if (auto p = try_stem(stem.substr(0, underscore))) return *p;
  }
  if (auto p = try_stem(stem)) return *p;
  std::vector<fs::path> found;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec) && lower(it->path().extension().string()) == ".asf") {
      found.push_back(it->path());
    }
  }
  if (found.size() == 1) return found.front();
  std::string msg = amc.string() + ": no skeleton (.asf) for this AMC: looked for ";
  for (std::size_t i = 0; i < tried.size(); ++i) {
    msg += (i > 0 ? " and " : "") + tried[i].string();
  }
  msg += ", then for the only .asf in " + dir.string() + ", found " + std::to_string(found.size());
  std::sort(found.begin(), found.end());
  for (std::size_t i = 0; i < found.size() && i < 5; ++i) {
    msg += (i == 0 ? " (" : ", ") + found[i].filename().string();
  }
  if (!found.empty()) msg += found.size() > 5 ? ", …)" : ")";
  msg += "; give the skeleton file explicitly (asf_path)";
  throw InputError(msg);
}

/// An AMC take and its skeleton, as the files state them (values in file units and angles).
struct AmcTake {
  Skeleton sk;
  std::string asf_name;
  std::size_t bones = 0;
  std::size_t points = 0;
  std::vector<std::size_t> first_value;  // where each bone's values start on a frame's row
  std::size_t per_frame = 0;
  std::vector<double> values;  // frames × per_frame: the root's (in :root order), then each bone's
  std::size_t frames = 0;
  std::size_t first_number = 0;
  bool degrees = true;
  bool fully_specified = false;
  double rate_hz = 120.0;
  std::vector<std::string> warnings;
};

AmcTake parse_amc(const std::string& path, double rate_hz, const std::string& asf_path) {
  if (rate_hz == 0.0) rate_hz = 120.0;  // ReadOptions' "0 = the format's default"
  if (!std::isfinite(rate_hz) || rate_hz < 0.0 || rate_hz > 10000.0) {
    throw OptionError("rate_hz: the AMC frame rate must be in (0, 10000] Hz, got " +
                      keypose::detail::to_text(rate_hz));
  }
  const std::string amc_text = keypose::detail::read_file(path, keypose::detail::kMotionFileLimit);
  const fs::path asf_file = find_asf(fs::path(path), asf_path);
  const std::string asf_name = asf_file.string();
  const std::string asf_text = keypose::detail::read_file(asf_file, keypose::detail::kSmallFileLimit);
  std::string_view asf_view(asf_text);
  if (asf_view.substr(0, 3) == "\xEF\xBB\xBF") asf_view.remove_prefix(3);
  Skeleton sk = AsfParser(asf_view, asf_name).parse();

  const std::size_t bones = sk.bones.size();
  const std::size_t points = bones + 1;  // the root, then each bone's end in :bonedata order
  // Layout of a frame's values: the root's, then each bone's, in :bonedata order.
  std::vector<std::size_t> first_value(bones);
  std::size_t per_frame = sk.root_order.size();
  for (std::size_t b = 0; b < bones; ++b) {
    first_value[b] = per_frame;
    per_frame += sk.bones[b].dofs.size();
  }

  // AMC: header keywords, then "frame number" lines each followed by "bone values…" lines.
  std::string_view amc_view(amc_text);
  if (amc_view.substr(0, 3) == "\xEF\xBB\xBF") amc_view.remove_prefix(3);
  detail::LineSplitter lines(amc_view);
  detail::Line line;
  std::vector<std::string_view> tokens;
  std::vector<double> values;
  std::vector<std::uint8_t> seen(points, 0);
  bool degrees = sk.degrees;
  bool angle_stated = false;
  bool fully_specified = false;
  std::size_t frames = 0;
  std::size_t first_number = 0;
  std::size_t last_number = 0;
  std::size_t frame_line = 0;
  std::vector<std::string> warnings = sk.warnings;

  auto finish_frame = [&](std::size_t at_line) {
    if (frames == 0) return;
    for (std::size_t b = 0; b < bones; ++b) {
      if (seen[b + 1] == 0 && !sk.bones[b].dofs.empty()) {
        fail_at_line(path, at_line,
                     "frame " + std::to_string(last_number) + " (line " +
                         std::to_string(frame_line) + ") has no line for bone " + sk.bones[b].name +
                         ", which the ASF gives " + std::to_string(sk.bones[b].dofs.size()) +
                         " dofs (truncated?)");
      }
    }
    if (seen[0] == 0 && !sk.root_order.empty()) {
      fail_at_line(path, at_line,
                   "frame " + std::to_string(last_number) + " (line " +
                       std::to_string(frame_line) + ") has no root line (truncated?)");
    }
  };

  while (lines.next(line)) {
    std::string_view text = line.text;
    const std::size_t hash = text.find('#');
    if (hash != std::string_view::npos) text = text.substr(0, hash);
    detail::split_tokens(text, tokens);
    if (tokens.empty()) continue;
    if (tokens[0].front() == ':') {
      if (frames > 0) {
        fail_at_line(path, line.number,
                     "expected a bone line or a frame number, found the keyword " + shown(tokens[0]));
      }
      const std::string kw = lower(tokens[0]);
      if (kw == ":fully-specified") {
        fully_specified = true;
      } else if (kw == ":degrees") {
        degrees = true;
        angle_stated = true;
      } else if (kw == ":radians") {
        degrees = false;
        angle_stated = true;
      } else {
        warnings.push_back("line " + std::to_string(line.number) + " of the AMC: unknown keyword " +
                           shown(tokens[0]) + " ignored");
      }
      continue;
    }
    std::size_t number = 0;
    const bool digits =
        tokens.size() == 1 && std::isdigit(static_cast<unsigned char>(tokens[0][0])) != 0;
    if (digits) {
      if (!detail::parse_count(tokens[0], number, kMaxFrameNumber)) {
        fail_at_line(path, line.number, "expected a frame number, found " + shown(tokens[0]));
      }
      finish_frame(line.number);
      if (frames > 0 && number != last_number + 1) {
        fail_at_line(path, line.number,
                     "expected frame number " + std::to_string(last_number + 1) + ", found " +
                         std::to_string(number) + " (frame numbers must count up by one)");
      }
      if (frames == 0) first_number = number;
      last_number = number;
      frame_line = line.number;
      ++frames;
      if (points > kMaxCoordinates / 3 / frames) {
        fail_at_line(path, line.number,
                     std::to_string(frames) + " frames × " + std::to_string(points) +
                         " points exceed the reader's limit of " + std::to_string(kMaxCoordinates) +
                         " coordinates");
      }
      values.resize(values.size() + per_frame, 0.0);
      std::fill(seen.begin(), seen.end(), std::uint8_t{0});
      continue;
    }
    if (frames == 0) {
      fail_at_line(path, line.number,
                   "expected a frame number (or a ':' keyword before the first frame), found " +
                       shown(tokens[0]));
    }
    // A bone line: "name v1 v2 …", one value per dof of that bone in the ASF.
    const std::string key = lower(tokens[0]);
    std::size_t point = 0;
    std::size_t expected = sk.root_order.size();
    std::size_t offset = 0;
    std::string bone_name = "root";
    if (key != "root") {
      const auto it = sk.index.find(key);
      if (it == sk.index.end()) {
        fail_at_line(path, line.number,
                     "unknown bone " + shown(tokens[0]) + " (not in " + asf_name + ")");
      }
      point = it->second + 1;
      expected = sk.bones[it->second].dofs.size();
      offset = first_value[it->second];
      bone_name = sk.bones[it->second].name;
    }
    if (seen[point] != 0) {
      fail_at_line(path, line.number,
                   "bone " + bone_name + " appears twice in frame " + std::to_string(last_number));
    }
    seen[point] = 1;
    if (tokens.size() - 1 != expected) {
      fail_at_line(path, line.number,
                   "bone " + bone_name + " has " + std::to_string(expected) +
                       " dofs in the ASF, so expected " + std::to_string(expected) +
                       " values, found " + std::to_string(tokens.size() - 1) +
                       (tokens.size() - 1 < expected ? " (truncated line?)" : ""));
    }
    double* out = values.data() + (frames - 1) * per_frame + offset;
    for (std::size_t k = 1; k < tokens.size(); ++k) {
      if (!detail::parse_number(tokens[k], out[k - 1])) {
        fail_at_line(path, line.number,
                     "value " + std::to_string(k) + " of bone " + bone_name +
                         ": expected a number, found " + shown(tokens[k]));
      }
    }
  }
  if (frames == 0) {
    fail_at_line(path, std::max<std::size_t>(lines.number(), 1),
                 "expected frames (a frame number line, then bone lines), found the end of the file");
  }
  finish_frame(std::max<std::size_t>(lines.number(), 1));
  if (angle_stated && degrees != sk.degrees) {
    warnings.push_back(std::string("the AMC says ") + (degrees ? ":DEGREES" : ":RADIANS") +
                       " and the ASF angle " + (sk.degrees ? "deg" : "rad") +
                       ": each file's angles are read in its own unit");
  }

  AmcTake take;
  take.sk = std::move(sk);
  take.asf_name = asf_name;
  take.bones = bones;
  take.points = points;
  take.first_value = std::move(first_value);
  take.per_frame = per_frame;
  take.values = std::move(values);
  take.frames = frames;
  take.first_number = first_number;
  take.degrees = degrees;
  take.fully_specified = fully_specified;
  take.rate_hz = rate_hz;
  take.warnings = std::move(warnings);
  return take;
}

// The root's position and the rotation of its dofs (in their order, each applied after the ones
// before it) on one frame's values `row`.
std::pair<Vector3d, Matrix3d> root_pose(const Skeleton& sk, const double* row, double to_rad) {
  Vector3d root_p = sk.root_position;
  Matrix3d root_m = Matrix3d::Identity();
  for (std::size_t k = 0; k < sk.root_order.size(); ++k) {
    const double v = row[k];
    switch (sk.root_order[k]) {
      case Dof::tx: root_p.x() += v; break;
      case Dof::ty: root_p.y() += v; break;
      case Dof::tz: root_p.z() += v; break;
      case Dof::rx: root_m = detail::axis_rotation(0, v * to_rad) * root_m; break;
      case Dof::ry: root_m = detail::axis_rotation(1, v * to_rad) * root_m; break;
      case Dof::rz: root_m = detail::axis_rotation(2, v * to_rad) * root_m; break;
      case Dof::l: break;
    }
  }
  return {root_p, root_m};
}

}  // namespace

motion::RawMotion read_amc(const std::string& path, double rate_hz, const std::string& asf_path) {
  AmcTake take = parse_amc(path, rate_hz, asf_path);
  const Skeleton& sk = take.sk;
  const std::string& asf_name = take.asf_name;
  const std::size_t bones = take.bones;
  const std::size_t points = take.points;
  const std::vector<std::size_t>& first_value = take.first_value;
  const std::size_t per_frame = take.per_frame;
  const std::vector<double>& values = take.values;
  const std::size_t frames = take.frames;
  const std::size_t first_number = take.first_number;
  const bool degrees = take.degrees;
  const bool fully_specified = take.fully_specified;
  rate_hz = take.rate_hz;
  std::vector<std::string>& warnings = take.warnings;

  // Forward kinematics in ASF length units, then × metres per unit.
  const double to_rad = degrees ? detail::kRadiansPerDegree : 1.0;
  const double metres_per_unit = kMetresPerInch / sk.length_multiplier;
  const Matrix3d orientation = ordered_rotation(sk.root_orientation, sk.root_axis_order);
  motion::RawMotion raw;
  raw.positions.resize(frames * points * 3);
  std::vector<Vector3d> end_p(bones);
  std::vector<Matrix3d> world_r(bones);
  for (std::size_t f = 0; f < frames; ++f) {
    const double* row = values.data() + f * per_frame;
    double* out = raw.positions.data() + f * points * 3;
    const auto [root_p, root_m] = root_pose(sk, row, to_rad);
    const Matrix3d root_r = orientation * root_m;
    for (Eigen::Index k = 0; k < 3; ++k) out[k] = root_p[k];
    for (const std::size_t b : sk.fk_order) {
      const AsfBone& bone = sk.bones[b];
      const double* v = row + first_value[b];
      Vector3d rot = Vector3d::Zero();
      Vector3d trans = Vector3d::Zero();
      double extra_length = 0.0;
      for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
        switch (bone.dofs[k]) {
          case Dof::rx: rot.x() = v[k] * to_rad; break;
          case Dof::ry: rot.y() = v[k] * to_rad; break;
          case Dof::rz: rot.z() = v[k] * to_rad; break;
          case Dof::tx: trans.x() = v[k]; break;
          case Dof::ty: trans.y() = v[k]; break;
          case Dof::tz: trans.z() = v[k]; break;
          case Dof::l: extra_length = v[k]; break;
        }
      }
      const bool from_root = bone.parent < 0;
      const auto parent = static_cast<std::size_t>(bone.parent);
      const Matrix3d& parent_r = from_root ? root_r : world_r[parent];
      const Vector3d& parent_end = from_root ? root_p : end_p[parent];
      const Matrix3d m = ordered_rotation(rot, bone.axis_order);
      world_r[b] = parent_r * bone.c * m * bone.c_inv;
      const Vector3d start = parent_end + parent_r * (bone.c * trans);
      end_p[b] = start + world_r[b] * (bone.direction * (bone.length + extra_length));
      for (Eigen::Index k = 0; k < 3; ++k) out[(b + 1) * 3 + static_cast<std::size_t>(k)] = end_p[b][k];
    }
  }
  for (double& x : raw.positions) x *= metres_per_unit;

  raw.source = path;
  raw.format = "amc";
  raw.rate_hz = rate_hz;
  raw.frames = frames;
  raw.unit = motion::LengthUnit::metre;
  raw.unit_stated = sk.length_stated;
  raw.up_axis = motion::UpAxis::y;
  raw.up_axis_stated = false;
  raw.first_time_s = first_number >= 1 ? static_cast<double>(first_number - 1) / rate_hz : 0.0;
  raw.names.reserve(points);
  raw.names.emplace_back("root");
  for (const AsfBone& b : sk.bones) raw.names.push_back(b.name);
  for (std::size_t b = 0; b < bones; ++b) {
    const std::size_t from = sk.bones[b].parent < 0 ? 0 : static_cast<std::size_t>(sk.bones[b].parent) + 1;
    raw.bones.push_back(motion::Bone{motion::BoneEnd{from, from}, motion::BoneEnd{b + 1, b + 1}});
  }
  raw.centre_points = {0};
  for (const auto& pair : {std::array<const char*, 2>{"lhipjoint", "rhipjoint"},
                           std::array<const char*, 2>{"lfemur", "rfemur"}}) {
    const auto l = sk.index.find(pair[0]);
    const auto r = sk.index.find(pair[1]);
    if (l != sk.index.end() && r != sk.index.end()) {
      raw.heading_pair = std::array<std::size_t, 2>{l->second + 1, r->second + 1};
      break;
    }
  }
  using keypose::detail::shortest;
  using keypose::detail::to_text;
  raw.facts = {
      {"asf", asf_name},
      {"asf_version", sk.version},
      {"asf_name", sk.name},
      {"length_unit", "ASF :units length " + to_text(sk.length_multiplier) +
                          (sk.length_stated ? "" : " (assumed)") + ": one unit is 1/" +
                          to_text(sk.length_multiplier) + " inch; positions converted to metres"},
      {"metres_per_unit", shortest(metres_per_unit)},
      {"angle_unit", degrees ? "deg" : "rad"},
      {"rate_hz", to_text(rate_hz) + " (given to the reader: AMC stores no frame rate)"},
      {"first_frame_number", std::to_string(first_number)},
      {"bones", std::to_string(bones)},
      {"dofs_per_frame", std::to_string(per_frame)},
      {"fully_specified", fully_specified ? "yes" : "no"},
  };
  raw.warnings = std::move(warnings);
  return raw;
}

BvhDocument amc_to_bvh(const std::string& path, double rate_hz, const std::string& asf_path) {
  const AmcTake take = parse_amc(path, rate_hz, asf_path);
  const Skeleton& sk = take.sk;
  for (const AsfBone& b : sk.bones) {
    for (const Dof d : b.dofs) {
      if (d == Dof::tx || d == Dof::ty || d == Dof::tz || d == Dof::l) {
        throw InputError(take.asf_name + ": line " + std::to_string(b.line) + ": bone " + b.name +
                         " has a translation or length dof: the BVH conversion takes rotation dofs "
                         "on bones (and translations on the root) only");
      }
    }
  }
  const double to_rad = take.degrees ? detail::kRadiansPerDegree : 1.0;

  // Joints, depth first from the root in :hierarchy order; a leaf bone ends in an End Site.
  BvhDocument doc;
  doc.source = path;
  BvhJoint root;
  root.name = "root";
  for (Eigen::Index k = 0; k < 3; ++k) root.offset[static_cast<std::size_t>(k)] = sk.root_position[k];
  root.channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position};
  // R_root = O · R_o3 · R_o2 · R_o1 for :root order o1 o2 o3: channels o3 o2 o1, then the axes
  // the order leaves out.
  std::array<int, 3> root_axes{};
  std::size_t root_rotations = 0;
  std::array<bool, 3> listed{};
  for (auto it = sk.root_order.rbegin(); it != sk.root_order.rend(); ++it) {
    const int a = *it == Dof::rx ? 0 : *it == Dof::ry ? 1 : *it == Dof::rz ? 2 : -1;
    if (a < 0 || listed[static_cast<std::size_t>(a)]) continue;
    listed[static_cast<std::size_t>(a)] = true;
    root_axes[root_rotations++] = a;
  }
  for (int a = 0; a < 3; ++a) {
    if (!listed[static_cast<std::size_t>(a)]) root_axes[root_rotations++] = a;
  }
  for (const int a : root_axes) root.channels.push_back(static_cast<BvhChannel>(3 + a));
  doc.joints.push_back(std::move(root));

  struct Placed {
    std::size_t bone;
    std::size_t joint;  // its BVH joint
    std::array<int, 3> axes{};
    bool rotates = false;
  };
  std::vector<Placed> placed;
  std::vector<std::pair<std::size_t, std::ptrdiff_t>> stack;  // bone, its parent's BVH joint
  for (auto it = sk.root_children.rbegin(); it != sk.root_children.rend(); ++it) stack.emplace_back(*it, 0);
  while (!stack.empty()) {
    const auto [b, parent] = stack.back();
    stack.pop_back();
    const AsfBone& bone = sk.bones[b];
    BvhJoint j;
    j.name = bone.name;
    j.parent = parent;
    Placed pl{b, doc.joints.size(), {bone.axis_order[2], bone.axis_order[1], bone.axis_order[0]}, false};
    for (const Dof d : bone.dofs) pl.rotates = pl.rotates || d == Dof::rx || d == Dof::ry || d == Dof::rz;
    if (pl.rotates) {
      for (const int a : pl.axes) j.channels.push_back(static_cast<BvhChannel>(3 + a));
    }
    doc.joints.push_back(std::move(j));
    placed.push_back(pl);
    const auto here = static_cast<std::ptrdiff_t>(pl.joint);
    if (bone.children.empty()) {
      BvhJoint end;
      end.name = bone.name + "_end";
      end.parent = here;
      end.end_site = true;
      doc.joints.push_back(std::move(end));
    }
    for (auto c = bone.children.rbegin(); c != bone.children.rend(); ++c) stack.emplace_back(*c, here);
  }
  // Offsets: a joint sits at its parent bone's end, an End Site at its bone's end.
  std::vector<std::ptrdiff_t> bone_of_joint(doc.joints.size(), -1);
  for (const Placed& pl : placed) bone_of_joint[pl.joint] = static_cast<std::ptrdiff_t>(pl.bone);
  for (BvhJoint& j : doc.joints) {
    if (j.parent <= 0) continue;
    const auto pb = bone_of_joint[static_cast<std::size_t>(j.parent)];
    const AsfBone& p = sk.bones[static_cast<std::size_t>(pb)];
    const Vector3d v = p.direction * p.length;
    for (Eigen::Index k = 0; k < 3; ++k) j.offset[static_cast<std::size_t>(k)] = v[k];
  }

  // Values: the root's position and rotation, and each bone's local rotation C · M · C⁻¹
  // (BVH's world(parent)⁻¹ · world(bone)), as angles nearest the previous frame's.
  const std::size_t count = doc.channel_count();
  std::vector<std::size_t> first(doc.joints.size(), 0);
  for (std::size_t i = 1; i < doc.joints.size(); ++i) {
    first[i] = first[i - 1] + doc.joints[i - 1].channels.size();
  }
  const Matrix3d orientation = ordered_rotation(sk.root_orientation, sk.root_axis_order);
  doc.frames = take.frames;
  doc.values.assign(take.frames * count, 0.0);
  std::array<double, 3> reference{};
  for (std::size_t f = 0; f < take.frames; ++f) {
    const double* row = take.values.data() + f * take.per_frame;
    double* out = doc.values.data() + f * count;
    const double* previous = f > 0 ? out - count : nullptr;
    const auto [root_p, root_m] = root_pose(sk, row, to_rad);
    for (Eigen::Index k = 0; k < 3; ++k) out[k] = root_p[k];
    for (std::size_t k = 0; k < 3; ++k) reference[k] = previous != nullptr ? previous[3 + k] : 0.0;
    detail::channel_angles(orientation * root_m, root_axes.data(), 3, reference.data(), out + 3);
    for (const Placed& pl : placed) {
      if (!pl.rotates) continue;
      const AsfBone& bone = sk.bones[pl.bone];
      const double* v = row + take.first_value[pl.bone];
      Vector3d rot = Vector3d::Zero();
      for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
        switch (bone.dofs[k]) {
          case Dof::rx: rot.x() = v[k] * to_rad; break;
          case Dof::ry: rot.y() = v[k] * to_rad; break;
          case Dof::rz: rot.z() = v[k] * to_rad; break;
          default: break;
        }
      }
      const Matrix3d local = bone.c * ordered_rotation(rot, bone.axis_order) * bone.c_inv;
      double* angles = out + first[pl.joint];
      for (std::size_t k = 0; k < 3; ++k) reference[k] = previous != nullptr ? previous[first[pl.joint] + k] : 0.0;
      detail::channel_angles(local, pl.axes.data(), 3, reference.data(), angles);
    }
  }
  doc.frame_time_s = 1.0 / take.rate_hz;
  doc.frames_stated = take.frames;
  doc.warnings = take.warnings;
  using keypose::detail::to_text;
  doc.warnings.push_back("BVH states no length unit: written in the ASF's units (one unit = " +
                         to_text(kMetresPerInch / sk.length_multiplier) +
                         " m); BVH readers guess the unit (keypose's from the skeleton's height)");
  if (take.first_number != 1) {
    doc.warnings.push_back("the AMC's first frame is number " + std::to_string(take.first_number) +
                           ": BVH stores no start time, the BVH starts at 0 s");
  }
  return doc;
}

}  // namespace keypose::io
