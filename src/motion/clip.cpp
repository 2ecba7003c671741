#include "keypose/motion/clip.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <utility>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "motion/body_names_internal.hpp"
#include "motion/gap_fill_internal.hpp"
#include "motion/lowpass_internal.hpp"
#include "motion/up_axis_internal.hpp"

namespace keypose::motion {

namespace {

constexpr double kMaxGapLimit_s = 10.0;  // PrepareOptions::max_gap_s range

std::string lower_copy(std::string_view text) {
  std::string s(text);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

double metres_per(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::metre: return 1.0;
    case LengthUnit::centimetre: return 0.01;
    case LengthUnit::millimetre: return 0.001;
  }
  return 1.0;
}

const char* to_string(LengthUnit unit) noexcept {
  switch (unit) {
    case LengthUnit::metre: return "m";
    case LengthUnit::centimetre: return "cm";
    case LengthUnit::millimetre: return "mm";
  }
  return "?";
}

const char* to_string(UpAxis axis) noexcept {
  switch (axis) {
    case UpAxis::x: return "x";
    case UpAxis::y: return "y";
    case UpAxis::z: return "z";
    case UpAxis::minus_x: return "-x";
    case UpAxis::minus_y: return "-y";
    case UpAxis::minus_z: return "-z";
  }
  return "?";
}

UpAxis parse_up_axis(std::string_view text) {
  const std::string s = lower_copy(text);
  for (UpAxis a : {UpAxis::x, UpAxis::y, UpAxis::z, UpAxis::minus_x, UpAxis::minus_y,
                   UpAxis::minus_z}) {
    if (s == to_string(a) || (s.size() == 2 && s[0] == '+' && s.substr(1) == to_string(a))) return a;
  }
  throw OptionError("up axis: expected x, y, z, -x, -y or -z, got \"" + std::string(text) + "\"");
}

const char* to_string(GapFill fill) noexcept {
  switch (fill) {
    case GapFill::none: return "none";
    case GapFill::linear: return "linear";
    case GapFill::cubic: return "cubic";
  }
  return "?";
}

GapFill parse_gap_fill(std::string_view text) {
  const std::string s = lower_copy(text);
  for (GapFill g : {GapFill::none, GapFill::linear, GapFill::cubic}) {
    if (s == to_string(g)) return g;
  }
  throw OptionError("gap fill: expected none, linear or cubic, got \"" + std::string(text) + "\"");
}

void PrepareOptions::validate() const {
  if (frozen_min_frames == 1) {
    throw OptionError("frozen_min_frames: must be 0 (off) or at least 2, got 1");
  }
  if (!(max_gap_s >= 0.0 && max_gap_s <= kMaxGapLimit_s)) {
    std::ostringstream ss;
    ss << "max_gap_s: must be in [0, " << kMaxGapLimit_s << "] s, got " << max_gap_s;
    throw OptionError(ss.str());
  }
  if (!(lowpass_hz >= 0.0) || !std::isfinite(lowpass_hz)) {
    std::ostringstream ss;
    ss << "lowpass_hz: must be 0 (off) or a positive frequency below rate / 2, got " << lowpass_hz;
    throw OptionError(ss.str());
  }
  for (const auto& n : centre_names) {
    if (n.empty()) throw OptionError("centre_names: a point name is empty");
  }
  if (!heading_names.empty()) {
    if (heading_names.size() != 2) {
      throw OptionError("heading_names: give two point names (left, right), got " +
                        std::to_string(heading_names.size()));
    }
    if (heading_names[0].empty() || heading_names[1].empty()) {
      throw OptionError("heading_names: a point name is empty");
    }
    if (heading_names[0] == heading_names[1]) {
      throw OptionError("heading_names: left and right are the same point \"" + heading_names[0] +
                        "\"");
    }
  }
}

double Clip::duration_s() const noexcept {
  return frames_ == 0 ? 0.0 : static_cast<double>(frames_) / rate_hz_;
}

double Clip::last_frame_s() const noexcept {
  return frames_ == 0 ? 0.0 : static_cast<double>(frames_ - 1) / rate_hz_;
}

Clip restamped(Clip clip, double rate_hz, double audio_offset_s, std::string rule) {
  if (!(rate_hz > 0.0 && rate_hz <= kMaxFrameRateHz)) {
    throw OptionError("restamped: the rate must be in (0, " +
                      ::keypose::detail::shortest(kMaxFrameRateHz) + "] Hz, got " +
                      ::keypose::detail::shortest(rate_hz));
  }
  if (!std::isfinite(audio_offset_s)) {
    throw OptionError("restamped: the audio offset must be a finite number of seconds");
  }
  clip.rate_hz_ = rate_hz;
  clip.audio_offset_s_ = audio_offset_s;
  clip.time_base_.rule = std::move(rule);
  return clip;
}

std::array<double, 3> Clip::centre(std::size_t f) const noexcept {
  std::array<double, 3> c{0.0, 0.0, 0.0};
  const double* p = positions_m_.data() + f * markers_ * 3;
  for (std::size_t m : centre_markers_) {
    for (std::size_t k = 0; k < 3; ++k) c[k] += p[m * 3 + k];
  }
  const double n = static_cast<double>(centre_markers_.size());
  for (double& v : c) v /= n;
  return c;
}

std::vector<std::uint8_t> find_frozen_runs(std::span<const double> records, std::size_t stride,
                                           std::size_t min_run) {
  const std::size_t n = stride == 0 ? 0 : records.size() / stride;
  std::vector<std::uint8_t> frozen(n, 0);
  if (min_run < 2 || n < 2) return frozen;
  std::size_t run_start = 0;
  auto close_run = [&](std::size_t end) {  // [run_start, end)
    if (end - run_start >= min_run) {
      for (std::size_t i = run_start; i < end; ++i) frozen[i] = 1;
    }
  };
  for (std::size_t i = 1; i < n; ++i) {
    // Bit-identical: compare the bytes, so that -0.0 vs 0.0 differ and NaN payloads count.
    const bool same = std::memcmp(records.data() + i * stride, records.data() + (i - 1) * stride,
                                  stride * sizeof(double)) == 0;
    if (!same) {
      close_run(i);
      run_start = i;
    }
  }
  close_run(n);
  return frozen;
}

namespace {

[[noreturn]] void fail(const RawMotion& raw, const std::string& what) {
  throw InputError(raw.source + ": " + what);
}

void check_index(const RawMotion& raw, std::size_t index, std::size_t points, const char* what) {
  if (index >= points) {
    std::ostringstream ss;
    ss << what << " refers to point " << index << ", but the motion has " << points << " points";
    fail(raw, ss.str());
  }
}

void check_raw(const RawMotion& raw) {
  const std::size_t points = raw.names.size();
  if (!(raw.rate_hz > 0.0) || !std::isfinite(raw.rate_hz)) {
    fail(raw, "frame rate must be a positive number, got " + std::to_string(raw.rate_hz));
  }
  if (raw.rate_hz > kMaxFrameRateHz) {
    fail(raw, "frame rate " + ::keypose::detail::shortest(raw.rate_hz) + " Hz is above " +
                  ::keypose::detail::shortest(kMaxFrameRateHz) +
                  " Hz: no capture system records so fast");
  }
  if (raw.frames == 0) fail(raw, "the motion holds no frames");
  if (points == 0) fail(raw, "the motion holds no points");
  if (raw.positions.size() != raw.frames * points * 3) {
    std::ostringstream ss;
    ss << "holds " << raw.positions.size() << " coordinates, expected frames × points × 3 = "
       << raw.frames << " × " << points << " × 3";
    fail(raw, ss.str());
  }
  if (!raw.reader_frozen.empty() && raw.reader_frozen.size() != raw.frames) {
    fail(raw, "frozen-frame flags do not match the frame count");
  }
  for (const Bone& b : raw.bones) {
    check_index(raw, b.from.a, points, "a bone");
    check_index(raw, b.from.b, points, "a bone");
    check_index(raw, b.to.a, points, "a bone");
    check_index(raw, b.to.b, points, "a bone");
  }
  for (std::size_t c : raw.centre_points) check_index(raw, c, points, "the body centre");
  if (raw.heading_pair) {
    check_index(raw, (*raw.heading_pair)[0], points, "the heading pair");
    check_index(raw, (*raw.heading_pair)[1], points, "the heading pair");
  }
  if (!std::isfinite(raw.audio_offset_s)) fail(raw, "audio offset is not finite");
}

std::string join(const std::vector<std::string>& items, std::size_t limit = 12) {
  std::string out;
  for (std::size_t i = 0; i < items.size() && i < limit; ++i) {
    if (i > 0) out += ", ";
    out += items[i];
  }
  if (items.size() > limit) out += ", … (" + std::to_string(items.size()) + " in all)";
  return out;
}

std::string format_number(double v, int precision = 3) {
  std::ostringstream ss;
  ss.precision(precision);
  ss << v;
  return ss.str();
}

// A point's sample is missing as a whole when any of its coordinates is not finite.
void mark_partial_samples_missing(std::vector<double>& p) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i + 2 < p.size(); i += 3) {
    if (!std::isfinite(p[i]) || !std::isfinite(p[i + 1]) || !std::isfinite(p[i + 2])) {
      p[i] = p[i + 1] = p[i + 2] = kNaN;
    }
  }
}

// Drops the points that no frame sees; remaps bones, centre points and the heading pair.
// Returns the names dropped.
std::vector<std::string> drop_unseen_points(RawMotion& raw) {
  const std::size_t points = raw.names.size();
  std::vector<bool> seen(points, false);
  for (std::size_t f = 0; f < raw.frames; ++f) {
    const double* p = raw.positions.data() + f * points * 3;
    for (std::size_t j = 0; j < points; ++j) {
      if (!seen[j] && std::isfinite(p[j * 3])) seen[j] = true;
    }
  }
  std::vector<std::string> dropped;
  constexpr std::size_t kGone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> new_index(points, kGone);
  std::size_t kept = 0;
  for (std::size_t j = 0; j < points; ++j) {
    if (seen[j]) {
      new_index[j] = kept++;
    } else {
      dropped.push_back(raw.names[j]);
    }
  }
  if (dropped.empty()) return dropped;
  if (kept == 0) fail(raw, "no point is ever seen: every coordinate is missing");

  std::vector<double> positions(raw.frames * kept * 3);
  for (std::size_t f = 0; f < raw.frames; ++f) {
    for (std::size_t j = 0; j < points; ++j) {
      if (new_index[j] == kGone) continue;
      std::copy_n(raw.positions.data() + (f * points + j) * 3, 3,
                  positions.data() + (f * kept + new_index[j]) * 3);
    }
  }
  raw.positions = std::move(positions);
  std::vector<std::string> names;
  names.reserve(kept);
  for (std::size_t j = 0; j < points; ++j) {
    if (new_index[j] != kGone) names.push_back(std::move(raw.names[j]));
  }
  raw.names = std::move(names);

  auto remap_end = [&](BoneEnd& e) {
    if (new_index[e.a] == kGone || new_index[e.b] == kGone) return false;
    e = {new_index[e.a], new_index[e.b]};
    return true;
  };
  std::vector<Bone> bones;
  for (Bone b : raw.bones) {
    if (remap_end(b.from) && remap_end(b.to)) bones.push_back(b);
  }
  raw.bones = std::move(bones);

  std::vector<std::size_t> centre;
  for (std::size_t c : raw.centre_points) {
    if (new_index[c] != kGone) centre.push_back(new_index[c]);
  }
  if (centre.size() != raw.centre_points.size()) {
    raw.warnings.emplace_back(
        centre.empty() ? "none of the body-centre points the file names is ever seen"
                       : "some body-centre points the file names are never seen: the centre is "
                         "the mean of the others");
  }
  raw.centre_points = std::move(centre);
  if (raw.heading_pair) {
    const auto [l, r] = *raw.heading_pair;
    if (new_index[l] == kGone || new_index[r] == kGone) {
      raw.heading_pair.reset();
      raw.warnings.emplace_back("a point of the heading pair is never seen: no heading pair");
    } else {
      raw.heading_pair = std::array<std::size_t, 2>{new_index[l], new_index[r]};
    }
  }
  raw.warnings.push_back(::keypose::detail::count_of(dropped.size(), "point") +
                         (dropped.size() == 1 ? " is" : " are") +
                         " never seen in any frame and dropped: " + join(dropped));
  return dropped;
}

// The point `name` names: an exact match, else one that differs only in case, else one with the
// same normal form (prefixes, case and separators aside).
std::optional<std::size_t> point_named(const std::vector<std::string>& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return i;
  }
  const std::string lowered = lower_copy(name);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (lower_copy(names[i]) == lowered) return i;
  }
  const std::string normal = detail::normalize_name(name);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (detail::normalize_name(names[i]) == normal) return i;
  }
  return std::nullopt;
}

