// The demo's choreography: 8 poses held on beats, "through" beats danced at full speed, and the
// path the dancer travels and turns along. Everything is a pure function of song time, so the
// truth (which beats are holds, which pose each shows) follows from the same numbers that draw
// the motion.
//
// The 12-beat cycle (3 bars of 4/4), beat c of the cycle:
//
//     c:     0   1   2   3   4   5   6   7   8   9  10  11
//     role:  H   H   t   H   H   t   H   H   t   H   H   t      H = hold, t = through
//     pose:  0   1   .   2   3   .   4   5   .   6   7   .
//
// A hold lasts kHoldFraction of a beat period, centred on its beat (the figure arrives half a
// hold before the beat). Between two holds the angles move with a minimum-jerk profile; across
// a through beat that movement spans two beats and passes the beat at its peak speed.
#pragma once

#include <array>
#include <cstddef>
#include <utility>
#include <vector>

#include "demo/body_internal.hpp"

namespace keypose::demo::detail {

inline constexpr std::size_t kPoseCount = 8;
inline constexpr long kCycleBeats = 12;
/// Length of a hold as a fraction of the beat period (the brief: 30–40 %).
inline constexpr double kHoldFraction = 0.36;
/// Tempo at which the travel distances below are given; at other tempi distances scale with the
/// beat period, so that travel speeds do not depend on the tempo.
inline constexpr double kReferenceTempoBpm = 116.0;
/// Peak travel speed during a glide hold, m/s (the body slides, limbs still relative to it).
inline constexpr double kGlideSpeedMPerS = 0.25;
/// Peak turning rate during a glide hold, rad/s (≈ 11°/s: a slow drift of the facing). The
/// method's local energy removes the body centre's velocity but not a rotation about it, so a
/// faster pivot would move hands and feet 0.7–0.8 m from the centre as fast as a real movement;
/// at this rate they move ≤ 0.16 m/s, below the marker noise's own apparent speed.
inline constexpr double kGlideTurnRadPerS = 0.20;

/// One pose of the choreography.
struct ChoreoPose {
  const char* name;
  Pose pose;
  bool glide;  ///< the body slides and pivots while this pose is held
};

/// The 8 poses, in the order danced.
const std::array<ChoreoPose, kPoseCount>& choreography_poses();

enum class BeatRole { hold, through };

/// The figure at one instant: its pose and where its body frame is on the floor.
struct BodyState {
  Pose pose;
  double x_m = 0.0;          ///< body centre on the floor, world x
  double z_m = 0.0;          ///< body centre on the floor, world z
  double heading_rad = 0.0;  ///< the body's forward axis is (sin h, 0, cos h) in the world
};

/// Another performance of the same choreography (the demo's student): holds danced through
/// without stopping, and holds whose pose differs.
struct Variation {
  /// Hold beats the figure moves through: the movement runs from the hold before to the hold
  /// after in one minimum-jerk sweep, at speed on the skipped beat.
  std::vector<long> skipped_beats;
  /// (hold beat, the pose held there instead of the choreography's).
  std::vector<std::pair<long, Pose>> changed_poses;
};

class Choreography {
 public:
  /// The motion covers song times [motion_start_s, motion_end_s]. The cycle is placed so that its
  /// first hold (pose 0) is the first hold whose whole hold lies inside the motion; what comes
  /// before it (the end of an earlier cycle) is danced too.
  Choreography(double tempo_bpm, double motion_start_s, double motion_end_s,
               Variation variation = {});

  double beat_period_s() const noexcept { return beat_period_s_; }
  /// Song time of beat k: k · 60 / tempo, exactly.
  double beat_time_s(long beat) const noexcept {
    return static_cast<double>(beat) * beat_period_s_;
  }
  /// Half the length of a hold, seconds.
  double hold_half_s() const noexcept { return hold_half_s_; }
  /// Song beat at which cycle 0 starts (pose 0 is held on it).
  long cycle_origin_beat() const noexcept { return origin_beat_; }

  BeatRole role(long beat) const noexcept;
  /// Pose held on a hold beat (undefined for a through beat).
  std::size_t pose_of(long beat) const noexcept;

  /// The pose held on a hold beat: the choreography's, or the variation's changed pose.
  const Pose& held_pose(long beat) const noexcept;

  /// Pose and body placement at song time `song_s` (no sway, no noise).
  BodyState at(double song_s) const;

 private:
  struct Ramp {  // a minimum-jerk change of travel and facing over [start_s, end_s]
    double start_s;
    double end_s;
    double travel_m;
    double turn_rad;
  };
  struct Hold {
    long beat;
    double time_s;
  };

  struct Progress {
    double travel_m = 0.0;
    double turn_rad = 0.0;
  };

  long cycle_index(long beat) const noexcept;
  /// Sum of all ramps at song_s (travel along the path, turn of the facing), from an arbitrary
  /// origin; the values at the motion start are subtracted by at().
  Progress progress(double song_s) const noexcept;

  double beat_period_s_;
  double hold_half_s_;
  long origin_beat_ = 0;
  std::vector<Hold> holds_;  // every hold beat around the motion, ascending
  std::vector<Hold> pose_holds_;  // those held (the variation's skipped ones left out)
  Variation variation_;
  std::vector<Ramp> ramps_;
  Progress at_start_;
  // Floor path: positions at equal arc-length steps over one closed loop.
  std::vector<std::array<double, 2>> path_;
  double path_step_m_;
};

/// Minimum-jerk profile: 0 → 1 on τ ∈ [0, 1] with zero velocity and acceleration at both ends.
double minimum_jerk(double tau) noexcept;

}  // namespace keypose::demo::detail
