#include "keypose/reduce/pca.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <sstream>

#include "keypose/error.hpp"

namespace keypose::reduce {

namespace {
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMap = Eigen::Map<const RowMatrix>;

// Rotation about +y by angle a applied to (x, z): R_y(a) maps +z to (sin a, 0, cos a).
inline void rotate_y(double a, double& x, double& z) {
  const double c = std::cos(a), s = std::sin(a);
  const double nx = c * x + s * z;
  const double nz = -s * x + c * z;
  x = nx;
  z = nz;
}

void unwrap(std::vector<double>& angles) {
  for (std::size_t i = 1; i < angles.size(); ++i) {
    double d = angles[i] - angles[i - 1];
    d -= 2.0 * std::numbers::pi * std::round(d / (2.0 * std::numbers::pi));
    angles[i] = angles[i - 1] + d;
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

std::vector<double> headings(const motion::Clip& clip) {
  const std::size_t frames = clip.frames();
  const std::size_t markers = clip.markers();
  std::vector<double> h(frames, 0.0);
  if (frames == 0) return h;
  if (const auto& pair = clip.heading_pair()) {
    for (std::size_t f = 0; f < frames; ++f) {
      const auto p = clip.frame(f);
      // right − left across the hips; facing = up × right = (r_z, 0, −r_x).
      const double rx = p[(*pair)[1] * 3] - p[(*pair)[0] * 3];
      const double rz = p[(*pair)[1] * 3 + 2] - p[(*pair)[0] * 3 + 2];
      const double fx = rz, fz = -rx;
      h[f] = (fx == 0.0 && fz == 0.0) ? (f > 0 ? h[f - 1] : 0.0) : std::atan2(fx, fz);
    }
  } else {
    // 2-D Kabsch against the first valid frame: the rotation about y that best maps each
    // frame's root-relative floor layout onto the reference one.
    std::size_t ref = 0;
    while (ref < frames && !clip.valid(ref)) ++ref;
    if (ref == frames) return h;
    const auto rc = clip.centre(ref);
    const auto rp = clip.frame(ref);
    for (std::size_t f = 0; f < frames; ++f) {
      const auto c = clip.centre(f);
      const auto p = clip.frame(f);
      double a = 0.0, b = 0.0;
      for (std::size_t m = 0; m < markers; ++m) {
        const double qx = p[m * 3] - c[0], qz = p[m * 3 + 2] - c[2];
        const double rx = rp[m * 3] - rc[0], rz = rp[m * 3 + 2] - rc[2];
        if (!std::isfinite(qx) || !std::isfinite(qz)) continue;
        a += rx * qx + rz * qz;
        b += rx * qz - rz * qx;
      }
      // R_y(α) with α = atan2(b, a) maps the frame onto the reference; its heading is −α.
      h[f] = (a == 0.0 && b == 0.0) ? (f > 0 ? h[f - 1] : 0.0) : -std::atan2(b, a);
    }
  }
  unwrap(h);
  return h;
}

PoseFrames pose_frames(const motion::Clip& clip, PoseSpace space) {
  PoseFrames out;
  out.space = space;
  out.frames = clip.frames();
  out.dims = clip.markers() * 3;
  const auto p = clip.positions_m();
  out.data.assign(p.begin(), p.end());
  out.root_m.assign(out.frames * 3, 0.0);
  out.heading_rad.assign(out.frames, 0.0);
  if (space == PoseSpace::world) return out;
  if (space == PoseSpace::heading) out.heading_rad = headings(clip);
  for (std::size_t f = 0; f < out.frames; ++f) {
    const auto c = clip.centre(f);
    std::copy(c.begin(), c.end(), out.root_m.begin() + static_cast<std::ptrdiff_t>(f * 3));
    double* row = out.data.data() + f * out.dims;
    const double a = -out.heading_rad[f];
    for (std::size_t m = 0; m < clip.markers(); ++m) {
      double x = row[m * 3] - c[0], y = row[m * 3 + 1] - c[1], z = row[m * 3 + 2] - c[2];
      if (space == PoseSpace::heading) rotate_y(a, x, z);
      row[m * 3] = x;
      row[m * 3 + 1] = y;
      row[m * 3 + 2] = z;
    }
  }
  return out;
}

void to_world(const PoseFrames& poses, std::size_t frame, std::span<const double> pose,
              std::span<double> world_out) {
  assert(pose.size() == poses.dims && world_out.size() == poses.dims);
  const double* root = poses.root_m.data() + frame * 3;
  const double a = poses.heading_rad[frame];
  for (std::size_t i = 0; i + 2 < poses.dims; i += 3) {
    double x = pose[i], z = pose[i + 2];
    if (a != 0.0) rotate_y(a, x, z);
    world_out[i] = x + root[0];
    world_out[i + 1] = pose[i + 1] + root[1];
    world_out[i + 2] = z + root[2];
  }
}

Basis Basis::fit(const PoseFrames& poses, const std::vector<std::size_t>& frames) {
  if (frames.size() < 2) {
    throw InputError("a PCA basis needs at least 2 frames, got " + std::to_string(frames.size()));
  }
  const auto dims = static_cast<Eigen::Index>(poses.dims);
  const auto m = static_cast<Eigen::Index>(frames.size());
  Eigen::MatrixXd x(m, dims);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto f = frames[static_cast<std::size_t>(i)];
    assert(f < poses.frames);
    x.row(i) = Eigen::Map<const Eigen::RowVectorXd>(poses.data.data() + f * poses.dims, dims);
  }
  if (!x.allFinite()) throw InputError("a PCA basis frame holds a missing coordinate");
  const Eigen::RowVectorXd mean = x.colwise().mean();
  x.rowwise() -= mean;
  const Eigen::MatrixXd cov = (x.transpose() * x) / static_cast<double>(m - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw InputError("PCA: the eigen decomposition did not converge");

  Basis b;
  b.fitted_frames_ = frames.size();
  b.mean_.assign(mean.data(), mean.data() + dims);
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
  return b;
}

double Basis::contribution(std::size_t d) const {
  assert(d >= 1);
  double total = 0.0, part = 0.0;
  for (std::size_t i = 0; i < eigenvalues_.size(); ++i) {
    total += eigenvalues_[i];
    if (i < d) part += eigenvalues_[i];
  }
  return total > 0.0 ? part / total : 1.0;
}

void Basis::project(std::span<const double> pose, std::size_t d, std::span<double> latent) const {
  assert(pose.size() == dims() && latent.size() == d && d <= dims());
  for (std::size_t i = 0; i < d; ++i) {
    const double* w = components_.data() + i * dims();
    double s = 0.0;
    for (std::size_t k = 0; k < dims(); ++k) s += w[k] * (pose[k] - mean_[k]);
    latent[i] = s;
  }
}

void Basis::reconstruct(std::span<const double> latent, std::span<double> pose) const {
  assert(pose.size() == dims() && latent.size() <= dims());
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

BasisResult evaluate(const motion::Clip& clip, const PoseFrames& poses, const Basis& basis,
                     std::string name, std::vector<std::size_t> frames, std::size_t dim,
                     const std::vector<std::size_t>& keypose_frames, bool keep_reconstruction) {
  BasisResult r;
  r.name = std::move(name);
  r.frames = std::move(frames);
  r.eigenvalues = basis.eigenvalues();
  for (std::size_t d = 1; d <= 5; ++d) r.contribution[d - 1] = basis.contribution(d);
  r.dim = dim;

  const auto n = static_cast<Eigen::Index>(poses.frames);
  const auto dims = static_cast<Eigen::Index>(poses.dims);
  const auto d = static_cast<Eigen::Index>(dim);
  const ConstRowMap p(poses.data.data(), n, dims);
  const Eigen::Map<const Eigen::RowVectorXd> mean(basis.mean().data(), dims);
  const ConstRowMap w(basis.component(0).data(), d, dims);  // rows = top-d eigenvectors

  // P^d = (P − K̄) W_dᵀ for every frame at once; P^l = K̄ + P^d W_d.
  RowMatrix latent = (p.rowwise() - mean) * w.transpose();
  RowMatrix recon = (latent * w).rowwise() + mean;
  r.latent.assign(latent.data(), latent.data() + latent.size());

  const std::size_t markers = clip.markers();
  std::vector<std::uint8_t> is_keypose(poses.frames, 0);
  for (std::size_t f : keypose_frames) is_keypose[f] = 1;
  double marker_sum = 0.0, keypose_marker_sum = 0.0;
  std::size_t keypose_count = 0;
  for (Eigen::Index f = 0; f < n; ++f) {
    const auto uf = static_cast<std::size_t>(f);
    if (!clip.valid(uf)) continue;
    const Eigen::RowVectorXd diff = recon.row(f) - p.row(f);
    r.errors.error_total_m += diff.norm();
    double per_marker = 0.0;
    for (std::size_t m = 0; m < markers; ++m) {
      per_marker += diff.segment(static_cast<Eigen::Index>(m * 3), 3).norm();
    }
    marker_sum += per_marker;
    ++r.errors.frames;
    if (is_keypose[uf] != 0) {
      keypose_marker_sum += per_marker;
      ++keypose_count;
    }
  }
  const auto md = static_cast<double>(markers);
  if (r.errors.frames > 0) {
    r.errors.mean_marker_error_m = marker_sum / (static_cast<double>(r.errors.frames) * md);
  }
  if (keypose_count > 0) {
    r.errors.mean_marker_error_at_keyposes_m = keypose_marker_sum / (static_cast<double>(keypose_count) * md);
  }
  if (keep_reconstruction) {
    r.reconstruction_m.resize(poses.frames * poses.dims);
    for (std::size_t f = 0; f < poses.frames; ++f) {
      to_world(poses, f, {recon.data() + f * poses.dims, poses.dims},
               {r.reconstruction_m.data() + f * poses.dims, poses.dims});
    }
  }
  return r;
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
  const PoseFrames poses = pose_frames(clip, options.space);

  std::vector<std::size_t> all = uniform_frames(clip, clip.valid_frames());
  if (all.size() >= 2) {
    const Basis b = Basis::fit(poses, all);
    r.all_frames = std::make_unique<BasisResult>(evaluate(clip, poses, b, "all_frames", all,
                                                          options.dim, keypose_frames, false));
  } else {
    r.warnings.emplace_back("fewer than 2 valid frames: no PCA basis at all");
  }
  if (keypose_frames.size() >= 2) {
    const Basis kb = Basis::fit(poses, keypose_frames);
    r.keypose = std::make_unique<BasisResult>(evaluate(clip, poses, kb, "keypose", keypose_frames,
                                                       options.dim, keypose_frames,
                                                       options.keep_reconstructions));
    std::vector<std::size_t> uni = uniform_frames(clip, keypose_frames.size());
    const Basis ub = Basis::fit(poses, uni);
    r.uniform = std::make_unique<BasisResult>(evaluate(clip, poses, ub, "uniform", std::move(uni),
                                                       options.dim, keypose_frames,
                                                       options.keep_reconstructions));
  } else {
    r.warnings.push_back("only " + std::to_string(keypose_frames.size()) +
                         " keyposes: the keypose and uniform bases need at least 2");
  }
  return r;
}

}  // namespace keypose::reduce
