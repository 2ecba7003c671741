// BVH reader: hierarchy → joints, MOTION → channel values, forward kinematics → world points.
//
// Conventions (docs/formats.md, "BVH"):
//   local(j) = T(t_j) · R_1(θ_1) · R_2(θ_2) · R_3(θ_3)   rotation channels in the order CHANNELS lists
//   t_j      = OFFSET, each axis replaced by its position channel when the joint has one
//   world(j) = world(parent) · local(j);   point(j) = translation of world(j)
//   End Site = world(parent) applied to its OFFSET.
#include "keypose/io/bvh.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "io/bvh_internal.hpp"
#include "io/kinematics_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::io {

namespace {

using detail::fail_at_line;
using detail::shown;
using Eigen::Matrix3d;
using Eigen::Vector3d;

/// Most coordinates a motion may hold (2 GiB of doubles): a file whose proven frames × points
/// exceed it is refused rather than exhausting memory.
constexpr std::size_t kMaxCoordinates = std::size_t{1} << 28;
/// Names listed in one warning.
constexpr std::size_t kMaxNamesListed = 5;
/// A human's standing height, for guessing the unit of a file that states none.
constexpr double kTypicalHeightM = 1.7;
/// Metres per CMU length unit: the CMU ASF files say ":units length 0.45", i.e. inches / 0.45.
constexpr double kCmuUnitM = 0.0254 / 0.45;

struct Channel {
  bool rotation = false;
  int axis = 0;  // 0 x, 1 y, 2 z
};

struct Node {
  std::string name;
  std::ptrdiff_t parent = -1;  // index into the node list; -1 for the root
  bool end_site = false;
  bool has_offset = false;
  bool has_channels = false;
  Vector3d offset = Vector3d::Zero();
  std::vector<Channel> channels;
  std::size_t first_value = 0;  // where its channels start on a frame line
  std::size_t line = 0;         // where it is declared
};

bool iequals(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto ca = static_cast<unsigned char>(a[i]);
    const auto cb = static_cast<unsigned char>(b[i]);
    if (std::tolower(ca) != std::tolower(cb)) return false;
  }
  return true;
}

bool istarts_with(std::string_view s, std::string_view prefix) noexcept {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

/// "Xposition" … "Zrotation" (any case).
std::optional<Channel> channel_named(std::string_view s) {
  if (s.size() != 9) return std::nullopt;
  static constexpr std::array<std::string_view, 3> kAxes = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    const auto a = static_cast<std::size_t>(axis);
    if (!iequals(s.substr(0, 1), kAxes[a])) continue;
    if (iequals(s.substr(1), "position")) return Channel{false, axis};
    if (iequals(s.substr(1), "rotation")) return Channel{true, axis};
  }
  return std::nullopt;
}

const char* channel_name(const Channel& c) {
  static constexpr std::array<const char*, 3> kPos = {"Xposition", "Yposition", "Zposition"};
  static constexpr std::array<const char*, 3> kRot = {"Xrotation", "Yrotation", "Zrotation"};
  return c.rotation ? kRot[static_cast<std::size_t>(c.axis)] : kPos[static_cast<std::size_t>(c.axis)];
}

struct Token {
  std::string_view text;
  std::size_t line = 0;
};

/// The tokens of the hierarchy and the MOTION header, with their line numbers. Blanks and tabs
/// separate tokens; '{' and '}' are tokens of their own even when glued to a name.
class Tokens {
 public:
  Tokens(std::string_view text, const std::string& file) : lines_(text), file_(file) {}

  /// The next token, or nullopt at the end of the file.
  std::optional<Token> next() {
    if (!fill()) return std::nullopt;
    return Token{tokens_[index_++], line_};
  }
  /// The next token without consuming it.
  std::optional<Token> peek() {
    if (!fill()) return std::nullopt;
    return Token{tokens_[index_], line_};
  }
  /// True when the current line has no tokens left.
  bool line_done() const noexcept { return index_ >= tokens_.size(); }
  std::size_t line() const noexcept { return line_; }
  /// The line where the file ends (for "found the end of the file").
  std::size_t last_line() const noexcept { return std::max<std::size_t>(lines_.number(), 1); }
  detail::LineSplitter& lines() noexcept { return lines_; }

  /// The next token, which must exist; `expected` says what should have been there.
  Token require(const std::string& expected) {
    auto t = next();
    if (!t) {
      fail_at_line(file_, last_line(),
                   "expected " + expected + ", found the end of the file (truncated?)");
    }
    return *t;
  }

