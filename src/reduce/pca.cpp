#include "keypose/reduce/pca.hpp"

#include <cblas.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "core/simd_internal.hpp"
#include "core/sum_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::reduce {

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMap = Eigen::Map<const RowMatrix>;

// Frames per block of the evaluation: a block's poses and residuals (2 × 92 KB at 60 markers) stay
// in the L2 cache between the loops over it.
constexpr std::size_t kBlockFrames = 64;
// Frames per rank-k update of the covariance: larger, so that the update's own traffic (reading
// and writing the 3N × 3N sums) is small against its multiply-adds.
constexpr std::size_t kCovarianceBlockFrames = 2048;

blasint blas_int(std::size_t v) {
  assert(v <= static_cast<std::size_t>(std::numeric_limits<blasint>::max()));
  return static_cast<blasint>(v);
}

// Rotation about +y by angle a, given as c = cos a and s = sin a, applied to (x, z): R_y(a) maps
// +z to (sin a, 0, cos a).
inline void rotate_y(double c, double s, double& x, double& z) {
  const double nx = c * x + s * z;
  const double nz = -s * x + c * z;
  x = nx;
  z = nz;
}

// Each angle moved by a whole number of turns to within π of the finite one before it; a value
// that is not finite is left as it is and skipped (it would carry NaN into every later angle).
void unwrap(std::vector<double>& angles) {
  const double* last = nullptr;
  for (double& a : angles) {
    if (!std::isfinite(a)) continue;
    if (last != nullptr) {
      double d = a - *last;
      d -= 2.0 * std::numbers::pi * std::round(d / (2.0 * std::numbers::pi));
      a = *last + d;
    }
    last = &a;
  }
}
}  // namespace

const char* to_string(PoseSpace space) noexcept {
  switch (space) {
    case PoseSpace::world: return "world";
    case PoseSpace::relative: return "relative";
    case PoseSpace::heading: return "heading";
  }
  return "?";
}

PoseSpace parse_pose_space(const std::string& text) {
  if (text == "world") return PoseSpace::world;
  if (text == "relative") return PoseSpace::relative;
  if (text == "heading") return PoseSpace::heading;
  throw OptionError("pose: must be world, relative or heading, got \"" + text + "\"");
}

namespace {
// The heading of every frame into h (unwrapped), and, when `turn` is given, cos and sin of its
// opposite (the rotation that takes the frame's heading off) as the unit vector of the fit
// itself: no trigonometric call per frame. A frame whose heading is undefined (a hip point
// missing, hips on top of each other, no marker to compare) keeps the one before it; frames
// before the first defined one take that one (0 when no frame has a heading).
KEYPOSE_HOT_LOOP void heading_frames(const motion::Clip& clip, std::vector<double>& h,
                                     std::vector<double>* turn_cos, std::vector<double>* turn_sin) {
  const std::size_t frames = clip.frames();
  const std::size_t markers = clip.markers();
  h.assign(frames, 0.0);
  if (turn_cos != nullptr) {
    turn_cos->assign(frames, 1.0);
    turn_sin->assign(frames, 0.0);
  }
  if (frames == 0) return;
  // y, x of the heading's opposite direction: h = atan2(−y, x) = −atan2(y, x).
  std::optional<std::size_t> first_defined;
  auto set = [&](std::size_t f, double x, double y) {
    if ((x == 0.0 && y == 0.0) || !std::isfinite(x) || !std::isfinite(y)) {
      if (f > 0) {
        h[f] = h[f - 1];
        if (turn_cos != nullptr) {
          (*turn_cos)[f] = (*turn_cos)[f - 1];
          (*turn_sin)[f] = (*turn_sin)[f - 1];
        }
      }
      return;
    }
    if (!first_defined) first_defined = f;
    h[f] = -std::atan2(y, x);
    if (turn_cos != nullptr) {
      const double r = std::hypot(x, y);
      (*turn_cos)[f] = x / r;
      (*turn_sin)[f] = y / r;
    }
  };
  // The frames before the first defined heading take it.
  auto fill_leading = [&] {
    if (!first_defined) return;
    for (std::size_t f = 0; f < *first_defined; ++f) {
      h[f] = h[*first_defined];
      if (turn_cos != nullptr) {
        (*turn_cos)[f] = (*turn_cos)[*first_defined];
        (*turn_sin)[f] = (*turn_sin)[*first_defined];
      }
    }
  };
  if (const auto& pair = clip.heading_pair()) {
    for (std::size_t f = 0; f < frames; ++f) {
      const auto p = clip.frame(f);
      // right − left across the hips; facing = up × right = (r_z, 0, −r_x); its heading is
      // atan2(f_x, f_z), so the opposite turn is (f_z, −f_x).
      const double rx = p[(*pair)[1] * 3] - p[(*pair)[0] * 3];
      const double rz = p[(*pair)[1] * 3 + 2] - p[(*pair)[0] * 3 + 2];
      const double fx = rz, fz = -rx;
      set(f, fz, -fx);
    }
  } else {
    // 2-D Kabsch against the first valid frame: the rotation about y that best maps each
    // frame's root-relative floor layout onto the reference one.
    std::size_t ref = 0;
    while (ref < frames && !clip.valid(ref)) ++ref;
    if (ref == frames) return;
    const auto rc = clip.centre(ref);
    const auto rp = clip.frame(ref);
    for (std::size_t f = 0; f < frames; ++f) {
      const auto c = clip.centre(f);
      const auto p = clip.frame(f);
      // Σ over the markers in four interleaved parts (m mod 4): four chains of adds, not one.
      double as[4] = {}, bs[4] = {};
      for (std::size_t m = 0; m < markers; ++m) {
        const double qx = p[m * 3] - c[0], qz = p[m * 3 + 2] - c[2];
        const double rx = rp[m * 3] - rc[0], rz = rp[m * 3 + 2] - rc[2];
        if (!std::isfinite(qx) || !std::isfinite(qz)) continue;
        as[m % 4] += rx * qx + rz * qz;
        bs[m % 4] += rx * qz - rz * qx;
      }
      const double a = (as[0] + as[1]) + (as[2] + as[3]);
      const double b = (bs[0] + bs[1]) + (bs[2] + bs[3]);
      // R_y(α) with α = atan2(b, a) maps the frame onto the reference: its heading is −α, and
      // (cos α, sin α) = (a, b) / |(a, b)| is the turn that takes it off.
      set(f, a, b);
    }
  }
  fill_leading();
  unwrap(h);
}
}  // namespace

