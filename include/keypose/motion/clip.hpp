// Motion data: raw as a file says it, and the prepared clip that every later stage trusts.
//
//   reader ─► RawMotion (names, native units and axes, native rate, what the file said)
//          ─► prepare()  (validate once; frozen runs → invalid; unseen points dropped;
//                         units → metres; gaps filled; up axis → +y; optional low-pass;
//                         body centre and heading pair found)
//          ─► Clip       (immutable; metres, right-handed, y up)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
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

/// Which file axis points up (`minus_z`: the file's −z points up, i.e. its z points down).
/// Internally +y is up; prepare() rotates the others onto it with a proper rotation.
enum class UpAxis { x, y, z, minus_x, minus_y, minus_z };
/// "x", "y", "z", "-x", "-y" or "-z".
const char* to_string(UpAxis axis) noexcept;
/// Parses "x", "y", "z", "-x", "-y", "-z" (also "+x" …; case-insensitive). Throws OptionError.
UpAxis parse_up_axis(std::string_view text);

/// The highest frame rate a motion may have, Hz. Capture systems record at most tens of kHz (at
/// a reduced field of view); a rate beyond this comes from a corrupt or misread field (a frame
/// time or time column not in seconds). The readers refuse it where the file states it;
/// prepare() refuses a RawMotion built with one.
inline constexpr double kMaxFrameRateHz = 1.0e6;

/// Where a motion's frame rate comes from, and what the file says of the song interval it
/// covers (docs/formats.md, "Dance folder: time base").
struct TimeBase {
  /// "file" (the rate the file states), "given" (a rate given by the user, --rate-hz),
  /// "assumed" (a format that stores none: AMC's CMU 120 Hz), "span"
  /// (a dance folder: its frames spread over the song interval config.json names) or "nominal"
  /// (a dance folder read at the format's 25 Hz).
  std::string rule = "file";
  /// The rate the format, the file or the user names (a dance folder's 25 Hz); equals the rate
  /// but for "span" and after a sync correction. Windows counted in frames (the pause stage's)
  /// follow it, so that a clock correction of a percent does not change them.
  double nominal_rate_hz = 0.0;
  /// The song interval the take covers, seconds of song time, when the files say (a dance
  /// folder's start_position / 25 and end_position / 25); NaN otherwise.
  double span_start_s = std::numeric_limits<double>::quiet_NaN();
  double span_end_s = std::numeric_limits<double>::quiet_NaN();
  friend bool operator==(const TimeBase&, const TimeBase&) = default;
};

/// Motion exactly as a file holds it. Readers fill this and never convert.
struct RawMotion {
  std::string source;            ///< path of the file or folder read
  std::string format;            ///< e.g. "dance-folder"
  double rate_hz = 0.0;          ///< frames per second as stored (or given); ≤ kMaxFrameRateHz
  TimeBase time_base;            ///< where rate_hz comes from (nominal_rate_hz 0 = rate_hz)
  std::size_t frames = 0;        ///< frames really held by the file
  std::vector<std::string> names;  ///< one per stored point
  /// frames × points × 3, row-major (frame, point, xyz), in `unit`, axes as in the file.
  /// A missing sample is NaN.
  std::vector<double> positions;
  LengthUnit unit = LengthUnit::metre;
  bool unit_stated = true;       ///< false when the file does not say (the reader's assumption)
  UpAxis up_axis = UpAxis::y;
  bool up_axis_stated = true;    ///< false when the file does not say (the reader's assumption)
  double first_time_s = 0.0;     ///< time of frame 0 in the file's own clock (C3D first frame, TRC time)
  /// Format-specific facts for `keypose info` (e.g. {"processor", "DEC"}, {"storage", "int16"}).
  std::vector<std::pair<std::string, std::string>> facts;
  /// Per frame, 1 where the reader itself saw a frozen stream (e.g. a root track that repeats
  /// bit for bit while the rest moves), every frame of such a run flagged. Empty means "none
  /// seen". prepare() adds its own check, and counts a run of these flags only when it is at
  /// least PrepareOptions::frozen_min_frames long (none when that is 0).
  std::vector<std::uint8_t> reader_frozen;
  std::vector<Bone> bones;                  ///< optional
  std::vector<std::size_t> centre_points;   ///< body centre = mean of these points (eq. 3's v_c)
  /// (left, right) points across the hips whose horizontal direction gives the heading.
  std::optional<std::array<std::size_t, 2>> heading_pair;
  double audio_offset_s = 0.0;   ///< time in the song at which frame 0 plays
  std::string audio_path;        ///< a song found beside the motion, if any ("" when none)
  std::vector<std::string> warnings;
};

