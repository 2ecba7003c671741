// C3D reader and writer (c3d.org, "The C3D File Format User Guide"; ezc3d and BTK as references
// for the conventions real writers follow). See docs/formats.md, "C3D", for every quirk handled.
//
// A C3D file is a sequence of 512-byte blocks:
//   block 1                 header: 16-bit words (numbered from 1 as the manual does)
//   block P (header byte 0) parameter section: a 4-byte header (block count, processor type), then
//                           group and parameter records chained by byte offsets
//   block D (DATA_START)    frames: per point x, y, z, residual word; then the analog samples
// Numbers are in the format of the processor that wrote the file (Intel, DEC or MIPS), and the
// points are int16 × POINT:SCALE, or 32-bit reals when the scale is negative.
//
// Reading policy: nothing the header or a parameter claims is believed before the file's size
// proves it. Sizes are checked before anything is allocated; every read is bounds-checked
// (c3d_detail::Bytes asserts); disagreements resolve to what the data size supports, with a
// warning; a file that cannot be read at all is an InputError naming the byte.
#include "keypose/io/c3d.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "core/text_internal.hpp"
#include "io/c3d_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::io {

namespace c3d_detail {

const char* to_string(Processor processor) noexcept {
  switch (processor) {
    case Processor::intel:
      return "Intel";
    case Processor::dec:
      return "DEC";
    case Processor::mips:
      return "MIPS";
  }
  return "?";
}

double vax_f_to_double(const unsigned char* bytes) noexcept {
  const std::uint32_t high = std::uint32_t{bytes[0]} | (std::uint32_t{bytes[1]} << 8);
  const std::uint32_t low = std::uint32_t{bytes[2]} | (std::uint32_t{bytes[3]} << 8);
  const std::uint32_t bits = (high << 16) | low;
  const bool negative = (bits >> 31) != 0;
  const int exponent = static_cast<int>((bits >> 23) & 0xFFu);
  const std::uint32_t fraction = bits & 0x7FFFFFu;
  if (exponent == 0) return negative ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  // (0.5 + f / 2^24) is exact in a double (25 significant bits); ldexp by a power of two is exact.
  const double mantissa = 0.5 + static_cast<double>(fraction) / 16777216.0;
  const double value = std::ldexp(mantissa, exponent - 128);
  return negative ? -value : value;
}

}  // namespace c3d_detail

namespace {

using c3d_detail::Bytes;
using c3d_detail::Processor;

constexpr std::size_t kBlockBytes = 512;
constexpr unsigned kC3dKey = 0x50;

// Byte offsets of the header words used (word w starts at byte 2 (w − 1)).
constexpr std::size_t kHeaderPoints = 2;       // word 2: 3-D points per frame
constexpr std::size_t kHeaderAnalogWords = 4;  // word 3: analog samples per 3-D frame, all channels
constexpr std::size_t kHeaderFirstFrame = 6;   // word 4: first frame number (1-based)
constexpr std::size_t kHeaderLastFrame = 8;    // word 5: last frame number
constexpr std::size_t kHeaderScale = 12;       // words 7–8: POINT scale (real)
constexpr std::size_t kHeaderDataStart = 16;   // word 9: first block of the data section
constexpr std::size_t kHeaderAnalogPerFrame = 18;  // word 10: analog samples per frame, per channel
constexpr std::size_t kHeaderRate = 20;            // words 11–12: frame rate (real)

// A residual word is valid when, read as a signed 16-bit word, it is not negative (its low byte
// is the residual / |scale|, its high byte the camera mask). Float storage keeps that word as a
// real; Qualisys writes 65535.0 for "invalid", i.e. the word 0xFFFF.
constexpr double kFloatResidualLimit = 32768.0;

// Unit detection when POINT:UNITS is absent: a human spans ~1–2 units per frame in metres,
// ~1000–2000 in millimetres. Below this median extent the numbers can only be metres.
constexpr double kMetresIfExtentBelow = 10.0;

// Bytes after the last announced frame that a well-formed file may hold: the rest of the last
// 512-byte block and, for some writers (Qualisys), one more frame or block of padding.
constexpr std::uint64_t kPaddingBytes = 2 * kBlockBytes;

// The "points" that are model outputs, not positions: Vicon/pyCGM2 list them by type.
constexpr std::array<const char*, 6> kModelOutputGroups = {"ANGLES", "FORCES",  "MOMENTS",
                                                           "POWERS", "SCALARS", "REACTIONS"};

std::string hex(unsigned value) {
  static const char digits[] = "0123456789abcdef";
  std::string s = "0x";
  s += digits[(value >> 4) & 0xFu];
  s += digits[value & 0xFu];
  return s;
}

std::string num(std::uint64_t value) { return std::to_string(value); }

// The exact value of a real read from the file, for facts ("65.0533447265625").
std::string exact(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return detail::shortest(value);
}

std::string upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

// Text of a label or name: up to the first NUL, without surrounding blanks.
std::string clean_text(std::string_view s) {
  const auto nul = s.find('\0');
  if (nul != std::string_view::npos) s = s.substr(0, nul);
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return std::string(s);
}

bool is_name_char(char c) { return c > ' ' && c < 127; }

// --- Parameter section ------------------------------------------------------------------------

struct Parameter {
  int type = 0;                   ///< −1 char, 1 byte, 2 int16, 4 real
  std::vector<std::size_t> dims;  ///< as stored (first = string length for char arrays)
  std::size_t data = 0;           ///< byte offset of the first value
  std::size_t count = 0;          ///< number of values (product of dims; 1 when no dims)
  std::size_t record = 0;         ///< byte offset of the record, for messages
};

// How the records of a walk stand against one offset (the header's DATA_START): whether they
// reach past it, and whether what lies past it reads as parameters (well-formed records of known
// groups up to a terminator) or as data taken for records.
struct RecordsPast {
  std::size_t offset = 0;
  std::size_t reach = 0;        ///< one past the last byte a record (or the terminator) uses
  std::size_t well_formed = 0;  ///< well-formed records that start at or after `offset`
  std::size_t first = 0;        ///< byte of the first of them
  bool broken = false;          ///< past `offset`: a record malformed or the chain broken (it
                                ///< went on past `offset`, into what does not read as records)
  std::vector<std::string>
      cut;  ///< names of the records that start before `offset` and end past it
  bool crossed() const { return reach > offset; }
  /// Well-formed parameters go on past the offset to a clean end: the records are parameters.
  bool parameters() const { return well_formed > 0 && !broken; }
};

class Parameters {
 public:
  /// Walks the records from `begin` to the terminator (a zero name length or a zero offset),
  /// `limit` (no record starts past it) or the end of the file. A broken chain stops the walk
  /// with a warning; a parameter whose own fields are malformed is skipped with a warning.
  /// `cut`: no byte at or past it belongs to a record (a record reaching past it is cut there,
  /// and its values, if they lie past it, are lost). `past` (optional) is filled for its offset.
  void read(const Bytes& bytes, std::size_t begin, std::size_t limit,
            std::vector<std::string>& warnings, std::size_t cut = SIZE_MAX,
            RecordsPast* past = nullptr) {
    const std::size_t watch = past != nullptr ? past->offset : SIZE_MAX;
    std::vector<int> ids_past;  // group ids of the parameters that start past `watch`
    bool terminated = false;
    const auto reach = [&](std::size_t end, const std::string& name, std::size_t at) {
      if (past == nullptr) return;
      past->reach = std::max(past->reach, end);
      if (at < watch && end > watch) past->cut.push_back(name);
    };
    // A record that does not read, or a chain that breaks, at bytes reaching past `watch`.
    const auto broken_at = [&](std::size_t at, std::size_t end = 0) {
      if (past != nullptr && (at >= watch || end > watch)) past->broken = true;
    };
    struct Raw {
      int group_id;
      std::string name;
      Parameter p;
    };
    std::vector<Raw> raws;
    std::map<int, std::string> group_names;
    std::size_t skipped = 0;
    std::string first_skip;
    std::size_t pos = begin;
    end_ = begin;
    const std::size_t file_end = std::min<std::size_t>(bytes.size(), cut);
    while (true) {
      if (pos >= limit || pos >= cut) {
        if (pos > limit) broken_at(pos);  // a chain that leaves the section; ending at it is fine
        if (pos >= cut) {
          warnings.push_back(
              "the chain of parameter records goes on at byte " + num(pos) +
              (pos == cut ? std::string(", where the parameter section ends")
                          : ", past the end of the parameter section (byte " + num(cut) + ")") +
              "; the parameters stop there");
        } else if (pos > limit) {
          warnings.push_back(
              "the chain of parameter records leaves the parameter section (next "
              "record at byte " +
              num(pos) + ", the section ends by byte " + num(limit) +
              "); the parameters stop there");
        }
        break;
      }
      if (!bytes.has(pos, 2) || pos + 2 > file_end) {
        broken_at(pos);
        if (pos + 2 > file_end && bytes.has(pos, 2)) {
          warnings.push_back("parameter record at byte " + num(pos) +
                             ": cut by the end of the parameter section (byte " + num(cut) +
                             "); the parameters stop there");
        } else if (records_ > 0 || pos < bytes.size()) {
          warnings.push_back("parameter section: the file ends at byte " + num(bytes.size()) +
                             " before the records' terminator");
        }
        break;
      }
      const int name_length = std::abs(bytes.i8(pos));
      if (name_length == 0) {  // terminator
        end_ = std::max(end_, pos + 2);
        reach(pos + 2, "the terminator", pos);
        terminated = true;
        break;
      }
      const int id = bytes.i8(pos + 1);
      const std::size_t name_at = pos + 2;
      const std::size_t offset_at = name_at + static_cast<std::size_t>(name_length);
      if (!bytes.has(name_at, static_cast<std::uint64_t>(name_length) + 2) ||
          offset_at + 2 > file_end) {
        broken_at(pos, offset_at + 2);
        warnings.push_back(
            "parameter record at byte " + num(pos) + ": runs past the end of the " +
            (offset_at + 2 > bytes.size() ? "file" : "parameter section (byte " + num(cut) + ")") +
            "; the parameter section stops there");
        break;
      }
      const std::string_view name_bytes =
          bytes.text(name_at, static_cast<std::size_t>(name_length));
      if (id == 0 || !std::all_of(name_bytes.begin(), name_bytes.end(), is_name_char)) {
        broken_at(pos, offset_at);
        warnings.push_back("parameter record at byte " + num(pos) +
                           ": not a group or parameter (group id " + std::to_string(id) +
                           ", name bytes not printable); the parameter section stops there");
        break;
      }
      const std::uint16_t next = bytes.u16(offset_at);
      if (next == 1) {
        broken_at(pos, offset_at + 2);
        warnings.push_back("parameter record at byte " + num(pos) +
                           ": offset to the next record is 1, expected 0 (last) or at least 2; "
                           "the parameter section stops there");
        break;
      }
      const std::size_t body = offset_at + 2;
      // The record's extent: up to the next record, or (last record) up to the end of the file
      // (of the parameter section, when it is cut).
      const std::size_t record_end =
          next == 0 ? file_end : std::min<std::size_t>(offset_at + next, file_end);
      ++records_;
      const std::string name = upper(name_bytes);
      if (past != nullptr && pos >= watch) {
        if (past->well_formed++ == 0) past->first = pos;
        if (id > 0) ids_past.push_back(id);
      }
      if (id < 0) {
        group_names[-id] = name;
        end_ = std::max(end_, std::min(record_end, body + 1));
        reach(std::min(record_end, body + 1), name, pos);
      } else {
        std::string problem;
        Parameter p;
        p.record = pos;
        if (body + 2 > record_end) {
          problem = "its type and dimension bytes lie past the record's end";
        } else {
          p.type = bytes.i8(body);
          const std::size_t ndims = bytes.u8(body + 1);
          if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
            problem = "type " + std::to_string(p.type) + ", expected -1, 1, 2 or 4";
          } else if (ndims > 7) {
            problem = num(ndims) + " dimensions, expected at most 7";
          } else if (body + 2 + ndims > record_end) {
            problem = "its dimensions lie past the record's end";
          } else {
            std::uint64_t count = 1;  // 255^7 × 4 fits in 64 bits
            for (std::size_t k = 0; k < ndims; ++k) {
              const std::size_t d = bytes.u8(body + 2 + k);
              p.dims.push_back(d);
              count *= d;
            }
            p.data = body + 2 + ndims;
            const std::uint64_t size = count * static_cast<std::uint64_t>(std::abs(p.type));
            if (size > record_end - p.data) {
              problem = num(size) + " bytes of values run past the record's end (byte " +
                        num(record_end) + ")";
            } else {
              p.count = static_cast<std::size_t>(count);
              end_ = std::max(end_, p.data + static_cast<std::size_t>(size));
              reach(p.data + static_cast<std::size_t>(size), name, pos);
            }
          }
        }
        if (problem.empty()) {
          raws.push_back({id, name, p});
        } else {
          broken_at(pos,
                    next == 0 ? offset_at + 2 : record_end);  // the last record's end is unknown
          if (past != nullptr && pos < watch && record_end > watch) past->cut.push_back(name);
          if (skipped++ == 0) first_skip = "byte " + num(pos) + " (" + name + "): " + problem;
        }
      }
      if (next == 0) {
        terminated = true;
        break;
      }
      if (offset_at + next > bytes.size()) {
        broken_at(pos);
        warnings.push_back("parameter record at byte " + num(pos) + " (" + name +
                           "): the next record would start at byte " + num(offset_at + next) +
                           ", past the end of the file; the parameter section stops there");
        break;
      }
      pos = offset_at + next;  // > pos: the walk always moves forward
    }
    if (skipped > 0) {
      warnings.push_back(num(skipped) + " malformed parameter(s) ignored; the first at " +
                         first_skip);
    }
    if (past != nullptr) {
      if (!terminated && past->crossed()) past->broken = true;
      for (const int id : ids_past) {
        if (!group_names.contains(id)) past->broken = true;
      }
    }
    for (auto& r : raws) {
      const auto g = group_names.find(r.group_id);
      const std::string group =
          g == group_names.end() ? "#" + std::to_string(r.group_id) : g->second;
      params_[group + ":" + r.name] = std::move(r.p);
    }
  }