std::vector<double> headings(const motion::Clip& clip) {
  std::vector<double> h;
  heading_frames(clip, h, nullptr, nullptr);
  return h;
}

// Pose vectors of a clip made one row at a time when asked (what pose_frames stores, without a
// second copy of a long capture), or read from stored PoseFrames.
class detail::PoseSource {
 public:
  PoseSource(const motion::Clip& clip, PoseSpace space)
      : clip_(&clip), space_(space), frames_(clip.frames()), dims_(clip.markers() * 3) {
    if (space == PoseSpace::heading) heading_frames(clip, heading_, &cos_, &sin_);
  }
  explicit PoseSource(const PoseFrames& stored)
      : stored_(&stored), space_(stored.space), frames_(stored.frames), dims_(stored.dims) {}

  std::size_t frames() const noexcept { return frames_; }
  std::size_t dims() const noexcept { return dims_; }
  PoseSpace space() const noexcept { return space_; }
  double heading(std::size_t f) const noexcept {
    if (stored_ != nullptr) return stored_->heading_rad[f];
    return heading_.empty() ? 0.0 : heading_[f];
  }
  std::array<double, 3> root(std::size_t f) const noexcept {
    if (stored_ != nullptr) {
      const double* r = stored_->root_m.data() + f * 3;
      return {r[0], r[1], r[2]};
    }
    return space_ == PoseSpace::world ? std::array<double, 3>{0.0, 0.0, 0.0} : clip_->centre(f);
  }

  /// P(f) into out (dims values): the row as stored, or the frame minus its body centre, rotated
  /// by minus its heading.
  void row(std::size_t f, double* out) const {
    if (stored_ != nullptr) {
      const double* in = stored_->data.data() + f * dims_;
      std::copy(in, in + dims_, out);
      return;
    }
    const double* in = clip_->positions_m().data() + f * dims_;
    if (space_ == PoseSpace::world) {
      std::copy(in, in + dims_, out);
      return;
    }
    const auto c = clip_->centre(f);
    if (space_ == PoseSpace::relative) {
      for (std::size_t i = 0; i < dims_; i += 3) {
        out[i] = in[i] - c[0];
        out[i + 1] = in[i + 1] - c[1];
        out[i + 2] = in[i + 2] - c[2];
      }
      return;
    }
    const double ca = cos_[f], sa = sin_[f];
    for (std::size_t i = 0; i < dims_; i += 3) {
      double x = in[i] - c[0], z = in[i + 2] - c[2];
      rotate_y(ca, sa, x, z);
      out[i] = x;
      out[i + 1] = in[i + 1] - c[1];
      out[i + 2] = z;
    }
  }

