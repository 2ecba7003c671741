// Motion data: raw as a file says it, and the prepared clip that every later stage trusts.
//
//   reader ─► RawMotion (names, native units and axes, native rate, what the file said)
//          ─► prepare()  (validate once; units → metres; up axis → y; frozen runs → invalid)
//          ─► Clip       (immutable; metres, right-handed, y up)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace keypose::motion {

/// One end of a bone: marker `a`, or the midpoint of markers `a` and `b` (`b == a` for one marker).
struct BoneEnd {
  std::size_t a = 0;
  std::size_t b = 0;
  friend bool operator==(const BoneEnd&, const BoneEnd&) = default;
};

/// A segment drawn between two bone ends (used for pictures only, never for numbers).
struct Bone {
  BoneEnd from;
  BoneEnd to;
  friend bool operator==(const Bone&, const Bone&) = default;
};

/// Length unit of a file's coordinates.
enum class LengthUnit { metre, centimetre, millimetre };

/// Factor that turns a length in `unit` into metres.
double metres_per(LengthUnit unit) noexcept;
/// "m", "cm" or "mm".
const char* to_string(LengthUnit unit) noexcept;

/// Which file axis points up. Internally y is up; prepare() rotates the others onto it.
enum class UpAxis { x, y, z };
const char* to_string(UpAxis axis) noexcept;

/// Motion exactly as a file holds it. Readers fill this and never convert.
struct RawMotion {
  std::string source;            ///< path of the file or folder read
  std::string format;            ///< e.g. "dance-folder"
  double rate_hz = 0.0;          ///< frames per second, as stored (or as given by the user)
  std::size_t frames = 0;        ///< frames really held by the file
  std::vector<std::string> names;  ///< one per stored point
  /// frames × points × 3, row-major (frame, point, xyz), in `unit`, axes as in the file.
  /// A missing sample is NaN.
  std::vector<double> positions;
  LengthUnit unit = LengthUnit::metre;
  UpAxis up_axis = UpAxis::y;
  /// Per frame, 1 where the reader itself saw a frozen stream (e.g. a root track that repeats
  /// bit for bit while the rest moves). Empty means "none seen". prepare() adds its own check.
  std::vector<std::uint8_t> reader_frozen;
  std::vector<Bone> bones;                  ///< optional
  std::vector<std::size_t> centre_points;   ///< body centre = mean of these points (eq. 2's v_c)
  /// (left, right) points across the hips whose horizontal direction gives the heading.
  std::optional<std::array<std::size_t, 2>> heading_pair;
  double audio_offset_s = 0.0;   ///< time in the song at which frame 0 plays
  std::string audio_path;        ///< a song found beside the motion, if any ("" when none)
  std::vector<std::string> warnings;
};

/// Options of prepare().
struct PrepareOptions {
  /// A run of at least this many consecutive bit-identical frames is a frozen capture and is
  /// marked invalid. 2 (one exact repeat) by default: real capture noise never repeats every
  /// coordinate of every point bit for bit. 0 disables the check. Range 0 or ≥ 2.
  std::size_t frozen_min_frames = 2;
  void validate() const;
};

/// Why a frame is not used.
enum class FrameStatus : std::uint8_t {
  valid = 0,
  frozen = 1,      ///< part of a run of bit-identical frames (or a frozen stream the reader saw)
  missing = 2,     ///< a coordinate is missing (NaN) or not finite
};

/// A prepared motion clip: metres, right-handed, y up; immutable.
class Clip {
 public:
  Clip() = default;

  const std::string& source() const noexcept { return source_; }
  const std::string& format() const noexcept { return format_; }
  double rate_hz() const noexcept { return rate_hz_; }
  std::size_t frames() const noexcept { return frames_; }
  std::size_t markers() const noexcept { return markers_; }
  double duration_s() const noexcept;
  double time_s(std::size_t frame) const noexcept { return static_cast<double>(frame) / rate_hz_; }

  /// frames × markers × 3, metres, y up.
  std::span<const double> positions_m() const noexcept { return positions_m_; }
  /// The 3·markers coordinates of one frame.
  std::span<const double> frame(std::size_t f) const noexcept {
    return {positions_m_.data() + f * markers_ * 3, markers_ * 3};
  }
  const std::vector<std::string>& names() const noexcept { return names_; }
  const std::vector<FrameStatus>& status() const noexcept { return status_; }
  bool valid(std::size_t f) const noexcept { return status_[f] == FrameStatus::valid; }
  std::size_t valid_frames() const noexcept { return valid_frames_; }
  const std::vector<Bone>& bones() const noexcept { return bones_; }
  const std::vector<std::size_t>& centre_markers() const noexcept { return centre_markers_; }
  const std::optional<std::array<std::size_t, 2>>& heading_pair() const noexcept {
    return heading_pair_;
  }
  double audio_offset_s() const noexcept { return audio_offset_s_; }
  const std::string& audio_path() const noexcept { return audio_path_; }
  /// What the file said before preparation.
  LengthUnit source_unit() const noexcept { return source_unit_; }
  UpAxis source_up_axis() const noexcept { return source_up_axis_; }
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }

  /// Body centre of frame f (mean of the centre markers), metres.
  std::array<double, 3> centre(std::size_t f) const noexcept;

 private:
  friend Clip prepare(RawMotion raw, const PrepareOptions& options);

  std::string source_;
  std::string format_;
  double rate_hz_ = 0.0;
  std::size_t frames_ = 0;
  std::size_t markers_ = 0;
  std::vector<double> positions_m_;
  std::vector<std::string> names_;
  std::vector<FrameStatus> status_;
  std::size_t valid_frames_ = 0;
  std::vector<Bone> bones_;
  std::vector<std::size_t> centre_markers_;
  std::optional<std::array<std::size_t, 2>> heading_pair_;
  double audio_offset_s_ = 0.0;
  std::string audio_path_;
  LengthUnit source_unit_ = LengthUnit::metre;
  UpAxis source_up_axis_ = UpAxis::y;
  std::vector<std::string> warnings_;
};

/// Validates a raw motion once and turns it into a Clip: units → metres, up axis → y
/// (a right-handed rotation), frozen runs and non-finite frames marked invalid.
/// Throws InputError when the raw motion is inconsistent (sizes, rate, indices), naming its source.
Clip prepare(RawMotion raw, const PrepareOptions& options = {});

/// Marks runs of ≥ `min_run` consecutive bit-identical records of `stride` doubles each
/// (1 = frozen). Every frame of such a run is marked, the first one included.
std::vector<std::uint8_t> find_frozen_runs(std::span<const double> records, std::size_t stride,
                                           std::size_t min_run);

}  // namespace keypose::motion