std::size_t require_point(const RawMotion& raw, const std::vector<std::string>& dropped,
                          const std::string& name, const char* option) {
  if (auto i = point_named(raw.names, name)) return *i;
  std::string what = std::string(option) + ": " + raw.source + " has no point named \"" + name + "\"";
  if (point_named(dropped, name)) {
    what += " that is ever seen (it is missing in every frame)";
  } else {
    what += "; its points are: " + join(raw.names, 40);
  }
  throw OptionError(what);
}

// Chooses the file axis to rotate onto +y. Returns it and whether it was detected. `positions`
// are in the raw motion's unit times `metres_per_unit` metres.
std::pair<UpAxis, bool> choose_up_axis(const RawMotion& raw, const std::vector<double>& positions,
                                       double metres_per_unit, const PrepareOptions& options,
                                       std::vector<std::string>& warnings) {
  if (options.up_axis) return {*options.up_axis, false};
  const UpAxis file = raw.up_axis;
  if (!options.detect_up_axis) return {file, false};

  std::vector<detail::BodyPart> parts;
  parts.reserve(raw.names.size());
  for (const auto& n : raw.names) parts.push_back(detail::body_part(n));
  const detail::UpAxisEvidence ev =
      detail::detect_up_axis(positions, raw.frames, raw.names.size(), parts);
  static constexpr const char* kAxisNames[] = {"x", "y", "z"};
  const std::string file_says = raw.up_axis_stated
                                    ? std::string("the file says ") + to_string(file) + " up"
                                    : std::string("the file does not say which axis is up (") +
                                          to_string(file) + " assumed)";
  // What the data showed, for the warnings.
  std::string evidence, no_sign;
  if (ev.long_axis) {
    evidence = std::string("the body's long axis is ") + kAxisNames[*ev.long_axis] + ", " +
               format_number(ev.long_ratio) + "× the next";
    const double lo = ev.low_end_motion, hi = ev.high_end_motion;
    const std::string floor_end = lo < hi ? "low" : "high";
    const std::string motion = "its " + floor_end + " end moves " +
                               format_number(std::min(lo, hi) / std::max(lo, hi), 2) +
                               " as much as the other";
    const std::string head_side = ev.head_above_feet > 0.0 ? "high" : "low";
    if (ev.cues_disagree) {
      no_sign = motion + " (a floor there), but the points named as head are on the " +
                (ev.head_above_feet > 0.0 ? std::string("high") : std::string("low")) + " side";
    } else if (ev.floor_clear) {
      evidence += "; " + motion + " (the floor)";
    } else if (ev.names_clear) {
      evidence += "; the points named as head are on its " + head_side + " side, the feet on the other";
    } else {
      no_sign = "neither of its ends moves clearly less than the other, and no head and feet are "
                "found by name";
    }
  }

  // An axis the file states is overridden only by a whole body: a long axis at least as long as
  // a standing person is tall. A lower body, an upper body or the hands alone are shorter than
  // that, and their ends say nothing sure about the floor (a foot's virtual points jitter more
  // than the pelvis; a hand is not a foot).
  const double long_extent_m =
      ev.long_axis ? ev.median_extent[*ev.long_axis] * metres_per_unit : 0.0;
  const bool whole_body = long_extent_m >= detail::kUpAxisWholeBodyHeight_m;
  const std::string not_a_body =
      "the points span " + format_number(long_extent_m, 2) + " m along it, less than a whole body's " +
      format_number(detail::kUpAxisWholeBodyHeight_m) + " m";
  if (ev.up) {
    if (*ev.up != file) {
      if (raw.up_axis_stated && !whole_body) {
        warnings.push_back("up axis: " + file_says + "; the data suggests " + to_string(*ev.up) +
                           " up (" + evidence + "), but " + not_a_body + ": using " +
                           to_string(file) + " (set the up axis to override)");
        return {file, false};
      }
      warnings.push_back("up axis: " + file_says + ", but the data shows " + to_string(*ev.up) +
                         " up (" + evidence + "): using " + to_string(*ev.up) +
                         " (set the up axis to override)");
      return {*ev.up, true};
    }
    return {file, !raw.up_axis_stated};
  }
  if (ev.long_axis && *ev.long_axis != detail::axis_index(file) && raw.up_axis_stated) {
    // A long axis without a sign never overrides what the file states.
    warnings.push_back("up axis: " + file_says + "; " + evidence + ", but " + no_sign + ": using " +
                       to_string(file) + " (set the up axis to override)");
    return {file, false};
  }
  if (ev.long_axis && *ev.long_axis != detail::axis_index(file)) {
    const UpAxis guess = detail::make_up_axis(*ev.long_axis, true);
    warnings.push_back("up axis: " + file_says + ", but " + evidence + " and " + no_sign +
                       ": using " + to_string(guess) +
                       " (the sign is a guess; set the up axis to override)");
    return {guess, true};
  }
  if (!raw.up_axis_stated) {
    std::string why;
    if (ev.long_axis) {
      why = evidence + ", but " + no_sign;
    } else if (ev.frames_used == 0) {
      why = "no frame sees " + std::to_string(detail::kUpAxisMinPoints) + " points or more";
    } else {
      why = "no axis is clearly the body's longest (largest extent " + format_number(ev.long_ratio) +
            "× the next)";
    }
    warnings.push_back("up axis: " + file_says + " and the data does not show it (" + why +
                       "): assuming " + to_string(file) + " up");
  }
  return {file, false};
}

