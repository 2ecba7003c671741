// BVH in time: rotation channels ↔ quaternions, and the document resampled at given times
// (docs/method.md, "Resampling a BVH: quaternions, not Euler angles").
//
//   key        q_f = channel rotation of frame f, sign chosen so that q_f · q_{f−1} ≥ 0
//   control    s_i = q_i · exp(−(log(q_i⁻¹ q_{i+1}) + log(q_i⁻¹ q_{i−1})) / 4)
//   squad      q(h) = slerp(slerp(q_i, q_{i+1}, h), slerp(s_i, s_{i+1}, h), 2h(1 − h))
//   (Shoemake, "Quaternion calculus and fast animation", SIGGRAPH 1987 course notes); at the
//   ends a mirrored key, q_{−1} = q_0 q_1⁻¹ q_0 and q_n = q_{n−1} q_{n−2}⁻¹ q_{n−1}, so s = q there.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/text_internal.hpp"
#include "io/bvh_internal.hpp"
#include "io/kinematics_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "motion/resample_internal.hpp"

namespace keypose::io {

namespace detail {

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kDegreesPerRadian = 180.0 / kPi;

/// Of the two solutions of three distinct axes, squared distance to the reference.
double distance2(const std::array<double, 3>& a, const double* reference) {
  double d = 0.0;
  for (std::size_t k = 0; k < 3; ++k) d += (a[k] - reference[k]) * (a[k] - reference[k]);
  return d;
}

/// The angle (radians) of a rotation about `axis` alone, from its matrix.
double angle_about(const Matrix3d& m, int axis) {
  const Eigen::Index k1 = (axis + 1) % 3;
  const Eigen::Index k2 = (axis + 2) % 3;
  return std::atan2(m(k2, k1), m(k1, k1));
}

}  // namespace

Quaterniond channel_rotation(const int* axes, const double* degrees, std::size_t n) {
  Quaterniond q = Quaterniond::Identity();
  for (std::size_t k = 0; k < n; ++k) {
    q = q * Quaterniond(Eigen::AngleAxisd(degrees[k] * kRadiansPerDegree, Vector3d::Unit(axes[k])));
  }
  return q;
}

double nearest_turn(double degrees, double reference) {
  return degrees + 360.0 * std::round((reference - degrees) / 360.0);
}

void channel_angles(const Matrix3d& r, const int* axes, std::size_t n, const double* reference,
                    double* degrees_out) {
  if (n == 0) return;
  if (n == 1) {
    degrees_out[0] = nearest_turn(angle_about(r, axes[0]) * kDegreesPerRadian, reference[0]);
    return;
  }
  // R = R_i(a) · R_j(b) · R_k(c): R e_k = σ sin b e_i − σ cos b sin a e_j + cos b cos a e_k,
  // σ = +1 when (i, j, k) is a cyclic order of (x, y, z), else −1.
  const int i = axes[0];
  const int j = axes[1];
  const int k = axes[2];
  const double sigma = (j == (i + 1) % 3) ? 1.0 : -1.0;
  const double cos_b = std::hypot(r(j, k), r(k, k));
  const double b = std::atan2(sigma * r(i, k), cos_b);
  const double a = cos_b < kGimbalLockCos ? reference[0] * kRadiansPerDegree
                                          : std::atan2(-sigma * r(j, k), r(k, k));
  // c from what is left: R_j(b)ᵀ · R_i(a)ᵀ · R = R_k(c).
  const Matrix3d rest =
      axis_rotation(j, b).transpose() * axis_rotation(i, a).transpose() * r;
  const double c = angle_about(rest, k);
  std::array<double, 3> first = {nearest_turn(a * kDegreesPerRadian, reference[0]),
                                 nearest_turn(b * kDegreesPerRadian, reference[1]),
                                 nearest_turn(c * kDegreesPerRadian, reference[2])};
  if (cos_b >= kGimbalLockCos) {
    // The other solution: (a + 180°, 180° − b, c + 180°).
    const std::array<double, 3> second = {
        nearest_turn(a * kDegreesPerRadian + 180.0, reference[0]),
        nearest_turn(180.0 - b * kDegreesPerRadian, reference[1]),
        nearest_turn(c * kDegreesPerRadian + 180.0, reference[2])};
    if (distance2(second, reference) < distance2(first, reference)) first = second;
  }
  for (std::size_t m = 0; m < 3; ++m) degrees_out[m] = first[m];
}

}  // namespace detail

namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

/// A frame time within this many frames of a source frame is that frame.
constexpr double kFrameSnap = 1e-9;

Vector3d log_unit(const Quaterniond& q) {
  const Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-300) return Vector3d::Zero();
  return v * (std::atan2(s, q.w()) / s);
}

Quaterniond exp_pure(const Vector3d& v) {
  const double t = v.norm();
  if (t < 1e-300) return Quaterniond::Identity();
  const Vector3d u = v * (std::sin(t) / t);
  return Quaterniond(std::cos(t), u.x(), u.y(), u.z());
}

/// Slerp along the arc from p to q as given (no sign flip: the keys are aligned already).
Quaterniond slerp_arc(const Quaterniond& p, const Quaterniond& q, double t) {
  const double d = std::clamp(p.dot(q), -1.0, 1.0);
  const double theta = std::acos(d);
  const double s = std::sin(theta);
  double wp = 1.0 - t;
  double wq = t;
  if (s > 1e-12) {
    wp = std::sin((1.0 - t) * theta) / s;
    wq = std::sin(t * theta) / s;
  }
  Quaterniond out(wp * p.w() + wq * q.w(), wp * p.x() + wq * q.x(), wp * p.y() + wq * q.y(),
                  wp * p.z() + wq * q.z());
  out.normalize();
  return out;
}