  const Parameter* find(std::string_view group, std::string_view name) const {
    const auto it = params_.find(std::string(group) + ":" + std::string(name));
    return it == params_.end() ? nullptr : &it->second;
  }
  std::size_t size() const noexcept { return params_.size(); }
  /// One past the last byte that the records use.
  std::size_t end() const noexcept { return end_; }

 private:
  std::map<std::string, Parameter, std::less<>> params_;
  std::size_t records_ = 0;
  std::size_t end_ = 0;
};

// Value i of a numeric parameter (char parameters have none).
std::optional<double> number(const Bytes& b, const Parameter* p, std::size_t i = 0) {
  if (p == nullptr || i >= p->count) return std::nullopt;
  switch (p->type) {
    case 1:
      return b.u8(p->data + i);
    case 2:
      return b.i16(p->data + 2 * i);
    case 4:
      return b.real(p->data + 4 * i);
    default:
      return std::nullopt;
  }
}

// A count stored in one 16-bit word, read as unsigned (POINT:USED, POINT:FRAMES, DATA_START
// reach 65535), or as a real holding a whole number.
std::optional<std::uint32_t> count_word(const Bytes& b, const Parameter* p) {
  if (p == nullptr || p->count == 0) return std::nullopt;
  if (p->type == 2) return b.u16(p->data);
  if (p->type == 1) return b.u8(p->data);
  if (p->type == 4) {
    const double v = b.real(p->data);
    if (std::isfinite(v) && v >= 0 && v < 4294967296.0 && v == std::floor(v)) {
      return static_cast<std::uint32_t>(v);
    }
  }
  return std::nullopt;
}

// A count that may exceed 65535: two 16-bit words, low then high (TRIAL:ACTUAL_START_FIELD,
// TRIAL:ACTUAL_END_FIELD, POINT:LONG_FRAMES as integers), one word, or a real.
std::optional<std::uint64_t> long_count(const Bytes& b, const Parameter* p) {
  if (p == nullptr || p->count == 0) return std::nullopt;
  if (p->type == 2) {
    const std::uint64_t low = b.u16(p->data);
    if (p->count == 1) return low;
    return low + (std::uint64_t{b.u16(p->data + 2)} << 16);
  }
  if (p->type == 4) {
    const double v = b.real(p->data);
    if (std::isfinite(v) && v >= 0 && v < 4294967296.0 && v == std::floor(v)) {
      return static_cast<std::uint64_t>(v);
    }
  }
  return std::nullopt;
}

// The strings of a char parameter: dims [length, n…] hold n… strings; one dimension, one string.
std::vector<std::string> strings(const Bytes& b, const Parameter* p) {
  std::vector<std::string> out;
  if (p == nullptr || p->type != -1) return out;
  if (p->dims.size() < 2) {
    if (p->count > 0) out.push_back(clean_text(b.text(p->data, p->count)));
    return out;
  }
  const std::size_t length = p->dims[0];
  std::size_t n = 1;
  for (std::size_t k = 1; k < p->dims.size(); ++k) n *= p->dims[k];
  if (length == 0) {  // n empty strings; n can reach 255^6, so it is capped (no label needs more)
    out.assign(std::min<std::size_t>(n, 65535), std::string());
    return out;
  }
  out.reserve(n);  // n × length ≤ the parameter's byte size, which lies inside the file
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(clean_text(b.text(p->data + i * length, length)));
  return out;
}