  /// The inverse: a pose vector of frame f back to world coordinates.
  void to_world(std::size_t f, const double* pose, double* out) const {
    const auto r = root(f);
    const double a = heading(f);
    const double ca = std::cos(a), sa = std::sin(a);
    for (std::size_t i = 0; i + 2 < dims_; i += 3) {
      double x = pose[i], z = pose[i + 2];
      if (a != 0.0) rotate_y(ca, sa, x, z);
      out[i] = x + r[0];
      out[i + 1] = pose[i + 1] + r[1];
      out[i + 2] = z + r[2];
    }
  }

 private:
  const motion::Clip* clip_ = nullptr;
  const PoseFrames* stored_ = nullptr;
  PoseSpace space_ = PoseSpace::heading;
  std::size_t frames_ = 0, dims_ = 0;
  std::vector<double> heading_, cos_, sin_;  // heading: per frame, and cos, sin of its opposite
};

namespace {
// PoseFrames is a plain struct a caller can fill: its arrays must match its counts.
void check_pose_frames(const PoseFrames& p, const char* what) {
  const bool ok = p.dims % 3 == 0 && (p.dims == 0 || p.frames <= p.data.max_size() / p.dims) &&
                  p.data.size() == p.frames * p.dims && p.root_m.size() == p.frames * 3 &&
                  p.heading_rad.size() == p.frames;
  if (!ok) {
    throw InputError(std::string(what) + ": pose frames of " + std::to_string(p.frames) + " × " +
                     std::to_string(p.dims) + " hold " + std::to_string(p.data.size()) + " values, " +
                     std::to_string(p.root_m.size()) + " root and " + std::to_string(p.heading_rad.size()) +
                     " heading values (expected frames × dims, frames × 3, frames; dims a multiple of 3)");
  }
}

// Every frame index below `frames`; `what` names the list in the message.
void check_frames(const std::vector<std::size_t>& list, std::size_t frames, const std::string& what) {
  for (std::size_t f : list) {
    if (f >= frames) {
      throw InputError(what + ": frame " + std::to_string(f) + " is outside the " + std::to_string(frames) +
                       " frames (0 to " + std::to_string(frames == 0 ? 0 : frames - 1) + ")");
    }
  }
}
}  // namespace

PoseFrames pose_frames(const motion::Clip& clip, PoseSpace space) {
  const detail::PoseSource source(clip, space);
  PoseFrames out;
  out.space = space;
  out.frames = source.frames();
  out.dims = source.dims();
  out.data.resize(out.frames * out.dims);
  out.root_m.resize(out.frames * 3);
  out.heading_rad.resize(out.frames);
  for (std::size_t f = 0; f < out.frames; ++f) {
    source.row(f, out.data.data() + f * out.dims);
    const auto r = source.root(f);
    std::copy(r.begin(), r.end(), out.root_m.begin() + static_cast<std::ptrdiff_t>(f * 3));
    out.heading_rad[f] = source.heading(f);
  }
  return out;
}

void to_world(const PoseFrames& poses, std::size_t frame, std::span<const double> pose,
              std::span<double> world_out) {
  check_pose_frames(poses, "to_world");
  if (frame >= poses.frames) {
    throw InputError("to_world: frame " + std::to_string(frame) + " is outside the " +
                     std::to_string(poses.frames) + " frames of the poses");
  }
  if (pose.size() != poses.dims || world_out.size() != poses.dims) {
    throw InputError("to_world: a pose of " + std::to_string(poses.dims) + " values expected, got " +
                     std::to_string(pose.size()) + " in and room for " + std::to_string(world_out.size()));
  }
  detail::PoseSource(poses).to_world(frame, pose.data(), world_out.data());
}