 private:
  bool fill() {
    while (index_ >= tokens_.size()) {
      detail::Line line;
      if (!lines_.next(line)) return false;
      raw_.clear();
      detail::split_tokens(line.text, raw_);
      tokens_.clear();
      for (std::string_view t : raw_) {
        // Cut braces out of tokens: "Hips{" → "Hips", "{".
        std::size_t start = 0;
        for (std::size_t i = 0; i < t.size(); ++i) {
          if (t[i] == '{' || t[i] == '}') {
            if (i > start) tokens_.push_back(t.substr(start, i - start));
            tokens_.push_back(t.substr(i, 1));
            start = i + 1;
          }
        }
        if (start < t.size()) tokens_.push_back(t.substr(start));
      }
      index_ = 0;
      line_ = line.number;
    }
    return true;
  }

  detail::LineSplitter lines_;
  const std::string& file_;
  std::vector<std::string_view> raw_;
  std::vector<std::string_view> tokens_;
  std::size_t index_ = 0;
  std::size_t line_ = 0;
};

class HierarchyParser {
 public:
  HierarchyParser(Tokens& tokens, const std::string& file) : tok_(tokens), file_(file) {}

  /// Reads HIERARCHY … up to and including the MOTION keyword.
  std::vector<Node> parse() {
    const Token first = tok_.require("HIERARCHY");
    if (!iequals(first.text, "HIERARCHY")) fail(first, "HIERARCHY");
    const Token root = tok_.require("ROOT");
    if (!iequals(root.text, "ROOT")) fail(root, "ROOT");
    open_joint(root, false);

    // Iterative, with an explicit stack: a deeply nested file cannot exhaust the call stack.
    while (!stack_.empty()) {
      const std::size_t current = stack_.back();
      const bool in_end_site = nodes_[current].end_site;
      const std::string what = in_end_site
                                   ? "OFFSET or '}' in the End Site of " +
                                         nodes_[static_cast<std::size_t>(nodes_[current].parent)].name
                                   : "OFFSET, CHANNELS, JOINT, End Site or '}' in joint " +
                                         nodes_[current].name;
      const std::string expected =
          what + " (" + std::to_string(stack_.size()) + " braces still open)";
      const Token t = tok_.require(expected);
      if (iequals(t.text, "OFFSET")) {
        read_offset(current, t);
      } else if (!in_end_site && iequals(t.text, "CHANNELS")) {
        read_channels(current, t);
      } else if (!in_end_site && iequals(t.text, "JOINT")) {
        open_joint(t, false);
      } else if (!in_end_site && iequals(t.text, "End")) {
        const Token site = tok_.require("'Site' after 'End'");
        if (!iequals(site.text, "Site")) fail(site, "'Site' after 'End'");
        open_joint(t, true);
      } else if (t.text == "}") {
        close_joint(current, t);
      } else {
        fail(t, expected);
      }
    }

    const Token motion = tok_.require("MOTION after the hierarchy");
    if (iequals(motion.text, "ROOT")) {
      fail_at_line(file_, motion.line,
                   "expected MOTION, found a second ROOT: only one skeleton per file is read");
    }
    if (motion.text == "}") {
      fail_at_line(file_, motion.line,
                   "expected MOTION, found '}': unbalanced braces (one '}' too many)");
    }
    if (!iequals(motion.text, "MOTION")) fail(motion, "MOTION after the hierarchy");
    return std::move(nodes_);
  }

  /// Up to kMaxNamesListed joint names that appeared more than once (the later ones got a
  /// "_2", "_3" … suffix), and how many joints were renamed.
  const std::vector<std::string>& renamed() const noexcept { return renamed_; }
  std::size_t renamed_count() const noexcept { return renamed_count_; }

 private:
  [[noreturn]] void fail(const Token& t, const std::string& expected) {
    fail_at_line(file_, t.line, "expected " + expected + ", found " + shown(t.text));
  }

  std::string unique(std::string name) {
    if (used_.insert(name).second) return name;
    // The next suffix to try per name, so that many repeats of one name stay linear.
    std::size_t& k = next_suffix_[name];
    k = std::max<std::size_t>(k, 2);
    for (;; ++k) {
      std::string candidate = name + "_" + std::to_string(k);
      if (used_.insert(candidate).second) {
        ++k;
        return candidate;
      }
    }
  }

