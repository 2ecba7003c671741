#include "keypose/io/trc.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::io {

namespace {

namespace fs = std::filesystem;
using keypose::detail::shortest;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxCount = 1e15;   // a header count beyond this is not a count
constexpr const char* kAxisLabel[] = {"X", "Y", "Z"};

// The lines of a text, LF or CRLF (a lone trailing CR is dropped), numbered from 1. A UTF-8
// byte-order mark at the start is skipped.
class TextLines {
 public:
  explicit TextLines(std::string_view text) : text_(text) {
    if (text_.starts_with("\xEF\xBB\xBF")) text_.remove_prefix(3);
  }
  // The next line, or false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++number_;
    return true;
  }
  // Number of the line last returned (0 before the first).
  std::size_t number() const noexcept { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

// Spaces and tabs trimmed from both ends.
std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Fields between `sep` characters (an empty line gives one empty field).
std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = line.find(sep, start);
    if (at == std::string_view::npos) {
      out.push_back(line.substr(start));
      return out;
    }
    out.push_back(line.substr(start, at - start));
    start = at + 1;
  }
}

// Parses a whole field (spaces around it allowed, a leading '+' too) as a double. "nan" (any
// case, as some writers print a gap) parses as NaN; anything else but a number fails.
bool parse_number(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  if (iequals(s, "nan")) {
    out = kNaN;
    return true;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// A field quoted for a message, cut at 40 characters.
std::string shown(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "\"";
  out.append(s.substr(0, kMax));
  if (s.size() > kMax) out += "…";
  out += "\"";
  return out;
}

// A count (≤ 1e15, whole) as digits.
std::string count_text(double v) { return std::to_string(static_cast<unsigned long long>(v)); }


[[noreturn]] void fail_line(const std::string& path, std::size_t line, const std::string& what) {
  throw InputError(path + ": line " + std::to_string(line) + ": " + what);
}

// Fields of a header line, trimmed, without the empty ones that pad its end.
std::vector<std::string_view> header_fields(std::string_view line) {
  std::vector<std::string_view> f = split(line, '\t');
  for (auto& s : f) s = trim(s);
  while (!f.empty() && f.back().empty()) f.pop_back();
  return f;
}

// Fields of the keys or the values line: header_fields, and a field holding spaces split at
// them too (a line written with spaces, or a tab missing between two keys). A blank field stays
// one blank field: it is an absent value, or padding.
std::vector<std::string_view> header_tokens(std::string_view line) {
  std::vector<std::string_view> out;
  for (const std::string_view field : header_fields(line)) {
    if (field.find(' ') == std::string_view::npos) {
      out.push_back(field);
      continue;
    }
    for (const std::string_view t : split(field, ' ')) {
      if (!t.empty()) out.push_back(t);
    }
  }
  return out;
}

// The PathFileType line's parts: the keyword, then any run of spaces and tabs before each of the
// version and the coordinates ("PathFileType  4\t(X/Y/Z)" as OpenSim's tools write it), then
// the name up to the next tab (a Windows path holds spaces). Nullopt when the line does not start
// with the keyword.
struct PathFileTypeLine {
  std::string_view version, coordinates, name;
};
std::optional<PathFileTypeLine> path_file_type(std::string_view line) {
  constexpr std::string_view kKeyword = "PathFileType";
  line = trim(line);
  if (line.size() < kKeyword.size() || !iequals(line.substr(0, kKeyword.size()), kKeyword))
    return std::nullopt;
  line.remove_prefix(kKeyword.size());
  if (!line.empty() && line.front() != ' ' && line.front() != '\t')
    return std::nullopt;  // "PathFileTypes"
  const auto word = [&line]() {
    const auto b = line.find_first_not_of(" \t");
    if (b == std::string_view::npos) {
      line = {};
      return std::string_view{};
    }
    line.remove_prefix(b);
    const auto e = line.find_first_of(" \t");
    const std::string_view w = line.substr(0, e);
    line.remove_prefix(e == std::string_view::npos ? line.size() : e);
    return w;
  };
  PathFileTypeLine out;
  out.version = word();
  out.coordinates = word();
  const auto b = line.find_first_not_of(" \t");
  if (b != std::string_view::npos) out.name = trim(line.substr(b, line.find('\t', b) - b));
  return out;
}

std::optional<motion::LengthUnit> parse_unit(std::string_view u) {
  for (const char* m : {"m", "meter", "meters", "metre", "metres"}) {
    if (iequals(u, m)) return motion::LengthUnit::metre;
  }
  for (const char* m : {"cm", "centimeter", "centimeters", "centimetre", "centimetres"}) {
    if (iequals(u, m)) return motion::LengthUnit::centimetre;
  }
  for (const char* m : {"mm", "millimeter", "millimeters", "millimetre", "millimetres"}) {
    if (iequals(u, m)) return motion::LengthUnit::millimetre;
  }
  return std::nullopt;
}

// Names made unique: a repeated name gets "_2", "_3", … (with a warning), so that every point
// can be found by its name.
void make_names_unique(std::vector<std::string>& names, std::vector<std::string>& warnings) {
  std::unordered_map<std::string, std::size_t> count;
  for (const auto& n : names) ++count[n];
  std::vector<std::string> repeated;
  std::unordered_map<std::string, std::size_t> used;
  for (auto& n : names) {
    if (count[n] < 2) continue;
    const std::size_t k = ++used[n];
    if (k == 1) {
      repeated.push_back(n);
      continue;
    }
    std::string candidate;
    std::size_t suffix = k;
    do {
      candidate = n + "_" + std::to_string(suffix++);
    } while (count.contains(candidate));
    count[candidate] = 1;
    n = candidate;
  }
  if (!repeated.empty()) {
    std::string list;
    for (const auto& r : repeated) list += (list.empty() ? "" : ", ") + r;
    warnings.push_back("marker names are repeated (" + list +
                       "): later ones get a suffix _2, _3, …");
  }
}

// Points that are exactly (0, 0, 0) in every frame that has them: a dead marker some systems
// write instead of leaving it empty.
std::vector<std::size_t> dead_points(const motion::RawMotion& raw) {
  const std::size_t points = raw.names.size();
  std::vector<std::size_t> dead;
  for (std::size_t j = 0; j < points; ++j) {
    bool any_zero = false, alive = false;
    for (std::size_t f = 0; f < raw.frames && !alive; ++f) {
      const double* p = raw.positions.data() + (f * points + j) * 3;
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
      if (p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0) {
        any_zero = true;
      } else {
        alive = true;
      }
    }
    if (any_zero && !alive) dead.push_back(j);
  }
  return dead;
}

std::string names_of(const motion::RawMotion& raw, const std::vector<std::size_t>& points) {
  std::string list;
  for (const std::size_t j : points) list += (list.empty() ? "" : ", ") + raw.names[j];
  return list;
}

// Dead markers become gaps.
void clear_dead_markers(motion::RawMotion& raw) {
  const std::size_t points = raw.names.size();
  const std::vector<std::size_t> dead = dead_points(raw);
  for (const std::size_t j : dead) {
    for (std::size_t f = 0; f < raw.frames; ++f) {
      double* p = raw.positions.data() + (f * points + j) * 3;
      p[0] = p[1] = p[2] = kNaN;
    }
  }
  if (!dead.empty()) {
    raw.warnings.push_back(std::to_string(dead.size()) +
                           " markers are 0, 0, 0 in every frame (dead), read as missing: " + names_of(raw, dead));
  }
}

// A header count (NumFrames, NumMarkers): a non-negative whole number, or absent.
std::optional<double> header_count(const std::string& path, std::size_t line, std::string_view key,
                                   std::string_view value) {
  if (value.empty()) return std::nullopt;
  double v = 0.0;
  if (!parse_number(value, v) || !(v >= 0.0) || v != std::floor(v) || v > kMaxCount) {
    fail_line(path, line,
              std::string(key) + ": expected a whole number ≥ 0, found " + shown(value));
  }
  return v;
}

class TrcReader {
 public:
  TrcReader(std::string path, std::string_view text) : path_(std::move(path)), lines_(text) {}

  motion::RawMotion read() {
    raw_.source = path_;
    raw_.format = "trc";
    raw_.up_axis = motion::UpAxis::y;  // OpenSim's convention; the file cannot say
    raw_.up_axis_stated = false;
    read_header();
    read_data();
    finish();
    return std::move(raw_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { fail_line(path_, lines_.number(), what); }

  std::string_view require_line(const char* expected) {
    std::string_view line;
    if (!lines_.next(line)) {
      if (lines_.number() == 0) throw InputError(path_ + ": the file is empty, expected a TRC header");
      fail_line(path_, lines_.number() + 1,
                std::string("the file ends in its header (truncated?): expected ") + expected);
    }
    return line;
  }

  void read_header() {
    std::string_view line = require_line("the PathFileType line");
    if (const auto first = path_file_type(line)) {
      if (!first->version.empty())
        raw_.facts.emplace_back("PathFileType", std::string(first->version));
      if (!first->coordinates.empty()) {
        raw_.facts.emplace_back("PathFileType_coordinates", std::string(first->coordinates));
      }
      if (!first->name.empty())
        raw_.facts.emplace_back("PathFileType_name", std::string(first->name));
      line = require_line(
          "the header keys line (DataRate, CameraRate, NumFrames, NumMarkers, Units, …)");
    }
    std::vector<std::string_view> f = header_tokens(line);
    const bool keys_line = std::any_of(f.begin(), f.end(), [](std::string_view k) {
      return iequals(k, "DataRate") || iequals(k, "CameraRate");
    });
    if (!keys_line) {
      fail(std::string("expected a TRC header: the PathFileType line or the keys line (DataRate, "
                       "CameraRate, NumFrames, NumMarkers, Units, …), found ") +
           shown(trim(line)));
    }
    const std::size_t keys_line_no = lines_.number();

    line = require_line("the header values line under DataRate, CameraRate, …");
    const std::size_t values_line_no = lines_.number();
    const std::vector<std::string_view> values = header_tokens(line);
    if (!values.empty() && iequals(values[0], "Frame#")) {
      fail("expected the header values under the keys of line " + std::to_string(keys_line_no) +
           ", found the marker names line");
    }
    std::optional<double> data_rate, camera_rate, num_frames, num_markers;
    bool units_given = false;
    for (const auto& pair : pair_keys(f, values, keys_line_no)) {
      const std::string_view key = pair.first;
      const std::string_view value = pair.second;
      raw_.facts.emplace_back(std::string(key), std::string(value));
      auto rate = [&]() -> std::optional<double> {
        if (value.empty()) return std::nullopt;
        double v = 0.0;
        if (!parse_number(value, v) || !(v > 0.0) || v > motion::kMaxFrameRateHz) {
          fail(std::string(key) + ": expected a positive number of frames per second, found " +
               shown(value));
        }
        return v;
      };
      if (iequals(key, "DataRate")) {
        data_rate = rate();
      } else if (iequals(key, "CameraRate")) {
        camera_rate = rate();
      } else if (iequals(key, "NumFrames")) {
        num_frames = header_count(path_, values_line_no, key, value);
      } else if (iequals(key, "NumMarkers")) {
        num_markers = header_count(path_, values_line_no, key, value);
      } else if (iequals(key, "Units")) {
        if (value.empty()) continue;
        const auto unit = parse_unit(value);
        if (!unit) {
          fail("Units: expected mm, cm or m, found " + shown(value) +
               " (spelt out is read too: millimeters, metres, …)");
        }
        raw_.unit = *unit;
        units_given = true;
      }
    }
    if (data_rate) {
      raw_.rate_hz = *data_rate;
    } else if (camera_rate) {
      raw_.rate_hz = *camera_rate;
      raw_.warnings.emplace_back("no DataRate in the header: using CameraRate");
    } else {
      fail("the header gives no DataRate (nor CameraRate): the frame rate is unknown");
    }
    if (!units_given) {
      raw_.unit = motion::LengthUnit::millimetre;
      raw_.unit_stated = false;
      raw_.warnings.emplace_back("no Units in the header: assuming mm");
    }
    claimed_frames_ = num_frames;
    claimed_markers_ = num_markers;

    read_names(require_line("the marker names line (Frame#, Time, names)"));

    // The coordinate labels line (X1 Y1 Z1 …) is optional: some writers go straight to data.
    line = require_line("the X1 Y1 Z1 line or the data");
    const std::vector<std::string_view> labels = header_fields(line);
    const bool is_labels = std::any_of(labels.begin(), labels.end(), [](std::string_view s) {
      return s.size() >= 2 && (s[0] == 'X' || s[0] == 'x') &&
             std::isdigit(static_cast<unsigned char>(s[1])) != 0;
    });
    if (is_labels) {
      const auto count = static_cast<std::size_t>(
          std::count_if(labels.begin(), labels.end(), [](std::string_view s) { return !s.empty(); }));
      if (count != raw_.names.size() * 3) {
        raw_.warnings.push_back("the coordinate labels line (line " + std::to_string(lines_.number()) +
                                ") labels " + std::to_string(count) + " columns, the names line " +
                                std::to_string(raw_.names.size()) + " markers × 3");
      }
    } else {
      pending_ = line;
    }
  }

  // The keys line's keys with the values line's values. Positionally when every value sits
  // under a key: the usual layout, where a blank value is an absent one (NumFrames left empty)
  // and blank fields between keys are padding with blank values under them. Else, when both
  // lines hold as many non-blank fields, in order: OpenSim's reading, which takes runs of tabs
  // as one separator, so the two lines' runs need not line up. Else the file is refused: no
  // pairing explains it.
  std::vector<std::pair<std::string_view, std::string_view>> pair_keys(
      const std::vector<std::string_view>& keys, const std::vector<std::string_view>& values,
      std::size_t keys_line_no) const {
    std::vector<std::pair<std::string_view, std::string_view>> out;
    std::optional<std::size_t> stray;  // a value under no key, by position
    for (std::size_t i = 0; i < values.size() && !stray; ++i) {
      if (!values[i].empty() && (i >= keys.size() || keys[i].empty())) stray = i;
    }
    if (!stray) {
      for (std::size_t i = 0; i < keys.size(); ++i) {
        if (!keys[i].empty())
          out.emplace_back(keys[i], i < values.size() ? values[i] : std::string_view{});
      }
      return out;
    }
    std::vector<std::string_view> k, v;
    std::copy_if(keys.begin(), keys.end(), std::back_inserter(k),
                 [](std::string_view s) { return !s.empty(); });
    std::copy_if(values.begin(), values.end(), std::back_inserter(v),
                 [](std::string_view s) { return !s.empty(); });
    if (k.size() != v.size()) {
      fail("the values do not line up with the keys of line " + std::to_string(keys_line_no) +
           ": " + std::to_string(v.size()) + " values for " + std::to_string(k.size()) +
           " keys, and the value " + shown(values[*stray]) + " (field " +
           std::to_string(*stray + 1) + ") sits under " +
           (*stray < keys.size() ? "a blank field of the keys line" : "no key"));
    }
    for (std::size_t i = 0; i < k.size(); ++i) out.emplace_back(k[i], v[i]);
    return out;
  }

  void read_names(std::string_view line) {
    const std::vector<std::string_view> f = split(line, '\t');
    if (f.size() < 2 || !iequals(trim(f[0]), "Frame#") || !iequals(trim(f[1]), "Time")) {
      fail("expected the marker names line \"Frame#<TAB>Time<TAB>name<TAB><TAB><TAB>name…\", found " +
           shown(trim(line)));
    }
    // Names sit at columns 2, 5, 8, … (three tabs apart, over their x, y, z), or one tab apart.
    bool on_triples = true;
    std::size_t last = 0;
    for (std::size_t j = 2; j < f.size(); ++j) {
      if (trim(f[j]).empty()) continue;
      last = j;
      if ((j - 2) % 3 != 0) on_triples = false;
    }
    if (last == 0) fail("the marker names line names no marker");
    std::size_t unnamed = 0;
    if (on_triples) {
      for (std::size_t j = 2; j <= last; j += 3) {
        const std::string_view n = trim(f[j]);
        if (n.empty()) {
          ++unnamed;
          raw_.names.push_back("M" + std::to_string((j - 2) / 3 + 1));
        } else {
          raw_.names.emplace_back(n);
        }
      }
    } else {
      for (std::size_t j = 2; j < f.size(); ++j) {
        if (!trim(f[j]).empty()) raw_.names.emplace_back(trim(f[j]));
      }
    }
    if (unnamed > 0) {
      raw_.warnings.push_back(std::to_string(unnamed) +
                              " markers have no name on the names line: named M<column>");
    }
    make_names_unique(raw_.names, raw_.warnings);
  }

  void read_row(std::string_view line) {
    const std::vector<std::string_view> f = split(line, '\t');
    const std::size_t n = raw_.names.size();
    if (f.size() < 2) {
      fail("expected Frame#, Time and the coordinates, separated by tabs, found " + shown(trim(line)));
    }
    double frame_no = 0.0, time = 0.0;
    if (!parse_number(f[0], frame_no) || !std::isfinite(frame_no) ||
        frame_no != std::floor(frame_no) || std::abs(frame_no) > kMaxCount) {
      fail("Frame#: expected a whole number, found " + shown(trim(f[0])));
    }
    if (!parse_number(f[1], time) || !std::isfinite(time)) {
      fail("Time: expected a number of seconds, found " + shown(trim(f[1])));
    }
    if (raw_.frames == 0) {
      first_frame_no_ = frame_no;
    } else if (frame_no != last_frame_no_ + 1.0 && !frame_jump_) {
      frame_jump_ = "data line " + std::to_string(raw_.frames + 1) + " (line " +
                    std::to_string(lines_.number()) + ") has Frame# " + shortest(frame_no) +
                    " after " + shortest(last_frame_no_);
    }
    last_frame_no_ = frame_no;
    std::size_t extra = 0;
    for (std::size_t j = 2 + 3 * n; j < f.size(); ++j) {
      if (!trim(f[j]).empty()) ++extra;
    }
    if (extra > 0) {
      fail("holds " + std::to_string(f.size() - 2 - count_trailing_empty(f)) +
           " coordinate columns, but the names line names " + std::to_string(n) + " markers (" +
           std::to_string(3 * n) + " columns)");
    }
    if (f.size() < 2 + 3 * n) ++short_rows_;
    for (std::size_t m = 0; m < n; ++m) {
      for (std::size_t c = 0; c < 3; ++c) {
        const std::size_t j = 2 + 3 * m + c;
        const std::string_view field = j < f.size() ? trim(f[j]) : std::string_view{};
        double v = kNaN;
        if (!field.empty()) {
          if (!parse_number(field, v) || std::isinf(v)) {
            fail(raw_.names[m] + " " + kAxisLabel[c] + " (column " + std::to_string(j + 1) +
                 "): expected a number or an empty field, found " + shown(field));
          }
        }
        raw_.positions.push_back(v);
      }
    }
    times_.push_back(time);
    ++raw_.frames;
  }

  static std::size_t count_trailing_empty(const std::vector<std::string_view>& f) {
    std::size_t k = 0;
    for (auto it = f.rbegin(); it != f.rend() && trim(*it).empty(); ++it) ++k;
    return k;
  }

  void read_data() {
    if (pending_) {
      if (!trim(*pending_).empty()) read_row(*pending_);
      pending_.reset();
    }
    std::string_view line;
    while (lines_.next(line)) {
      if (trim(line).empty()) continue;
      read_row(line);
    }
    if (raw_.frames == 0) {
      fail_line(path_, lines_.number(), "the file holds no data lines after its header");
    }
  }

  void finish() {
    if (claimed_frames_ && *claimed_frames_ != static_cast<double>(raw_.frames)) {
      raw_.warnings.push_back("the header says NumFrames " + count_text(*claimed_frames_) +
                              ", but the file holds " + std::to_string(raw_.frames) +
                              " data lines: the lines win");
    }
    if (claimed_markers_ && *claimed_markers_ != static_cast<double>(raw_.names.size())) {
      raw_.warnings.push_back("the header says NumMarkers " + count_text(*claimed_markers_) +
                              ", but the names line names " + std::to_string(raw_.names.size()) +
                              ": the names win");
    }
    if (short_rows_ > 0) {
      raw_.warnings.push_back(std::to_string(short_rows_) +
                              " data lines end before the last marker: the rest read as missing");
    }
    if (frame_jump_) {
      raw_.warnings.push_back("Frame# does not count up by one: " + *frame_jump_ +
                              "; the lines are read in the file's order, at the rate");
    }
    raw_.first_time_s = times_.front();
    raw_.facts.emplace_back("first_frame_number", shortest(first_frame_no_));
    // The time column is often rounded to 3 decimals: allow that, or a quarter frame.
    const double tolerance = std::max(0.25 / raw_.rate_hz, 0.0005);
    for (std::size_t i = 0; i < times_.size(); ++i) {
      const double expected = raw_.first_time_s + static_cast<double>(i) / raw_.rate_hz;
      if (std::abs(times_[i] - expected) > tolerance + 1e-9 * (1.0 + std::abs(expected))) {
        raw_.warnings.push_back("the time column disagrees with the rate of " +
                                shortest(raw_.rate_hz) + " Hz at data line " +
                                std::to_string(i + 1) + " (time " + shortest(times_[i]) +
                                " s, expected " + shortest(expected) +
                                " s): the rate wins");
        break;
      }
    }
    clear_dead_markers(raw_);
  }

  std::string path_;
  TextLines lines_;
  motion::RawMotion raw_;
  std::optional<double> claimed_frames_, claimed_markers_;
  std::optional<std::string_view> pending_;
  std::vector<double> times_;
  double first_frame_no_ = 1.0;
  double last_frame_no_ = 0.0;
  std::optional<std::string> frame_jump_;  // the first line whose Frame# is not the last + 1
  std::size_t short_rows_ = 0;
};

// What every writer checks first: a motion it can write whole.
void check_writable(const std::string& path, const motion::RawMotion& m) {
  auto fail = [&](const std::string& what) { throw InputError(path + ": cannot write: " + what); };
  if (!(m.rate_hz > 0.0) || !std::isfinite(m.rate_hz)) fail("the frame rate is not a positive number");
  if (m.frames == 0) fail("the motion holds no frames");
  if (m.names.empty()) fail("the motion holds no points");
  if (m.positions.size() != m.frames * m.names.size() * 3) {
    fail("the motion holds " + std::to_string(m.positions.size()) + " coordinates, not frames × points × 3");
  }
  if (!std::isfinite(m.first_time_s)) fail("the time of the first frame is not finite");
}

void append_coordinate(std::string& out, double v) {
  out += shortest(v);  // "" for a gap
}

double frame_time(const motion::RawMotion& m, std::size_t i) {
  return m.first_time_s + static_cast<double>(i) / m.rate_hz;
}

// RFC 4180: a field holding a comma, a quote or a line break is quoted, its quotes doubled.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

// Fields of a CSV line; quoted fields may hold commas and doubled quotes (not line breaks).
std::vector<std::string> csv_fields(const std::string& path, std::size_t line_no, std::string_view line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"' && trim(field).empty() && !was_quoted) {
      field.clear();
      quoted = was_quoted = true;
    } else if (c == ',') {
      out.push_back(std::move(field));
      field.clear();
      was_quoted = false;
    } else {
      field += c;
    }
  }
  if (quoted) fail_line(path, line_no, "a quoted field is not closed");
  out.push_back(std::move(field));
  return out;
}

// The unit of a file that does not say, from the size of the body: the median over frames of the
// largest extent of the points. A person is 1–2.2 m tall: below 20 units it is metres, below 600
// centimetres, else millimetres (the limits sit between the ranges, a factor ~10 from each).
motion::LengthUnit guess_unit(const motion::RawMotion& m, std::string& why) {
  const std::size_t points = m.names.size();
  std::vector<double> sizes;
  for (std::size_t f = 0; f < m.frames; ++f) {
    double lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
    std::size_t seen = 0;
    for (std::size_t j = 0; j < points; ++j) {
      const double* p = m.positions.data() + (f * points + j) * 3;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
      ++seen;
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], p[k]);
        hi[k] = std::max(hi[k], p[k]);
      }
    }
    if (seen >= 2) sizes.push_back(std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}));
  }
  if (sizes.empty()) {
    why = "no frame sees two points";
    return motion::LengthUnit::metre;
  }
  std::nth_element(sizes.begin(), sizes.begin() + static_cast<std::ptrdiff_t>(sizes.size() / 2), sizes.end());
  const double size = sizes[sizes.size() / 2];
  why = "the body spans " + shortest(std::round(size * 1000.0) / 1000.0) + " units";
  if (size < 20.0) return motion::LengthUnit::metre;
  if (size < 600.0) return motion::LengthUnit::centimetre;
  return motion::LengthUnit::millimetre;
}

