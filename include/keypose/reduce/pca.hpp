// Low-dimensional representation (paper section 3, eqs. 5–12).
//
//   P(t)     pose vector: the 3N marker coordinates of frame t in the chosen pose space (eq. 5)
//   K̄        mean of the basis frames (eq. 7 writes a sum; it means the mean)
//   W_d      top-d eigenvectors of the basis frames' covariance (eq. 8)
//   P^d(t)   = W_d (P(t) − K̄)                 projection (eq. 9)
//   P^l(t)   = K̄ + W_dᵀ P^d(t)                reconstruction (eq. 10)
//   ρ(d)     = Σ_{i≤d} λ_i / Σ_i λ_i           cumulative contribution ratio (eq. 11)
//   d'       = Σ_t ‖P^l(t) − P(t)‖             reconstruction error (eq. 12)
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::reduce {

/// Coordinates in which poses are compared.
enum class PoseSpace {
  world,     ///< the paper's literal choice: marker positions as captured
  relative,  ///< minus the body centre of the same frame
  heading,   ///< root-relative and rotated about the vertical so the dancer faces +z (default)
};
const char* to_string(PoseSpace space) noexcept;
/// Parses "world", "relative" or "heading"; throws OptionError otherwise.
PoseSpace parse_pose_space(const std::string& text);

/// Pose vectors of every frame, plus what maps them back to world coordinates.
struct PoseFrames {
  PoseSpace space = PoseSpace::heading;
  std::size_t frames = 0;
  std::size_t dims = 0;               ///< 3 · markers
  std::vector<double> data;           ///< frames × dims, row-major
  std::vector<double> root_m;         ///< frames × 3: subtracted body centre (0 in world space)
  std::vector<double> heading_rad;    ///< per frame: rotation removed about +y (0 unless heading)
  std::span<const double> row(std::size_t f) const { return {data.data() + f * dims, dims}; }
};

/// Heading of each frame: the angle about +y of the body's facing direction. With a heading
/// pair (left, right hip points): facing = up × (right − left) projected on the floor. Without
/// one: the rotation about y that best aligns the frame's root-relative points with those of the
/// first valid frame (2-D Kabsch). Radians, unwrapped.
std::vector<double> headings(const motion::Clip& clip);

/// Builds pose vectors in `space`.
PoseFrames pose_frames(const motion::Clip& clip, PoseSpace space);

/// Maps a pose vector of frame f back to world coordinates (inverse of pose_frames).
void to_world(const PoseFrames& poses, std::size_t frame, std::span<const double> pose,
              std::span<double> world_out);

namespace detail {
class PoseSource;  // pose vectors made on demand (src/reduce/pca.cpp)
}
struct Options;
struct Result;

/// A PCA basis fitted on chosen frames.
class Basis {
 public:
  /// Fits the basis on rows `frames` of `poses`: at least 2 different frames, each once, each
  /// below poses.frames. Throws InputError otherwise.
  static Basis fit(const PoseFrames& poses, const std::vector<std::size_t>& frames);

  std::size_t dims() const noexcept { return mean_.size(); }
  std::size_t fitted_frames() const noexcept { return fitted_frames_; }
  const std::vector<double>& mean() const noexcept { return mean_; }
  /// Eigenvalues λ_1 ≥ λ_2 ≥ … ≥ 0 of the covariance (divisor M − 1), m².
  const std::vector<double>& eigenvalues() const noexcept { return eigenvalues_; }
  /// Eigenvector i < dims() (unit length, dims values). Sign fixed so its largest |component| is
  /// > 0. Only the first rank() are determined by the data. Throws InputError for i ≥ dims().
  std::span<const double> component(std::size_t i) const;
  /// How many components the fitted frames determine: at most M − 1 for M frames, and only those
  /// whose eigenvalue exceeds kRankTolerance × λ_1 (the others are the eigen-solver's rounding,
  /// directions it picks at will). Evaluating beyond it gives solver-dependent numbers.
  std::size_t rank() const noexcept { return rank_; }
  /// ρ(d) = Σ_{i≤d} λ_i / Σ λ_i (eq. 11), d ≥ 1 (1 when all variance is zero). Throws OptionError
  /// for d = 0.
  double contribution(std::size_t d) const;

  /// P^d = W_d (P − K̄), eq. 9. d in [1, dims()]; pose: dims() values, latent_out: d.
  void project(std::span<const double> pose, std::size_t d, std::span<double> latent_out) const;
  /// P^l = K̄ + W_dᵀ P^d, eq. 10. latent: at most dims() values; pose_out: dims().
  void reconstruct(std::span<const double> latent, std::span<double> pose_out) const;

 private:
  friend Result reduce(const motion::Clip&, const std::vector<std::size_t>&, const Options&);
  static Basis fit(const detail::PoseSource& poses, const std::vector<std::size_t>& frames);
  std::vector<double> mean_;
  std::vector<double> eigenvalues_;
  std::vector<double> components_;  // row i = eigenvector i
  std::size_t fitted_frames_ = 0;
  std::size_t rank_ = 0;
};

/// An eigenvalue at most this fraction of the largest is rounding, not variance: the solver's
/// error is about dims · ε · λ_1 (≤ 1e-13 λ_1 at a few hundred dimensions), while the smallest
/// real variance a capture has — (0.1 mm of marker noise)² against (1 m)² — is 1e-8 of it.
inline constexpr double kRankTolerance = 1e-10;

/// Reconstruction errors of a basis at dimension d, over valid frames.
struct Errors {
  double error_total_m = 0.0;         ///< Σ_t ‖P^l(t) − P(t)‖ over valid frames (eq. 12)
  double mean_marker_error_m = 0.0;   ///< mean over valid frames and markers of the distance
  double mean_marker_error_at_keyposes_m = 0.0;  ///< same, over keypose frames only
  std::size_t frames = 0;             ///< valid frames summed
};

/// One basis and what it gives.
struct BasisResult {
  std::string name;                      ///< "keypose", "uniform" or "all_frames"
  std::vector<std::size_t> frames;       ///< frames the basis was fitted on
  std::vector<double> eigenvalues;       ///< all of them, m²
  std::array<double, 5> contribution{};  ///< ρ(1..5)
  Errors errors;
  std::size_t dim = 0;                   ///< the dimension evaluated: the one asked, at most rank (but 3 · markers)
  std::size_t rank = 0;                  ///< Basis::rank() of the basis
  std::vector<double> latent;            ///< frames × dim: P^d(t) for every frame
  std::vector<double> reconstruction_m;  ///< frames × markers × 3, world coordinates
};

struct Options {
  PoseSpace space = PoseSpace::heading;
  std::size_t dim = 3;  ///< the paper's choice; range [1, 3 · markers]
  /// Keep the per-frame world reconstructions of the keypose and uniform bases (frames × markers
  /// × 3 doubles each; the report's player shows them). Off by default: the numbers need only the
  /// errors. The all-frames basis never keeps them.
  bool keep_reconstructions = false;
  void validate(std::size_t markers) const;
};

/// The three bases of the paper's evaluation. Each basis is evaluated at `dim` or, when that is
/// beyond what its frames determine, at its rank (a warning says so), unless `dim` is the whole
/// space (3 · markers: every basis reconstructs exactly there). The keypose and uniform bases are
/// always evaluated at the same dimension, the smaller of their two ranks, so that their errors
/// compare: with M keyposes, at most M − 1.
struct Result {
  PoseSpace space = PoseSpace::heading;
  std::size_t dim = 0;  ///< the dimension asked (options.dim); each BasisResult::dim the one used
  std::unique_ptr<BasisResult> keypose;     ///< null when fewer than 2 keyposes
  std::unique_ptr<BasisResult> uniform;     ///< M uniformly spaced valid frames; null with keypose
  std::unique_ptr<BasisResult> all_frames;  ///< every valid frame
  std::vector<std::string> warnings;
};

/// M frames spaced evenly over the valid frames: element round(i·(V−1)/(M−1)) of the list of
/// valid frames, i = 0..M−1 (M ≤ V).
std::vector<std::size_t> uniform_frames(const motion::Clip& clip, std::size_t m);

/// Fits the keypose, uniform and all-frames bases and evaluates each at `options.dim`.
Result reduce(const motion::Clip& clip, const std::vector<std::size_t>& keypose_frames,
              const Options& options = {});

/// Evaluates one basis at min(dim, basis.rank()) (at dim when dim = 3 · markers, the whole space,
/// where the reconstruction is exact whatever the rank): projection, reconstruction and errors of every
/// frame. `poses` must be pose_frames(clip, …); dim in [1, 3 · markers]; `frames` (recorded) and
/// `keypose_frames` (where mean_marker_error_at_keyposes_m is measured) below clip.frames().
/// Throws InputError or OptionError otherwise.
BasisResult evaluate(const motion::Clip& clip, const PoseFrames& poses, const Basis& basis,
                     std::string name, std::vector<std::size_t> frames, std::size_t dim,
                     const std::vector<std::size_t>& keypose_frames, bool keep_reconstruction);

}  // namespace keypose::reduce
