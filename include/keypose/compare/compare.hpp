// One performance against another (beyond the paper; docs/compare.md, docs/method.md §9): a
// reference (a master) and another dance of the same choreography (a student), each analysed by
// the method, compared keypose by keypose.
//
//   REF, OTHER ─► analyses (beats, pause candidates, keyposes; in parallel)
//              ─► points matched by name; poses normalised (root, heading, body scale)
//              ─► alignment REF time → OTHER time: beat to beat when both dances are locked to
//                 their music (keypose::Evidence), else DTW of the pose trajectories in REF's
//                 keypose basis
//              ─► per REF keypose: OTHER's hold near the aligned time (hit), its timing (the hold's
//                 centre against REF's, against its beat), its pose difference (total and by part)
//              ─► summary and a score out of 100
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/pipeline/analyze.hpp"
#include "keypose/pipeline/settings.hpp"

namespace keypose::compare {

/// Body parts, from point names (part_of).
enum class Part { arms, legs, trunk, head, other };
inline constexpr std::size_t kPartCount = 5;
/// "arms", "legs", "trunk", "head", "other".
const char* to_string(Part part) noexcept;
/// The part a point belongs to by its name (case-insensitive words and marker codes: "left_elbow",
/// "LELB", "RightForeArm", "lhumerus", "RKNE", "LTOE", "C7", "LFHD", …); unknown names → other.
/// Shoulders and hips are trunk (they move with it).
Part part_of(std::string_view point_name);

/// How REF's time is mapped onto OTHER's.
enum class AlignMode {
  automatic,  ///< beats when both dances are beat-locked (their evidence), else dtw
  beats,      ///< beat to beat (refused when either dance has fewer than two beats)
  dtw,        ///< dynamic time warping of the normalised pose trajectories
};
const char* to_string(AlignMode mode) noexcept;
/// "auto", "beats" or "dtw". Throws OptionError naming --align.
AlignMode parse_align_mode(std::string_view text);

/// A hold is still while the pose stays within this RMS distance of its middle, m: five times
/// the RMS difference two frames of a still pose show under 4 mm marker noise (≈ 8 mm), and a
/// tenth of the ≈ 0.4 m RMS change of a transition between two keyposes.
inline constexpr double kStillM = 0.04;
/// A keypose is hit when OTHER has a pause candidate within ± this fraction of a beat of the
/// aligned time: more than the ±120 ms a student is early or late at 116 BPM (0.23 beat), less
/// than half a beat, so that the next keypose's pause is never taken for this one's.
inline constexpr double kHitWindowBeats = 0.4;
/// OTHER's pause must stay within kStillM of its middle for this long to count as a hold, s (or as
/// long as REF's, when REF's is shorter): two frames at 25 Hz. Moving through a beat at speed
/// stays that still for a frame or less.
inline constexpr double kMinStillS = 0.08;
/// … and for at least this share of REF's hold (its still stretch, aligned): the students' holds
/// in the demo stay 0.77–1.3 times as long as the master's, moving through a beat 0.4 times.
inline constexpr double kMinStillShare = 0.6;
/// Fewer matched points than this: the skeletons are too different to compare.
inline constexpr std::size_t kMinMatchedPoints = 4;
/// A keypose's score: exp(−½ (offset / σ_t)²) · exp(−½ (pose error / σ_p)²) · 100, 0 when missed.
/// σ_t = 100 ms: a tenth of a second late is clearly late to a teacher's eye at ballroom tempi;
/// σ_p = 0.1 m RMS over the body: an arm 30° off is ≈ 0.07 m.
inline constexpr double kScoreTimingSigmaS = 0.1;
inline constexpr double kScorePoseSigmaM = 0.1;

struct Options {
  AlignMode align = AlignMode::automatic;
  /// The analyses of REF and OTHER when they are motions (an analysis folder's own settings are
  /// used for it): the CLI's analysis flags; `audio` names the song of a motion file.
  pipeline::AnalyzeSettings ref_analysis;
  pipeline::AnalyzeSettings other_analysis;
  /// DTW: the rate the trajectories are resampled to, Hz (range [2, 50]), and the Sakoe–Chiba
  /// band's half-width, s (range [1, 120]), beyond the two dances' difference in length.
  double dtw_rate_hz = 10.0;
  double dtw_band_s = 8.0;
  /// Number of PCA components of REF's keyposes the DTW compares (range [1, 32]).
  std::size_t dtw_dim = 8;
  void validate() const;
};

/// One side of the comparison.
struct Side {
  std::string input;   ///< as given (an analysis folder, a dance folder, a motion file)
  std::string motion;  ///< the motion analysed
  std::string song;
  double duration_s = 0.0;
  double song_start_s = 0.0;  ///< song time of frame 0 (the analysis's sync)
  double rate_hz = 0.0;       ///< on the clock used
  std::size_t frames = 0;
  std::size_t points = 0;
  std::size_t keyposes = 0;
  double tempo_bpm = 0.0;
  bool beat_locked = false;  ///< keypose::Evidence::locked
  double beat_lock_p = 1.0;
};

/// How the two bodies were put on one footing.
struct Normalisation {
  std::vector<std::string> points;         ///< matched by name, REF's order
  std::vector<std::string> dropped_ref;    ///< REF's points OTHER lacks
  std::vector<std::string> dropped_other;  ///< OTHER's points REF lacks
  std::vector<std::string> root;           ///< the body centre's points (their mean is the origin)
  std::vector<std::string>
      heading;              ///< (left, right): their line is turned onto the x axis; empty: none
  double body_scale = 1.0;  ///< OTHER's lengths are multiplied by this (REF / OTHER)
  std::string scale_from;   ///< "bones" or "point pairs"
  std::size_t scale_lengths = 0;  ///< how many lengths the median ratio is over
};

/// REF time → OTHER time (song times).
struct Alignment {
  std::string method;           ///< "beats" or "dtw"
  std::string reason;           ///< why (the evidence of both, or the option)
  long beat_shift = 0;          ///< beats: REF beat j ↔ OTHER beat j + beat_shift
  std::vector<double> ref_s;    ///< knots, ascending
  std::vector<double> other_s;  ///< knots, ascending
  /// OTHER's song time at REF song time t: piecewise linear through the knots, the end slopes
  /// beyond them.
  double other_at(double ref_s) const;
  /// The inverse.
  double ref_at(double other_s) const;
};

struct PartError {
  Part part = Part::other;
  double rms_m = 0.0;  ///< RMS distance of its points after normalisation
  std::size_t points = 0;
};

/// One keypose of REF and what OTHER did with it.
struct KeyposeResult {
  std::size_t index = 0;              ///< in REF's keyposes
  std::size_t frame = 0;              ///< REF's frame (its keypose)
  double ref_time_s = 0.0;            ///< song time of REF's hold centre
  double ref_beat_offset_s = 0.0;     ///< REF's hold centre minus its keypose's beat
  std::optional<double> ref_still_s;  ///< how long REF's pose stays within kStillM of its middle, s
  std::optional<double> still_s;      ///< the same of OTHER's pause near the aligned time
  bool hit = false;
  bool outside = false;    ///< the aligned time falls outside OTHER's motion
  double aligned_s = 0.0;  ///< OTHER's song time REF's hold centre maps to
  std::optional<std::size_t> other_frame;
  std::optional<double> other_time_s;   ///< song time of OTHER's hold centre
  std::optional<double> offset_s;       ///< OTHER minus REF (after alignment), s; + = late
  std::optional<double> beat_offset_s;  ///< OTHER's hold centre minus its nearest beat, s
  std::optional<double> pose_error_m;   ///< RMS over the matched points
  std::vector<PartError> parts;         ///< the parts present, in Part order
  std::optional<Part> worst_part;
  std::optional<long> vocabulary_class;  ///< REF's vocabulary class of this keypose, when known
  double score = 0.0;                    ///< 0–100
  std::size_t rank = 0;                  ///< 1 = worst (missed first, then by pose error)
};

struct Summary {
  std::size_t keyposes = 0;
  std::size_t hits = 0;
  std::vector<std::size_t> missed;  ///< indices
  double mean_offset_s = 0.0;       ///< over hits
  double sd_offset_s = 0.0;
  double mean_abs_offset_s = 0.0;
  double mean_beat_offset_s = 0.0;  ///< OTHER against its own beats
  double sd_beat_offset_s = 0.0;
  double mean_pose_error_m = 0.0;
  std::vector<double> part_mean_m;  ///< per Part (NaN where the part has no points)
  std::vector<std::size_t> worst;   ///< up to five indices, worst pose error first (hits)
  double score = 0.0;               ///< 0–100: the mean of the keyposes' scores
  std::string grade;                ///< a word for the score
};

struct Result {
  Side ref;
  Side other;
  Normalisation normalisation;
  Alignment alignment;
  std::vector<KeyposeResult> keyposes;
  Summary summary;
  std::vector<std::string> warnings;
  /// For the page: normalised poses of both (OTHER scaled), frames × points × 3, metres, and the
  /// bones between matched points (REF's; each end the midpoint of two indices into
  /// `normalisation.points`, equal for one point).
  std::vector<double> ref_poses_m;
  std::vector<double> other_poses_m;
  std::vector<std::array<std::size_t, 4>> bones;
};

/// Compares two analyses. `ref_vocabulary`: REF's vocabulary class per keypose (result.json
/// `vocabulary.sequence`), or empty. Throws InputError: REF without keyposes, fewer than
/// kMinMatchedPoints common point names, no overlap in time, beats requested without beats.
Result compare(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
               const Options& options, const std::vector<long>& ref_vocabulary = {});

/// Reads and analyses both inputs (each an analysis folder holding result.json, a dance folder,
/// or a motion file with its song in options' `audio`), in parallel, then compares them.
Result compare(const std::string& ref, const std::string& other, const Options& options = {});

/// compare.json (docs/compare.md).
std::string compare_json(const Result& result);
/// compare.html: the two dancers side by side at the same aligned time, the sortable table.
std::string compare_html(const Result& result);
/// Writes compare.json and compare.html into `out_dir`, all or nothing. Returns the files.
std::vector<std::string> write_compare(const Result& result, const std::string& out_dir);

}  // namespace keypose::compare