/// How gaps (missing samples of a point) are filled.
enum class GapFill {
  none,    ///< left as gaps
  linear,  ///< straight line between the samples either side
  cubic,   ///< shape-preserving piecewise cubic (PCHIP, Fritsch–Carlson): no overshoot (default)
};
const char* to_string(GapFill fill) noexcept;
/// Parses "none", "linear" or "cubic". Throws OptionError.
GapFill parse_gap_fill(std::string_view text);

/// Options of prepare().
struct PrepareOptions {
  /// A run of at least this many consecutive bit-identical frames is a frozen capture and is
  /// marked invalid. 2 (one exact repeat) by default: real capture noise never repeats every
  /// coordinate of every point bit for bit. 0 disables the check. Range 0 or ≥ 2. Judged on the
  /// data as stored, before any gap filling or filtering; the reader's flags (reader_frozen) by
  /// the same length.
  std::size_t frozen_min_frames = 2;
  /// The file's up axis, overriding what it says and what the data shows. Unset (default): the
  /// axis the file states, unless it states none or the data contradicts it (the body's long
  /// axis; the floor side: the end whose extreme moves least, or head and feet found by name),
  /// then the detected one, with a warning. Fewer than 8 points: no detection.
  std::optional<UpAxis> up_axis;
  bool detect_up_axis = true;  ///< false: trust the file (or `up_axis`) without looking
  GapFill gap_fill = GapFill::cubic;
  /// Gaps (runs of missing samples of one point) of at most this duration (missing frames /
  /// rate) with samples on both sides are filled; longer ones and gaps at either end stay
  /// gaps (their frames are invalid). Default 0.25 s: shorter than half a beat at 120 BPM, so
  /// that a fill never hides or invents a whole pause. Range [0, 10] s; 0 fills nothing.
  double max_gap_s = 0.25;
  /// Zero-phase low-pass, Hz: a 2nd-order Butterworth section run forwards then backwards (4th
  /// order, no phase shift) over each stretch of a point without gaps; `lowpass_hz` is the −3 dB
  /// frequency of the whole (forward + backward) filter. 0 = off (default). Range 0 or
  /// (0, rate / 2).
  double lowpass_hz = 0.0;
  /// Points never seen in any frame are dropped (with a warning). Default true.
  bool drop_unseen = true;
  /// Body centre by point names (their mean); empty = the reader's choice, else the pelvis
  /// points found by name (LASI/RASI/LPSI/RPSI, LFWT/RFWT/LBWT/RBWT, Hips, pelvis, root, waist,
  /// hip joints), else the centroid of all points. A name that is not a point is an OptionError.
  std::vector<std::string> centre_names;
  /// Heading pair (left, right) by point names; empty = the reader's, else found by name
  /// (LASI/RASI, LFWT/RFWT, LeftUpLeg/RightUpLeg, lhipjoint/rhipjoint, …), else none. Two names
  /// or none.
  std::vector<std::string> heading_names;
  /// Throws OptionError naming the option and its range (the rate-dependent bound of
  /// `lowpass_hz` is checked by prepare()).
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
  /// Where the rate comes from (TimeBase; nominal_rate_hz is always set, to rate_hz when the
  /// file names no other).
  const TimeBase& time_base() const noexcept { return time_base_; }
  std::size_t frames() const noexcept { return frames_; }
  std::size_t markers() const noexcept { return markers_; }
  /// The length of the take, frames / rate (each frame stands for 1 / rate): what summary.csv,
  /// result.json and `keypose info` call duration_s. 0 without frames.
  double duration_s() const noexcept;
  /// The time of the last frame, (frames − 1) / rate: the end of the motion's time line (a beat
  /// after it falls on no frame). 0 without frames.
  double last_frame_s() const noexcept;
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
  /// The file axis that prepare() rotated onto +y (the option's, the file's or the detected one).
  UpAxis up_axis() const noexcept { return up_axis_; }
  /// True when `up_axis()` comes from looking at the data (the file stated none, or the data
  /// contradicted it), not from the file or the options.
  bool up_axis_detected() const noexcept { return up_axis_detected_; }
  /// Names of the points dropped because no frame ever saw them.
  const std::vector<std::string>& dropped_points() const noexcept { return dropped_points_; }
  /// Samples (point × frame) filled by gap filling.
  std::size_t filled_samples() const noexcept { return filled_samples_; }
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }

  /// Body centre of frame f (mean of the centre markers), metres.
  std::array<double, 3> centre(std::size_t f) const noexcept;

 private:
  friend Clip prepare(RawMotion raw, const PrepareOptions& options);
  friend Clip restamped(Clip clip, double rate_hz, double audio_offset_s, std::string rule);

  std::string source_;
  std::string format_;
  double rate_hz_ = 0.0;
  TimeBase time_base_;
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
  UpAxis up_axis_ = UpAxis::y;
  bool up_axis_detected_ = false;
  std::vector<std::string> dropped_points_;
  std::size_t filled_samples_ = 0;
  std::vector<std::string> warnings_;
};