/// q made to lie in the same hemisphere as `near` (q and −q are one rotation).
Quaterniond aligned(const Quaterniond& q, const Quaterniond& near) {
  if (q.dot(near) >= 0.0) return q;
  return Quaterniond(-q.w(), -q.x(), -q.y(), -q.z());
}

Quaterniond control_point(const Quaterniond& before, const Quaterniond& q, const Quaterniond& after) {
  const Quaterniond inv = q.conjugate();
  const Vector3d sum = log_unit(inv * after) + log_unit(inv * before);
  return q * exp_pure(-0.25 * sum);
}

struct RotatingJoint {
  std::array<int, 3> axes{};
  std::array<std::size_t, 3> columns{};  // where each rotation channel is on a frame line
  std::size_t n = 0;
};

}  // namespace

BvhDocument resample_bvh(const BvhDocument& doc, const std::vector<double>& source_times_s,
                         double frame_time_s) {
  using keypose::detail::to_text;
  if (source_times_s.empty()) throw OptionError("source_times_s: at least one time is needed");
  for (std::size_t i = 0; i < source_times_s.size(); ++i) {
    if (!std::isfinite(source_times_s[i])) {
      throw OptionError("source_times_s[" + std::to_string(i) + "]: must be a finite time in seconds, got " +
                        to_text(source_times_s[i]));
    }
  }
  if (!(std::isfinite(frame_time_s) && frame_time_s > 0.0)) {
    throw OptionError("frame_time_s: must be a finite number of seconds > 0, got " + to_text(frame_time_s));
  }
  const std::vector<std::size_t> first = detail::checked_layout(doc, doc.source);
  const std::size_t count = doc.channel_count();
  const std::size_t n = doc.frames;

  std::vector<RotatingJoint> rotating;
  std::vector<std::size_t> positions;  // columns of the position channels
  for (std::size_t j = 0; j < doc.joints.size(); ++j) {
    const BvhJoint& joint = doc.joints[j];
    RotatingJoint r;
    std::string names;
    for (std::size_t k = 0; k < joint.channels.size(); ++k) {
      const BvhChannel c = joint.channels[k];
      if (is_rotation(c)) {
        r.axes[r.n] = axis_of(c);
        r.columns[r.n] = first[j] + k;
        ++r.n;
        names += std::string(names.empty() ? "" : " ") + to_string(c);
      } else {
        positions.push_back(first[j] + k);
      }
    }
    if (r.n == 2) {
      throw InputError(doc.source + ": joint " + joint.name + " has two rotation channels (" + names +
                       "): a rotation between two of its poses is in general not one that two "
                       "turns can state, so it cannot be resampled as a rotation");
    }
    if (r.n > 0) rotating.push_back(r);
  }

  BvhDocument out;
  out.source = doc.source;
  out.joints = doc.joints;
  out.frames = source_times_s.size();
  out.frame_time_s = frame_time_s;
  out.values.assign(out.frames * count, 0.0);

  const double last = static_cast<double>(n - 1);
  std::array<double, 3> degrees{};
  std::array<double, 3> reference{};
  for (std::size_t o = 0; o < out.frames; ++o) {
    double pos = std::clamp(source_times_s[o] / doc.frame_time_s, 0.0, last);
    if (std::abs(pos - std::round(pos)) <= kFrameSnap) pos = std::round(pos);
    double* row = out.values.data() + o * count;
    for (const std::size_t col : positions) {
      row[col] = motion::detail::cubic_at(doc.values.data() + col, count, n, pos);
    }
    const motion::detail::Segment seg = motion::detail::segment_at(n, pos);
    // Angles are referred to the previous output frame; the first to its nearest source frame.
    const double* ref_row =
        o > 0 ? row - count : doc.values.data() + static_cast<std::size_t>(std::round(pos)) * count;
    for (const RotatingJoint& r : rotating) {
      auto key = [&](std::size_t f) {
        for (std::size_t k = 0; k < r.n; ++k) degrees[k] = doc.values[f * count + r.columns[k]];
        return detail::channel_rotation(r.axes.data(), degrees.data(), r.n);
      };
      Quaterniond q;
      if (n == 1 || seg.h == 0.0) {
        q = key(seg.i);
      } else if (seg.h == 1.0) {
        q = key(seg.i + 1);
      } else {
        const std::size_t i = seg.i;
        const Quaterniond q1 = key(i);
        const Quaterniond q2 = aligned(key(i + 1), q1);
        // At the ends a mirrored key (q_{−1} = q_0 q_1⁻¹ q_0): the end segment's control point
        // is its key, so it turns at a constant rate, as the cubic's one-sided tangents move.
        const Quaterniond q0 = i > 0 ? aligned(key(i - 1), q1) : q1 * q2.conjugate() * q1;
        const Quaterniond q3 = i + 2 < n ? aligned(key(i + 2), q2) : q2 * q1.conjugate() * q2;
        const Quaterniond s1 = control_point(q0, q1, q2);
        const Quaterniond s2 = aligned(control_point(q1, q2, q3), s1);
        const double h = seg.h;
        q = slerp_arc(slerp_arc(q1, q2, h), aligned(slerp_arc(s1, s2, h), slerp_arc(q1, q2, h)),
                      2.0 * h * (1.0 - h));
      }
      for (std::size_t k = 0; k < r.n; ++k) reference[k] = ref_row[r.columns[k]];
      detail::channel_angles(q.normalized().toRotationMatrix(), r.axes.data(), r.n, reference.data(),
                             degrees.data());
      for (std::size_t k = 0; k < r.n; ++k) row[r.columns[k]] = degrees[k];
    }
  }
  return out;
}

}  // namespace keypose::io
