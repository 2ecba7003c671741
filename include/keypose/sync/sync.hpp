// One clock for motion and music (beyond the paper, which assumes the two are in sync).
//
// An alignment maps motion time t (frame / rate) to song time s = offset_s + t / rate_ratio.
// On it, the beats (song time) give every motion instant a beat phase u(s): k + (s − b_k) /
// (b_{k+1} − b_k) between beats k and k + 1. Two views of how strongly the motion follows them:
//
//   energy lock   the motion energy x(t) = E_G(t) + E_L(t), per cycle c of m beats (m = 1: the
//                 beat; m = 2, 3, 4: a bar), z_c = Σ_{t∈c} (x(t) − x̄_c) e^{−2πi φ(t)} with
//                 φ = u/m − c the phase in the cycle; lock = |Σ_c z_c| / Σ_c |z_c| ∈ [0, 1]
//                 (the amplitude-weighted mean resultant length of the cycles' phases) and
//                 its Rayleigh test with n = (Σ|z_c|)² / Σ|z_c|² cycles;
//   pause phases  each pause candidate's phase around its nearest beat, u − round(u) ∈ [−½, ½):
//                 mean resultant length R, Rayleigh p, mean phase (the dancer's lead or lag).
//
// The estimate searches rate ratios within 1 ± max_drift for the one that makes these strongest,
// and the offset that puts the pauses on the beats (docs/method.md, "Sync").
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/keypose/evidence.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"