std::optional<std::string> first_string(const Bytes& b, const Parameter* p) {
  auto s = strings(b, p);
  if (s.empty()) return std::nullopt;
  return s.front();
}

// --- The reader -------------------------------------------------------------------------------

struct Header {
  std::size_t parameter_block = 0;
  std::size_t parameter_offset = 0;
  std::uint16_t points = 0;
  std::uint16_t analog_words = 0;
  std::uint16_t first_frame = 0;
  std::uint16_t last_frame = 0;
  std::uint16_t data_start = 0;
  std::uint16_t analog_per_frame = 0;
  double scale = 0.0;
  double rate = 0.0;
};

// How the frames are laid out: what the header says, or what the parameters say.
struct Layout {
  std::uint32_t points = 0;
  std::uint64_t analog_words = 0;
  double scale = 0.0;  ///< < 0: reals; > 0: int16 × scale
  std::uint32_t data_start = 0;
  bool is_float() const { return scale < 0; }
  std::uint64_t sample_bytes() const { return is_float() ? 4 : 2; }
  std::uint64_t frame_bytes() const {
    return (std::uint64_t{points} * 4 + analog_words) * sample_bytes();
  }
  std::uint64_t data_offset() const { return (std::uint64_t{data_start} - 1) * kBlockBytes; }
};

struct Claim {
  std::string source;
  std::uint64_t frames = 0;
  bool saturated = false;  ///< a 16-bit field at its maximum: a lower bound, not a count
};

bool valid_rate(double r) { return std::isfinite(r) && r > 0 && r <= motion::kMaxFrameRateHz; }
bool valid_scale(double s) { return std::isfinite(s) && s != 0 && std::abs(s) < 1.0e30; }

enum class Sample : std::uint8_t { present, bad_residual_zero, bad_residual_given, non_finite };

class Reader {
 public:
  Reader(std::string path, std::string_view data)
      : path_(std::move(path)), data_(data), bytes_(data, Processor::intel) {}

  motion::RawMotion read() {
    read_header();
    read_parameters();
    choose_rate();
    choose_layout_and_frames();
    read_labels();
    decode_points();
    choose_units();
    choose_up_axis();
    raw_.source = path_;
    raw_.format = "c3d";
    raw_.warnings = std::move(warnings_);
    raw_.facts = std::move(facts_);
    return std::move(raw_);
  }

 private:
  [[noreturn]] void fail(std::uint64_t byte, const std::string& what) const {
    throw InputError(path_ + ": byte " + num(byte) + ": " + what);
  }
  void warn(std::string w) { warnings_.push_back(std::move(w)); }
  void fact(std::string key, std::string value) {
    facts_.emplace_back(std::move(key), std::move(value));
  }
  const Parameter* param(std::string_view group, std::string_view name) const {
    return params_.find(group, name);
  }

  void read_header() {
    const std::size_t size = data_.size();
    if (size == 0) fail(0, "the file is empty; expected a C3D header (512 bytes)");
    if (size < 2) fail(size, "the file ends after 1 byte; expected a C3D header (512 bytes)");
    const unsigned key = static_cast<unsigned char>(data_[1]);
    if (key != kC3dKey) {
      fail(1, "expected the C3D key " + hex(kC3dKey) + ", found " + hex(key) + " (not a C3D file)");
    }
    if (size < kBlockBytes) {
      fail(size, "the header is incomplete: the file ends after " + num(size) +
                     " bytes, expected at least 512");
    }
    header_.parameter_block = static_cast<unsigned char>(data_[0]);
    if (header_.parameter_block < 2) {
      fail(0, "the parameter section starts at block " + num(header_.parameter_block) +
                  ", expected block 2 or later (block 1 is the header)");
    }
    header_.parameter_offset = (header_.parameter_block - 1) * kBlockBytes;
    if (header_.parameter_offset + 4 > size) {
      fail(header_.parameter_offset,
           "the parameter section (block " + num(header_.parameter_block) +
               ") starts past the end of the file (" + num(size) + " bytes): truncated?");
    }
    const std::size_t processor_at = header_.parameter_offset + 3;
    const unsigned processor = static_cast<unsigned char>(data_[processor_at]);
    if (processor != 84 && processor != 85 && processor != 86) {
      fail(processor_at, "expected the processor type 84 (Intel), 85 (DEC) or 86 (MIPS), found " +
                             num(processor));
    }
    bytes_ = Bytes(data_, static_cast<Processor>(processor));
    header_.points = bytes_.u16(kHeaderPoints);
    header_.analog_words = bytes_.u16(kHeaderAnalogWords);
    header_.first_frame = bytes_.u16(kHeaderFirstFrame);
    header_.last_frame = bytes_.u16(kHeaderLastFrame);
    header_.scale = bytes_.real(kHeaderScale);
    header_.data_start = bytes_.u16(kHeaderDataStart);
    header_.analog_per_frame = bytes_.u16(kHeaderAnalogPerFrame);
    header_.rate = bytes_.real(kHeaderRate);
    fact("processor", c3d_detail::to_string(bytes_.processor()));
    fact("header", "points " + num(header_.points) + ", frames " + num(header_.first_frame) + "–" +
                       num(header_.last_frame) + ", scale " + exact(header_.scale) + ", rate " +
                       exact(header_.rate) + " Hz, DATA_START " + num(header_.data_start) +
                       ", analog words per frame " + num(header_.analog_words));
  }

  void read_parameters() {
    const std::size_t at = header_.parameter_offset;
    const std::size_t blocks = bytes_.u8(at + 2);
    // Records lie in the blocks announced, or before the header's DATA_START: a chain that
    // leaves both points into the data.
    const std::size_t announced = blocks > 0 ? at + blocks * kBlockBytes : 0;
    const std::size_t header_data =
        header_.data_start > header_.parameter_block ? (header_.data_start - 1u) * kBlockBytes : 0;
    const std::size_t bound = std::max(announced, header_data);
    const std::size_t limit = bound > at + 4 ? std::min(bound, data_.size()) : data_.size();
    // Where the records stand against the header's DATA_START, when it lies inside the file.
    const bool watch = header_data > at + 4 && header_data < data_.size();
    RecordsPast past;
    past.offset = watch ? header_data : SIZE_MAX;
    std::vector<std::string> walk_warnings;
    params_.read(bytes_, at + 4, limit, walk_warnings, SIZE_MAX, watch ? &past : nullptr);
    // The parameter section cut by the data (c3d.org's "bad parameter section" sample: more
    // blocks announced than lie before DATA_START, and the last records overwritten by frames).
    // The records run past the header's DATA_START, what lies past it does not read as
    // parameters, and the header's own layout fits the data from there: the header is believed,
    // the parameters end at DATA_START. When well-formed parameters go on past it to a clean
    // end, the two conflict; the choice below (POINT:DATA_START, else an error) decides.
    const bool count_too_large = blocks * kBlockBytes > header_data - at;
    if (watch && (past.crossed() || (past.broken && count_too_large)) && !past.parameters() &&
        header_layout_fits(header_data)) {
      Parameters cut;
      std::vector<std::string> cut_warnings;
      cut.read(bytes_, at + 4, header_data, cut_warnings, header_data);
      params_ = std::move(cut);
      std::string lost;
      for (std::size_t k = 0; k < past.cut.size() && k < 5; ++k)
        lost += (k ? ", " : "") + past.cut[k];
      if (past.cut.size() > 5) lost += ", …";
      std::string w = "the parameter section is cut by the data: ";
      w += count_too_large
               ? "its block count at byte " + num(at + 2) + " is " + num(blocks) +
                     ", but DATA_START (header word 9) is block " + num(header_.data_start) +
                     ", which leaves room for " + num((header_data - at) / kBlockBytes) + "; "
               : "DATA_START (header word 9) is block " + num(header_.data_start) + "; ";
      w += "the records reaching past byte " + num(header_data) +
           (lost.empty() ? std::string() : " (" + lost + ")") +
           " hold frames, not parameters, and are dropped; the header's layout (" +
           num(header_.points) + " points, frames " + num(header_.first_frame) + "–" +
           num(header_.last_frame) + ") fits the data from block " + num(header_.data_start) +
           ", which is read";
      warn(std::move(w));
      for (auto& cw : cut_warnings) warn(std::move(cw));
      parameters_cut_ = true;
    } else {
      for (auto& ww : walk_warnings) warn(std::move(ww));
      if (watch && past.crossed() && past.parameters()) {
        conflict_ = "; well-formed parameter records go on past it, from byte " + num(past.first) +
                    " to a clean end (" + num(blocks) + " block(s) announced at byte " +
                    num(at + 2) + "): the header and the parameter section conflict";
      }
    }
    fact("parameter_section",
         "block " + num(header_.parameter_block) + ", " + num(blocks) + " block(s) announced, " +
             num(params_.size()) + " parameters" +
             (parameters_cut_ ? ", cut at DATA_START (byte " + num(header_data) + ")" : ""));
    if (params_.size() == 0) {
      warn("no parameters (the block count at byte " + num(at + 2) + " is " + num(blocks) +
           "): header only, so labels, units and axes are not stated");
      return;
    }
    if (blocks == 0) {
      warn("the parameter block count at byte " + num(at + 2) + " is 0, yet " +
           num(params_.size()) + " parameters follow; they are read");
    } else if (params_.end() > at + blocks * kBlockBytes) {
      warn("the parameters run to byte " + num(params_.end()) + ", past the " + num(blocks) +
           " block(s) announced at byte " + num(at + 2));
    }
  }

