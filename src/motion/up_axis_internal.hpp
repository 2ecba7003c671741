// Which file axis points up, from the data: the body's long axis, and the floor side.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include "keypose/motion/clip.hpp"
#include "motion/body_names_internal.hpp"

namespace keypose::motion::detail {

/// A frame counts when it sees at least this many points: fewer do not outline a body.
inline constexpr std::size_t kUpAxisMinPoints = 8;
/// The long axis is up when its median extent exceeds the next axis's by this factor: a standing
/// or dancing body is 1.6–1.9 m tall and rarely wider than 1 m (arms spread reach ~1.3×).
inline constexpr double kUpAxisLongMargin = 1.3;
/// The floor end is the one whose per-frame extreme moves at most 1 / this of the other's.
inline constexpr double kUpAxisFloorMargin = 1.5;
/// An up axis the file states is overridden only when the data's long axis is at least this long
/// (median over frames, metres): a whole standing body. The shared whole-body captures span
/// 1.30 m (c7 to heel, no head) to 1.85 m; lower bodies (pelvis to toes) 0.9–1.15 m, upper bodies
/// 0.75–0.95 m, hands alone less.
inline constexpr double kUpAxisWholeBodyHeight_m = 1.2;

struct UpAxisEvidence {
  std::size_t frames_used = 0;               ///< frames that see ≥ kUpAxisMinPoints points
  std::array<double, 3> median_extent{};     ///< per file axis, in the data's unit
  std::optional<std::size_t> long_axis;      ///< 0, 1, 2 when clear
  double long_ratio = 0.0;                   ///< largest / second largest median extent
  /// Mean absolute frame-to-frame change of the lowest and of the highest point along the long
  /// axis (data unit per frame), over frames that see every point when at least a tenth do (a
  /// point dropping out moves an extreme as a step would): the floor end moves least.
  double low_end_motion = 0.0;
  double high_end_motion = 0.0;
  /// Median over frames of (mean head point − mean foot point) along the long axis, when points
  /// named as head and feet are seen; 0 otherwise.
  double head_above_feet = 0.0;
  bool floor_clear = false;  ///< the floor side alone decides the sign
  bool names_clear = false;  ///< head and feet by name alone decide the sign
  bool cues_disagree = false;  ///< both decide, differently: no sign
  std::optional<UpAxis> up;  ///< the long axis with its sign, when the evidence is clear
};

/// Looks at frames × points × 3 positions (NaN = missing). The sign of the long axis comes from
/// the floor side (the end whose extreme moves at most 1/kUpAxisFloorMargin of the other's);
/// when that is unclear (running: both feet leave the floor), from head and feet found by name
/// (`parts`, one per point, may be empty) if they are at least a quarter of the height apart.
/// Contradicting cues leave the sign open.
UpAxisEvidence detect_up_axis(std::span<const double> positions, std::size_t frames,
                              std::size_t points, std::span<const BodyPart> parts = {});

/// The axis (0, 1, 2) and sign (+1, −1) of an UpAxis.
std::size_t axis_index(UpAxis a) noexcept;
double axis_sign(UpAxis a) noexcept;
UpAxis make_up_axis(std::size_t index, bool positive) noexcept;

/// Rotates positions (xyz triples) so that file axis `up` becomes +y, by a proper rotation.
void rotate_to_y_up(std::span<double> positions, UpAxis up) noexcept;

}  // namespace keypose::motion::detail
