// Shared by the BVH reader, writer, resampler and the AMC → BVH conversion: the document's
// layout check, and rotation channels ↔ rotations.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <string>
#include <vector>

#include "keypose/io/bvh.hpp"

namespace keypose::io::detail {

/// Where each joint's channels start on a frame line. Throws InputError "WHO: …" unless `doc`
/// is a hierarchy a BVH file can state (write_bvh's list, names aside) with frames × channels
/// finite values.
std::vector<std::size_t> checked_layout(const BvhDocument& doc, const std::string& who);

/// The rotation of rotation channels about `axes` (0 x, 1 y, 2 z; n of them) by `degrees`, in
/// BVH's order: R_axes[0](θ_0) · R_axes[1](θ_1) · …
Eigen::Quaterniond channel_rotation(const int* axes, const double* degrees, std::size_t n);

/// |cos| of the middle angle below which three rotation channels are in gimbal lock.
constexpr double kGimbalLockCos = 1e-10;

/// Angles (degrees) about `axes` whose channel_rotation is `r`, each the 360°-equivalent nearest
/// reference[k], and of the two solutions of three distinct axes the one nearer `reference`
/// (sum of squares). n = 1 (r must be a rotation about axes[0]) or 3 (distinct axes). At gimbal
/// lock (|cos θ_1| < kGimbalLockCos) θ_0 keeps reference[0] and θ_2 takes the rest.
void channel_angles(const Eigen::Matrix3d& r, const int* axes, std::size_t n, const double* reference,
                    double* degrees_out);

/// `degrees` moved by a multiple of 360 to within 180 of `reference`.
double nearest_turn(double degrees, double reference);

}  // namespace keypose::io::detail