  void open_joint(const Token& keyword, bool end_site) {
    Node node;
    node.end_site = end_site;
    node.line = keyword.line;
    node.parent = stack_.empty() ? -1 : static_cast<std::ptrdiff_t>(stack_.back());
    std::string name;
    if (end_site) {
      name = nodes_[stack_.back()].name + "_end";
    } else {
      // The name is the rest of the line up to '{' (names with blanks are joined by one blank).
      while (!tok_.line_done() && tok_.peek()->text != "{") {
        if (!name.empty()) name += ' ';
        name += tok_.next()->text;
      }
      if (name.empty()) {
        fail_at_line(file_, keyword.line,
                     "expected a joint name after " + std::string(keyword.text) +
                         ", found the end of the line");
      }
    }
    node.name = unique(name);
    if (node.name != name && !end_site &&
        std::find(renamed_.begin(), renamed_.end(), name) == renamed_.end() &&
        renamed_.size() < kMaxNamesListed) {
      renamed_.push_back(name);
    }
    if (node.name != name && !end_site) ++renamed_count_;
    const Token brace = tok_.require("'{' opening " + name);
    if (brace.text != "{") fail(brace, "'{' opening " + name);
    stack_.push_back(nodes_.size());
    nodes_.push_back(std::move(node));
  }

  void close_joint(std::size_t current, const Token& brace) {
    Node& n = nodes_[current];
    if (!n.has_offset) {
      fail_at_line(file_, brace.line,
                   (n.end_site ? "the End Site of " +
                                     nodes_[static_cast<std::size_t>(n.parent)].name
                               : "joint " + n.name) +
                       " (line " + std::to_string(n.line) + ") closes without an OFFSET");
    }
    stack_.pop_back();
  }

  void read_offset(std::size_t current, const Token& keyword) {
    Node& n = nodes_[current];
    if (n.has_offset) {
      fail_at_line(file_, keyword.line, "a second OFFSET in " + n.name);
    }
    static constexpr std::array<const char*, 3> kAxis = {"x", "y", "z"};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::string expected = std::string("the ") + kAxis[k] + " of OFFSET (a number)";
      const Token t = tok_.require(expected);
      double v = 0.0;
      if (!detail::parse_number(t.text, v)) fail(t, expected);
      n.offset[static_cast<Eigen::Index>(k)] = v;
    }
    n.has_offset = true;
  }

  void read_channels(std::size_t current, const Token& keyword) {
    Node& n = nodes_[current];
    if (n.has_channels) {
      fail_at_line(file_, keyword.line, "a second CHANNELS in joint " + n.name);
    }
    const Token count_token = tok_.require("a channel count (0 to 6)");
    std::size_t count = 0;
    if (!detail::parse_count(count_token.text, count, 6)) {
      fail(count_token, "a channel count (0 to 6)");
    }
    std::array<bool, 6> seen{};
    for (std::size_t k = 0; k < count; ++k) {
      const std::string expected = "a channel name (Xposition … Zrotation; CHANNELS says " +
                                   std::to_string(count) + ", " + std::to_string(k) + " given)";
      const Token t = tok_.require(expected);
      const auto c = channel_named(t.text);
      if (!c) fail(t, expected);
      const std::size_t slot = (c->rotation ? 3U : 0U) + static_cast<std::size_t>(c->axis);
      if (seen[slot]) {
        fail_at_line(file_, t.line,
                     "joint " + n.name + " lists channel " + channel_name(*c) + " twice");
      }
      seen[slot] = true;
      n.channels.push_back(*c);
    }
    n.has_channels = true;
  }

  Tokens& tok_;
  const std::string& file_;
  std::vector<Node> nodes_;
  std::vector<std::size_t> stack_;
  std::unordered_set<std::string> used_;
  std::unordered_map<std::string, std::size_t> next_suffix_;
  std::vector<std::string> renamed_;
  std::size_t renamed_count_ = 0;
};

/// Relative width of a Frame Time's printed rounding below which it is taken as 1/n exactly.
constexpr double kFrameTimeSnapPrecision = 1e-4;

