#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "demo/choreography_internal.hpp"

namespace keypose::demo::detail {

namespace {

constexpr double deg(double d) { return d * std::numbers::pi / 180.0; }

// ---- The floor path -----------------------------------------------------------------------------
// The body centre travels along a closed curve given by its direction θ(s) as a function of arc
// length s: θ(s) = s / R + A · sin(2 s / R). Over one loop (s = 2πR) the direction turns by one
// full revolution and, because the sine term has twice the loop frequency, ∫ e^{iθ} ds over the
// loop vanishes (Jacobi–Anger: no Bessel term of order −1): the curve closes. It is an elongated
// loop about 4.1 m long and 1.7 m wide, 10 m round — the dancer keeps circling the floor, as
// ballroom couples do.
constexpr double kPathRadiusM = 1.6;
constexpr double kPathWobbleRad = 0.6;
constexpr double kPathTableStepM = 0.002;  // chord error < 1 µm at this curvature

double path_direction_rad(double s) {
  return s / kPathRadiusM + kPathWobbleRad * std::sin(2.0 * s / kPathRadiusM);
}

// ---- Travel and turns of the 8 transitions (from pose h to pose h + 1) --------------------------
// Distances at the reference tempo; the odd transitions cross a through beat and are the long,
// travelling ones. The turns of one cycle add up to zero, so the dancer's facing relative to the
// path does not drift except through the glide pivots.
constexpr std::array<double, kPoseCount> kTransitionTravelM = {0.15, 0.50, 0.20, 0.45,
                                                               0.10, 0.50, 0.20, 0.40};
constexpr std::array<double, kPoseCount> kTransitionTurnDeg = {15.0, 135.0, -20.0, -90.0,
                                                               25.0, 90.0,  -20.0, -135.0};
/// Direction of the pivot of each glide hold (0 for holds without a glide).
constexpr std::array<double, kPoseCount> kGlideTurnSign = {0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0};
/// Peak of the minimum-jerk velocity profile relative to its mean (30/16).
constexpr double kMinimumJerkPeakRatio = 1.875;

ArmAngles arm(double azimuth_deg, double raise_deg, double twist_deg, double elbow_deg) {
  return {deg(azimuth_deg), deg(raise_deg), deg(twist_deg), deg(elbow_deg)};
}

LegAngles leg(double azimuth_deg, double raise_deg, double twist_deg, double knee_deg,
              double toe_out_deg, double foot_pitch_deg) {
  return {deg(azimuth_deg), deg(raise_deg),   deg(twist_deg),
          deg(knee_deg),    deg(toe_out_deg), deg(foot_pitch_deg)};
}

Pose pose(double bend_deg, double side_deg, double twist_deg, double nod_deg, ArmAngles left_arm,
          ArmAngles right_arm, LegAngles left_leg, LegAngles right_leg) {
  Pose p;
  p.torso_bend_rad = deg(bend_deg);
  p.torso_side_rad = deg(side_deg);
  p.torso_twist_rad = deg(twist_deg);
  p.head_nod_rad = deg(nod_deg);
  p.left_arm = left_arm;
  p.right_arm = right_arm;
  p.left_leg = left_leg;
  p.right_leg = right_leg;
  return p;
}

std::array<ChoreoPose, kPoseCount> make_poses() {
  // In the order danced. Poses 2k and 2k + 1 are held on consecutive beats, so they are paired
  // for the smaller movements (the fastest marker travels 0.74–0.83 m); a through beat separates
  // 2k + 1 from 2k + 2, and those transitions, 2.6 times as long, carry the bigger changes
  // (≈ 1.0 m) and the big turns.
  //       bend side twist nod  left arm: azimuth raise twist elbow  right arm
  //       left leg: azimuth raise twist knee toe-out foot-pitch     right leg
  return {{
      {"reach up",
       pose(0, 0, 0, -12, arm(60, 155, 0, 12), arm(60, 155, 0, 12),  //
            leg(90, 4, 0, 0, 8, 0), leg(90, 4, 0, 0, 8, 0)),
       false},
      {"open arms, left leg pointed to the side",
       pose(0, 6, 0, 0, arm(90, 90, 0, 5), arm(90, 90, 0, 5),  //
            leg(90, 24, 0, 0, 10, 45), leg(90, 0, 0, 0, 10, 0)),
       true},
      {"side bend to the right, left arm overhead",
       pose(0, 25, 0, 0, arm(75, 160, 30, 35), arm(80, 25, 0, 40),  //
            leg(90, 12, 0, 4, 12, 0), leg(90, 12, 0, 4, 12, 0)),
       false},
      {"left lunge, right arm back",
       pose(-4, 0, 0, 0, arm(5, 135, 0, 5), arm(10, -40, 0, 5),  //
            leg(0, 50, 0, 62, 5, 0), leg(0, -32, 0, 12, 5, 38)),
       false},
      {"forward reach in plie",
       pose(14, 0, 0, 5, arm(8, 88, 0, 8), arm(8, 88, 0, 8),  //
            leg(20, 38, 0, 70, 15, 0), leg(20, 38, 0, 70, 15, 0)),
       false},
      {"torso twist to the left, arms folded",
       pose(0, 0, 50, 0, arm(35, 85, -90, 110), arm(35, 85, -90, 110),  //
            leg(70, 18, 0, 25, 25, 0), leg(70, 18, 0, 25, 25, 0)),
       true},
      {"right knee lift, right arm in goal post",
       pose(-3, 0, 0, 0, arm(20, 95, 0, 60), arm(90, 90, 0, 90),  //
            leg(0, 0, 0, 0, 8, 0), leg(5, 88, 0, 95, 5, 40)),
       false},
      {"arabesque: leaning forward, left leg extended back",
       pose(30, 0, 0, 5, arm(10, 110, 0, 5), arm(90, 85, 0, 10),  //
            leg(0, -40, 0, 5, 5, 30), leg(0, 0, 0, 8, 8, 0)),
       true},
  }};
}

}  // namespace

double minimum_jerk(double tau) noexcept {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

const std::array<ChoreoPose, kPoseCount>& choreography_poses() {
  static const std::array<ChoreoPose, kPoseCount> poses = make_poses();
  return poses;
}

Choreography::Choreography(double tempo_bpm, double motion_start_s, double motion_end_s,
                           Variation variation)
    : beat_period_s_(60.0 / tempo_bpm),
      hold_half_s_(0.5 * kHoldFraction * beat_period_s_),
      variation_(std::move(variation)),
      path_step_m_(kPathTableStepM) {
  assert(tempo_bpm > 0.0 && motion_end_s >= motion_start_s);
  // The first beat whose whole hold lies at or after the motion start opens cycle 0.
  constexpr double kEpsilonS = 1e-9;
  origin_beat_ =
      static_cast<long>(std::ceil((motion_start_s + hold_half_s_) / beat_period_s_ - kEpsilonS));

  // Every hold beat that can matter: a few beats beyond both ends of the motion.
  constexpr long kMarginBeats = 4;
  const long first = static_cast<long>(std::floor(motion_start_s / beat_period_s_)) - kMarginBeats;
  const long last = static_cast<long>(std::ceil(motion_end_s / beat_period_s_)) + kMarginBeats;
  for (long k = first; k <= last; ++k) {
    if (role(k) == BeatRole::hold) holds_.push_back({k, beat_time_s(k)});
  }
  for (const Hold& h : holds_) {
    const auto& skipped = variation_.skipped_beats;
    if (std::find(skipped.begin(), skipped.end(), h.beat) == skipped.end())
      pose_holds_.push_back(h);
  }

  const auto& poses = choreography_poses();
  const double tempo_scale = beat_period_s_ / (60.0 / kReferenceTempoBpm);
  for (std::size_t i = 0; i + 1 < holds_.size(); ++i) {
    const std::size_t h = pose_of(holds_[i].beat);
    ramps_.push_back({holds_[i].time_s + hold_half_s_, holds_[i + 1].time_s - hold_half_s_,
                      kTransitionTravelM[h] * tempo_scale, deg(kTransitionTurnDeg[h])});
  }
  // Glides span one beat centred on the hold, so they ramp up and down inside the neighbouring
  // transitions and run near their peak speed throughout the hold itself.
  for (const Hold& hold : holds_) {
    const std::size_t h = pose_of(hold.beat);
    if (!poses[h].glide) continue;
    const double mean_over_peak = beat_period_s_ / kMinimumJerkPeakRatio;
    ramps_.push_back({hold.time_s - 0.5 * beat_period_s_, hold.time_s + 0.5 * beat_period_s_,
                      kGlideSpeedMPerS * mean_over_peak,
                      kGlideTurnSign[h] * kGlideTurnRadPerS * mean_over_peak});
  }
  at_start_ = progress(motion_start_s);

  // Path table over one closed loop, integrated with Simpson's rule per step; then centred so
  // that the loop circles the middle of the floor.
  const double loop_m = 2.0 * std::numbers::pi * kPathRadiusM;
  const auto steps = static_cast<std::size_t>(std::ceil(loop_m / kPathTableStepM));
  path_step_m_ = loop_m / static_cast<double>(steps);
  path_.resize(steps + 1);
  path_[0] = {0.0, 0.0};
  for (std::size_t i = 0; i < steps; ++i) {
    const double s0 = static_cast<double>(i) * path_step_m_;
    const double a0 = path_direction_rad(s0);
    const double am = path_direction_rad(s0 + 0.5 * path_step_m_);
    const double a1 = path_direction_rad(s0 + path_step_m_);
    const double dx = path_step_m_ / 6.0 * (std::sin(a0) + 4.0 * std::sin(am) + std::sin(a1));
    const double dz = path_step_m_ / 6.0 * (std::cos(a0) + 4.0 * std::cos(am) + std::cos(a1));
    path_[i + 1] = {path_[i][0] + dx, path_[i][1] + dz};
  }
  std::array<double, 2> mean{0.0, 0.0};
  for (std::size_t i = 0; i < steps; ++i) {
    mean[0] += path_[i][0];
    mean[1] += path_[i][1];
  }
  mean[0] /= static_cast<double>(steps);
  mean[1] /= static_cast<double>(steps);
  for (auto& p : path_) {
    p[0] -= mean[0];
    p[1] -= mean[1];
  }
}

long Choreography::cycle_index(long beat) const noexcept {
  return ((beat - origin_beat_) % kCycleBeats + kCycleBeats) % kCycleBeats;
}

BeatRole Choreography::role(long beat) const noexcept {
  return cycle_index(beat) % 3 == 2 ? BeatRole::through : BeatRole::hold;
}

std::size_t Choreography::pose_of(long beat) const noexcept {
  const long c = cycle_index(beat);
  return static_cast<std::size_t>(c - c / 3);
}

Choreography::Progress Choreography::progress(double song_s) const noexcept {
  Progress p;
  for (const Ramp& r : ramps_) {
    const double w = minimum_jerk((song_s - r.start_s) / (r.end_s - r.start_s));
    p.travel_m += r.travel_m * w;
    p.turn_rad += r.turn_rad * w;
  }
  return p;
}

const Pose& Choreography::held_pose(long beat) const noexcept {
  for (const auto& [b, p] : variation_.changed_poses) {
    if (b == beat) return p;
  }
  return choreography_poses()[pose_of(beat)].pose;
}

BodyState Choreography::at(double song_s) const {
  assert(!pose_holds_.empty());
  BodyState state;

  // The last hold that has begun at song_s.
  auto it =
      std::upper_bound(pose_holds_.begin(), pose_holds_.end(), song_s,
                       [this](double t, const Hold& h) { return t < h.time_s - hold_half_s_; });
  if (it == pose_holds_.begin()) {
    state.pose = held_pose(pose_holds_.front().beat);
  } else {
    const Hold& prev = *(it - 1);
    const Pose& from = held_pose(prev.beat);
    if (song_s <= prev.time_s + hold_half_s_ || it == pose_holds_.end()) {
      state.pose = from;
    } else {
      const Hold& next = *it;
      const double start = prev.time_s + hold_half_s_;
      const double end = next.time_s - hold_half_s_;
      state.pose =
          blend(from, held_pose(next.beat), minimum_jerk((song_s - start) / (end - start)));
    }
  }

  const Progress now = progress(song_s);
  const double s = now.travel_m - at_start_.travel_m;  // along the path since the motion start
  const double loop_m = path_step_m_ * static_cast<double>(path_.size() - 1);
  double u = std::fmod(s, loop_m);
  if (u < 0.0) u += loop_m;
  const double fi = u / path_step_m_;
  const auto i = std::min(static_cast<std::size_t>(fi), path_.size() - 2);
  const double w = fi - static_cast<double>(i);
  state.x_m = path_[i][0] + w * (path_[i + 1][0] - path_[i][0]);
  state.z_m = path_[i][1] + w * (path_[i + 1][1] - path_[i][1]);
  state.heading_rad = path_direction_rad(s) + (now.turn_rad - at_start_.turn_rad);
  return state;
}

}  // namespace keypose::demo::detail
