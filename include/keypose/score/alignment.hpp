// Motion–music alignment as dance-synthesis papers score it: the Beat Align Score (BAS) in its two
// incompatible definitions (docs/method.md, "Alignment scores"), beside our own figure of how
// close the keyposes' pauses come to their beats.
//
//   FACT / AIST++  (google-research/mint, tools/calculate_beat_scores.py)
//     e(t)   = Σ_j |p_j(t) − p_j(t−1)|, e(0) = 0                       (t = 0 … T−1)
//     motion beats M = strict local minima of e over ±10 frames (SciPy argrelextrema, mode clip)
//     music beats  B = frames round(b · rate) in [0, T)
//     BAS_FACT = (1/|M|) Σ_{m∈M} exp(−min_{b∈B} (m − b)² / (2 · 3²));  0 when M is empty
//
//   Bailando  (lisiyao21/Bailando, utils/beat_align_score.py)
//     v(t)   = (1/J) Σ_j |p_j(t+1) − p_j(t)|                          (t = 0 … T−2)
//     ṽ      = v smoothed by a Gaussian of σ = 5 frames (gaussian_filter1d, reflect, truncate 4)
//     motion beats M = strict local minima of ṽ (order 1, mode clip)
//     music beats  B = frames round(b · rate) in [0, T − 1)
//     BAS_Bailando = (1/|B|) Σ_{b∈B} exp(−min_{m∈M} (m − b)² / (2 · 9))
//
// Both are defined at AIST++'s 60 fps: by default the positions are resampled to 60 Hz (a natural
// cubic spline per coordinate through the frames at k / rate, evaluated at i / 60 while
// i / 60 ≤ (T − 1) / rate) and the beats become 60-Hz frames.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"