namespace {
// Why a basis's sums are not finite: a frame with a missing coordinate, or (only with absurd
// coordinates, ~1e300 m) finite values whose sum overflows.
// Rows `frames[0 … rows)` of a basis's frames minus the shift s into block, their sum added to
// sum (the loops of Basis::fit that are not BLAS).
KEYPOSE_HOT_LOOP void shifted_rows(const detail::PoseSource& poses, const std::size_t* frames,
                                   std::size_t rows, const double* shift, double* sum, double* block) {
  const std::size_t n = poses.dims();
  for (std::size_t i = 0; i < rows; ++i) {
    double* out = block + i * n;
    assert(frames[i] < poses.frames());
    poses.row(frames[i], out);
    for (std::size_t k = 0; k < n; ++k) {
      out[k] -= shift[k];
      sum[k] += out[k];
    }
  }
}

[[noreturn]] void throw_non_finite(const detail::PoseSource& poses, const std::vector<std::size_t>& frames) {
  std::vector<double> row(poses.dims());
  for (std::size_t f : frames) {
    poses.row(f, row.data());
    for (double x : row) {
      if (!std::isfinite(x)) throw InputError("a PCA basis frame holds a missing coordinate");
    }
  }
  throw InputError("PCA: the coordinates are too large to add up (beyond 1e300)");
}

}  // namespace

Basis Basis::fit(const PoseFrames& poses, const std::vector<std::size_t>& frames) {
  check_pose_frames(poses, "Basis::fit");
  check_frames(frames, poses.frames, "Basis::fit");
  return fit(detail::PoseSource(poses), frames);
}

Basis Basis::fit(const detail::PoseSource& poses, const std::vector<std::size_t>& frames) {
  if (frames.size() < 2) {
    throw InputError("a PCA basis needs at least 2 frames, got " + std::to_string(frames.size()));
  }
  {
    // Each frame once: a repeated frame adds no variance but weighs the mean and the covariance
    // as if it did (fit([0, 0, 0]) would claim ρ = 1).
    std::vector<std::uint8_t> seen(poses.frames(), 0);
    for (std::size_t f : frames) {
      assert(f < poses.frames());
      if (seen[f] != 0) {
        throw InputError("a PCA basis takes each frame once: frame " + std::to_string(f) + " is given twice");
      }
      seen[f] = 1;
    }
  }
  const std::size_t n = poses.dims();
  const std::size_t m = frames.size();
  // One pass over the frames: Σ (x − s) and Σ (x − s)(x − s)ᵀ about a shift s close to the mean
  // (the mean of every 64th frame), then cov = [Σ (x − s)(x − s)ᵀ − M (x̄ − s)(x̄ − s)ᵀ] / (M − 1).
  // With s near x̄ the correction is tiny, so nothing cancels; a long capture is read once.
  std::vector<double> shift(n, 0.0), row(n);
  std::size_t sampled = 0;
  for (std::size_t i = 0; i < m; i += 64, ++sampled) {
    assert(frames[i] < poses.frames());
    poses.row(frames[i], row.data());
    for (std::size_t k = 0; k < n; ++k) shift[k] += row[k];
  }
  for (double& x : shift) x /= static_cast<double>(sampled);
  std::vector<double> sum(n, 0.0), lower(n * n, 0.0);
  std::vector<double> block(std::min(m, kCovarianceBlockFrames) * n);
  for (std::size_t at = 0; at < m; at += kCovarianceBlockFrames) {
    const std::size_t rows = std::min(kCovarianceBlockFrames, m - at);
    shifted_rows(poses, frames.data() + at, rows, shift.data(), sum.data(), block.data());
    cblas_dsyrk(CblasRowMajor, CblasLower, CblasTrans, blas_int(n), blas_int(rows), 1.0,
                block.data(), blas_int(n), 1.0, lower.data(), blas_int(n));
  }
  // A NaN or an infinity anywhere stays in its coordinate's sum: one check per coordinate, not a
  // branch per value in the loop above (which would keep it from vectorising).
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(sum[k])) throw_non_finite(poses, frames);
  }
  std::vector<double> mean(n), offset(n);  // offset = x̄ − s
  for (std::size_t k = 0; k < n; ++k) {
    offset[k] = sum[k] / static_cast<double>(m);
    mean[k] = shift[k] + offset[k];
  }
  cblas_dsyr(CblasRowMajor, CblasLower, blas_int(n), -static_cast<double>(m), offset.data(), 1,
             lower.data(), blas_int(n));
  const auto dims = static_cast<Eigen::Index>(n);
  // Row-major lower half = the lower triangle the solver reads; the divisor is M − 1.
  const Eigen::MatrixXd cov = ConstRowMap(lower.data(), dims, dims) / static_cast<double>(m - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw InputError("PCA: the eigen decomposition did not converge");

  Basis b;
  b.fitted_frames_ = frames.size();
  b.mean_ = std::move(mean);
  b.eigenvalues_.resize(static_cast<std::size_t>(dims));
  b.components_.resize(static_cast<std::size_t>(dims * dims));
  // Eigen sorts ascending; we want descending.
  for (Eigen::Index i = 0; i < dims; ++i) {
    const Eigen::Index src = dims - 1 - i;
    b.eigenvalues_[static_cast<std::size_t>(i)] = std::max(0.0, eig.eigenvalues()(src));
    Eigen::VectorXd v = eig.eigenvectors().col(src);
    Eigen::Index arg = 0;
    v.cwiseAbs().maxCoeff(&arg);
    if (v(arg) < 0) v = -v;
    std::copy(v.data(), v.data() + dims, b.components_.begin() + i * dims);
  }
  const double largest = b.eigenvalues_.empty() ? 0.0 : b.eigenvalues_.front();
  std::size_t rank = 0;
  while (rank < b.eigenvalues_.size() && rank + 1 < m && b.eigenvalues_[rank] > kRankTolerance * largest &&
         b.eigenvalues_[rank] > 0.0) {
    ++rank;
  }
  b.rank_ = rank;
  return b;
}