/// The frame rate of a Frame Time: 1 / frame time, or the whole number n when the token is 1/n
/// rounded to the digits it prints and those digits are precise to 1e-4 or better
/// (".0083333" is 1/120 to 7 decimals: 120 Hz, not 120.0005; "0.033" is too coarse to tell).
double rate_from_frame_time(std::string_view token, double frame_time_s) {
  const double rate = 1.0 / frame_time_s;
  const double n = std::round(rate);
  if (n < 1.0) return rate;
  if (std::abs(rate - n) <= 1e-12 * n) return n;  // 1 / 0.04: binary rounding only
  const std::size_t dot = token.find('.');
  if (dot == std::string_view::npos || token.find_first_of("eE") != std::string_view::npos) {
    return rate;
  }
  const auto decimals = static_cast<int>(token.size() - dot - 1);
  const double half_step = 0.5 * std::pow(10.0, -decimals);
  if (half_step > kFrameTimeSnapPrecision * frame_time_s) return rate;
  if (std::abs(frame_time_s - 1.0 / n) <= half_step * (1.0 + 1e-9)) return n;
  return rate;
}

struct UnitGuess {
  const char* label;
  double metres_per_unit;
  std::optional<motion::LengthUnit> unit;  // nullopt: no LengthUnit value, converted to metres
};


BvhChannel to_public(const Channel& c) noexcept {
  return static_cast<BvhChannel>((c.rotation ? 3 : 0) + c.axis);
}

Channel from_public(BvhChannel c) noexcept { return Channel{is_rotation(c), axis_of(c)}; }

/// A name BVH can state as the one token after ROOT / JOINT: printable, no blank, no brace.
bool writable_name(std::string_view name) noexcept {
  if (name.empty()) return false;
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == '{' || c == '}') return false;
  }
  return true;
}

void append_number(std::string& out, double v) {
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), res.ptr);
}

}  // namespace

namespace detail {

std::vector<std::size_t> checked_layout(const BvhDocument& doc, const std::string& who) {
  auto refuse = [&](const std::string& what) { throw InputError(who + ": " + what); };
  if (doc.joints.empty()) refuse("the document has no joints (a BVH file needs a ROOT)");
  if (doc.joints.front().parent != -1 || doc.joints.front().end_site) {
    refuse("the first joint, " + doc.joints.front().name + ", is not a root (parent -1, not an End Site)");
  }
  std::vector<std::size_t> first(doc.joints.size(), 0);
  std::vector<std::size_t> open;  // the joints whose braces are open at joint i
  std::size_t count = 0;
  for (std::size_t i = 0; i < doc.joints.size(); ++i) {
    const BvhJoint& j = doc.joints[i];
    if (i > 0) {
      if (j.parent < 0) refuse("joint " + j.name + " is a second root: a BVH file holds one ROOT");
      const auto p = static_cast<std::size_t>(j.parent);
      if (p >= i) {
        refuse("joint " + j.name + " has parent index " + std::to_string(p) +
               ", not an earlier joint (the joints must be in file order)");
      }
      if (doc.joints[p].end_site) {
        refuse("joint " + j.name + " is a child of an End Site (" + doc.joints[p].name +
               "): an End Site has no children");
      }
      while (!open.empty() && open.back() != p) open.pop_back();
      if (open.empty()) {
        refuse("joint " + j.name + " follows a joint outside its parent " + doc.joints[p].name +
               ": the joints are not a depth-first walk of the hierarchy, so braces cannot nest them");
      }
    }
    open.push_back(i);
    for (double v : j.offset) {
      if (!std::isfinite(v)) refuse("joint " + j.name + " has an OFFSET that is not a finite number");
    }
    if (j.end_site && !j.channels.empty()) {
      refuse("the End Site " + j.name + " has channels: BVH gives an End Site an OFFSET only");
    }
    if (j.channels.size() > 6) {
      refuse("joint " + j.name + " has " + std::to_string(j.channels.size()) +
             " channels: BVH states at most 6 (each of X/Y/Z position and rotation once)");
    }
    std::array<bool, 6> seen{};
    for (const BvhChannel c : j.channels) {
      const auto slot = static_cast<std::size_t>(c);
      if (slot >= 6) refuse("joint " + j.name + " has a channel that is none of the six of BVH");
      if (seen[slot]) {
        refuse("joint " + j.name + " lists channel " + to_string(c) +
               " twice: a BVH channel layout names each channel type once (a rotation "
               "composed of more than one turn about an axis cannot be written)");
      }
      seen[slot] = true;
    }
    first[i] = count;
    count += j.channels.size();
  }
  if (count == 0) refuse("the hierarchy has no CHANNELS: nothing moves");
  if (doc.frames == 0) refuse("the document has no frames (BVH needs at least one frame line)");
  if (doc.values.size() / count != doc.frames || doc.values.size() % count != 0) {
    refuse(std::to_string(doc.values.size()) + " values for " + std::to_string(doc.frames) +
           " frames × " + std::to_string(count) + " channels");
  }
  if (!(std::isfinite(doc.frame_time_s) && doc.frame_time_s > 0.0)) {
    refuse("the Frame Time " + keypose::detail::to_text(doc.frame_time_s) +
           " s is not a finite number > 0");
  }
  for (std::size_t k = 0; k < doc.values.size(); ++k) {
    if (!std::isfinite(doc.values[k])) {
      const std::size_t f = k / count;
      const std::size_t c = k % count;
      std::size_t i = 0;
      while (i + 1 < doc.joints.size() && first[i + 1] <= c) ++i;
      refuse("frame " + std::to_string(f) + ", " + doc.joints[i].name + " " +
             to_string(doc.joints[i].channels[c - first[i]]) + ": the value " +
             keypose::detail::to_text(doc.values[k]) + " is not a finite number");
    }
  }
  return first;
}

}  // namespace detail