namespace keypose::score {

/// AIST++'s frame rate, at which both scores are defined, Hz.
inline constexpr double kReferenceRateHz = 60.0;
/// The highest scoring rate accepted, Hz: beyond it the resampled motion would be mostly made up
/// (and a 4-minute dance would need gigabytes).
inline constexpr double kMaxScoreRateHz = 1000.0;
/// FACT: a motion beat is the strict minimum within ± this many frames.
inline constexpr std::size_t kFactOrder = 10;
/// FACT: σ of the score's Gaussian, frames.
inline constexpr double kFactSigmaFrames = 3.0;
/// Bailando: σ of the smoothing Gaussian, frames, and its truncation (radius ⌊4σ + ½⌋ = 20).
inline constexpr double kBailandoSmoothSigmaFrames = 5.0;
inline constexpr double kBailandoTruncate = 4.0;
/// Bailando: the score's 2σ² (exp(−d² / 2 / 9)), frames².
inline constexpr double kBailandoTwoSigma2 = 18.0;

/// The two definitions.
enum class Variant { fact, bailando };
/// "fact" or "bailando".
const char* to_string(Variant variant) noexcept;
/// Parses "fact" or "bailando" (case-insensitive). Throws OptionError.
Variant parse_variant(std::string_view text);

struct Options {
  /// The rate the scores are computed at, Hz: kReferenceRateHz (default) resamples the positions
  /// to AIST++'s 60 fps; 0 = native (the motion's own rate, no resampling). Range 0 or
  /// (0, kMaxScoreRateHz].
  double rate_hz = kReferenceRateHz;
  /// Throws OptionError naming score_rate and its range.
  void validate() const;
  friend bool operator==(const Options&, const Options&) = default;
};

/// Parses `--score-rate`: "native" (→ 0) or a positive number of Hz up to kMaxScoreRateHz.
/// Throws OptionError naming score_rate.
double parse_score_rate(std::string_view text);

/// One definition's score.
struct VariantScore {
  /// The score in [0, 1]; unset where the reference itself fails (FACT: motion beats but no
  /// music beat, argmin of nothing; Bailando: no music beat, a division by zero, or no motion
  /// beat, min of nothing). The reason is among Alignment::warnings.
  std::optional<double> score;
  std::vector<std::size_t> motion_beats;  ///< frames (at the scoring rate), ascending
  std::vector<std::size_t> music_beats;   ///< distinct beat frames that count, ascending
  std::size_t curve_frames = 0;           ///< length of the motion curve (FACT T, Bailando T − 1)
};

/// Both scores of one motion against one list of beats.
struct Alignment {
  double rate_hz = 0.0;            ///< scoring rate, Hz
  double motion_rate_hz = 0.0;     ///< the motion's own rate, Hz
  bool resampled = false;          ///< positions resampled to rate_hz (false: native)
  std::size_t frames = 0;          ///< T, frames at rate_hz
  std::size_t points = 0;          ///< J: every point of the motion (the joint set)
  std::string joint_set = "all points";
  /// Non-finite samples filled (linear in time between the point's own finite samples of that
  /// coordinate, held at the ends) before scoring.
  std::size_t filled_samples = 0;
  /// The music beats that count for FACT (frame round(b · rate_hz) in [0, T)), motion time, s,
  /// ascending; Bailando uses those with a frame below T − 1.
  std::vector<double> beats_s;
  VariantScore fact;
  VariantScore bailando;
  std::vector<std::string> warnings;
};

/// Both scores of `positions_m` (frames × points × 3, row-major, any unit: the scores are scale
/// free) sampled at `rate_hz` against `beats_s` (motion time, s, any order). Throws OptionError
/// for bad options, a rate outside (0, kMaxFrameRateHz] or a beat that is not finite; InputError
/// when the sizes disagree, there is no frame or point, or a coordinate has no finite sample.
Alignment beat_align(std::span<const double> positions_m, std::size_t frames, std::size_t points,
                     double rate_hz, std::span<const double> beats_s, const Options& options = {});

/// The same for a prepared clip: its world positions of every point, at its rate.
Alignment beat_align(const motion::Clip& clip, std::span<const double> beats_s,
                     const Options& options = {});

// The building blocks, each as its reference computes it (exposed for tests and the bindings).

/// How many frames a motion of `frames` frames at `rate_hz` has at `out_rate_hz`: the i ≥ 0 with
/// i / out_rate_hz ≤ (frames − 1) / rate_hz (1 for a single frame, 0 for none).
std::size_t resampled_frames(std::size_t frames, double rate_hz, double out_rate_hz);

/// `positions` (frames × points × 3) resampled per coordinate by the natural cubic spline through
/// (k / rate_hz, p_k), at i / out_rate_hz for i < resampled_frames(…) (SciPy's
/// CubicSpline(bc_type="natural"); two frames: the straight line; one frame: itself). The
/// positions must be finite.
std::vector<double> resample_cubic(std::span<const double> positions, std::size_t frames,
                                   std::size_t points, double rate_hz, double out_rate_hz);

/// FACT's envelope: e(0) = 0, e(t) = Σ_j |p_j(t) − p_j(t−1)|; length `frames`.
std::vector<double> fact_envelope(std::span<const double> positions, std::size_t frames,
                                  std::size_t points);

/// Bailando's speed: v(t) = (1/J) Σ_j |p_j(t+1) − p_j(t)|; length frames − 1 (0 for < 2 frames).
std::vector<double> bailando_speed(std::span<const double> positions, std::size_t frames,
                                   std::size_t points);

/// SciPy's gaussian_filter1d(x, sigma, mode="reflect", truncate): the correlation with the
/// normalised weights exp(−j² / 2σ²), |j| ≤ ⌊truncate · σ + ½⌋, the signal extended by half-sample
/// symmetric reflection (d c b a | a b c d | d c b a), repeatedly for short signals. sigma > 0.
std::vector<double> gaussian_filter1d(std::span<const double> x, double sigma, double truncate);

/// SciPy's argrelextrema(x, np.less, order, mode="clip"): the i with x[i] < x[clip(i ± s)] for
/// every s in 1 … order, where clip keeps an index inside [0, n − 1]. So neither end is ever one
/// (it would be compared with itself), and a NaN is never one. order ≥ 1.
std::vector<std::size_t> strict_minima(std::span<const double> x, std::size_t order);

/// The distinct frames round(b · rate_hz) (half away from zero) of `beats_s` that lie in
/// [0, limit), ascending.
std::vector<std::size_t> beat_frames(std::span<const double> beats_s, double rate_hz,
                                     std::size_t limit);

/// FACT's score: the mean over `motion_beats` of exp(−d² / 18), d the distance to the nearest of
/// `music_beats`; 0 without motion beats; unset with motion beats but no music beat.
std::optional<double> fact_score(std::span<const std::size_t> motion_beats,
                                 std::span<const std::size_t> music_beats);

/// Bailando's score: the mean over `music_beats` of exp(−d² / 18), d the distance to the nearest
/// of `motion_beats`; unset when either list is empty.
std::optional<double> bailando_score(std::span<const std::size_t> music_beats,
                                     std::span<const std::size_t> motion_beats);

/// One variant's score of a motion (beat_align's number for it). Unset as in VariantScore.
std::optional<double> beat_align_score(std::span<const double> positions_m, std::size_t frames,
                                       std::size_t points, double rate_hz,
                                       std::span<const double> beats_s, Variant variant,
                                       const Options& options = {});

/// How close the pauses that justify the keyposes come to their beats (beyond the references):
/// a keypose sits on its beat's frame by construction, so what can miss is its nearest justifying
/// pause candidate.
struct CandidateShare {
  std::size_t keyposes = 0;          ///< keyposes with at least one justifying candidate
  std::size_t within_1_frame = 0;    ///< of them, those whose nearest candidate is ≤ 1 frame away
  double share = 0.0;                ///< within_1_frame / keyposes (0 without keyposes)
  double mean_abs_offset_frames = 0.0;  ///< mean |candidate frame − keypose frame| (0 without)
};

/// The share for `keyposes` whose candidate indices point into `candidates` (frames of the clip's
/// own rate). Throws std::out_of_range for an index past the list (a programmer error).
CandidateShare candidate_share(const keypose::Result& keyposes,
                               std::span<const pause::Candidate> candidates);

}  // namespace keypose::score