namespace keypose::sync {

/// Song time of motion time t: offset_s + t / rate_ratio.
struct Alignment {
  double offset_s = 0.0;   ///< song time of motion frame 0
  double rate_ratio = 1.0; ///< motion clock / song clock: seconds on the motion's clock per song second
  double song_time_s(double motion_s) const noexcept { return offset_s + motion_s / rate_ratio; }
  double motion_time_s(double song_s) const noexcept { return (song_s - offset_s) * rate_ratio; }
  friend bool operator==(const Alignment&, const Alignment&) = default;
};

enum class Mode {
  automatic,  ///< estimate, and apply what the evidence supports (default)
  off,        ///< measure only: the offset and clock the files (or options) give
};
const char* to_string(Mode mode) noexcept;
/// Parses "auto" or "off". Throws OptionError.
Mode parse_mode(std::string_view text);

struct Options {
  Mode mode = Mode::automatic;
  /// The offset is searched within ± this of the given one, seconds; 0 (default) = ± one beat
  /// period. Range [0, 60] s. The pauses fix the offset modulo one beat: the estimate is the
  /// correction nearest to zero.
  double search_s = 0.0;
  /// Rate ratios within 1 ± max_drift are searched. Default 0.03 (3 %). Range [0, 0.1]; 0 searches
  /// the offset only.
  double max_drift = 0.03;
  /// Length of the windows of the drift view (locks and pause phases per window, each half a
  /// window after the last), seconds. Default 20 (ten bars of a slow waltz). Range [4, 600].
  double window_s = 20.0;
  /// The keypose window (keypose::Options::window_s), for the evidence that decides whether an
  /// estimate is applied.
  double keypose_window_s = 0.1;
  void validate() const;
};

/// Phase locking of the motion energy to cycles of `beats_per_cycle` beats.
struct Lock {
  int beats_per_cycle = 1;
  double lock = 0.0;              ///< [0, 1]; 0 without cycles
  double p_value = 1.0;           ///< Rayleigh test with n = effective_cycles
  std::size_t cycles = 0;         ///< cycles with enough valid frames
  double effective_cycles = 0.0;  ///< (Σ|z_c|)² / Σ|z_c|²
  double peak_phase = 0.0;        ///< phase of the energy's peak in the cycle, [0, 1)
};

/// Circular statistics of phases in [−½, ½) (cycles).
struct PhaseStats {
  std::size_t n = 0;
  double resultant_length = 0.0;  ///< |mean of e^{2πiφ}|, [0, 1]
  double rayleigh_p = 1.0;
  double mean_phase = 0.0;        ///< the circular mean, [−½, ½); 0 without phases
  /// The circular standard error of the mean phase, cycles (Fisher 1993, eq. 4.21); NaN for
  /// fewer than 2 phases.
  double mean_phase_se = 0.0;
  std::vector<std::size_t> histogram;  ///< counts in equal bins over [−½, ½)
};

/// Circular statistics of `phases` (cycles; any real values, taken modulo 1 into [−½, ½)), with
/// a histogram of `bins` bins (≥ 1).
PhaseStats phase_stats(std::span<const double> phases, std::size_t bins = 20);

/// The Rayleigh test of uniformity for n phases (n may be fractional: an effective count) whose
/// mean resultant length is R: p = exp(√(1 + 4n + 4(n² − (nR)²)) − (1 + 2n)) (Zar, Biostatistical
/// Analysis, eq. 27.4), in [0, 1]; 1 for n < 2.
double rayleigh_p(double n, double resultant_length);

/// The motion as the sync sees it.
struct MotionSignal {
  double rate_hz = 0.0;              ///< of `energy`
  /// E_G + E_L, NaN where undefined or invalid: per frame, or for a motion at 50 Hz or more the means
  /// of blocks of ⌊rate / 25⌋ frames (the energy is smooth over its 0.2-s window already).
  std::vector<double> energy;
  std::vector<double> candidates_s;  ///< pause candidates, motion time, ascending
};
/// From a clip and its pauses (motion time = frame / the clip's rate).
MotionSignal motion_signal(const motion::Clip& clip, const pause::Result& pauses);

/// One window of the drift view.
struct Window {
  double start_s = 0.0;  ///< motion time
  double end_s = 0.0;
  Lock beat;
  Lock bar;                ///< at the take's beats per bar
  std::size_t candidates = 0;
  double lag_s = 0.0;      ///< the candidates' mean phase × beat period (NaN without candidates)
};

/// How strongly the motion follows the beats at one alignment.
struct Measure {
  Alignment alignment;
  double beat_period_s = 0.0;      ///< median beat period (song time)
  Lock beat;                       ///< m = 1
  std::array<Lock, 3> bars;        ///< m = 2, 3, 4
  Lock bar;                        ///< the strongest of `bars` (lowest p): the take's bar
  PhaseStats pauses_beat;          ///< pause phases around the beat (20 bins)
  PhaseStats pauses_bar;           ///< pause phases around the bar of bar.beats_per_cycle beats
  /// The pauses' mean phase as a time: negative = before the beat (the dancer leads).
  double lag_s = 0.0;
  std::vector<Window> windows;
};

/// Measures the sync at `alignment`. `beats_s` in song time, ascending.
Measure measure(const MotionSignal& motion, std::span<const double> beats_s,
                const Alignment& alignment, double window_s = 20.0);

/// The estimate of the alignment from the dance.
struct Estimate {
  /// "pauses" (the candidates follow the beat: offset and ratio), "energy" (the motion's beat or
  /// bar periodicity: the ratio only), or "none" (no evidence strong enough).
  std::string basis = "none";
  Alignment alignment;             ///< the estimate (the given one when basis is none)
  double offset_se_s = 0.0;        ///< standard errors (0 when not estimated)
  double rate_ratio_se = 0.0;
  int beats_per_cycle = 1;         ///< the cycle of the evidence used
  /// The beat grid the pauses were measured on: 0 the music's, i > 0 other_grids[i − 1] (a
  /// metrical level of it, when the music's level is not the dance's).
  std::size_t grid = 0;
  double grid_period_s = 0.0;      ///< its median beat period
  double p_value = 1.0;            ///< of the evidence at the estimate, corrected for the search
  double statistic_given = 0.0;    ///< Rayleigh Z = n R² of that evidence at the given alignment
  double statistic = 0.0;          ///< and at the estimate
  bool offset_at_bound = false;    ///< the best offset lies on the search's bound
  bool drift_at_bound = false;     ///< the best ratio lies on 1 ± max_drift
};

/// Searches the alignment near `given`. The pauses are also tried on `other_grids` (other
/// metrical levels of the music, song time, ascending), each corrected for the grids tried.
Estimate estimate(const MotionSignal& motion, std::span<const double> beats_s,
                  const Alignment& given, const Options& options,
                  std::span<const std::vector<double>> other_grids = {});

/// Everything the sync did for one analysis.
struct Result {
  Mode mode = Mode::automatic;
  Alignment given;        ///< what the files (or options) said
  Alignment used;         ///< what the analysis used
  bool applied = false;   ///< used differs from given
  Estimate estimate;      ///< (basis none when mode is off)
  /// The keypose evidence at `given` and at the estimate (when there is one), on the beat grid the
  /// estimate was found on (Estimate::grid).
  keypose::Evidence evidence_given;
  keypose::Evidence evidence_estimate;
  std::string decision;   ///< why the estimate was or was not applied, in words
  Measure measure;        ///< at `used`
  std::vector<std::string> warnings;
};

/// The alpha of the sync's decisions: an estimate needs evidence with p below this (after the
/// correction for the search), and is applied only when it improves the keypose evidence by at
/// least kImprovementFactor (pauses) or the energy's Rayleigh statistic by kMinStatisticGain.
inline constexpr double kStrongP = 1e-3;
inline constexpr double kImprovementFactor = 100.0;
inline constexpr double kMinStatisticGain = 10.0;
/// An estimate from the pauses on another metrical level than the music's is applied only when
/// its evidence there is this many times stronger than on the music's beats (the beat level's
/// kLevelFactor): the dance follows that level.
inline constexpr double kOtherLevelFactor = 1000.0;

/// Measures at `given`, estimates (mode automatic) and decides. `clip` and `pauses` are on the
/// clock of `given` (motion time = frame / clip rate).
Result synchronise(const motion::Clip& clip, const pause::Result& pauses,
                   std::span<const double> beats_s, const Alignment& given, const Options& options,
                   std::span<const std::vector<double>> other_grids = {});

}  // namespace keypose::sync