std::span<const double> Basis::component(std::size_t i) const {
  if (i >= dims()) {
    throw InputError("Basis::component: " + std::to_string(i) + " is beyond the " + std::to_string(dims()) +
                     " components");
  }
  return {components_.data() + i * dims(), dims()};
}

double Basis::contribution(std::size_t d) const {
  if (d < 1) throw OptionError("d: must be at least 1, got 0");
  double total = 0.0, part = 0.0;
  for (std::size_t i = 0; i < eigenvalues_.size(); ++i) {
    total += eigenvalues_[i];
    if (i < d) part += eigenvalues_[i];
  }
  return total > 0.0 ? part / total : 1.0;
}

void Basis::project(std::span<const double> pose, std::size_t d, std::span<double> latent) const {
  if (d < 1 || d > dims()) {
    throw OptionError("d: must be in [1, " + std::to_string(dims()) + "] (the basis's dimensions), got " +
                      std::to_string(d));
  }
  if (pose.size() != dims() || latent.size() != d) {
    throw InputError("Basis::project: a pose of " + std::to_string(dims()) + " values and room for " +
                     std::to_string(d) + " expected, got " + std::to_string(pose.size()) + " and " +
                     std::to_string(latent.size()));
  }
  for (std::size_t i = 0; i < d; ++i) {
    const double* w = components_.data() + i * dims();
    double s = 0.0;
    for (std::size_t k = 0; k < dims(); ++k) s += w[k] * (pose[k] - mean_[k]);
    latent[i] = s;
  }
}

void Basis::reconstruct(std::span<const double> latent, std::span<double> pose) const {
  if (pose.size() != dims() || latent.size() > dims()) {
    throw InputError("Basis::reconstruct: at most " + std::to_string(dims()) + " latent values and room for " +
                     std::to_string(dims()) + " expected, got " + std::to_string(latent.size()) + " and " +
                     std::to_string(pose.size()));
  }
  std::copy(mean_.begin(), mean_.end(), pose.begin());
  for (std::size_t i = 0; i < latent.size(); ++i) {
    const double* w = components_.data() + i * dims();
    for (std::size_t k = 0; k < dims(); ++k) pose[k] += latent[i] * w[k];
  }
}

void Options::validate(std::size_t markers) const {
  if (dim < 1 || dim > 3 * markers) {
    std::ostringstream ss;
    ss << "dim: must be in [1, " << 3 * markers << "] (3 × markers), got " << dim;
    throw OptionError(ss.str());
  }
}

std::vector<std::size_t> uniform_frames(const motion::Clip& clip, std::size_t m) {
  std::vector<std::size_t> valid;
  valid.reserve(clip.valid_frames());
  for (std::size_t f = 0; f < clip.frames(); ++f) {
    if (clip.valid(f)) valid.push_back(f);
  }
  std::vector<std::size_t> out;
  if (m == 0 || valid.empty()) return out;
  if (m == 1) return {valid[(valid.size() - 1) / 2]};
  m = std::min(m, valid.size());
  out.reserve(m);
  const double step = static_cast<double>(valid.size() - 1) / static_cast<double>(m - 1);
  for (std::size_t i = 0; i < m; ++i) {
    out.push_back(valid[static_cast<std::size_t>(std::lround(static_cast<double>(i) * step))]);
  }
  return out;
}

