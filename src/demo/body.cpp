#include <Eigen/Geometry>
#include <algorithm>
#include <limits>

#include "demo/body_internal.hpp"

namespace keypose::demo::detail {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

Vec3 to_array(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

double mix(double a, double b, double w) { return a + (b - a) * w; }

ArmAngles blend(const ArmAngles& a, const ArmAngles& b, double w) {
  return {mix(a.azimuth_rad, b.azimuth_rad, w), mix(a.raise_rad, b.raise_rad, w),
          mix(a.twist_rad, b.twist_rad, w), mix(a.elbow_rad, b.elbow_rad, w)};
}

LegAngles blend(const LegAngles& a, const LegAngles& b, double w) {
  return {mix(a.azimuth_rad, b.azimuth_rad, w), mix(a.raise_rad, b.raise_rad, w),
          mix(a.twist_rad, b.twist_rad, w),     mix(a.knee_rad, b.knee_rad, w),
          mix(a.toe_out_rad, b.toe_out_rad, w), mix(a.foot_pitch_rad, b.foot_pitch_rad, w)};
}

// Orientation of a limb's proximal segment: hanging straight down at zero angles. `side` is +1
// for the left limb and −1 for the right one (the right limb is the mirror image in the sagittal
// plane x = 0, which flips the sign of rotations about y and z).
Matrix3d limb_frame(double side, double azimuth, double raise, double twist) {
  return rot_y(side * azimuth) * rot_x(-raise) * rot_y(side * twist);
}

struct ArmPoints {
  Vector3d elbow, forearm, wrist, extra;
};

ArmPoints arm_points(const Matrix3d& chest, const Vector3d& shoulder, const ArmAngles& a,
                     double side, double extra_along, double extra_out) {
  const Matrix3d upper = chest * limb_frame(side, a.azimuth_rad, a.raise_rad, a.twist_rad);
  const Matrix3d lower = upper * rot_x(-a.elbow_rad);  // flexion brings the forearm forwards
  ArmPoints p;
  p.elbow = shoulder + upper * Vector3d(0.0, -kUpperArmM, 0.0);
  p.forearm = p.elbow + lower * Vector3d(0.0, -kForearmMarkerM, 0.0);
  p.wrist = p.elbow + lower * Vector3d(0.0, -kForearmM, 0.0);
  p.extra = p.elbow + lower * Vector3d(side * extra_out, -extra_along, 0.0);
  return p;
}

struct LegPoints {
  Vector3d knee, ankle, heel, toe;
};

LegPoints leg_points(const Vector3d& hip, const LegAngles& a, double side) {
  const Matrix3d thigh = limb_frame(side, a.azimuth_rad, a.raise_rad, a.twist_rad);
  const Matrix3d shin = thigh * rot_x(a.knee_rad);  // flexion brings the shin backwards
  const Matrix3d foot = rot_y(side * a.toe_out_rad) * rot_x(a.foot_pitch_rad);
  LegPoints p;
  p.knee = hip + thigh * Vector3d(0.0, -kThighM, 0.0);
  p.ankle = p.knee + shin * Vector3d(0.0, -kShinM, 0.0);
  p.heel = p.ankle + foot * Vector3d(0.0, -kHeelDownM, -kHeelBackM);
  p.toe = p.heel + foot * Vector3d(side * kToeOutM, 0.0, kFootM);
  return p;
}

}  // namespace

Pose blend(const Pose& a, const Pose& b, double w) noexcept {
  Pose p;
  p.torso_bend_rad = mix(a.torso_bend_rad, b.torso_bend_rad, w);
  p.torso_side_rad = mix(a.torso_side_rad, b.torso_side_rad, w);
  p.torso_twist_rad = mix(a.torso_twist_rad, b.torso_twist_rad, w);
  p.head_nod_rad = mix(a.head_nod_rad, b.head_nod_rad, w);
  p.left_arm = blend(a.left_arm, b.left_arm, w);
  p.right_arm = blend(a.right_arm, b.right_arm, w);
  p.left_leg = blend(a.left_leg, b.left_leg, w);
  p.right_leg = blend(a.right_leg, b.right_leg, w);
  return p;
}

BodyPoints body_points(const Pose& pose) noexcept {
  // Spine: half of each angle at the lumbar joint (body centre), half at the thoracic joint
  // (point 2).
  const Matrix3d lumbar = rot_y(0.5 * pose.torso_twist_rad) * rot_z(0.5 * pose.torso_side_rad) *
                          rot_x(0.5 * pose.torso_bend_rad);
  const Matrix3d chest = lumbar * lumbar;  // the thoracic joint turns by the same half again
  const Matrix3d head = chest * rot_x(pose.head_nod_rad);

  const Vector3d mid_torso = lumbar * Vector3d(0.0, kMidTorsoUpM, kMidTorsoForwardM);
  const Vector3d neck_base = mid_torso + chest * Vector3d(0.0, kShoulderUpM, 0.0);
  const Vector3d left_shoulder =
      mid_torso + chest * Vector3d(kHalfShoulderWidthM, kShoulderUpM, 0.0);
  const Vector3d right_shoulder =
      mid_torso + chest * Vector3d(-kHalfShoulderWidthM, kShoulderUpM, 0.0);
  const Vector3d head_pivot = neck_base + chest * Vector3d(0.0, kNeckM, 0.0);

  const ArmPoints la =
      arm_points(chest, left_shoulder, pose.left_arm, 1.0, kLeftHandAlongM, kLeftHandOutM);
  const ArmPoints ra =
      arm_points(chest, right_shoulder, pose.right_arm, -1.0, kRightArmAlongM, kRightArmOutM);

  const Vector3d left_hip(kHalfHipWidthM, 0.0, 0.0);
  const Vector3d right_hip(-kHalfHipWidthM, 0.0, 0.0);
  const LegPoints ll = leg_points(left_hip, pose.left_leg, 1.0);
  const LegPoints rl = leg_points(right_hip, pose.right_leg, -1.0);

  BodyPoints p{};
  p[0] = to_array(head_pivot + head * Vector3d(kHalfHeadWidthM, kHeadUpM, kHeadForwardM));
  p[1] = to_array(head_pivot + head * Vector3d(-kHalfHeadWidthM, kHeadUpM, kHeadForwardM));
  p[2] = to_array(mid_torso);
  p[3] = to_array(left_shoulder);
  p[4] = to_array(la.elbow);
  p[5] = to_array(la.forearm);
  p[6] = to_array(la.wrist);
  p[7] = to_array(left_hip);
  p[8] = to_array(ll.knee);
  p[9] = to_array(ll.ankle);
  p[10] = to_array(ll.heel);
  p[11] = to_array(ll.toe);
  p[12] = to_array(right_shoulder);
  p[13] = to_array(ra.elbow);
  p[14] = to_array(ra.forearm);
  p[15] = to_array(ra.wrist);
  p[16] = to_array(right_hip);
  p[17] = to_array(rl.knee);
  p[18] = to_array(rl.ankle);
  p[19] = to_array(rl.heel);
  p[20] = to_array(rl.toe);
  p[21] = to_array(ra.extra);
  p[22] = to_array(la.extra);
  return p;
}

double standing_height_m(const BodyPoints& points) noexcept {
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t j : {std::size_t{10}, std::size_t{11}, std::size_t{19}, std::size_t{20}}) {
    lowest = std::min(lowest, points[j][1]);
  }
  return kMarkerFloorM - lowest;
}

}  // namespace keypose::demo::detail