const char* to_string(BvhChannel channel) noexcept { return channel_name(from_public(channel)); }

bool is_rotation(BvhChannel channel) noexcept { return static_cast<int>(channel) >= 3; }

int axis_of(BvhChannel channel) noexcept { return static_cast<int>(channel) % 3; }

std::size_t BvhDocument::channel_count() const noexcept {
  std::size_t n = 0;
  for (const BvhJoint& j : joints) n += j.channels.size();
  return n;
}

double BvhDocument::rate_hz() const {
  const std::string text =
      frame_time_text.empty() ? keypose::detail::shortest(frame_time_s) : frame_time_text;
  return rate_from_frame_time(text, frame_time_s);
}

BvhDocument read_bvh_document(const std::string& path) {
  const std::string text = keypose::detail::read_file(path, keypose::detail::kMotionFileLimit);
  std::string_view view(text);
  if (view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);  // UTF-8 byte-order mark

  Tokens tokens(view, path);
  HierarchyParser parser(tokens, path);
  std::vector<Node> nodes = parser.parse();

  BvhDocument doc;
  doc.source = path;

  // Channel layout of a frame line.
  std::size_t values_per_frame = 0;
  for (Node& n : nodes) {
    n.first_value = values_per_frame;
    values_per_frame += n.channels.size();
  }
  if (values_per_frame == 0) {
    fail_at_line(path, nodes.front().line, "the hierarchy declares no CHANNELS: nothing moves");
  }

  // MOTION header: "Frames: N" and "Frame Time: T" (a TAB or glued value is fine).
  const Token frames_kw = tokens.require("'Frames:'");
  std::string_view frames_text;
  if (iequals(frames_kw.text, "Frames:")) {
    frames_text = tokens.require("the frame count after 'Frames:'").text;
  } else if (istarts_with(frames_kw.text, "Frames:")) {
    frames_text = frames_kw.text.substr(7);
  } else {
    fail_at_line(path, frames_kw.line, "expected 'Frames:', found " + shown(frames_kw.text));
  }
  std::size_t frames_stated = 0;
  if (!detail::parse_count(frames_text, frames_stated, std::numeric_limits<std::size_t>::max())) {
    fail_at_line(path, tokens.line(),
                 "expected a whole number of frames after 'Frames:', found " + shown(frames_text));
  }
  const Token frame_kw = tokens.require("'Frame Time:'");
  if (!iequals(frame_kw.text, "Frame")) {
    fail_at_line(path, frame_kw.line, "expected 'Frame Time:', found " + shown(frame_kw.text));
  }
  const Token time_kw = tokens.require("'Time:' after 'Frame'");
  std::string_view time_text;
  if (iequals(time_kw.text, "Time:")) {
    time_text = tokens.require("the frame time in seconds after 'Frame Time:'").text;
  } else if (istarts_with(time_kw.text, "Time:")) {
    time_text = time_kw.text.substr(5);
  } else {
    fail_at_line(path, time_kw.line, "expected 'Frame Time:', found " + shown(time_kw.text));
  }
  double frame_time_s = 0.0;
  if (!detail::parse_number(time_text, frame_time_s) || frame_time_s <= 0.0) {
    fail_at_line(path, tokens.line(),
                 "expected a frame time in seconds (> 0) after 'Frame Time:', found " +
                     shown(time_text));
  }
  const std::size_t header_line = tokens.line();
  if (!tokens.line_done()) {
    fail_at_line(path, header_line,
                 "expected the end of the line after the frame time, found " +
                     shown(tokens.next()->text));
  }
  if (!(rate_from_frame_time(time_text, frame_time_s) <= motion::kMaxFrameRateHz)) {
    fail_at_line(path, header_line,
                 "the frame time " + shown(time_text) + " s is a rate above " +
                     keypose::detail::shortest(motion::kMaxFrameRateHz) +
                     " Hz: no capture system records so fast (is it in seconds?)");
  }

  // Frame lines: one frame per non-blank line, exactly values_per_frame numbers each. Nothing is
  // reserved from "Frames:": the lines decide how many frames there are.
  std::vector<double>& values = doc.values;
  std::vector<std::string_view> fields;
  std::size_t frames = 0;
  detail::Line line;
  detail::LineSplitter& lines = tokens.lines();
  while (lines.next(line)) {
    detail::split_tokens(line.text, fields);
    if (fields.empty()) continue;
    if (fields.size() != values_per_frame) {
      fail_at_line(path, line.number,
                   "frame " + std::to_string(frames) + " holds " + std::to_string(fields.size()) +
                       " values, the hierarchy's CHANNELS need " +
                       std::to_string(values_per_frame) +
                       (fields.size() < values_per_frame ? " (truncated line?)" : ""));
    }
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double v = 0.0;
      if (!detail::parse_number(fields[k], v)) {
        // Name the joint and channel of the bad value.
        std::string where;
        for (const Node& n : nodes) {
          if (k >= n.first_value && k < n.first_value + n.channels.size()) {
            where = " (" + n.name + " " + channel_name(n.channels[k - n.first_value]) + ")";
            break;
          }
        }
        fail_at_line(path, line.number,
                     "value " + std::to_string(k + 1) + " of frame " + std::to_string(frames) +
                         where + ": expected a number, found " + shown(fields[k]));
      }
      values.push_back(v);
    }
    ++frames;
  }
  if (frames == 0) {
    fail_at_line(path, std::max(lines.number(), header_line),
                 "expected frame lines after 'Frame Time:', found the end of the file (Frames: says " +
                     std::to_string(frames_stated) + ")");
  }
  if (frames != frames_stated) {
    doc.warnings.push_back("'Frames:' says " + std::to_string(frames_stated) +
                           " but the file holds " + std::to_string(frames) +
                           " frame lines: all " + std::to_string(frames) + " are read");
  }
  if (parser.renamed_count() > 0) {
    std::string list;
    for (const std::string& name : parser.renamed()) list += (list.empty() ? "'" : ", '") + name + "'";
    if (parser.renamed().size() == kMaxNamesListed) list += ", …";
    doc.warnings.push_back("joint name " + list + " appears more than once: " +
                           std::to_string(parser.renamed_count()) +
                           " later joints get a suffix _2, _3 …");
  }

  doc.frames = frames;
  doc.frames_stated = frames_stated;
  doc.frame_time_s = frame_time_s;
  doc.frame_time_text = std::string(time_text);
  doc.joints.reserve(nodes.size());
  for (Node& n : nodes) {
    BvhJoint j;
    j.name = std::move(n.name);
    j.parent = n.parent;
    j.end_site = n.end_site;
    for (Eigen::Index k = 0; k < 3; ++k) j.offset[static_cast<std::size_t>(k)] = n.offset[k];
    j.channels.reserve(n.channels.size());
    for (const Channel& c : n.channels) j.channels.push_back(to_public(c));
    doc.joints.push_back(std::move(j));
  }
  return doc;
}