  // The header alone describes the data from `offset`: its points, scale and frame count make
  // frames that fill the bytes from there, up to a frame and some padding.
  bool header_layout_fits(std::uint64_t offset) const {
    if (header_.points == 0 || !valid_scale(header_.scale) ||
        header_.last_frame < header_.first_frame)
      return false;
    const std::uint64_t fb =
        (std::uint64_t{header_.points} * 4 + header_.analog_words) * (header_.scale < 0 ? 4 : 2);
    const std::uint64_t frames = std::uint64_t{header_.last_frame} - header_.first_frame + 1;
    if (offset >= data_.size()) return false;
    const std::uint64_t have = data_.size() - offset;
    return frames <= have / fb && have - frames * fb < fb + kPaddingBytes;
  }

  void choose_rate() {
    const auto point_rate = number(bytes_, param("POINT", "RATE"));
    if (point_rate && valid_rate(*point_rate)) {
      rate_ = *point_rate;
      fact("rate_source", "POINT:RATE");
      if (!valid_rate(header_.rate)) {
        warn("the header's frame rate (byte 20) is " + exact(header_.rate) + ": POINT:RATE " +
             exact(rate_) + " Hz is used");
      } else if (std::abs(header_.rate - rate_) > 1e-6 * rate_) {
        warn("POINT:RATE is " + exact(rate_) + " Hz, the header (byte 20) " + exact(header_.rate) +
             " Hz: POINT:RATE is used");
      }
      return;
    }
    if (!valid_rate(header_.rate)) {
      fail(kHeaderRate,
           "the frame rate (header words 11–12) is " + exact(header_.rate) +
               (point_rate ? ", POINT:RATE " + exact(*point_rate) : ", no POINT:RATE") +
               "; expected a positive finite number of frames per second");
    }
    rate_ = header_.rate;
    if (point_rate) {
      warn("POINT:RATE is " + exact(*point_rate) + ", not a frame rate: the header's " +
           exact(rate_) + " Hz is used");
      fact("rate_source", "header (POINT:RATE unusable)");
    } else {
      fact("rate_source", params_.size() > 0 ? "header (no POINT:RATE)" : "header");
    }
  }

  // Analog samples per frame (all channels) by the parameters, when they say it exactly.
  std::optional<std::uint64_t> analog_words_by_parameters() const {
    const auto used = count_word(bytes_, param("ANALOG", "USED"));
    if (!used) return std::nullopt;
    if (*used == 0) return 0;
    const auto analog_rate = number(bytes_, param("ANALOG", "RATE"));
    if (!analog_rate || !valid_rate(*analog_rate)) return std::nullopt;
    const double ratio = *analog_rate / rate_;
    const double whole = std::round(ratio);
    if (whole < 1 || whole > 65535 || std::abs(ratio - whole) > 1e-3 * whole) return std::nullopt;
    return std::uint64_t{*used} * static_cast<std::uint64_t>(whole);
  }

  std::vector<Claim> frame_claims() const {
    std::vector<Claim> claims;  // in order of preference: the widest fields first
    const auto start = long_count(bytes_, param("TRIAL", "ACTUAL_START_FIELD"));
    const auto end = long_count(bytes_, param("TRIAL", "ACTUAL_END_FIELD"));
    if (start && end && *end >= *start)
      claims.push_back({"TRIAL:ACTUAL_START/END_FIELD", *end - *start + 1});
    const auto long_frames = long_count(bytes_, param("POINT", "LONG_FRAMES"));
    if (long_frames && *long_frames > 0) claims.push_back({"POINT:LONG_FRAMES", *long_frames});
    const auto frames = count_word(bytes_, param("POINT", "FRAMES"));
    if (frames && *frames > 0) claims.push_back({"POINT:FRAMES", *frames, *frames == 65535});
    if (header_.last_frame >= header_.first_frame) {
      claims.push_back({"header", std::uint64_t{header_.last_frame} - header_.first_frame + 1,
                        header_.last_frame == 65535});
    }
    return claims;
  }

  bool data_start_usable(std::uint32_t block) const {
    return block > header_.parameter_block &&
           (std::uint64_t{block} - 1) * kBlockBytes >= params_.end() &&
           (std::uint64_t{block} - 1) * kBlockBytes < data_.size();
  }

  bool layout_usable(const Layout& l) const {
    return l.points > 0 && valid_scale(l.scale) && data_start_usable(l.data_start);
  }

  std::uint64_t data_bytes(const Layout& l) const { return data_.size() - l.data_offset(); }

  // A claimed frame count fits a layout when the data holds that many frames and at most some
  // padding after them.
  bool fits(const Layout& l, std::uint64_t frames) const {
    const std::uint64_t have = data_bytes(l);
    const std::uint64_t fb = l.frame_bytes();
    if (frames > have / fb) return false;
    return have - frames * fb < fb + kPaddingBytes;
  }