// The unit of the last decimal a time column is printed with (0.001 for "9.983"), 0 when it is
// printed in full (an exponent, or more than nine decimals: no rounding to allow for).
double time_resolution(int decimals) {
  return decimals < 0 || decimals > 9 ? 0.0 : std::pow(10.0, -decimals);
}

// The rate of a time column: a round rate (a whole number of Hz, NTSC's n / 1.001, or two
// decimals) when every time is that rate's up to the column's rounding (`resolution`: the unit of
// its last decimal; the difference of two rounded times is off by at most one unit), else
// (n − 1) / (t_last − t_first), snapped to six decimals when it is one up to rounding.
double rate_from_times(const std::vector<double>& t, double resolution) {
  const double rate = static_cast<double>(t.size() - 1) / (t.back() - t.front());
  if (resolution > 0.0 && std::isfinite(rate) && rate > 0.0) {
    const auto explains = [&](double r) {
      if (!(r > 0.0) || std::abs(r - rate) > 0.01 * rate) return false;
      for (std::size_t i = 0; i < t.size(); ++i) {
        const double expected = t.front() + static_cast<double>(i) / r;
        if (std::abs(t[i] - expected) > resolution * (1.0 + 1e-6) + 1e-9 * std::abs(expected)) return false;
      }
      return true;
    };
    for (const double r : {std::round(rate), std::round(rate * 1.001) / 1.001, std::round(rate * 100.0) / 100.0}) {
      if (explains(r)) return r;
    }
  }
  const double snapped = std::round(rate * 1e6) / 1e6;
  return std::abs(snapped - rate) <= 1e-9 * rate ? snapped : rate;
}

}  // namespace