motion::RawMotion read_bvh(const std::string& path) { return bvh_motion(read_bvh_document(path)); }

motion::RawMotion bvh_motion(const BvhDocument& doc) {
  const std::string& path = doc.source;
  const std::vector<BvhJoint>& nodes = doc.joints;
  const std::vector<std::size_t> first_value = detail::checked_layout(doc, path);
  const std::size_t values_per_frame = doc.channel_count();
  const std::size_t frames = doc.frames;

  motion::RawMotion raw;
  raw.source = path;
  raw.format = "bvh";
  raw.warnings = doc.warnings;
  raw.rate_hz = doc.rate_hz();
  if (!(raw.rate_hz <= motion::kMaxFrameRateHz)) {
    throw InputError(path + ": the frame time " + keypose::detail::shortest(doc.frame_time_s) +
                     " s is a rate above " + keypose::detail::shortest(motion::kMaxFrameRateHz) +
                     " Hz: no capture system records so fast (is it in seconds?)");
  }

  std::size_t joints = 0;
  std::vector<std::string> orders;
  for (const BvhJoint& n : nodes) {
    if (!n.end_site) ++joints;
    std::string order;
    for (const BvhChannel c : n.channels) {
      if (is_rotation(c)) order += static_cast<char>('X' + axis_of(c));
    }
    if (!order.empty() && std::find(orders.begin(), orders.end(), order) == orders.end()) {
      orders.push_back(order);
    }
  }

  const std::size_t points = nodes.size();
  if (points > kMaxCoordinates / 3 / frames) {
    throw InputError(path + ": " + std::to_string(frames) + " frames × " +
                     std::to_string(points) + " points exceed the reader's limit of " +
                     std::to_string(kMaxCoordinates) + " coordinates");
  }

  // Forward kinematics, frame by frame, parents before children (the file's order).
  raw.frames = frames;
  raw.positions.resize(frames * points * 3);
  std::vector<Vector3d> world_p(points);
  std::vector<Matrix3d> world_r(points);
  for (std::size_t f = 0; f < frames; ++f) {
    const double* row = doc.values.data() + f * values_per_frame;
    for (std::size_t i = 0; i < points; ++i) {
      const BvhJoint& n = nodes[i];
      Vector3d t(n.offset[0], n.offset[1], n.offset[2]);
      Matrix3d r = Matrix3d::Identity();
      for (std::size_t k = 0; k < n.channels.size(); ++k) {
        const Channel c = from_public(n.channels[k]);
        const double v = row[first_value[i] + k];
        if (c.rotation) {
          r = r * detail::axis_rotation(c.axis, v * detail::kRadiansPerDegree);
        } else {
          t[c.axis] = v;
        }
      }
      if (n.parent < 0) {
        world_p[i] = t;
        world_r[i] = r;
      } else {
        const auto p = static_cast<std::size_t>(n.parent);
        world_p[i] = world_p[p] + world_r[p] * t;
        world_r[i] = world_r[p] * r;
      }
      double* out = raw.positions.data() + (f * points + i) * 3;
      for (Eigen::Index k = 0; k < 3; ++k) out[k] = world_p[i][k];
    }
  }

  for (std::size_t i = 0; i < points; ++i) {
    raw.names.push_back(nodes[i].name);
    if (nodes[i].parent >= 0) {
      const auto p = static_cast<std::size_t>(nodes[i].parent);
      raw.bones.push_back(motion::Bone{motion::BoneEnd{p, p}, motion::BoneEnd{i, i}});
    }
  }

  // Unit: BVH states none. Guess from the standing height: the median over frames of the
  // vertical (y) extent of all points, taken as the unit that makes it nearest 1.7 m.
  std::vector<double> extents;
  extents.reserve(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t i = 0; i < points; ++i) {
      const double y = raw.positions[(f * points + i) * 3 + 1];
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    extents.push_back(hi - lo);
  }
  std::nth_element(extents.begin(), extents.begin() + static_cast<std::ptrdiff_t>(frames / 2),
                   extents.end());
  const double height = extents[frames / 2];
  static const std::array<UnitGuess, 5> kUnits = {{
      {"m", 1.0, motion::LengthUnit::metre},
      {"cm", 0.01, motion::LengthUnit::centimetre},
      {"mm", 0.001, motion::LengthUnit::millimetre},
      {"inches", 0.0254, std::nullopt},
      {"CMU units (inches / 0.45)", kCmuUnitM, std::nullopt},
  }};
  const UnitGuess* guess = &kUnits[1];  // no height to judge by: centimetres, BVH's usual unit
  if (std::isfinite(height) && height > 0.0) {
    double best = std::numeric_limits<double>::infinity();
    for (const UnitGuess& u : kUnits) {
      const double d = std::abs(std::log(height * u.metres_per_unit / kTypicalHeightM));
      if (d < best) {
        best = d;
        guess = &u;
      }
    }
  }
  raw.unit_stated = false;
  raw.up_axis = motion::UpAxis::y;
  raw.up_axis_stated = false;
  using keypose::detail::to_text;
  std::string unit_warning = "BVH states no length unit: guessed " + std::string(guess->label) +
                             " from the skeleton's standing height (" + to_text(height) +
                             " file units, median over frames";
  if (guess->unit) {
    raw.unit = *guess->unit;
    unit_warning += ")";
  } else {
    // LengthUnit has no such value: the reader converts to metres.
    raw.unit = motion::LengthUnit::metre;
    for (double& v : raw.positions) v *= guess->metres_per_unit;
    unit_warning += "); positions converted to metres (× " + to_text(guess->metres_per_unit) + ")";
  }
  raw.warnings.push_back(unit_warning);

  // Body centre and heading from the joints' names (shared with the animation reader).
  {
    std::vector<std::uint8_t> end_sites(points);
    for (std::size_t i = 0; i < points; ++i) end_sites[i] = nodes[i].end_site ? 1 : 0;
    const detail::Landmarks marks = detail::skeleton_landmarks(raw.names, end_sites, raw.positions, frames);
    raw.centre_points = {marks.centre};
    raw.heading_pair = marks.heading_pair;
  }
  const std::size_t centre = raw.centre_points.front();

  std::string order_list;
  for (const std::string& o : orders) order_list += (order_list.empty() ? "" : ", ") + o;
  raw.facts = {
      {"joints", std::to_string(joints)},
      {"end_sites", std::to_string(points - joints)},
      {"channels_per_frame", std::to_string(values_per_frame)},
      {"rotation_orders", order_list.empty() ? "none" : order_list},
      {"frames_stated", std::to_string(doc.frames_stated)},
      {"frame_time_s", doc.frame_time_text.empty() ? keypose::detail::shortest(doc.frame_time_s)
                                                   : doc.frame_time_text},
      {"length_unit", std::string(guess->label) + " (guessed)"},
      {"metres_per_unit", keypose::detail::shortest(guess->metres_per_unit)},
      {"standing_height_file_units", to_text(height)},
      {"centre", raw.names[centre]},
  };
  if (raw.heading_pair) {
    raw.facts.emplace_back("heading_pair", raw.names[(*raw.heading_pair)[0]] + ", " +
                                               raw.names[(*raw.heading_pair)[1]]);
  }
  return raw;
}