  void choose_layout_and_frames() {
    // The layout the header describes, and the parameters' values for each of its fields (only
    // usable ones: a present but unusable value is a warning, and the header's stands).
    Layout head;
    head.points = header_.points;
    head.analog_words = header_.analog_words;
    head.scale = header_.scale;
    head.data_start = header_.data_start;
    std::optional<std::uint32_t> p_points, p_data_start;
    std::optional<std::uint64_t> p_analog;
    std::optional<double> p_scale;
    if (const auto used = count_word(bytes_, param("POINT", "USED"))) {
      if (*used > 0 && *used <= 65535) {
        p_points = *used;
      } else {
        warn("POINT:USED is " + num(*used) + ": the header's " + num(head.points) +
             " points are used");
      }
    }
    p_analog = analog_words_by_parameters();
    if (const auto sc = number(bytes_, param("POINT", "SCALE"))) {
      if (valid_scale(*sc)) {
        p_scale = *sc;
      } else {
        warn("POINT:SCALE is " + exact(*sc) + ", not a usable scale: the header's " +
             exact(head.scale) + " is used");
      }
    }
    if (const auto ds = count_word(bytes_, param("POINT", "DATA_START"))) {
      if (parameters_cut_ && *ds != head.data_start) {
        // The bytes from the header's DATA_START are frames (they do not read as parameters):
        // a later start would skip frames, however well its size fits.
        warn("POINT:DATA_START is " + num(*ds) + ", the header's DATA_START " +
             num(head.data_start) +
             ", where the parameter section is cut and the frames start: the header's is used");
      } else if (*ds <= 65535 && data_start_usable(*ds)) {
        p_data_start = *ds;
      } else {
        warn("POINT:DATA_START is " + num(*ds) +
             ", not a block where data can start: the "
             "header's " +
             num(head.data_start) + " is used");
      }
    }

    // Errors that no choice can mend.
    if (head.points == 0 && !p_points) {
      fail(kHeaderPoints,
           "the header announces 0 3-D points (and no usable POINT:USED): no "
           "motion to read");
    }
    if (!valid_scale(head.scale) && !p_scale) {
      fail(kHeaderScale, "the POINT scale (header words 7–8) is " + exact(head.scale) +
                             "; expected a non-zero finite number (its sign tells int16 from "
                             "float storage)");
    }
    if (!data_start_usable(head.data_start) && !p_data_start) {
      const std::uint64_t block = head.data_start;
      const std::uint64_t offset = block == 0 ? 0 : (block - 1) * kBlockBytes;
      std::string what = "the data section starts at block " + num(block) + " (header word 9";
      if (const auto ds = count_word(bytes_, param("POINT", "DATA_START")); ds && *ds != block) {
        what += "; POINT:DATA_START " + num(*ds);
      }
      what += ")";
      if (offset >= data_.size()) {
        what += ", at or past the end of the file (" + num(data_.size()) + " bytes): truncated?";
      } else {
        what += ", inside the header or the parameter section (which ends at byte " +
                num(params_.end()) + ")" + conflict_;
      }
      fail(block == 0 ? kHeaderDataStart : offset, what);
    }
    if (!valid_scale(head.scale)) {
      warn("the header's POINT scale (byte 12) is " + exact(head.scale) + ": POINT:SCALE " +
           exact(*p_scale) + " is used");
    }

    // Every mix of header and parameter values, fitted against every stated frame count. The
    // tightest fit wins (a DATA_START one block off also fits, with a block more left over);
    // on a tie, the one taking the fewest values from the parameters.
    enum : unsigned { kPoints = 1, kAnalog = 2, kScale = 4, kDataStart = 8 };
    const std::vector<Claim> claims = frame_claims();
    std::optional<std::uint64_t> best_left;
    unsigned best_mask = 0;
    for (unsigned mask = 0; mask < 16; ++mask) {
      Layout l = head;
      if (mask & kPoints) {
        if (!p_points || *p_points == head.points) continue;
        l.points = *p_points;
      }
      if (mask & kAnalog) {
        if (!p_analog || *p_analog == head.analog_words) continue;
        l.analog_words = *p_analog;
      }
      if (mask & kScale) {
        if (!p_scale || *p_scale == head.scale) continue;
        l.scale = *p_scale;
      }
      if (mask & kDataStart) {
        if (!p_data_start || *p_data_start == head.data_start) continue;
        l.data_start = *p_data_start;
      }
      if (!layout_usable(l)) continue;
      for (const auto& c : claims) {
        if (!fits(l, c.frames)) continue;
        const std::uint64_t left = data_bytes(l) - c.frames * l.frame_bytes();
        const bool better = !best_left || left < *best_left ||
                            (left == *best_left && std::popcount(mask) < std::popcount(best_mask));
        if (better) {
          best_left = left;
          best_mask = mask;
        }
      }
    }
    const bool proven = best_left.has_value();
    if (!proven) {
      // Nothing fits: the header where usable, else every usable parameter value.
      best_mask = 0;
      if (head.points == 0) best_mask |= kPoints;
      if (!valid_scale(head.scale)) best_mask |= kScale;
      if (!data_start_usable(head.data_start)) best_mask |= kDataStart;
    }
    layout_ = head;
    if (best_mask & kPoints) layout_.points = *p_points;
    if (best_mask & kAnalog) layout_.analog_words = *p_analog;
    if (best_mask & kScale) layout_.scale = *p_scale;
    if (best_mask & kDataStart) layout_.data_start = *p_data_start;
    const auto differ = [&](unsigned field, const std::string& what, const std::string& in_header,
                            const std::string& in_parameters) {
      if (in_header == in_parameters) return;
      const bool from_parameters = (best_mask & field) != 0;
      warn(what + ": the header says " + in_header + ", the parameters " + in_parameters + "; " +
           (proven ? std::string("the data size agrees with the ") +
                         (from_parameters ? "parameters" : "header")
                   : std::string("the data size agrees with neither; the ") +
                         (from_parameters ? "parameters' value" : "header's value") + " is used"));
    };
    if (p_points) {
      differ(kPoints, "3-D points per frame (header word 2, POINT:USED)", num(head.points),
             num(*p_points));
    }
    if (p_analog) {
      differ(kAnalog, "analog samples per frame (header word 3, ANALOG:USED × rate ratio)",
             num(head.analog_words), num(*p_analog));
    }
    if (p_scale && valid_scale(head.scale)) {
      const bool same_storage = (head.scale < 0) == (*p_scale < 0);
      // A float file's scale only scales residuals; an int16 file's scales every coordinate.
      if (!same_storage ||
          (!layout_.is_float() && std::abs(head.scale - *p_scale) > 1e-6 * std::abs(head.scale))) {
        differ(kScale, "the POINT scale (header words 7–8, POINT:SCALE)", exact(head.scale),
               exact(*p_scale));
      }
    }
    if (p_data_start) {
      differ(kDataStart, "DATA_START (header word 9, POINT:DATA_START)", num(head.data_start),
             num(*p_data_start));
    }

    // Frames: the preferred claim that fits; else what the data holds.
    const std::uint64_t fb = layout_.frame_bytes();
    const std::uint64_t have_bytes = data_bytes(layout_);
    const std::uint64_t available = have_bytes / fb;
    std::string claims_text;
    for (const auto& c : claims) {
      claims_text += (claims_text.empty() ? "" : ", ") + c.source + " " + num(c.frames);
    }
    if (claims_text.empty()) claims_text = "none";
    const auto fitting = std::find_if(claims.begin(), claims.end(),
                                      [&](const Claim& c) { return fits(layout_, c.frames); });
    const auto within = std::find_if(claims.begin(), claims.end(),
                                     [&](const Claim& c) { return c.frames <= available; });
    const bool header_saturated = header_.last_frame == 65535;
    if (fitting != claims.end()) {
      frames_ = fitting->frames;
      for (const auto& c : claims) {
        if (c.frames != frames_ && !(c.saturated && c.frames < frames_)) {
          warn("frame counts disagree (" + claims_text + "): the data holds " + num(available) +
               " complete frames; " + num(frames_) + " (" + fitting->source + ") are read");
          break;
        }
      }
    } else if (header_saturated && std::all_of(claims.begin(), claims.end(), [&](const Claim& c) {
                 return c.frames <= available;
               })) {
      frames_ = available;
      warn(
          "the header's last frame is 65535 (saturated) and no parameter gives a longer count "
          "that fits: all " +
          num(available) + " complete frames the data holds are read");
    } else if (within != claims.end()) {
      frames_ = within->frames;
      warn("the data holds " + num(available) + " complete frames, more than announced (" +
           claims_text + "): the " + num(frames_) + " of " + within->source + " are read");
    } else {
      frames_ = available;
      if (available == 0) {
        fail(layout_.data_offset() + have_bytes,
             "the data section (block " + num(layout_.data_start) + ", byte " +
                 num(layout_.data_offset()) + ") holds " + num(have_bytes) +
                 " bytes, less than one frame of " + num(fb) +
                 " bytes (frames announced: " + claims_text + "): truncated?");
      }
      std::string w = claims.empty() ? "no frame count is stated"
                                     : "the data is shorter than announced (" + claims_text + ")";
      w += ": the " + num(available) + " complete frames it holds are read";
      if (have_bytes % fb != 0)
        w += "; a partial frame of " + num(have_bytes % fb) + " bytes at the end is ignored";
      warn(w);
    }
    const std::size_t blocks = bytes_.u8(header_.parameter_offset + 2);
    if (!parameters_cut_ &&
        header_.parameter_offset + blocks * kBlockBytes > layout_.data_offset()) {
      warn("the parameter block count " + num(blocks) + " (byte " +
           num(header_.parameter_offset + 2) + ") reaches past the start of the data (block " +
           num(layout_.data_start) + ", room for " +
           num((layout_.data_offset() - header_.parameter_offset) / kBlockBytes) +
           " blocks); the parameters end at byte " + num(params_.end()) +
           ", before it: the count is wrong, the data is read from block " +
           num(layout_.data_start));
    }
    fact("storage", layout_.is_float() ? "float" : "int16");
    fact("scale", exact(layout_.scale));
    fact("data_start",
         "block " + num(layout_.data_start) + " (byte " + num(layout_.data_offset()) + ")");
    fact("frame_counts", claims_text + "; data holds " + num(available));
    fact("frames_read", num(frames_));
    {
      const auto used = count_word(bytes_, param("ANALOG", "USED"));
      const auto analog_rate = number(bytes_, param("ANALOG", "RATE"));
      std::string a =
          num(layout_.analog_words) +
          " samples per frame skipped (header words 3, 10: " + num(header_.analog_words) + ", " +
          num(header_.analog_per_frame) + ")";
      if (used) a += "; ANALOG:USED " + num(*used);
      if (analog_rate) a += ", ANALOG:RATE " + exact(*analog_rate) + " Hz";
      fact("analog", a);
    }
    // First frame: TRIAL:ACTUAL_START_FIELD (32 bits) when present, else header word 4.
    std::uint64_t first = header_.first_frame;
    if (const auto start = long_count(bytes_, param("TRIAL", "ACTUAL_START_FIELD"))) {
      if (*start != first && header_.first_frame != 65535) {
        warn("first frame: header word 4 says " + num(first) + ", TRIAL:ACTUAL_START_FIELD " +
             num(*start) + ": the latter is used");
      }
      first = *start;
    }
    fact("first_frame", num(first));
    raw_.first_time_s = first >= 1 ? static_cast<double>(first - 1) / rate_ : 0.0;
    raw_.rate_hz = rate_;
  }