motion::RawMotion read_trc(const std::string& path) {
  const std::string text = keypose::detail::read_file(path, keypose::detail::kMotionFileLimit);
  return TrcReader(path, text).read();
}

std::vector<std::string> write_trc(const std::string& path, const motion::RawMotion& m) {
  check_writable(path, m);
  for (const auto& n : m.names) {
    if (n.find_first_of("\t\r\n") != std::string::npos || trim(n).empty()) {
      throw InputError(path + ": cannot write: TRC cannot store the marker name " + shown(n) +
                       " (empty, or holding a tab or a line break)");
    }
  }
  const std::size_t points = m.names.size();
  const std::string rate = shortest(m.rate_hz);
  std::string out;
  out.reserve(m.positions.size() * 12 + 1024);
  out += "PathFileType\t4\t(X/Y/Z)\t" + fs::path(path).filename().string() + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  out += rate + "\t" + rate + "\t" + std::to_string(m.frames) + "\t" + std::to_string(points) + "\t" +
         motion::to_string(m.unit) + "\t" + rate + "\t1\t" + std::to_string(m.frames) + "\n";
  out += "Frame#\tTime";
  for (std::size_t j = 0; j < points; ++j) out += "\t" + m.names[j] + (j + 1 < points ? "\t\t" : "");
  out += "\n\t";
  for (std::size_t j = 1; j <= points; ++j) {
    const std::string k = std::to_string(j);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (std::size_t f = 0; f < m.frames; ++f) {
    out += std::to_string(f + 1);
    out += '\t';
    out += shortest(frame_time(m, f));
    const double* p = m.positions.data() + f * points * 3;
    for (std::size_t k = 0; k < points * 3; ++k) {
      out += '\t';
      append_coordinate(out, p[k]);
    }
    out += '\n';
  }
  keypose::detail::write_file_atomically(path, out);
  std::vector<std::string> warnings;
  const std::vector<std::size_t> dead = dead_points(m);
  if (!dead.empty()) {
    warnings.push_back(path + ": " + std::to_string(dead.size()) +
                       " points are 0, 0, 0 in every frame, written so; TRC readers take that for a "
                       "dead marker and read them as missing: " + names_of(m, dead));
  }
  return warnings;
}

void write_csv(const std::string& path, const motion::RawMotion& m) {
  check_writable(path, m);
  const std::size_t points = m.names.size();
  std::string out;
  out.reserve(m.positions.size() * 12 + 1024);
  out += "time_s";
  const std::string unit = std::string("_") + motion::to_string(m.unit);
  for (const auto& n : m.names) {
    for (const char* axis : {"_x", "_y", "_z"}) out += "," + csv_field(n + axis + unit);
  }
  out += '\n';
  for (std::size_t f = 0; f < m.frames; ++f) {
    out += shortest(frame_time(m, f));
    const double* p = m.positions.data() + f * points * 3;
    for (std::size_t k = 0; k < points * 3; ++k) {
      out += ',';
      append_coordinate(out, p[k]);
    }
    out += '\n';
  }
  keypose::detail::write_file_atomically(path, out);
}

motion::RawMotion read_csv(const std::string& path, double rate_hz) {
  const std::string text = keypose::detail::read_file(path, keypose::detail::kMotionFileLimit);
  TextLines lines(text);
  std::string_view line;
  if (!lines.next(line)) throw InputError(path + ": the file is empty, expected a CSV header");
  const std::vector<std::string> header = csv_fields(path, 1, line);
  auto fail_header = [&](const std::string& what) { fail_line(path, 1, what); };
  if (trim(header[0]) != "time_s") {
    fail_header("expected the header \"time_s,<name>_x_<unit>,<name>_y_<unit>,<name>_z_<unit>,…\", found " +
                shown(line));
  }
  if (header.size() < 4 || (header.size() - 1) % 3 != 0) {
    fail_header("expected time_s then three columns per marker, found " +
                std::to_string(header.size()) + " columns");
  }
  motion::RawMotion raw;
  raw.source = path;
  raw.format = "csv";
  raw.up_axis = motion::UpAxis::y;
  raw.up_axis_stated = false;
  // The unit, when the columns carry it (write_csv's "<name>_x_mm"); the first triple decides and
  // every other must agree. Without it ("<name>_x"), the unit is guessed below.
  std::string suffix;  // "" or "_mm", "_cm", "_m"
  for (const motion::LengthUnit u : {motion::LengthUnit::millimetre, motion::LengthUnit::centimetre,
                                     motion::LengthUnit::metre}) {
    const std::string tail = std::string("_") + motion::to_string(u);
    const std::string& x = header[1];
    if (x.size() > tail.size() + 2 && x.ends_with("_x" + tail) &&
        header[2] == x.substr(0, x.size() - tail.size() - 2) + "_y" + tail) {
      suffix = tail;
      raw.unit = u;
      break;
    }
  }
  for (std::size_t j = 1; j + 2 < header.size(); j += 3) {
    const std::string& x = header[j];
    const std::string x_tail = "_x" + suffix;
    if (x.size() <= x_tail.size() || !x.ends_with(x_tail)) {
      fail_header("column " + std::to_string(j + 1) + ": expected <name>" + x_tail + " (as column 2), found " +
                  shown(x));
    }
    const std::string name = x.substr(0, x.size() - x_tail.size());
    for (std::size_t c = 1; c < 3; ++c) {
      const std::string expected = name + (c == 1 ? "_y" : "_z") + suffix;
      if (header[j + c] != expected) {
        fail_header("column " + std::to_string(j + c + 1) + ": expected " + shown(expected) +
                    ", found " + shown(header[j + c]));
      }
    }
    raw.names.push_back(name);
  }
  std::vector<double> times;
  int time_decimals = 0;  // the most decimals a time is printed with (-1: an exponent: exact)
  while (lines.next(line)) {
    if (trim(line).empty()) continue;
    const std::vector<std::string> f = csv_fields(path, lines.number(), line);
    if (f.size() != header.size()) {
      fail_line(path, lines.number(),
                "holds " + std::to_string(f.size()) + " fields, the header " + std::to_string(header.size()));
    }
    double t = 0.0;
    if (!parse_number(f[0], t) || !std::isfinite(t)) {
      fail_line(path, lines.number(), "time_s: expected a number of seconds, found " + shown(f[0]));
    }
    if (!times.empty() && !(t > times.back())) {
      fail_line(path, lines.number(), "time_s must increase from line to line, found " + shown(f[0]) +
                                          " after " + shortest(times.back()));
    }
    times.push_back(t);
    if (time_decimals >= 0) {
      const std::string_view field = trim(f[0]);
      if (field.find_first_of("eE") != std::string_view::npos) {
        time_decimals = -1;
      } else if (const auto dot = field.find('.'); dot != std::string_view::npos) {
        time_decimals = std::max(time_decimals, static_cast<int>(field.size() - dot - 1));
      }
    }
    for (std::size_t j = 1; j < f.size(); ++j) {
      double v = kNaN;
      if (!trim(f[j]).empty() && (!parse_number(f[j], v) || std::isinf(v))) {
        fail_line(path, lines.number(), header[j] + " (column " + std::to_string(j + 1) +
                                            "): expected a number or an empty field, found " + shown(f[j]));
      }
      raw.positions.push_back(v);
    }
    ++raw.frames;
  }
  if (raw.frames == 0) fail_line(path, lines.number(), "the file holds no rows after its header");
  raw.first_time_s = times.front();
  if (rate_hz > 0.0) {
    raw.rate_hz = rate_hz;
  } else if (times.size() >= 2) {
    raw.rate_hz = rate_from_times(times, time_resolution(time_decimals));
  } else {
    throw InputError(path + ": one row only: the frame rate cannot be told from the time column; "
                            "give the rate");
  }
  if (!(raw.rate_hz > 0.0 && raw.rate_hz <= motion::kMaxFrameRateHz)) {
    throw InputError(path + ": time_s: " + std::to_string(times.size()) + " rows from " +
                     shortest(times.front()) + " s to " + shortest(times.back()) +
                     " s make a frame rate of " +
                     (std::isfinite(raw.rate_hz) ? shortest(raw.rate_hz) : std::string("∞")) +
                     " Hz, outside (0, " + shortest(motion::kMaxFrameRateHz) +
                     "] Hz (is the column in seconds?)");
  }
  // Evenly sampled up to the column's rounding (the first time is rounded too: twice half a unit
  // of its last decimal), or a microsecond.
  const double slack = std::max(1e-6, time_resolution(time_decimals));
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double expected = raw.first_time_s + static_cast<double>(i) / raw.rate_hz;
    if (std::abs(times[i] - expected) > slack + 1e-9 * std::abs(expected)) {
      raw.warnings.push_back("the time column is not sampled at " + shortest(raw.rate_hz) +
                             " Hz (row " + std::to_string(i + 1) + ": " + shortest(times[i]) +
                             " s, expected " + shortest(expected) + " s): frames are taken as evenly spaced");
      break;
    }
  }
  if (suffix.empty()) {
    std::string why;
    raw.unit = guess_unit(raw, why);
    raw.unit_stated = false;
    raw.warnings.push_back(std::string("the CSV columns do not name a unit (<name>_x_mm …): ") +
                           motion::to_string(raw.unit) + " guessed (" + why + ")");
  }
  return raw;
}

}  // namespace keypose::io