void write_bvh(const std::string& path, const BvhDocument& doc) {
  detail::checked_layout(doc, path);
  for (const BvhJoint& j : doc.joints) {
    if (!j.end_site && !writable_name(j.name)) {
      throw InputError(path + ": the joint name " + shown(j.name) +
                       " cannot be written: a BVH name is one token (no blanks, braces or "
                       "control characters) after ROOT or JOINT");
    }
  }
  const std::size_t count = doc.channel_count();
  std::string out;
  out.reserve(doc.joints.size() * 96 + doc.values.size() * 12 + 64);
  out += "HIERARCHY\n";
  std::vector<std::size_t> open;
  auto indent = [&](std::size_t depth) { out.append(depth, '\t'); };
  auto close_to = [&](std::size_t depth) {
    while (open.size() > depth) {
      open.pop_back();
      indent(open.size());
      out += "}\n";
    }
  };
  for (std::size_t i = 0; i < doc.joints.size(); ++i) {
    const BvhJoint& j = doc.joints[i];
    if (j.parent >= 0) {
      const auto p = static_cast<std::size_t>(j.parent);
      std::size_t depth = open.size();
      while (depth > 0 && open[depth - 1] != p) --depth;
      close_to(depth);
    }
    indent(open.size());
    if (j.parent < 0) {
      out += "ROOT " + j.name + "\n";
    } else if (j.end_site) {
      out += "End Site\n";
    } else {
      out += "JOINT " + j.name + "\n";
    }
    indent(open.size());
    out += "{\n";
    open.push_back(i);
    indent(open.size());
    out += "OFFSET";
    for (const double v : j.offset) {
      out += ' ';
      append_number(out, v);
    }
    out += '\n';
    if (!j.end_site) {
      indent(open.size());
      out += "CHANNELS " + std::to_string(j.channels.size());
      for (const BvhChannel c : j.channels) {
        out += ' ';
        out += to_string(c);
      }
      out += '\n';
    }
  }
  close_to(0);
  out += "MOTION\nFrames: " + std::to_string(doc.frames) + "\nFrame Time: ";
  append_number(out, doc.frame_time_s);
  out += '\n';
  for (std::size_t f = 0; f < doc.frames; ++f) {
    const double* row = doc.values.data() + f * count;
    for (std::size_t k = 0; k < count; ++k) {
      if (k > 0) out += ' ';
      append_number(out, row[k]);
    }
    out += '\n';
  }
  keypose::detail::write_file_atomically(path, out);
}

}  // namespace keypose::io