  void read_labels() {
    const std::size_t points = layout_.points;
    // POINT:LABELS, then LABELS2, LABELS3 … for the points beyond the first 255.
    std::vector<std::string> labels = strings(bytes_, param("POINT", "LABELS"));
    for (int k = 2; labels.size() < points; ++k) {
      const Parameter* more = param("POINT", "LABELS" + std::to_string(k));
      if (more == nullptr) break;
      const auto extra = strings(bytes_, more);
      labels.insert(labels.end(), extra.begin(), extra.end());
    }
    const std::size_t empty_stored = static_cast<std::size_t>(std::count(
        labels.begin(),
        labels.begin() + static_cast<std::ptrdiff_t>(std::min(labels.size(), points)), ""));
    if (labels.size() > points) {
      fact("labels", num(labels.size()) + " stored, the first " + num(points) + " used");
      labels.resize(points);
    } else if (labels.size() < points) {
      if (params_.size() > 0) {
        warn("POINT:LABELS holds " + num(labels.size()) + " labels for " + num(points) +
             " points: the others are named P<n>");
      } else {
        warn("no labels: the points are named P1…P" + num(points));
      }
      labels.resize(points);
    }

    // Model outputs (angles, forces…) stored as points: listed by type in POINT groups.
    std::map<std::string, std::string> output_type;  // label → group
    for (const char* group : kModelOutputGroups) {
      for (int k = 1;; ++k) {
        const std::string name = k == 1 ? std::string(group) : group + std::to_string(k);
        const Parameter* p = param("POINT", name);
        if (p == nullptr) break;
        for (const auto& s : strings(bytes_, p)) {
          if (!s.empty()) output_type.emplace(s, group);
        }
      }
    }
    // A model output, by its label or by its label without a subject prefix.
    const auto output_of = [&](const std::string& label) {
      auto it = output_type.find(label);
      const auto colon = label.rfind(':');
      if (it == output_type.end() && colon != std::string::npos)
        it = output_type.find(label.substr(colon + 1));
      return it;
    };
    std::map<std::string, std::size_t> dropped_by_type;
    std::vector<std::string> kept_labels;
    for (std::size_t i = 0; i < points; ++i) {
      const auto it = output_of(labels[i]);
      if (!labels[i].empty() && it != output_type.end()) {
        ++dropped_by_type[it->second];
        continue;
      }
      kept_.push_back(i);
      kept_labels.push_back(labels[i]);
    }
    if (!dropped_by_type.empty()) {
      std::string list;
      std::size_t total = 0;
      for (const auto& [type, n] : dropped_by_type) {
        list += (list.empty() ? "" : ", ") + type + " " + num(n);
        total += n;
      }
      fact("model_outputs_dropped", num(total) + " (" + list + ")");
      warn(num(total) + " points are model outputs, not markers (" + list + "): dropped");
    }
    if (kept_.empty()) {
      const Parameter* p = param("POINT", "LABELS");
      fail(
          p ? p->record : kHeaderPoints,
          "all " + num(points) + " points are model outputs (angles, forces…): no markers to read");
    }

    strip_subject_prefix(kept_labels);

    // Empty labels get a name; duplicates get a suffix.
    std::set<std::string> taken(kept_labels.begin(), kept_labels.end());
    for (std::size_t k = 0; k < kept_labels.size(); ++k) {
      if (kept_labels[k].empty()) kept_labels[k] = "P" + num(kept_[k] + 1);
    }
    if (empty_stored > 0) {
      warn(num(empty_stored) +
           " points have empty labels: named P<n> (n = the point's place in "
           "the file)");
    }
    std::set<std::string> seen;
    std::vector<std::string> renamed;
    for (auto& label : kept_labels) {
      if (seen.insert(label).second) continue;
      std::string candidate;
      for (std::size_t n = 2;; ++n) {
        candidate = label + "_" + num(n);
        if (!taken.count(candidate) && !seen.count(candidate)) break;
      }
      renamed.push_back(label + " → " + candidate);
      label = candidate;
      seen.insert(label);
      taken.insert(label);
    }
    if (!renamed.empty()) {
      std::string list;
      for (std::size_t k = 0; k < renamed.size() && k < 5; ++k)
        list += (k ? ", " : "") + renamed[k];
      if (renamed.size() > 5) list += ", …";
      warn(num(renamed.size()) + " duplicate label(s) made unique: " + list);
      fact("labels_renamed", list);
    }
    raw_.names = std::move(kept_labels);
  }

  // "*12": how Vicon names a trajectory it did not label (no subject's).
  static bool unlabelled(const std::string& l) {
    return l.size() > 1 && l[0] == '*' &&
           std::all_of(l.begin() + 1, l.end(), [](char c) { return c >= '0' && c <= '9'; });
  }

  // "vskvsk:LFHD" → "LFHD" when one subject's prefix is on the labels: the prefix
  // SUBJECTS:LABEL_PREFIXES names (on the labels that carry it), else a "name:" prefix that every
  // label carries but Vicon's unlabelled "*N" (two labels at least: one label alone is no evidence of a subject). Never when
  // SUBJECTS:USES_PREFIXES is 0 (write_c3d says so), nor when stripping would make two labels
  // equal. With several subjects the prefixes stay: they tell them apart.
  void strip_subject_prefix(std::vector<std::string>& labels) {
    if (const auto uses = number(bytes_, param("SUBJECTS", "USES_PREFIXES")); uses && *uses == 0) return;
    std::vector<std::string> prefixes;
    for (auto& s : strings(bytes_, param("SUBJECTS", "LABEL_PREFIXES"))) {
      if (!s.empty()) prefixes.push_back(s);
    }
    bool stated = !prefixes.empty();
    if (!stated) {
      std::set<std::string> found;
      std::size_t named = 0, prefixed = 0;
      for (const auto& l : labels) {
        if (l.empty() || unlabelled(l)) continue;  // "*12": Vicon's unlabelled, no subject's
        ++named;
        const auto colon = l.find(':');
        if (colon != std::string::npos && colon > 0 && colon + 1 < l.size()) {
          found.insert(l.substr(0, colon + 1));
          ++prefixed;
        }
      }
      // Only when every label has one: "LFHD:x" beside plain "a", "b" is a name, not a subject.
      if (prefixed < 2 || prefixed != named) return;
      prefixes.assign(found.begin(), found.end());
    }
    if (prefixes.size() > 1) {
      std::string list;
      for (const auto& p : prefixes) list += (list.empty() ? "" : ", ") + p;
      warn("labels of several subjects (" + list + "): prefixes kept");
      return;
    }
    const std::string& prefix = prefixes.front();
    std::vector<std::string> out = labels;
    std::size_t stripped = 0;
    std::string example;
    for (auto& l : out) {
      if (l.size() > prefix.size() && l.compare(0, prefix.size(), prefix) == 0) {
        if (example.empty()) example = l;
        l = clean_text(std::string_view(l).substr(prefix.size()));
        ++stripped;
      }
    }
    if (stripped == 0) return;
    const std::set<std::string> before(labels.begin(), labels.end()), after(out.begin(), out.end());
    if (after.size() < before.size()) {  // "Bob:LFHD" and "LFHD" would merge
      warn("subject prefix " + prefix + " kept: without it two different labels would be one");
      return;
    }
    labels = std::move(out);
    fact("label_prefix_stripped", prefix + " (from " + num(stripped) + " labels, e.g. " + example +
                                      (stated ? ", SUBJECTS:LABEL_PREFIXES" : "") + ")");
  }

