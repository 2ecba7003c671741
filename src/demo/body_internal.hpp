// The demo's body model: a small skeleton driven by joint angles through forward kinematics, so
// that every bone keeps its length whatever the pose. It yields the 23 points of the dance-folder
// layout (keypose/io/dance_folder.hpp).
//
// Body frame: origin at the body centre (midpoint of the waist points 7 and 16, which sit on the
// hip joints), x to the dancer's left, y up, z forward — right-handed, metres. Lengths are those
// of a ~1.70 m adult standing with the pelvis at 0.95 m, close to the marker-to-marker lengths
// measured in the real dances of ../shared/data/dance (upper arm 32 cm, elbow–wrist 23–24 cm,
// thigh 53 cm, shin 35–37 cm, ankle–heel 11 cm, heel–toe 21 cm, shoulders 31.5 cm, waist 20 cm,
// head markers 11 cm apart at ≈ 1.62 m).
#pragma once

#include <array>
#include <cstddef>

namespace keypose::demo::detail {

inline constexpr std::size_t kBodyPoints = 23;

/// A point, metres.
using Vec3 = std::array<double, 3>;
/// The 23 points of the layout, in the order of the dance folder.
using BodyPoints = std::array<Vec3, kBodyPoints>;

// ---- Segment lengths and marker offsets, metres -------------------------------------------------
inline constexpr double kHalfHipWidthM = 0.100;  ///< waist point to body centre (7–16: 20 cm)
inline constexpr double kThighM = 0.470;         ///< hip (waist point) → knee
inline constexpr double kShinM = 0.370;          ///< knee → ankle
inline constexpr double kHeelDownM = 0.065;      ///< ankle → heel marker, downwards
inline constexpr double kHeelBackM = 0.070;      ///< ankle → heel marker, backwards
inline constexpr double kFootM = 0.200;          ///< heel marker → toe marker, forwards
inline constexpr double kToeOutM = 0.025;        ///< heel → toe marker, outwards
inline constexpr double kMidTorsoUpM = 0.130;    ///< body centre → mid-torso point 2
inline constexpr double kMidTorsoForwardM = 0.020;
inline constexpr double kShoulderUpM = 0.330;         ///< point 2 → shoulder line
inline constexpr double kHalfShoulderWidthM = 0.160;  ///< shoulder → neck base (3–12: 32 cm)
inline constexpr double kNeckM = 0.040;               ///< neck base → head pivot
inline constexpr double kHeadUpM = 0.170;             ///< head pivot → head markers 0, 1
inline constexpr double kHeadForwardM = 0.030;
inline constexpr double kHalfHeadWidthM = 0.055;  ///< 0–1: 11 cm
inline constexpr double kUpperArmM = 0.300;       ///< shoulder → elbow
inline constexpr double kForearmMarkerM = 0.125;  ///< elbow → forearm marker (5, 14)
inline constexpr double kForearmM = 0.240;        ///< elbow → wrist (6, 15)
inline constexpr double kLeftHandAlongM = 0.255;  ///< elbow → extra left-hand point 22, along
inline constexpr double kLeftHandOutM = 0.035;    ///< … and out of the forearm axis
inline constexpr double kRightArmAlongM = 0.110;  ///< elbow → extra right-arm point 21, along
inline constexpr double kRightArmOutM = 0.045;    ///< … and out of the forearm axis
/// Height of the lowest foot marker above the floor when it touches it (markers sit on the shoe;
/// the real dances show toe markers at ≈ 4.7 cm).
inline constexpr double kMarkerFloorM = 0.045;

/// Angles of one arm, radians. The upper arm hangs down at zero; `raise` lifts it in the vertical
/// plane at `azimuth` (0 = forward, π/2 = out to the side, negative raise = backwards); `twist`
/// turns it about its own axis (which turns the plane of the elbow); `elbow` flexes the forearm
/// (0 = straight; it bends forwards when the arm hangs).
struct ArmAngles {
  double azimuth_rad = 0.0;
  double raise_rad = 0.0;
  double twist_rad = 0.0;
  double elbow_rad = 0.0;
};

/// Angles of one leg, radians, as for the arm: `raise` lifts the thigh in the plane at `azimuth`
/// (0 = forward, π/2 = out to the side, negative = backwards); `knee` flexes the shin backwards.
/// The foot is oriented in the pelvis frame: `toe_out` turns it outwards about the vertical,
/// `foot_pitch` points the toe down (positive) or up.
struct LegAngles {
  double azimuth_rad = 0.0;
  double raise_rad = 0.0;
  double twist_rad = 0.0;
  double knee_rad = 0.0;
  double toe_out_rad = 0.0;
  double foot_pitch_rad = 0.0;
};

/// A whole-body pose. The spine bends in two equal parts (lumbar at the body centre, thoracic at
/// point 2): `torso_bend` forwards, `torso_side` towards the dancer's right, `torso_twist` turns
/// the chest to the dancer's left. `head_nod` tilts the head down.
struct Pose {
  double torso_bend_rad = 0.0;
  double torso_side_rad = 0.0;
  double torso_twist_rad = 0.0;
  double head_nod_rad = 0.0;
  ArmAngles left_arm;
  ArmAngles right_arm;
  LegAngles left_leg;
  LegAngles right_leg;
};

/// (1 − w)·a + w·b, angle by angle. Because points come from forward kinematics of the blended
/// angles, every intermediate pose keeps the bone lengths.
Pose blend(const Pose& a, const Pose& b, double w) noexcept;

/// The 23 points of `pose` in the body frame (origin at the midpoint of the waist points).
BodyPoints body_points(const Pose& pose) noexcept;

/// Height of the body centre above the floor that puts the lowest foot marker of `points` at
/// kMarkerFloorM (the figure stands on the floor; the standing leg carries it).
double standing_height_m(const BodyPoints& points) noexcept;

}  // namespace keypose::demo::detail