struct BodyPoints {
  std::vector<std::size_t> centre;
  std::optional<std::array<std::size_t, 2>> heading;
};

// Body centre: the options' names, else the reader's points, else the pelvis by name, else the
// centroid (with a warning). Heading pair: the options' names, else the reader's, else by name.
BodyPoints resolve_body_points(RawMotion& raw, const std::vector<std::string>& dropped,
                               const PrepareOptions& options) {
  BodyPoints body;
  const std::size_t points = raw.names.size();
  if (!options.centre_names.empty()) {
    for (const auto& n : options.centre_names) {
      body.centre.push_back(require_point(raw, dropped, n, "centre"));
    }
  } else if (!raw.centre_points.empty()) {
    body.centre = raw.centre_points;
  } else {
    body.centre = detail::centre_by_names(raw.names);
  }
  if (body.centre.empty()) {
    body.centre.resize(points);
    for (std::size_t i = 0; i < points; ++i) body.centre[i] = i;
    raw.warnings.emplace_back(
        "no body centre given or found by name (pelvis markers or joints): using the centroid of "
        "all points");
  }
  if (!options.heading_names.empty()) {
    const std::size_t l = require_point(raw, dropped, options.heading_names[0], "heading");
    const std::size_t r = require_point(raw, dropped, options.heading_names[1], "heading");
    if (l == r) throw OptionError("heading: both names are the point \"" + raw.names[l] + "\"");
    body.heading = std::array<std::size_t, 2>{l, r};
  } else if (raw.heading_pair) {
    body.heading = raw.heading_pair;
  } else {
    body.heading = detail::heading_by_names(raw.names);
  }
  return body;
}