  void decode_points() {
    const std::size_t markers = kept_.size();
    const std::size_t frames = static_cast<std::size_t>(frames_);
    // frames × frame_bytes ≤ the file's size, and each marker takes ≥ 8 of those bytes: the
    // allocation below is at most 3 doubles per 8 bytes of the file.
    raw_.frames = frames;
    raw_.positions.assign(frames * markers * 3, 0.0);
    std::vector<Sample> kind(frames * markers, Sample::present);
    const std::size_t base = static_cast<std::size_t>(layout_.data_offset());
    const std::size_t frame_bytes = static_cast<std::size_t>(layout_.frame_bytes());
    const std::size_t point_bytes = static_cast<std::size_t>(4 * layout_.sample_bytes());
    const bool is_float = layout_.is_float();
    const double scale = layout_.scale;
    std::size_t valid_residuals = 0;
    for (std::size_t f = 0; f < frames; ++f) {
      for (std::size_t k = 0; k < markers; ++k) {
        const std::size_t at = base + f * frame_bytes + kept_[k] * point_bytes;
        double xyz[3];
        bool residual_ok = false;
        if (is_float) {
          for (std::size_t c = 0; c < 3; ++c) xyz[c] = bytes_.real(at + 4 * c);
          const double r = bytes_.real(at + 12);
          residual_ok = r >= 0 && r < kFloatResidualLimit;  // false for NaN
        } else {
          for (std::size_t c = 0; c < 3; ++c) xyz[c] = bytes_.i16(at + 2 * c) * scale;
          residual_ok = bytes_.i16(at + 6) >= 0;
        }
        double* out = &raw_.positions[(f * markers + k) * 3];
        std::copy(xyz, xyz + 3, out);
        Sample& s = kind[f * markers + k];
        if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
          s = Sample::non_finite;
        } else if (!residual_ok) {
          s = xyz[0] == 0 && xyz[1] == 0 && xyz[2] == 0 ? Sample::bad_residual_zero
                                                        : Sample::bad_residual_given;
        } else {
          ++valid_residuals;
        }
      }
    }
    std::size_t zero = 0, given = 0, non_finite = 0;
    for (const Sample s : kind) {
      zero += s == Sample::bad_residual_zero;
      given += s == Sample::bad_residual_given;
      non_finite += s == Sample::non_finite;
    }
    // A writer that never fills the residual word (SIMI: −1 on every sample, with real
    // coordinates) marks nothing: then only non-finite or exactly-zero samples are gaps.
    const bool residuals_unused = valid_residuals == 0 && given > 0;
    if (residuals_unused) {
      warn("every sample's residual is negative, yet " + num(given) +
           " hold coordinates: the writer did not use residuals; those samples are kept");
      fact("residuals", "unused by the writer (all negative)");
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::size_t gaps = 0;
    for (std::size_t i = 0; i < kind.size(); ++i) {
      const Sample s = kind[i];
      if (s == Sample::present || (s == Sample::bad_residual_given && residuals_unused)) continue;
      std::fill_n(&raw_.positions[i * 3], 3, nan);
      ++gaps;
    }
    fact("gaps",
         num(gaps) + " of " + num(kind.size()) + " samples (residual < 0 with xyz 0: " + num(zero) +
             "; residual < 0 with xyz given: " + num(given) + (residuals_unused ? " (kept)" : "") +
             "; non-finite xyz: " + num(non_finite) + ")");
  }

  void choose_units() {
    const Parameter* p = param("POINT", "UNITS");
    const auto stated = first_string(bytes_, p);
    if (stated) {
      const std::string u = lower(*stated);
      if (u == "mm") raw_.unit = motion::LengthUnit::millimetre;
      if (u == "cm") raw_.unit = motion::LengthUnit::centimetre;
      if (u == "m") raw_.unit = motion::LengthUnit::metre;
      if (u == "mm" || u == "cm" || u == "m") {
        raw_.unit_stated = true;
        fact("units_source", "POINT:UNITS");
        return;
      }
      warn("POINT:UNITS is \"" + *stated + "\", not mm, cm or m: treated as absent");
    }
    raw_.unit_stated = false;
    const double extent = median_frame_extent();
    if (extent > 0 && extent < kMetresIfExtentBelow) {
      raw_.unit = motion::LengthUnit::metre;
      fact("units_source",
           "detected: metres (median frame extent " + detail::to_text(extent) + ")");
      warn("POINT:UNITS absent: the points span a median of " + detail::to_text(extent) +
           " units per frame, a body's size in metres: read as metres");
    } else {
      raw_.unit = motion::LengthUnit::millimetre;
      fact("units_source", "assumed: millimetres (C3D default; median frame extent " +
                               detail::to_text(extent) + ")");
      warn(
          "POINT:UNITS absent: millimetres assumed (the C3D default; the points span a median of " +
          detail::to_text(extent) + " units per frame)");
    }
  }

  // Median over frames (with ≥ 3 present markers) of the largest side of the markers' box.
  double median_frame_extent() const {
    const std::size_t markers = raw_.names.size();
    std::vector<double> extents;
    for (std::size_t f = 0; f < raw_.frames; ++f) {
      std::array<double, 3> lo{}, hi{};
      lo.fill(std::numeric_limits<double>::infinity());
      hi.fill(-std::numeric_limits<double>::infinity());
      std::size_t present = 0;
      for (std::size_t k = 0; k < markers; ++k) {
        const double* p = &raw_.positions[(f * markers + k) * 3];
        if (std::isnan(p[0])) continue;
        ++present;
        for (std::size_t c = 0; c < 3; ++c) {
          lo[c] = std::min(lo[c], p[c]);
          hi[c] = std::max(hi[c], p[c]);
        }
      }
      if (present < 3) continue;
      extents.push_back(std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}));
    }
    if (extents.empty()) return 0.0;
    const auto mid = extents.begin() + static_cast<std::ptrdiff_t>(extents.size() / 2);
    std::nth_element(extents.begin(), mid, extents.end());
    return *mid;
  }

  void choose_up_axis() {
    const auto y_screen = first_string(bytes_, param("POINT", "Y_SCREEN"));
    if (y_screen) {
      std::string_view s = *y_screen;
      bool down = false;
      if (!s.empty() && (s.front() == '+' || s.front() == '-')) {
        down = s.front() == '-';
        s.remove_prefix(1);
      }
      const std::string axis = upper(s);
      if (axis == "X" || axis == "Y" || axis == "Z") {
        using motion::UpAxis;
        if (axis == "X") raw_.up_axis = down ? UpAxis::minus_x : UpAxis::x;
        if (axis == "Y") raw_.up_axis = down ? UpAxis::minus_y : UpAxis::y;
        if (axis == "Z") raw_.up_axis = down ? UpAxis::minus_z : UpAxis::z;
        raw_.up_axis_stated = true;
        fact("up_axis_source", "POINT:Y_SCREEN " + *y_screen);
        return;
      }
      warn("POINT:Y_SCREEN is \"" + *y_screen + "\", not ±X, ±Y or ±Z: ignored");
    }
    raw_.up_axis = motion::UpAxis::z;
    raw_.up_axis_stated = false;
    fact("up_axis_source", "assumed: z (the usual lab convention; no POINT:Y_SCREEN)");
  }

  std::string path_;
  std::string_view data_;
  Bytes bytes_;
  Header header_;
  Parameters params_;
  bool parameters_cut_ = false;  // the parameter section was cut at the header's DATA_START
  std::string conflict_;  // why the header's DATA_START and the parameters disagree, for an error
  double rate_ = 0.0;
  Layout layout_;
  std::uint64_t frames_ = 0;
  std::vector<std::size_t> kept_;  ///< file indices of the points read
  motion::RawMotion raw_;
  std::vector<std::string> warnings_;
  std::vector<std::pair<std::string, std::string>> facts_;
};

// --- The writer -------------------------------------------------------------------------------

// Little-endian (Intel) output.
class Out {
 public:
  void u8(unsigned v) { s_.push_back(static_cast<char>(v & 0xFFu)); }
  void i8(int v) { u8(static_cast<unsigned>(v) & 0xFFu); }
  void u16(unsigned v) {
    u8(v & 0xFFu);
    u8((v >> 8) & 0xFFu);
  }
  void i16(int v) { u16(static_cast<unsigned>(v) & 0xFFFFu); }
  void f32(float v) {
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
    u16(bits & 0xFFFFu);
    u16(bits >> 16);
  }
  void text(std::string_view t) { s_.append(t); }
  void pad_to_block() {
    s_.resize((s_.size() + kBlockBytes - 1) / kBlockBytes * kBlockBytes, '\0');
  }
  std::size_t size() const { return s_.size(); }
  std::string& str() { return s_; }

 private:
  std::string s_;
};

// One group or parameter record, without its chain offset (added when the section is joined).
struct Record {
  int id = 0;  ///< < 0 group, > 0 parameter of group −id
  std::string name;
  std::string body;  ///< everything after the offset word
};

Record group_record(int id, const std::string& name, const std::string& description) {
  Out body;
  body.u8(static_cast<unsigned>(description.size()));
  body.text(description);
  return {-id, name, body.str()};
}

Record param_record(int group, const std::string& name, int type,
                    const std::vector<std::size_t>& dims, const std::string& values) {
  Out body;
  body.i8(type);
  body.u8(static_cast<unsigned>(dims.size()));
  for (const std::size_t d : dims) body.u8(static_cast<unsigned>(d));
  body.text(values);
  body.u8(0);  // no description
  return {group, name, body.str()};
}

std::string int16_values(std::initializer_list<unsigned> words) {
  Out o;
  for (const unsigned w : words) o.u16(w);
  return o.str();
}

std::string float_value(float v) {
  Out o;
  o.f32(v);
  return o.str();
}

Record string_param(int group, const std::string& name, const std::string& value) {
  return param_record(group, name, -1, {value.size()}, value);
}