/// Validates a raw motion once and turns it into a Clip, in this order: frozen runs found on the
/// data as stored; points never seen dropped (names, bones, centre and heading remapped); units →
/// metres; short gaps filled; up axis chosen (options, file, detection) and rotated onto +y (a
/// proper rotation); optional zero-phase low-pass; body centre and heading pair resolved (by
/// options, reader, or point names); frozen frames and frames still missing a coordinate marked
/// invalid (docs/formats.md, "Preparation (all formats)"). Throws InputError when the raw motion is inconsistent (sizes, rate, indices), naming
/// its source; OptionError for options that do not fit it (a centre name that is not a point, a
/// low-pass cutoff at or above rate / 2).
Clip prepare(RawMotion raw, const PrepareOptions& options = {});

/// The same clip on another clock: frame f at time f / rate_hz, frame 0 at song time
/// audio_offset_s. What a sync correction does (the rate ratio and the offset between motion and
/// song, docs/method.md "Sync"); positions, validity and everything else are unchanged.
/// `rule` is recorded as the time base's rule (its nominal rate stays). Throws OptionError for a
/// rate outside (0, kMaxFrameRateHz] or a non-finite offset.
Clip restamped(Clip clip, double rate_hz, double audio_offset_s, std::string rule);

/// The file axis that points up, as prepare() chooses it: `option` when given, else the file's
/// unless it states none (then the detected one) or a whole body contradicts it (a long axis of
/// ≥ 1.2 m with a clear sign; docs/formats.md, "Up axis from the data"). Warnings (an override, a
/// guessed sign, a contradiction too weak to act on) are appended to `warnings`.
UpAxis choose_up_axis(const RawMotion& raw, std::optional<UpAxis> option,
                      std::vector<std::string>& warnings);

/// Turns a raw motion so that its file axis `up` points along +y, by the proper rotation prepare()
/// uses, and records y as its stated up axis: for writing y-up files (OpenSim expects a TRC with
/// y up). Nothing else changes (unit, gaps, names). `keypose convert --y-up`.
void turn_to_y_up(RawMotion& raw, UpAxis up) noexcept;

/// Marks runs of ≥ `min_run` consecutive bit-identical records of `stride` doubles each
/// (1 = frozen). Every frame of such a run is marked, the first one included.
std::vector<std::uint8_t> find_frozen_runs(std::span<const double> records, std::size_t stride,
                                           std::size_t min_run);

}  // namespace keypose::motion