struct GapSummary {
  std::size_t filled_gaps = 0, filled_samples = 0, left_gaps = 0, left_samples = 0;
};

GapSummary fill_all_gaps(std::vector<double>& p, std::size_t frames, std::size_t points,
                         std::size_t max_run, GapFill method) {
  GapSummary sum;
  const std::size_t stride = points * 3;
  // Which coordinates have a gap at all, in one pass in memory order: a clean capture (the usual
  // case) is not walked track by track, frame stride apart, for nothing.
  std::vector<std::uint8_t> gappy(stride, 0);
  for (std::size_t f = 0; f < frames; ++f) {
    const double* row = p.data() + f * stride;
    for (std::size_t c = 0; c < stride; ++c) {
      if (!std::isfinite(row[c])) gappy[c] = 1;
    }
  }
  for (std::size_t j = 0; j < points; ++j) {
    if (gappy[j * 3] == 0 && gappy[j * 3 + 1] == 0 && gappy[j * 3 + 2] == 0) continue;
    for (std::size_t k = 0; k < 3; ++k) {
      // Missing samples are missing in all three coordinates: the gaps are the same on each
      // axis, so count them once per point.
      const detail::GapCount c = detail::fill_gaps(p.data() + j * 3 + k, frames, stride, max_run, method);
      if (k == 0) {
        sum.filled_gaps += c.filled_gaps;
        sum.filled_samples += c.filled_samples;
        sum.left_gaps += c.left_gaps;
        sum.left_samples += c.left_samples;
      }
    }
  }
  return sum;
}

}  // namespace