// The parameter section, padded to whole blocks: 4-byte header, then the records chained.
std::string parameter_section(const std::vector<Record>& records, const std::string& path) {
  Out o;
  o.u8(1);
  o.u8(kC3dKey);
  o.u8(0);   // block count, set below
  o.u8(84);  // Intel
  for (std::size_t i = 0; i < records.size(); ++i) {
    const Record& r = records[i];
    const std::size_t to_next = 2 + r.body.size();
    if (to_next > 32767) {
      throw InputError(path + ": cannot write C3D: parameter " + r.name + " needs " + num(to_next) +
                       " bytes, more than a record holds (32767)");
    }
    o.i8(static_cast<int>(r.name.size()));
    o.i8(r.id);
    o.text(r.name);
    o.u16(i + 1 == records.size() ? 0u : static_cast<unsigned>(to_next));  // 0: the last record
    o.text(r.body);
  }
  o.u8(0);  // terminator
  o.u8(0);
  o.pad_to_block();
  const std::size_t blocks = o.size() / kBlockBytes;
  if (blocks > 255) {
    throw InputError(path + ": cannot write C3D: the labels need " + num(blocks) +
                     " parameter blocks, more than the format's 255");
  }
  o.str()[2] = static_cast<char>(blocks);
  return std::move(o.str());
}

// POINT:Y_SCREEN for an up axis: the axis drawn upwards on screen.
std::string screen_axis(motion::UpAxis axis) {
  switch (axis) {
    case motion::UpAxis::x:
      return "+X";
    case motion::UpAxis::y:
      return "+Y";
    case motion::UpAxis::z:
      return "+Z";
    case motion::UpAxis::minus_x:
      return "-X";
    case motion::UpAxis::minus_y:
      return "-Y";
    case motion::UpAxis::minus_z:
      return "-Z";
  }
  return "+Z";
}

void check_writable(const std::string& path, const motion::RawMotion& m) {
  const auto fail = [&](const std::string& what) {
    throw InputError(path + ": cannot write C3D: " + what);
  };
  const std::size_t n = m.names.size();
  if (n == 0 || n > 65535) fail(num(n) + " points; a C3D holds 1 to 65535");
  if (m.frames == 0) fail("the motion has no frames");
  if (m.frames > 0xFFFFFFFFull - 65535) fail(num(m.frames) + " frames; at most 2^32 − 65536");
  if (m.positions.size() / 3 / n != m.frames || m.positions.size() != m.frames * n * 3) {
    fail("positions hold " + num(m.positions.size()) +
         " values, expected frames × points × 3 = " + num(m.frames) + " × " + num(n) + " × 3");
  }
  if (!std::isfinite(m.rate_hz) || m.rate_hz <= 0 || m.rate_hz > motion::kMaxFrameRateHz) {
    fail("the frame rate is " + detail::to_text(m.rate_hz) + " Hz; expected (0, 1e6]");
  }
  for (const auto& name : m.names) {
    if (name.size() > 255)
      fail("the name \"" + name.substr(0, 20) + "…\" is longer than 255 bytes");
  }
}

}  // namespace

motion::RawMotion read_c3d(const std::string& path) {
  const std::string data = detail::read_file(path, detail::kMotionFileLimit);
  return Reader(path, data).read();
}

void write_c3d(const std::string& path, const motion::RawMotion& m) {
  check_writable(path, m);
  const std::size_t n = m.names.size();
  const std::uint64_t frames = m.frames;
  const float rate = static_cast<float>(m.rate_hz);

  // First frame from first_time_s (the reader's (first − 1) / rate), when it is a frame time ≥ 0.
  std::uint64_t first = 1;
  if (std::isfinite(m.first_time_s) && m.first_time_s >= 0) {
    const double f = std::round(m.first_time_s * m.rate_hz);
    if (f < 65535.0) first = static_cast<std::uint64_t>(f) + 1;
  }
  const std::uint64_t last = first + frames - 1;

  std::size_t label_length = 1;
  for (const auto& name : m.names) label_length = std::max(label_length, name.size());
  // Labels go 255 (or fewer, so that a record stays under 32 KiB) per parameter: LABELS, LABELS2…
  const std::size_t per_record = std::min<std::size_t>(255, 32000 / label_length);

  const auto build = [&](unsigned data_start) {
    std::vector<Record> r;
    constexpr int kPoint = 1, kAnalog = 2, kTrial = 3;
    r.push_back(group_record(kPoint, "POINT", "3-D point parameters"));
    r.push_back(param_record(kPoint, "USED", 2, {}, int16_values({static_cast<unsigned>(n)})));
    r.push_back(param_record(kPoint, "SCALE", 4, {}, float_value(-1.0f)));
    r.push_back(param_record(kPoint, "RATE", 4, {}, float_value(rate)));
    r.push_back(param_record(kPoint, "DATA_START", 2, {}, int16_values({data_start})));
    r.push_back(param_record(
        kPoint, "FRAMES", 2, {},
        int16_values({static_cast<unsigned>(std::min<std::uint64_t>(frames, 65535))})));
    if (frames > 65535) {
      r.push_back(
          param_record(kPoint, "LONG_FRAMES", 4, {}, float_value(static_cast<float>(frames))));
    }
    for (std::size_t begin = 0, k = 1; begin < n; begin += per_record, ++k) {
      const std::size_t count = std::min(per_record, n - begin);
      std::string values;
      for (std::size_t i = begin; i < begin + count; ++i) {
        std::string label = m.names[i];
        label.resize(label_length, ' ');
        values += label;
      }
      r.push_back(param_record(kPoint, k == 1 ? "LABELS" : "LABELS" + num(k), -1,
                               {label_length, count}, values));
    }
    r.push_back(string_param(kPoint, "UNITS", motion::to_string(m.unit)));
    const std::string y_screen = screen_axis(m.up_axis);
    const std::string x_screen =
        m.up_axis == motion::UpAxis::x || m.up_axis == motion::UpAxis::minus_x ? "+Y" : "+X";
    r.push_back(string_param(kPoint, "X_SCREEN", x_screen));
    r.push_back(string_param(kPoint, "Y_SCREEN", y_screen));
    r.push_back(group_record(kAnalog, "ANALOG", "Analog data parameters"));
    r.push_back(param_record(kAnalog, "USED", 2, {}, int16_values({0})));
    r.push_back(param_record(kAnalog, "RATE", 4, {}, float_value(rate)));
    r.push_back(group_record(kTrial, "TRIAL", "Trial parameters"));
    const auto words = [](std::uint64_t v) {
      return int16_values(
          {static_cast<unsigned>(v & 0xFFFFu), static_cast<unsigned>((v >> 16) & 0xFFFFu)});
    };
    r.push_back(param_record(kTrial, "ACTUAL_START_FIELD", 2, {2}, words(first)));
    r.push_back(param_record(kTrial, "ACTUAL_END_FIELD", 2, {2}, words(last)));
    // The names are written as they are: no subject prefix to strip on reading ("Bob:LFHD" stays).
    constexpr int kSubjects = 4;
    r.push_back(group_record(kSubjects, "SUBJECTS", "Subjects"));
    r.push_back(param_record(kSubjects, "USES_PREFIXES", 2, {}, int16_values({0})));
    return parameter_section(r, path);
  };
  std::string params = build(0);
  const unsigned data_start = static_cast<unsigned>(2 + params.size() / kBlockBytes);
  params = build(data_start);  // same size: DATA_START is a fixed-size word

  Out o;
  o.u8(2);  // parameter section at block 2
  o.u8(kC3dKey);
  o.u16(static_cast<unsigned>(n));
  o.u16(0);  // analog samples per frame
  o.u16(static_cast<unsigned>(first));
  o.u16(static_cast<unsigned>(std::min<std::uint64_t>(last, 65535)));
  o.u16(0);  // maximum interpolation gap
  o.f32(-1.0f);
  o.u16(data_start);
  o.u16(1);  // analog samples per frame per channel (no channels; 1 keeps ratios defined)
  o.f32(rate);
  o.str().resize(std::size_t{2} * 147, '\0');  // words 13–147 reserved
  o.u16(0);                       // word 148: no label and range section
  o.u16(0);                       // word 149
  o.u16(0x3039);                  // word 150: four-character event labels
  o.u16(0);                       // word 151: no events
  o.pad_to_block();
  o.text(params);
  o.str().reserve(o.size() + static_cast<std::size_t>(frames) * n * 16 + kBlockBytes);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t k = 0; k < n; ++k) {
      const double* p = &m.positions[(f * n + k) * 3];
      const bool present = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
      for (std::size_t c = 0; c < 3; ++c) o.f32(present ? static_cast<float>(p[c]) : 0.0f);
      o.f32(present ? 0.0f : -1.0f);
    }
  }
  o.pad_to_block();
  detail::write_file_atomically(path, o.str());
}

}  // namespace keypose::io