namespace {

// One pose P against a basis: c = P − K̄, P^d = W_d c (eq. 9), and the squares of
// P^l − P = W_dᵀ P^d − c (eq. 10 minus the pose), coordinate by coordinate, into sq (all that
// the errors need of it). The d dot products share one pass over c, eight partial sums each
// (D = the dimension when it is small enough to unroll, 0 for any d), then added pairwise: a
// fixed order, the same numbers on every machine.
// Always inlined: it is compiled into each version of project_row (a call would reach one
// portable build of it).
template <std::size_t D>
[[gnu::always_inline]] inline void project_row_fixed(const double* pose, const double* mean,
                                                     const double* w, std::size_t n, std::size_t d,
                                                     double* latent, double* sq) {
  double* diff = sq;  // c first, then the residual's squares in its place
  constexpr std::size_t kMax = D == 0 ? 1 : D;
  const std::size_t dims = D == 0 ? d : D;
  for (std::size_t k = 0; k < n; ++k) diff[k] = pose[k] - mean[k];  // c, for now
  for (std::size_t i0 = 0; i0 < dims; i0 += kMax) {
    const std::size_t count = std::min(kMax, dims - i0);
    double s[kMax][8] = {};
    std::size_t k = 0;
    for (; k + 8 <= n; k += 8) {
      for (std::size_t i = 0; i < count; ++i) {
        const double* wi = w + (i0 + i) * n + k;
        for (std::size_t j = 0; j < 8; ++j) s[i][j] += wi[j] * diff[k + j];
      }
    }
    for (std::size_t i = 0; i < count; ++i) {
      double tail = 0.0;
      for (std::size_t kk = k; kk < n; ++kk) tail += w[(i0 + i) * n + kk] * diff[kk];
      const double* si = s[i];
      latent[i0 + i] =
          (((si[0] + si[1]) + (si[2] + si[3])) + ((si[4] + si[5]) + (si[6] + si[7]))) + tail;
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    double v = -diff[k];
    for (std::size_t i = 0; i < dims; ++i) v += latent[i] * w[i * n + k];
    diff[k] = v * v;
  }
}

KEYPOSE_HOT_LOOP void project_row(const double* pose, const double* mean, const double* w,
                                  std::size_t n, std::size_t d, double* latent, double* sq) {
  switch (d) {
    case 1: project_row_fixed<1>(pose, mean, w, n, d, latent, sq); break;
    case 2: project_row_fixed<2>(pose, mean, w, n, d, latent, sq); break;
    case 3: project_row_fixed<3>(pose, mean, w, n, d, latent, sq); break;
    case 4: project_row_fixed<4>(pose, mean, w, n, d, latent, sq); break;
    case 5: project_row_fixed<5>(pose, mean, w, n, d, latent, sq); break;
    default: project_row_fixed<0>(pose, mean, w, n, d, latent, sq); break;
  }
}

// One basis to evaluate: what to fit it on and whether to keep its world reconstruction.
struct Evaluation {
  const Basis* basis = nullptr;
  BasisResult result;
  std::size_t dim = 0;  // the dimension evaluated
  bool keep_reconstruction = false;
  double marker_sum = 0.0, keypose_marker_sum = 0.0;
  std::size_t keypose_count = 0;
};

// Evaluates every basis of `jobs` at its dimension in one pass over the frames, block by block
// (project_row, then the norms of P^l − P: eq. 12). A long capture's poses are made once.
KEYPOSE_HOT_LOOP void evaluate_all(const motion::Clip& clip, const detail::PoseSource& poses,
                                   const std::vector<std::size_t>& keypose_frames,
                                   std::vector<Evaluation>& jobs) {
  const std::size_t n = poses.dims(), count = poses.frames();
  const std::size_t markers = clip.markers();
  std::vector<std::uint8_t> is_keypose(count, 0);
  for (std::size_t f : keypose_frames) is_keypose[f] = 1;
  for (auto& job : jobs) {
    BasisResult& r = job.result;
    r.eigenvalues = job.basis->eigenvalues();
    for (std::size_t d = 1; d <= 5; ++d) r.contribution[d - 1] = job.basis->contribution(d);
    r.dim = job.dim;
    r.rank = job.basis->rank();
    r.latent.resize(count * job.dim);
    if (job.keep_reconstruction) r.reconstruction_m.resize(count * n);
  }
  const std::size_t block_rows = std::min(count, kBlockFrames);
  std::vector<double> pose_block(block_rows * n), block(block_rows * n), recon(n), squared(markers);
  const auto squared_at = [values = squared.data()](std::size_t m) { return values[m]; };
  for (std::size_t at = 0; at < count; at += kBlockFrames) {
    const std::size_t rows = std::min(kBlockFrames, count - at);
    for (std::size_t i = 0; i < rows; ++i) poses.row(at + i, pose_block.data() + i * n);
    for (auto& job : jobs) {
      BasisResult& r = job.result;
      const Basis& basis = *job.basis;
      const std::size_t dim = job.dim;
      const double* w = basis.component(0).data();  // rows = top-d eigenvectors
      const double* mean = basis.mean().data();
      double* latent = r.latent.data() + at * dim;
      for (std::size_t i = 0; i < rows; ++i) {
        project_row(pose_block.data() + i * n, mean, w, n, dim, latent + i * dim,
                    block.data() + i * n);
      }
      for (std::size_t i = 0; i < rows; ++i) {
        const std::size_t f = at + i;
        const double* sq = block.data() + i * n;  // (P^l − P)², coordinate by coordinate
        if (job.keep_reconstruction) {
          basis.reconstruct({latent + i * dim, dim}, recon);
          poses.to_world(f, recon.data(), r.reconstruction_m.data() + f * n);
        }
        if (!clip.valid(f)) continue;
        // Squared distances first, then their roots in a loop of their own (it vectorises); each
        // sum over the markers in four interleaved parts (m mod 4), not one chain of dependent
        // adds, whose latency would bound the whole evaluation.
        for (std::size_t m = 0; m < markers; ++m) {
          const double* q = sq + m * 3;
          squared[m] = (q[0] + q[1]) + q[2];
        }
        const double total = ::keypose::detail::sum_in_fours(markers, squared_at);
        for (std::size_t m = 0; m < markers; ++m) squared[m] = std::sqrt(squared[m]);
        const double per_marker = ::keypose::detail::sum_in_fours(markers, squared_at);
        r.errors.error_total_m += std::sqrt(total);
        job.marker_sum += per_marker;
        ++r.errors.frames;
        if (is_keypose[f] != 0) {
          job.keypose_marker_sum += per_marker;
          ++job.keypose_count;
        }
      }
    }
  }
  const auto md = static_cast<double>(markers);
  for (auto& job : jobs) {
    Errors& e = job.result.errors;
    if (e.frames > 0) e.mean_marker_error_m = job.marker_sum / (static_cast<double>(e.frames) * md);
    if (job.keypose_count > 0) {
      e.mean_marker_error_at_keyposes_m =
          job.keypose_marker_sum / (static_cast<double>(job.keypose_count) * md);
    }
  }
}

// The dimension a basis of `rank` is evaluated at when `dim` is asked: at most its rank, since the
// components beyond it are the solver's choice — except the whole space (dim = dims), where the
// reconstruction is exact whichever they are.
std::size_t effective_dim(std::size_t dim, std::size_t dims, std::size_t rank) {
  return dim >= dims ? dim : std::min(dim, rank);
}

Evaluation evaluation(const Basis& basis, std::string name, std::vector<std::size_t> frames,
                      std::size_t dim, bool keep_reconstruction) {
  Evaluation e;
  e.basis = &basis;
  e.dim = dim;
  e.result.name = std::move(name);
  e.result.frames = std::move(frames);
  e.keep_reconstruction = keep_reconstruction;
  return e;
}

}  // namespace

BasisResult evaluate(const motion::Clip& clip, const PoseFrames& poses, const Basis& basis,
                     std::string name, std::vector<std::size_t> frames, std::size_t dim,
                     const std::vector<std::size_t>& keypose_frames, bool keep_reconstruction) {
  check_pose_frames(poses, "evaluate");
  if (poses.frames != clip.frames() || poses.dims != 3 * clip.markers()) {
    throw InputError("evaluate: the poses (" + std::to_string(poses.frames) + " frames × " +
                     std::to_string(poses.dims) + ") are not those of " + clip.source() + " (" +
                     std::to_string(clip.frames()) + " frames × " + std::to_string(3 * clip.markers()) + ")");
  }
  if (basis.dims() != poses.dims) {
    throw InputError("evaluate: the basis has " + std::to_string(basis.dims()) + " dimensions, the poses " +
                     std::to_string(poses.dims));
  }
  if (dim < 1 || dim > basis.dims()) {
    throw OptionError("dim: must be in [1, " + std::to_string(basis.dims()) + "] (3 × markers), got " +
                      std::to_string(dim));
  }
  check_frames(frames, clip.frames(), "evaluate: frames");
  check_frames(keypose_frames, clip.frames(), "evaluate: keypose_frames");
  std::vector<Evaluation> jobs;
  jobs.push_back(evaluation(basis, std::move(name), std::move(frames), effective_dim(dim, basis.dims(), basis.rank()),
                            keep_reconstruction));
  evaluate_all(clip, detail::PoseSource(poses), keypose_frames, jobs);
  return std::move(jobs.front().result);
}

Result reduce(const motion::Clip& clip, const std::vector<std::size_t>& keypose_frames,
              const Options& options) {
  options.validate(clip.markers());
  for (std::size_t f : keypose_frames) {
    if (f >= clip.frames() || !clip.valid(f)) {
      throw InputError(clip.source() + ": keypose frame " + std::to_string(f) +
                       " is outside the clip or invalid");
    }
  }
  Result r;
  r.space = options.space;
  r.dim = options.dim;
  const detail::PoseSource poses(clip, options.space);  // rows made when needed: no second copy

  // Fit the three bases, then evaluate them together in one pass over the frames.
  std::vector<std::size_t> all = uniform_frames(clip, clip.valid_frames());
  std::optional<Basis> all_basis, keypose_basis, uniform_basis;
  std::vector<std::size_t> uni;
  if (all.size() >= 2) {
    all_basis = Basis::fit(poses, all);
  } else {
    r.warnings.emplace_back("fewer than 2 valid frames: no PCA basis at all");
  }
  if (keypose_frames.size() >= 2) {
    keypose_basis = Basis::fit(poses, keypose_frames);
    uni = uniform_frames(clip, keypose_frames.size());
    uniform_basis = Basis::fit(poses, uni);
  } else {
    r.warnings.push_back("only " + std::to_string(keypose_frames.size()) +
                         " keyposes: the keypose and uniform bases need at least 2");
  }
  // Components beyond a basis's rank are the solver's choice, not the data's: a basis is evaluated
  // at most at its rank, and the keypose and uniform bases at one dimension, so that their errors
  // compare.
  std::vector<Evaluation> jobs;
  if (all_basis) {
    const std::size_t d = effective_dim(options.dim, all_basis->dims(), all_basis->rank());
    if (d < options.dim) {
      r.warnings.push_back("dim " + std::to_string(options.dim) + " is beyond the rank of the all-frames basis (" +
                           std::to_string(all_basis->rank()) + "): it is evaluated at d = " + std::to_string(d));
    }
    jobs.push_back(evaluation(*all_basis, "all_frames", std::move(all), d, false));
  }
  if (keypose_basis) {
    const std::size_t rank = std::min(keypose_basis->rank(), uniform_basis->rank());
    const std::size_t d = effective_dim(options.dim, keypose_basis->dims(), rank);
    if (d < options.dim) {
      r.warnings.push_back("dim " + std::to_string(options.dim) + " is beyond the rank of the keypose and uniform bases (" +
                           std::to_string(keypose_basis->rank()) + " and " + std::to_string(uniform_basis->rank()) +
                           "; " + std::to_string(keypose_frames.size()) + " frames determine at most " +
                           std::to_string(keypose_frames.size() - 1) + " components): both are evaluated at d = " +
                           std::to_string(d));
    }
    jobs.push_back(evaluation(*keypose_basis, "keypose", keypose_frames, d, options.keep_reconstructions));
    jobs.push_back(evaluation(*uniform_basis, "uniform", std::move(uni), d, options.keep_reconstructions));
  }
  evaluate_all(clip, poses, keypose_frames, jobs);
  for (auto& job : jobs) {
    auto result = std::make_unique<BasisResult>(std::move(job.result));
    if (result->name == "all_frames") {
      r.all_frames = std::move(result);
    } else if (result->name == "keypose") {
      r.keypose = std::move(result);
    } else {
      r.uniform = std::move(result);
    }
  }
  return r;
}

}  // namespace keypose::reduce