UpAxis choose_up_axis(const RawMotion& raw, std::optional<UpAxis> option,
                      std::vector<std::string>& warnings) {
  PrepareOptions options;
  options.up_axis = option;
  return choose_up_axis(raw, raw.positions, metres_per(raw.unit), options, warnings).first;
}

void turn_to_y_up(RawMotion& raw, UpAxis up) noexcept {
  detail::rotate_to_y_up(raw.positions, up);
  raw.up_axis = UpAxis::y;
  raw.up_axis_stated = true;
}

Clip prepare(RawMotion raw, const PrepareOptions& options) {
  options.validate();
  check_raw(raw);
  if (options.lowpass_hz > 0.0 && options.lowpass_hz >= raw.rate_hz / 2.0) {
    std::ostringstream ss;
    ss << "lowpass_hz: must be below half the frame rate of " << raw.source << " ("
       << raw.rate_hz / 2.0 << " Hz), got " << options.lowpass_hz;
    throw OptionError(ss.str());
  }

  // Frozen runs are judged on the data exactly as stored, before any arithmetic. A frame without
  // a single finite coordinate holds no capture at all: it is missing, not frozen (consecutive
  // empty frames are bit-identical NaNs).
  std::vector<std::uint8_t> frozen =
      find_frozen_runs(raw.positions, raw.names.size() * 3, options.frozen_min_frames);
  for (std::size_t f = 0; f < raw.frames; ++f) {
    if (frozen[f] == 0) continue;
    const auto first = raw.positions.begin() + static_cast<std::ptrdiff_t>(f * raw.names.size() * 3);
    const auto last = first + static_cast<std::ptrdiff_t>(raw.names.size() * 3);
    if (std::none_of(first, last, [](double v) { return std::isfinite(v); })) frozen[f] = 0;
  }

  mark_partial_samples_missing(raw.positions);
  std::vector<std::string> dropped;
  if (options.drop_unseen) dropped = drop_unseen_points(raw);
  const std::size_t points = raw.names.size();

  Clip clip;
  clip.source_ = raw.source;
  clip.format_ = raw.format;
  clip.rate_hz_ = raw.rate_hz;
  clip.time_base_ = raw.time_base;
  if (!(clip.time_base_.nominal_rate_hz > 0.0)) clip.time_base_.nominal_rate_hz = raw.rate_hz;
  clip.frames_ = raw.frames;
  clip.markers_ = points;
  clip.audio_offset_s_ = raw.audio_offset_s;
  clip.audio_path_ = raw.audio_path;
  clip.source_unit_ = raw.unit;
  clip.source_up_axis_ = raw.up_axis;
  clip.dropped_points_ = std::move(dropped);

  std::vector<double>& pos = raw.positions;
  const double scale = metres_per(raw.unit);
  if (scale != 1.0) {
    for (double& v : pos) v *= scale;
  }
  // Short gaps filled: ⌊max_gap_s · rate⌋ missing frames at most (a hair of slack so that a
  // limit given as a whole number of frames is not lost to rounding). Before the up axis is
  // looked for, as complete frames show the body best; filling each coordinate on its own
  // commutes with the axis maps (signed permutations), so the order changes no number.
  const auto max_run = static_cast<std::size_t>(std::floor(options.max_gap_s * raw.rate_hz + 1e-9));
  const GapSummary gaps = fill_all_gaps(pos, raw.frames, points, max_run, options.gap_fill);
  clip.filled_samples_ = gaps.filled_samples;
  if (gaps.filled_gaps > 0) {
    raw.warnings.push_back(::keypose::detail::count_of(gaps.filled_gaps, "gap") + " (" +
                           ::keypose::detail::count_of(gaps.filled_samples, "sample") + ") of at most " +
                           format_number(options.max_gap_s) + " s filled (" +
                           to_string(options.gap_fill) + ")");
  }
  if (gaps.left_gaps > 0) {
    raw.warnings.push_back(
        ::keypose::detail::count_of(gaps.left_gaps, "gap") + " (" + ::keypose::detail::count_of(gaps.left_samples, "sample") +
        (gaps.left_gaps == 1 ? ") stays" : ") stay") + " missing: " +
        (options.gap_fill == GapFill::none
             ? std::string("gap filling is off")
             : "longer than " + format_number(options.max_gap_s) + " s or at an end of the take"));
  }

  const auto [up, detected] = choose_up_axis(raw, pos, 1.0, options, raw.warnings);
  clip.up_axis_ = up;
  clip.up_axis_detected_ = detected;
  detail::rotate_to_y_up(pos, up);

  if (options.lowpass_hz > 0.0) {
    const detail::Biquad section = detail::zero_phase_lowpass_section(options.lowpass_hz, raw.rate_hz);
    const std::size_t pad = detail::lowpass_padding(options.lowpass_hz, raw.rate_hz);
    std::vector<double> scratch;
    for (std::size_t c = 0; c < points * 3; ++c) {
      detail::filter_track(section, pos.data() + c, raw.frames, points * 3, pad, scratch);
    }
  }

  BodyPoints body = resolve_body_points(raw, clip.dropped_points_, options);
  clip.centre_markers_ = std::move(body.centre);
  clip.heading_pair_ = body.heading;

  // The reader's own flags (a stream frozen on its own) count by the same rule: a run of at least
  // frozen_min_frames flagged frames (the reader flags every frame of a run, the first included).
  std::vector<std::uint8_t> reader_frozen(clip.frames_, 0);
  if (!raw.reader_frozen.empty() && options.frozen_min_frames != 0) {
    for (std::size_t f = 0; f < clip.frames_;) {
      if (raw.reader_frozen[f] == 0) {
        ++f;
        continue;
      }
      std::size_t end = f;
      while (end < clip.frames_ && raw.reader_frozen[end] != 0) ++end;
      if (end - f >= options.frozen_min_frames) std::fill(reader_frozen.begin() + static_cast<std::ptrdiff_t>(f),
                                                          reader_frozen.begin() + static_cast<std::ptrdiff_t>(end), 1);
      f = end;
    }
  }
  clip.status_.assign(clip.frames_, FrameStatus::valid);
  std::size_t frozen_count = 0, missing_count = 0;
  for (std::size_t f = 0; f < clip.frames_; ++f) {
    const bool reader_says = reader_frozen[f] != 0;
    if (frozen[f] != 0 || reader_says) {
      clip.status_[f] = FrameStatus::frozen;
      ++frozen_count;
      continue;
    }
    const double* p = pos.data() + f * points * 3;
    for (std::size_t k = 0; k < points * 3; ++k) {
      if (!std::isfinite(p[k])) {
        clip.status_[f] = FrameStatus::missing;
        ++missing_count;
        break;
      }
    }
  }
  clip.valid_frames_ = clip.frames_ - frozen_count - missing_count;
  if (frozen_count > 0) {
    raw.warnings.push_back(::keypose::detail::count_of(frozen_count, "frame") + (frozen_count == 1 ? " is" : " are") +
                           " part of frozen (bit-identical) runs and not used");
  }
  if (missing_count > 0) {
    raw.warnings.push_back(::keypose::detail::count_of(missing_count, "frame") + (missing_count == 1 ? " has" : " have") +
                           " missing coordinates and " + (missing_count == 1 ? "is" : "are") + " not used");
  }
  clip.positions_m_ = std::move(pos);
  clip.names_ = std::move(raw.names);
  clip.bones_ = std::move(raw.bones);
  clip.warnings_ = std::move(raw.warnings);
  return clip;
}

}  // namespace keypose::motion
