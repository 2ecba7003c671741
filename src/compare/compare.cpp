// compare(): two analyses of one choreography, keypose by keypose (docs/compare.md).

#include "keypose/compare/compare.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/text_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/pause/energy.hpp"
#include "pipeline/recorded_internal.hpp"

namespace keypose::compare {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// The heading (the hips' line) is averaged over ± this much, s: marker noise of 4 mm on points
/// 20 cm apart turns a single frame's heading by ≈ 1.6°, which moves a hand 0.8 m from the centre
/// by 2 cm; seven frames at 25 Hz divide that by √7. The demo's glide turns 0.2 rad/s: 0.5° over
/// the window, symmetric about its middle.
constexpr double kHeadingHalfWindowS = 0.12;
/// An edge's weight is 1 / (|ln(pace ratio)| + kPaceLogFloor)²: the floor keeps two sides of equal
/// pace equal; a side whose pace is unknown (its neighbouring keypose missed, or none) counts as
/// this unlike (a pace ratio of e ≈ 2.7: that transition is not the one REF danced).
constexpr double kPaceLogFloor = 0.1;
constexpr double kUnknownPaceLog = 1.0;
/// Candidate shifts of OTHER's beats against REF's, beyond the one that pairs their first beats.
constexpr long kMaxBeatShift = 4;
/// Two beat shifts whose pose costs differ by less than this are a tie (the smaller shift wins), m.
constexpr double kBeatShiftTieM = 0.001;
/// Keyposes sampled to choose the beat shift.
constexpr std::size_t kShiftSampleKeyposes = 48;
/// The DTW map is smoothed by a running mean over ± this much REF time, s: the map keeps the
/// tempo and the phrase, and a single hold's timing (±0.1 s) stays in the offsets.
constexpr double kDtwSmoothHalfS = 2.0;
/// A dance shorter than this fraction of the other: a warning (only the overlap is compared).
constexpr double kShortShare = 0.5;
/// The bone lengths used for the body scale are medians over at most this many frames.
constexpr std::size_t kScaleSampleFrames = 400;

double song_time(const pipeline::AnalyzeResult& r, double frame);
double frame_at(const pipeline::AnalyzeResult& r, double song_s);

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool has(const std::string& s, std::initializer_list<const char*> words) {
  return std::any_of(words.begin(), words.end(),
                     [&](const char* w) { return s.find(w) != std::string::npos; });
}

// The median of the finite values (the mean of the middle two of an even count); NaN for none.
double median(std::vector<double> v) { return pause::quantile(std::move(v), 0.5); }

std::string list_names(const std::vector<std::string>& names, std::size_t max = 8) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < max; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > max) out += ", … (" + std::to_string(names.size()) + " in all)";
  return out.empty() ? "none" : out;
}

// ---- One body, normalised ----------------------------------------------------------------------

// A clip seen through the matched points: root at the body centre, the hips' line turned onto the
// x axis (x to the dancer's left, z forward), lengths multiplied by `scale`.
class Body {
 public:
  Body(const motion::Clip& clip, std::vector<std::size_t> points, std::vector<std::size_t> centre,
       std::optional<std::array<std::size_t, 2>> heading, double scale)
      : clip_(clip), points_(std::move(points)), centre_(std::move(centre)), scale_(scale) {
    const std::size_t n = clip.frames();
    left_.assign(n, {1.0, 0.0});
    if (!heading) return;
    // Per frame, the unit vector from the right point to the left one, horizontal; then averaged.
    std::vector<std::array<double, 2>> raw(n, {kNaN, kNaN});
    for (std::size_t f = 0; f < n; ++f) {
      const auto p = clip.frame(f);
      const double x = p[(*heading)[0] * 3] - p[(*heading)[1] * 3];
      const double z = p[(*heading)[0] * 3 + 2] - p[(*heading)[1] * 3 + 2];
      const double len = std::hypot(x, z);
      if (std::isfinite(len) && len > 0.0) raw[f] = {x / len, z / len};
    }
    const auto half = static_cast<std::size_t>(std::lround(kHeadingHalfWindowS * clip.rate_hz()));
    std::array<double, 2> sum{0.0, 0.0};
    std::vector<std::array<double, 2>> prefix(n + 1, {0.0, 0.0});
    for (std::size_t f = 0; f < n; ++f) {
      if (std::isfinite(raw[f][0])) {
        sum[0] += raw[f][0];
        sum[1] += raw[f][1];
      }
      prefix[f + 1] = sum;
    }
    std::array<double, 2> last{1.0, 0.0};
    for (std::size_t f = 0; f < n; ++f) {
      const std::size_t a = f >= half ? f - half : 0;
      const std::size_t b = std::min(n, f + half + 1);
      const double x = prefix[b][0] - prefix[a][0];
      const double z = prefix[b][1] - prefix[a][1];
      const double len = std::hypot(x, z);
      if (len > 1e-9) last = {x / len, z / len};
      left_[f] = last;
    }
  }

  std::size_t frames() const noexcept { return clip_.frames(); }
  std::size_t points() const noexcept { return points_.size(); }
  double rate_hz() const noexcept { return clip_.rate_hz(); }
  bool valid(std::size_t f) const noexcept { return clip_.valid(f); }

  /// The normalised pose of frame f, 3 · points values.
  void pose(std::size_t f, double* out) const noexcept {
    const auto p = clip_.frame(f);
    double c[3] = {0.0, 0.0, 0.0};
    for (std::size_t j : centre_) {
      for (std::size_t k = 0; k < 3; ++k) c[k] += p[j * 3 + k];
    }
    for (double& v : c) v /= static_cast<double>(centre_.size());
    const double lx = left_[f][0];
    const double lz = left_[f][1];
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const double x = p[points_[i] * 3] - c[0];
      const double y = p[points_[i] * 3 + 1] - c[1];
      const double z = p[points_[i] * 3 + 2] - c[2];
      out[i * 3] = scale_ * (x * lx + z * lz);
      out[i * 3 + 1] = scale_ * y;
      out[i * 3 + 2] = scale_ * (-x * lz + z * lx);
    }
  }
  std::vector<double> pose(std::size_t f) const {
    std::vector<double> out(points_.size() * 3);
    pose(f, out.data());
    return out;
  }
  /// The mean normalised pose over the valid frames of [f − half, f + half].
  std::vector<double> mean_pose(std::size_t f, std::size_t half) const {
    std::vector<double> sum(points_.size() * 3, 0.0), one(points_.size() * 3);
    std::size_t count = 0;
    for (std::size_t g = f >= half ? f - half : 0; g <= std::min(frames() - 1, f + half); ++g) {
      if (!valid(g) && g != f) continue;
      pose(g, one.data());
      for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += one[k];
      ++count;
    }
    for (double& v : sum) v /= static_cast<double>(std::max<std::size_t>(count, 1));
    return sum;
  }

 private:
  const motion::Clip& clip_;
  std::vector<std::size_t> points_;
  std::vector<std::size_t> centre_;
  double scale_;
  std::vector<std::array<double, 2>> left_;
};

double rms_distance(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s / (static_cast<double>(a.size()) / 3.0));  // per point
}

// The still stretch around a pause: on either side, where the pose first moves kStillM (RMS) away
// from the pose at its middle (linear between frames), fractional frames; a side that never does
// within the search ends at the search's end.
struct Still {
  double left = 0.0, right = 0.0;
  double centre() const noexcept { return 0.5 * (left + right); }
  double width() const noexcept { return right - left; }
};

/// Passes of hold_edges at most (each from the middle the last one found).
constexpr int kStillPasses = 6;

// From the seed, then from the middle found, until the middle stays on the frame it started from
// (so that two searches from nearby seeds end alike), at most kStillPasses times.
Still hold_edges(const Body& body, std::size_t seed, std::size_t max_half) {
  Still out;
  double centre = static_cast<double>(seed);
  std::vector<double> pose(body.points() * 3);
  std::vector<long> visited;
  std::vector<Still> found;
  for (int pass = 0; pass < kStillPasses; ++pass) {
    const auto s = static_cast<std::size_t>(
        std::clamp(std::lround(centre), 0L, static_cast<long>(body.frames()) - 1));
    if (const auto it = std::find(visited.begin(), visited.end(), static_cast<long>(s));
        it != visited.end()) {
      // A cycle: the stretch found from its lowest frame, whichever seed led into it.
      const auto first = static_cast<std::size_t>(it - visited.begin());
      std::size_t low = first;
      for (std::size_t q = first; q < visited.size(); ++q) {
        if (visited[q] < visited[low]) low = q;
      }
      return found[low];
    }
    visited.push_back(static_cast<long>(s));
    const std::vector<double> still = body.mean_pose(s, 1);
    auto edge = [&](int dir) {
      double previous = 0.0;
      for (std::size_t step = 1; step <= max_half; ++step) {
        const long g = static_cast<long>(s) + dir * static_cast<long>(step);
        if (g < 0 || g >= static_cast<long>(body.frames()))
          return static_cast<double>(s) + dir * (static_cast<double>(step) - 1.0);
        body.pose(static_cast<std::size_t>(g), pose.data());
        const double d = rms_distance(pose, still);
        if (!std::isfinite(d))
          return static_cast<double>(s) + dir * (static_cast<double>(step) - 1.0);
        if (d >= kStillM) {
          return static_cast<double>(s) +
                 dir * (static_cast<double>(step) - 1.0 + (kStillM - previous) / (d - previous));
        }
        previous = d;
      }
      return static_cast<double>(s) + dir * static_cast<double>(max_half);
    };
    out.left = edge(-1);
    out.right = edge(1);
    found.push_back(out);
    centre = out.centre();
  }
  return out;
}

// ---- Alignment ---------------------------------------------------------------------------------

double interpolate(const std::vector<double>& x, const std::vector<double>& y, double t) {
  assert(x.size() >= 2 && x.size() == y.size());
  std::size_t k;
  if (t <= x.front()) {
    k = 1;
  } else if (t >= x.back()) {
    k = x.size() - 1;
  } else {
    k = static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin());
  }
  const double w = (t - x[k - 1]) / (x[k] - x[k - 1]);
  return y[k - 1] + w * (y[k] - y[k - 1]);
}

double song_time(const pipeline::AnalyzeResult& r, double frame) {
  return r.audio.offset_s + frame / r.clip.rate_hz();
}
double frame_at(const pipeline::AnalyzeResult& r, double song_s) {
  return (song_s - r.audio.offset_s) * r.clip.rate_hz();
}

double beat_period_s(const pipeline::AnalyzeResult& r) {
  std::vector<double> d;
  for (std::size_t i = 1; i < r.beats.beats_s.size(); ++i)
    d.push_back(r.beats.beats_s[i] - r.beats.beats_s[i - 1]);
  return median(d);
}

// Knots pairing REF beat j with OTHER beat j + shift, both inside or near their motions.
bool beat_knots(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
                long shift, Alignment& a) {
  a.ref_s.clear();
  a.other_s.clear();
  const auto& br = ref.beats.beats_s;
  const auto& bo = other.beats.beats_s;
  for (std::size_t j = 0; j < br.size(); ++j) {
    const long k = static_cast<long>(j) + shift;
    if (k < 0 || k >= static_cast<long>(bo.size())) continue;
    a.ref_s.push_back(br[j]);
    a.other_s.push_back(bo[static_cast<std::size_t>(k)]);
  }
  return a.ref_s.size() >= 2;
}

// Pose cost of an alignment: the median over (sampled) REF keyposes of the RMS distance between
// REF's pose and OTHER's at the aligned time; +∞ when none falls inside OTHER.
double alignment_cost(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
                      const Body& rb, const Body& ob, const Alignment& a) {
  const auto& kps = ref.keyposes.keyposes;
  const std::size_t step = std::max<std::size_t>(1, kps.size() / kShiftSampleKeyposes);
  std::vector<double> d;
  for (std::size_t i = 0; i < kps.size(); i += step) {
    const double t = a.other_at(song_time(ref, static_cast<double>(kps[i].frame)));
    const long f = std::lround(frame_at(other, t));
    if (f < 0 || f >= static_cast<long>(other.clip.frames())) continue;
    const double e = rms_distance(rb.pose(kps[i].frame), ob.pose(static_cast<std::size_t>(f)));
    if (std::isfinite(e)) d.push_back(e);
  }
  return d.empty() ? std::numeric_limits<double>::infinity() : median(d);
}

std::size_t first_beat_in_motion(const pipeline::AnalyzeResult& r) {
  const auto& b = r.beats.beats_s;
  return static_cast<std::size_t>(std::lower_bound(b.begin(), b.end(), r.audio.offset_s) -
                                  b.begin());
}

Alignment align_beats(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
                      const Body& rb, const Body& ob) {
  const long base =
      static_cast<long>(first_beat_in_motion(other)) - static_cast<long>(first_beat_in_motion(ref));
  Alignment best;
  double best_cost = std::numeric_limits<double>::infinity();
  long best_delta = 0;
  for (long delta = -kMaxBeatShift; delta <= kMaxBeatShift; ++delta) {
    Alignment a;
    a.method = "beats";
    a.beat_shift = base + delta;
    if (!beat_knots(ref, other, a.beat_shift, a)) continue;
    const double cost = alignment_cost(ref, other, rb, ob, a);
    const bool better =
        best.ref_s.empty() || cost < best_cost - kBeatShiftTieM ||
        (std::abs(cost - best_cost) <= kBeatShiftTieM && std::abs(delta) < std::abs(best_delta));
    if (better) {
      best = std::move(a);
      best_cost = cost;
      best_delta = delta;
    }
  }
  if (best.ref_s.empty()) {
    throw InputError("compare: the beats of REF and OTHER do not overlap (" +
                     std::to_string(ref.beats.beats_s.size()) + " and " +
                     std::to_string(other.beats.beats_s.size()) + " beats): use --align dtw");
  }
  return best;
}

// PCA of REF's keyposes (normalised), the first `dim` directions: the keypose basis.
Eigen::MatrixXd keypose_basis(const pipeline::AnalyzeResult& ref, const Body& rb, std::size_t dim,
                              Eigen::VectorXd& mean) {
  const auto& kps = ref.keyposes.keyposes;
  const auto n = static_cast<Eigen::Index>(rb.points() * 3);
  Eigen::MatrixXd x(static_cast<Eigen::Index>(kps.size()), n);
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const std::vector<double> p = rb.pose(kps[i].frame);
    for (Eigen::Index k = 0; k < n; ++k)
      x(static_cast<Eigen::Index>(i), k) =
          std::isfinite(p[static_cast<std::size_t>(k)]) ? p[static_cast<std::size_t>(k)] : 0.0;
  }
  mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd centred = x.rowwise() - mean.transpose();
  const Eigen::MatrixXd cov = centred.transpose() * centred;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const auto d = static_cast<Eigen::Index>(std::min<std::size_t>(dim, static_cast<std::size_t>(n)));
  return eig.eigenvectors().rightCols(
      d);  // ascending eigenvalues: the last columns are the largest
}

std::vector<Eigen::VectorXd> trajectory(const Body& body, const Eigen::MatrixXd& basis,
                                        const Eigen::VectorXd& mean, double rate_hz,
                                        std::vector<std::size_t>& frames) {
  const std::size_t step =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(body.rate_hz() / rate_hz)));
  std::vector<Eigen::VectorXd> out;
  Eigen::VectorXd last = Eigen::VectorXd::Zero(basis.cols());
  std::vector<double> p(body.points() * 3);
  for (std::size_t f = 0; f < body.frames(); f += step) {
    frames.push_back(f);
    body.pose(f, p.data());
    const Eigen::Map<const Eigen::VectorXd> v(p.data(), static_cast<Eigen::Index>(p.size()));
    if (body.valid(f) && v.allFinite()) last = basis.transpose() * (v - mean);
    out.push_back(last);
  }
  return out;
}

Alignment align_dtw(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
                    const Body& rb, const Body& ob, const Options& options) {
  Eigen::VectorXd mean;
  const Eigen::MatrixXd basis = keypose_basis(ref, rb, options.dtw_dim, mean);
  std::vector<std::size_t> rf, of;
  const auto a = trajectory(rb, basis, mean, options.dtw_rate_hz, rf);
  const auto b = trajectory(ob, basis, mean, options.dtw_rate_hz, of);
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  if (n < 2 || m < 2)
    throw InputError("compare: a dance of fewer than two DTW samples cannot be aligned");
  // Sakoe–Chiba band about the diagonal from (0, 0) to (n − 1, m − 1).
  const auto w = static_cast<long>(std::ceil(options.dtw_band_s * options.dtw_rate_hz)) + 1;
  const long width = 2 * w + 1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(n * static_cast<std::size_t>(width), kInf);
  auto centre = [&](std::size_t i) {
    return static_cast<long>(std::lround(static_cast<double>(i) * static_cast<double>(m - 1) /
                                         static_cast<double>(n - 1)));
  };
  auto cell = [&](std::size_t i, long j) -> double* {
    const long off = j - centre(i) + w;
    if (off < 0 || off >= width || j < 0 || j >= static_cast<long>(m)) return nullptr;
    return &cost[i * static_cast<std::size_t>(width) + static_cast<std::size_t>(off)];
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (long j = std::max(0L, centre(i) - w);
         j <= std::min(static_cast<long>(m) - 1, centre(i) + w); ++j) {
      const double d = (a[i] - b[static_cast<std::size_t>(j)]).norm();
      double prev = (i == 0 && j == 0) ? 0.0 : kInf;
      if (i > 0) {
        if (const double* c = cell(i - 1, j)) prev = std::min(prev, *c);
        if (const double* c = cell(i - 1, j - 1)) prev = std::min(prev, *c);
      }
      if (const double* c = cell(i, j - 1)) prev = std::min(prev, *c);
      *cell(i, j) = d + prev;
    }
  }
  if (cell(n - 1, static_cast<long>(m) - 1) == nullptr ||
      !std::isfinite(*cell(n - 1, static_cast<long>(m) - 1))) {
    throw InputError("compare: DTW found no path within its band (--dtw-band-s)");
  }
  // Back from the end: per REF sample, the mean OTHER sample on the path.
  std::vector<double> sum(n, 0.0), count(n, 0.0);
  std::size_t i = n - 1;
  long j = static_cast<long>(m) - 1;
  while (true) {
    sum[i] += static_cast<double>(j);
    count[i] += 1.0;
    if (i == 0 && j == 0) break;
    double best = kInf;
    int move = 0;
    if (i > 0 && j > 0) {
      if (const double* c = cell(i - 1, j - 1); c && *c < best) {
        best = *c;
        move = 0;
      }
    }
    if (i > 0) {
      if (const double* c = cell(i - 1, j); c && *c < best) {
        best = *c;
        move = 1;
      }
    }
    if (j > 0) {
      if (const double* c = cell(i, j - 1); c && *c < best) {
        best = *c;
        move = 2;
      }
    }
    if (move == 0) {
      --i;
      --j;
    } else if (move == 1) {
      --i;
    } else {
      --j;
    }
  }
  // Song times, smoothed over ± kDtwSmoothHalfS, made strictly increasing.
  std::vector<double> rt(n), ot(n);
  for (std::size_t k = 0; k < n; ++k) {
    rt[k] = song_time(ref, static_cast<double>(rf[k]));
    ot[k] = song_time(
        other, static_cast<double>(of[static_cast<std::size_t>(std::lround(sum[k] / count[k]))]));
  }
  const auto half = static_cast<std::size_t>(std::lround(kDtwSmoothHalfS * options.dtw_rate_hz));
  Alignment out;
  out.method = "dtw";
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k >= half ? k - half : 0;
    const std::size_t hi = std::min(n - 1, k + half);
    // The mean of the offsets, so that the ends (where the window is one-sided) keep their slope.
    double s = 0.0;
    for (std::size_t q = lo; q <= hi; ++q) s += ot[q] - rt[q];
    const double t = rt[k] + s / static_cast<double>(hi - lo + 1);
    if (!out.other_s.empty() && t <= out.other_s.back()) continue;
    out.ref_s.push_back(rt[k]);
    out.other_s.push_back(t);
  }
  if (out.ref_s.size() < 2) throw InputError("compare: DTW gave a map of fewer than two knots");
  return out;
}

// ---- Scale -------------------------------------------------------------------------------------

struct Lengths {
  std::vector<double> ref, other;
};

double end_distance(std::span<const double> p, std::size_t a1, std::size_t b1, std::size_t a2,
                    std::size_t b2) {
  double d = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double u = 0.5 * (p[a1 * 3 + k] + p[b1 * 3 + k]);
    const double v = 0.5 * (p[a2 * 3 + k] + p[b2 * 3 + k]);
    d += (u - v) * (u - v);
  }
  return std::sqrt(d);
}

// The median length over (sampled) valid frames of a segment between two ends, each the midpoint
// of two points.
double median_length(const motion::Clip& clip, std::size_t a1, std::size_t b1, std::size_t a2,
                     std::size_t b2) {
  const std::size_t step = std::max<std::size_t>(1, clip.frames() / kScaleSampleFrames);
  std::vector<double> d;
  for (std::size_t f = 0; f < clip.frames(); f += step) {
    if (!clip.valid(f)) continue;
    const double v = end_distance(clip.frame(f), a1, b1, a2, b2);
    if (std::isfinite(v)) d.push_back(v);
  }
  return median(d);
}

// ---- Reading the inputs -------------------------------------------------------------------------

struct Loaded {
  pipeline::AnalyzeResult result;
  std::vector<long> vocabulary;
  std::vector<std::string> warnings;
};

std::vector<long> read_vocabulary(const fs::path& dir, std::vector<std::string>& warnings) {
  std::ifstream in(dir / "result.json", std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  std::vector<long> out;
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("vocabulary")) return out;
  const auto& v = doc["vocabulary"];
  if (!v.is_object() || !v.contains("sequence") || !v["sequence"].is_array()) return out;
  for (const auto& c : v["sequence"]) {
    if (!c.is_number_integer()) {
      warnings.push_back((dir / "result.json").string() +
                         ": vocabulary.sequence holds a non-integer; classes not shown");
      return {};
    }
    out.push_back(c.get<long>());
  }
  return out;
}

// What compare needs of an analysis, from its result.json (docs/output.md): the beats, the pause
// candidates, the keyposes, their evidence and the clock; the motion is read and prepared again
// with the recorded options. False (analyse again) when result.json lacks a field or its motion no
// longer has the frames it had.
bool reuse_analysis(const std::string& dir, const std::string& motion,
                    const pipeline::AnalyzeSettings& settings, pipeline::AnalyzeResult& r) {
  std::ifstream in(fs::path(dir) / "result.json", std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return false;
  try {
    const auto& audio = doc.at("input").at("audio");
    const double offset_s = audio.at("offset_s").get<double>();
    const double rate_hz = doc.at("rate_hz").get<double>();
    const auto frames = doc.at("frames").get<std::size_t>();
    const pipeline::AnalyzeOptions o = settings.options();
    o.validate();
    motion::Clip clip = pipeline::load_motion(motion, o.read, o.prepare);
    if (clip.frames() != frames) return false;
    if (clip.rate_hz() != rate_hz || clip.audio_offset_s() != offset_s) {
      std::string rule = clip.time_base().rule;
      clip = motion::restamped(std::move(clip), rate_hz, offset_s, std::move(rule));
    }
    r.clip = std::move(clip);
    r.audio.path = audio.value("path", std::string());
    r.audio.offset_s = offset_s;
    r.beats.tempo_bpm = doc.value("tempo_bpm", 0.0);
    for (const auto& b : doc.at("beats_s")) {
      r.beats_motion_s.push_back(b.get<double>());
      r.beats.beats_s.push_back(b.get<double>() + offset_s);
    }
    for (const auto& c : doc.at("candidates")) {
      pause::Candidate cand;
      cand.frame = c.at("frame").get<std::size_t>();
      cand.time_s = c.at("time_s").get<double>();
      if (cand.frame >= frames) return false;
      r.pauses.candidates.push_back(cand);
    }
    for (const auto& k : doc.at("keyposes")) {
      keypose::Keypose kp;
      kp.frame = k.at("frame").get<std::size_t>();
      kp.time_s = k.at("time_s").get<double>();
      kp.beat_s = k.at("beat_s").get<double>();
      if (kp.frame >= frames) return false;
      for (const auto& f : k.at("candidate_frames")) {
        const auto frame = f.get<std::size_t>();
        const auto it =
            std::lower_bound(r.pauses.candidates.begin(), r.pauses.candidates.end(), frame,
                             [](const pause::Candidate& c, std::size_t x) { return c.frame < x; });
        if (it != r.pauses.candidates.end() && it->frame == frame) {
          kp.candidates.push_back(static_cast<std::size_t>(it - r.pauses.candidates.begin()));
        }
      }
      r.keyposes.keyposes.push_back(std::move(kp));
    }
    const auto& ev = doc.at("keypose_evidence");
    r.evidence.locked = ev.at("locked").get<bool>();
    r.evidence.p_value = ev.at("p_value").get<double>();
    for (const auto& w : doc.value("warnings", nlohmann::json::array())) {
      if (w.is_string()) r.warnings.push_back(w.get<std::string>());
    }
  } catch (const nlohmann::json::exception&) {
    r = pipeline::AnalyzeResult{};
    return false;
  }
  return true;
}

Loaded load(const std::string& input, const pipeline::AnalyzeSettings& given, const char* which) {
  Loaded out;
  std::error_code ec;
  if (input.empty()) throw InputError(std::string("compare: ") + which + ": an empty path");
  if (!fs::exists(input, ec))
    throw InputError(std::string(which) + " " + input + ": no such file or folder");
  std::string motion = input;
  pipeline::AnalyzeSettings settings = given;
  if (pipeline::detail::is_analysis_folder(input)) {
    try {
      settings = pipeline::detail::settings_of_analysis(input, motion, out.warnings);
      out.vocabulary = read_vocabulary(input, out.warnings);
      // The analysis as recorded: only the motion is read again.
      if (reuse_analysis(input, motion, settings, out.result)) return out;
    } catch (const InputError& e) {
      throw InputError(std::string(which) + ": " + e.what());
    }
  }
  try {
    const pipeline::AnalyzeOptions base = settings.options();
    base.validate();
    pipeline::Inputs in = pipeline::load_inputs(motion, base);
    const pipeline::AnalyzeOptions o = settings.options_for(in.clip);
    out.result = pipeline::analyze(std::move(in.clip), o, std::move(in.song));
  } catch (const InputError& e) {
    throw InputError(std::string(which) + ": " + e.what());
  }
  return out;
}

Side side_of(const std::string& input, const pipeline::AnalyzeResult& r) {
  Side s;
  s.input = input;
  s.motion = r.clip.source();
  s.song = r.audio.path;
  s.duration_s = r.clip.duration_s();
  s.song_start_s = r.audio.offset_s;
  s.rate_hz = r.clip.rate_hz();
  s.frames = r.clip.frames();
  s.points = r.clip.markers();
  s.keyposes = r.keyposes.keyposes.size();
  s.tempo_bpm = r.beats.tempo_bpm;
  s.beat_locked = r.evidence.locked;
  s.beat_lock_p = r.evidence.p_value;
  return s;
}

std::optional<std::size_t> index_of(const std::vector<std::string>& names,
                                    const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<std::size_t>(it - names.begin());
}

}  // namespace

// ---- Public helpers ----------------------------------------------------------------------------

const char* to_string(Part part) noexcept {
  switch (part) {
    case Part::arms:
      return "arms";
    case Part::legs:
      return "legs";
    case Part::trunk:
      return "trunk";
    case Part::head:
      return "head";
    case Part::other:
      break;
  }
  return "other";
}

Part part_of(std::string_view point_name) {
  std::string n = lower(point_name);
  if (const auto colon = n.rfind(':'); colon != std::string::npos)
    n = n.substr(colon + 1);  // vsk:LFHD
  if (has(n, {"shoulder", "clavicle", "collar", "hip", "pelvis", "waist", "torso", "spine", "chest",
              "thorax", "abdomen", "sternum", "back", "root", "sacrum"})) {
    return Part::trunk;
  }
  if (has(n, {"forearm", "elbow", "wrist", "hand", "finger", "thumb", "humerus", "radius", "ulna",
              "arm"})) {
    return Part::arms;
  }
  if (has(n, {"head", "skull", "neck", "nose", "eye", "ear", "face", "chin", "jaw"}))
    return Part::head;
  if (has(n, {"knee", "ankle", "heel", "toe", "foot", "feet", "leg", "thigh", "shin", "femur",
              "tibia", "calf", "fibula"})) {
    return Part::legs;
  }
  // Marker codes (Vicon Plug-in Gait and kin): a side letter, then a code.
  std::string code = n;
  code.erase(std::remove_if(code.begin(), code.end(),
                            [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }),
             code.end());
  if (code == "c7" || code == "t10" || code == "clav" || code == "strn" || code == "sacr")
    return Part::trunk;
  if (code.size() >= 3 && (code[0] == 'l' || code[0] == 'r')) {
    const std::string c = code.substr(1);
    auto starts = [&](std::initializer_list<const char*> codes) {
      return std::any_of(codes.begin(), codes.end(),
                         [&](const char* k) { return c.rfind(k, 0) == 0; });
    };
    if (starts({"fhd", "bhd", "hd"})) return Part::head;
    if (starts({"elb", "wr", "fin", "upa", "frm", "hnd", "thm", "uar", "far"})) return Part::arms;
    if (starts({"kne", "ank", "hee", "toe", "thi", "tib", "mt", "fo", "sha"})) return Part::legs;
    if (starts({"sho", "asi", "psi", "fwt", "bwt", "bak", "ac"})) return Part::trunk;
  }
  return Part::other;
}

const char* to_string(AlignMode mode) noexcept {
  switch (mode) {
    case AlignMode::beats:
      return "beats";
    case AlignMode::dtw:
      return "dtw";
    case AlignMode::automatic:
      break;
  }
  return "auto";
}

AlignMode parse_align_mode(std::string_view text) {
  const std::string t = lower(text);
  if (t == "auto") return AlignMode::automatic;
  if (t == "beats") return AlignMode::beats;
  if (t == "dtw") return AlignMode::dtw;
  throw OptionError("--align: must be auto, beats or dtw, got \"" + std::string(text) + "\"");
}

void Options::validate() const {
  if (!(std::isfinite(dtw_rate_hz) && dtw_rate_hz >= 2.0 && dtw_rate_hz <= 50.0)) {
    throw OptionError("--dtw-rate-hz: must be from 2 to 50 Hz, got " +
                      ::keypose::detail::to_text(dtw_rate_hz));
  }
  if (!(std::isfinite(dtw_band_s) && dtw_band_s >= 1.0 && dtw_band_s <= 120.0)) {
    throw OptionError("--dtw-band-s: must be from 1 to 120 s, got " +
                      ::keypose::detail::to_text(dtw_band_s));
  }
  if (dtw_dim < 1 || dtw_dim > 32) {
    throw OptionError("--dtw-dim: must be from 1 to 32, got " + std::to_string(dtw_dim));
  }
}

double Alignment::other_at(double ref_time_s) const {
  return interpolate(ref_s, other_s, ref_time_s);
}
double Alignment::ref_at(double other_time_s) const {
  return interpolate(other_s, ref_s, other_time_s);
}

// ---- compare() ---------------------------------------------------------------------------------

Result compare(const pipeline::AnalyzeResult& ref, const pipeline::AnalyzeResult& other,
               const Options& options, const std::vector<long>& ref_vocabulary) {
  options.validate();
  Result out;
  out.ref = side_of(ref.clip.source(), ref);
  out.other = side_of(other.clip.source(), other);
  const auto& kps = ref.keyposes.keyposes;
  if (kps.empty()) {
    throw InputError("compare: REF " + ref.clip.source() + " has no keyposes (" +
                     std::to_string(ref.beats_motion_s.size()) + " beats, " +
                     std::to_string(ref.pauses.candidates.size()) +
                     " pause candidates): there is nothing to compare against");
  }
  if (other.keyposes.keyposes.empty()) {
    out.warnings.push_back("OTHER " + other.clip.source() + " has no keyposes of its own (" +
                           std::to_string(other.pauses.candidates.size()) +
                           " pause candidates): REF's keyposes are looked for among its pauses");
  }

  // Points by name.
  Normalisation& norm = out.normalisation;
  const auto& rn = ref.clip.names();
  const auto& on = other.clip.names();
  std::vector<std::size_t> ri, oi;
  for (std::size_t j = 0; j < rn.size(); ++j) {
    if (const auto k = index_of(on, rn[j])) {
      norm.points.push_back(rn[j]);
      ri.push_back(j);
      oi.push_back(*k);
    } else {
      norm.dropped_ref.push_back(rn[j]);
    }
  }
  for (const auto& name : on) {
    if (!index_of(rn, name)) norm.dropped_other.push_back(name);
  }
  if (norm.points.size() < kMinMatchedPoints) {
    throw InputError("compare: REF and OTHER share " + std::to_string(norm.points.size()) +
                     " point names (at least " + std::to_string(kMinMatchedPoints) +
                     " are needed): different skeletons? REF has " + list_names(rn) +
                     "; OTHER has " + list_names(on));
  }
  if (!norm.dropped_ref.empty() || !norm.dropped_other.empty()) {
    out.warnings.push_back("points matched by name: " + std::to_string(norm.points.size()) +
                           " compared; dropped " + std::to_string(norm.dropped_ref.size()) +
                           " of REF's (" + list_names(norm.dropped_ref) + ") and " +
                           std::to_string(norm.dropped_other.size()) + " of OTHER's (" +
                           list_names(norm.dropped_other) + ")");
  }

  // Root: REF's centre points when OTHER has them all, else the centroid of the matched points.
  std::vector<std::size_t> rc, oc;
  for (std::size_t j : ref.clip.centre_markers()) {
    const auto k = index_of(on, rn[j]);
    if (!k) {
      rc.clear();
      break;
    }
    rc.push_back(j);
    oc.push_back(*k);
    norm.root.push_back(rn[j]);
  }
  if (rc.empty()) {
    rc = ri;
    oc = oi;
    norm.root = {"centroid of the matched points"};
    out.warnings.push_back(
        "OTHER lacks REF's body-centre points: the root is the centroid of the matched points");
  }
  // Heading: REF's pair, else OTHER's, by name.
  std::optional<std::array<std::size_t, 2>> rh, oh;
  auto pair_by_names = [&](const std::string& l, const std::string& r) {
    const auto a = index_of(rn, l), b = index_of(rn, r), c = index_of(on, l), d = index_of(on, r);
    if (a && b && c && d) {
      rh = std::array<std::size_t, 2>{*a, *b};
      oh = std::array<std::size_t, 2>{*c, *d};
      norm.heading = {l, r};
    }
  };
  if (const auto& p = ref.clip.heading_pair()) pair_by_names(rn[(*p)[0]], rn[(*p)[1]]);
  if (!rh) {
    if (const auto& p = other.clip.heading_pair()) pair_by_names(on[(*p)[0]], on[(*p)[1]]);
  }
  if (!rh)
    out.warnings.push_back(
        "no heading pair both dances have: the dancers' facing is not normalised");

  // Body scale: REF / OTHER lengths of REF's bones between matched points, else of point pairs.
  std::vector<double> ratios;
  auto matched = [&](std::size_t j) { return index_of(norm.points, rn[j]); };
  for (const auto& bone : ref.clip.bones()) {
    const auto a1 = matched(bone.from.a), b1 = matched(bone.from.b), a2 = matched(bone.to.a),
               b2 = matched(bone.to.b);
    if (!a1 || !b1 || !a2 || !b2) continue;
    out.bones.push_back({*a1, *b1, *a2, *b2});
    const double lr = median_length(ref.clip, ri[*a1], ri[*b1], ri[*a2], ri[*b2]);
    const double lo = median_length(other.clip, oi[*a1], oi[*b1], oi[*a2], oi[*b2]);
    if (std::isfinite(lr) && std::isfinite(lo) && lr > 0.0 && lo > 0.0) ratios.push_back(lr / lo);
  }
  norm.scale_from = "bones";
  constexpr std::size_t kMinBones = 3;
  if (ratios.size() < kMinBones) {
    ratios.clear();
    norm.scale_from = "point pairs";
    for (std::size_t a = 0; a < ri.size(); ++a) {
      for (std::size_t b = a + 1; b < ri.size(); ++b) {
        const double lr = median_length(ref.clip, ri[a], ri[a], ri[b], ri[b]);
        const double lo = median_length(other.clip, oi[a], oi[a], oi[b], oi[b]);
        if (std::isfinite(lr) && std::isfinite(lo) && lr > 0.0 && lo > 0.0)
          ratios.push_back(lr / lo);
      }
    }
  }
  norm.scale_lengths = ratios.size();
  norm.body_scale = ratios.empty() ? 1.0 : median(ratios);
  if (ratios.empty()) out.warnings.push_back("no lengths to compare the bodies by: body scale 1");

  const Body rb(ref.clip, ri, rc, rh, 1.0);
  const Body ob(other.clip, oi, oc, oh, norm.body_scale);

  // Lengths.
  const double overlap_share = std::min(out.ref.duration_s, out.other.duration_s) /
                               std::max(out.ref.duration_s, out.other.duration_s);
  if (overlap_share < kShortShare) {
    const bool other_short = out.other.duration_s < out.ref.duration_s;
    out.warnings.push_back(
        std::string(other_short ? "OTHER" : "REF") + " is much shorter than " +
        (other_short ? "REF" : "OTHER") + " (" +
        ::keypose::detail::to_text(std::min(out.other.duration_s, out.ref.duration_s)) +
        " s against " +
        ::keypose::detail::to_text(std::max(out.other.duration_s, out.ref.duration_s)) +
        " s): only the keyposes that fall inside both are compared; the rest are missed (outside)");
  }

  // Alignment.
  const bool both_beats = ref.beats.beats_s.size() >= 2 && other.beats.beats_s.size() >= 2;
  const bool both_locked = ref.evidence.locked && other.evidence.locked;
  Alignment& al = out.alignment;
  if (options.align == AlignMode::beats ||
      (options.align == AlignMode::automatic && both_locked && both_beats)) {
    if (!both_beats) {
      throw InputError("compare: --align beats needs two beats in each dance (REF " +
                       std::to_string(ref.beats.beats_s.size()) + ", OTHER " +
                       std::to_string(other.beats.beats_s.size()) + ")");
    }
    al = align_beats(ref, other, rb, ob);
    al.reason = options.align == AlignMode::beats
                    ? "asked for (--align beats)"
                    : "both dances follow their music (keyposes beat-locked: REF p = " +
                          ::keypose::detail::to_text(ref.evidence.p_value) +
                          ", OTHER p = " + ::keypose::detail::to_text(other.evidence.p_value) + ")";
  } else {
    al = align_dtw(ref, other, rb, ob, options);
    if (options.align == AlignMode::dtw) {
      al.reason = "asked for (--align dtw)";
    } else {
      al.reason =
          std::string(!both_beats ? "a dance without beats" : "") +
          (both_beats
               ? std::string(ref.evidence.locked
                                 ? ""
                                 : "REF's keyposes are not beat-locked (p = " +
                                       ::keypose::detail::to_text(ref.evidence.p_value) + ")") +
                     (ref.evidence.locked || other.evidence.locked ? "" : "; ") +
                     (other.evidence.locked
                          ? ""
                          : "OTHER's keyposes are not beat-locked (p = " +
                                ::keypose::detail::to_text(other.evidence.p_value) + ")")
               : "") +
          ": the pose trajectories are aligned instead (DTW in REF's keypose basis)";
    }
  }

  // Keyposes.
  const double ref_period_s = beat_period_s(ref);
  const double other_period_s = [&] {
    const double p = beat_period_s(other);
    if (std::isfinite(p)) return p;
    const double slope =
        (al.other_s.back() - al.other_s.front()) / (al.ref_s.back() - al.ref_s.front());
    return std::isfinite(ref_period_s) ? ref_period_s * slope : 0.5;
  }();
  // A hold's edges are looked for up to a beat away: the neighbouring holds are a beat or more
  // away.
  const auto ref_half =
      static_cast<std::size_t>(std::max(1L, std::lround(ref_period_s * ref.clip.rate_hz())));
  const auto other_half =
      static_cast<std::size_t>(std::max(1L, std::lround(other_period_s * other.clip.rate_hz())));
  const double window_s = kHitWindowBeats * other_period_s;
  std::vector<Part> part(norm.points.size());
  for (std::size_t j = 0; j < part.size(); ++j) part[j] = part_of(norm.points[j]);
  const auto& cands = other.pauses.candidates;
  const auto& obeats = other.beats.beats_s;
  // REF's classes: those its result.json recorded, else the vocabulary its analysis built.
  std::vector<long> ref_classes = ref_vocabulary;
  if (ref_classes.empty()) {
    for (const std::size_t c : ref.vocabulary.sequence) ref_classes.push_back(static_cast<long>(c));
  }
  if (!ref_classes.empty() && ref_classes.size() != kps.size()) {
    out.warnings.push_back("REF's vocabulary.sequence has " +
                           std::to_string(ref_classes.size()) + " classes for " +
                           std::to_string(kps.size()) + " keyposes: classes not shown");
  }
  const bool classes = !ref_classes.empty() && ref_classes.size() == kps.size();

  // REF's holds: each one's still stretch, from its pause candidate nearest the keypose.
  std::vector<Still> ref_still(kps.size());
  std::vector<std::size_t> ref_seed(kps.size());
  for (std::size_t i = 0; i < kps.size(); ++i) {
    std::size_t seed = kps[i].frame;
    long best = std::numeric_limits<long>::max();
    for (std::size_t c : kps[i].candidates) {
      const long d = std::abs(static_cast<long>(ref.pauses.candidates[c].frame) -
                              static_cast<long>(kps[i].frame));
      if (d < best) {
        best = d;
        seed = ref.pauses.candidates[c].frame;
      }
    }
    ref_seed[i] = seed;
    ref_still[i] = hold_edges(rb, seed, ref_half);
  }
  // Pass 1: OTHER's holds near the aligned times.
  std::vector<std::optional<Still>> other_still(kps.size());
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const auto& kp = kps[i];
    KeyposeResult k;
    k.index = i;
    k.frame = kp.frame;
    if (classes) k.vocabulary_class = ref_classes[i];
    const std::size_t seed = ref_seed[i];
    const Still& rs = ref_still[i];
    k.ref_time_s = song_time(ref, rs.centre());
    k.ref_still_s = rs.width() / ref.clip.rate_hz();
    k.ref_beat_offset_s = k.ref_time_s - (ref.audio.offset_s + kp.beat_s);
    k.aligned_s = al.other_at(k.ref_time_s);
    out.keyposes.push_back(k);
    KeyposeResult& kk = out.keyposes.back();
    const double expected = frame_at(other, k.aligned_s);
    if (expected < 0.0 || expected > static_cast<double>(other.clip.frames() - 1)) {
      kk.outside = true;
      continue;
    }
    // OTHER's pause candidate nearest where REF's seed candidate aligns, within the window (the
    // same seed gives the same stretch: a dance against itself is measured exactly).
    const double aligned_seed_s = al.other_at(song_time(ref, static_cast<double>(seed)));
    const pause::Candidate* found = nullptr;
    double nearest = window_s;
    for (const auto& c : cands) {
      const double d = std::abs(song_time(other, static_cast<double>(c.frame)) - aligned_seed_s);
      if (d <= nearest && other.clip.valid(c.frame)) {
        nearest = d;
        found = &c;
      }
    }
    if (found == nullptr) continue;
    const Still os = hold_edges(ob, found->frame, other_half);
    kk.still_s = os.width() / other.clip.rate_hz();
    // A pause where OTHER does not stay still for a good part of REF's hold is a slow-down while
    // moving through: missed.
    const double slope = al.other_at(k.ref_time_s + 0.5) - al.other_at(k.ref_time_s - 0.5);
    const double ref_width_s = *k.ref_still_s * slope;
    if (*kk.still_s < std::max(kMinStillShare * ref_width_s, std::min(kMinStillS, ref_width_s)))
      continue;
    // It must be this keypose OTHER holds, not its neighbour's: its pose nearer REF's here than
    // REF's at the keyposes before and after.
    {
      const auto of = static_cast<std::size_t>(
          std::clamp(std::lround(os.centre()), 0L, static_cast<long>(other.clip.frames()) - 1));
      const std::vector<double> po = ob.mean_pose(of, 1);
      auto ref_pose = [&](std::size_t j) {
        return rb.mean_pose(
            static_cast<std::size_t>(std::clamp(std::lround(ref_still[j].centre()), 0L,
                                                static_cast<long>(ref.clip.frames()) - 1)),
            1);
      };
      const double own = rms_distance(po, ref_pose(i));
      bool other_keypose = false;
      for (std::size_t j : {i - 1, i + 1}) {
        if (j >= kps.size()) continue;  // i − 1 wraps for i = 0
        if (rms_distance(po, ref_pose(j)) < own) other_keypose = true;
      }
      if (other_keypose) continue;
    }
    kk.hit = true;
    other_still[i] = os;
  }

  // Pass 2: timing and pose of the hits.
  for (std::size_t i = 0; i < kps.size(); ++i) {
    KeyposeResult& k = out.keyposes[i];
    if (!k.hit) continue;
    const Still& rs = ref_still[i];
    const Still& os = *other_still[i];
    // The offset of each edge (OTHER's against REF's aligned), corrected for the pace of the
    // transition on that side and weighted by how alike the paces are (docs/compare.md, "Timing").
    {
      double sum_w = 0.0, sum = 0.0;
      for (int side = 0; side < 2; ++side) {
        const double ref_near = side == 0 ? rs.left : rs.right;
        const double other_near = side == 0 ? os.left : os.right;
        const double ref_edge = al.other_at(song_time(ref, ref_near));
        const double o = song_time(other, other_near) - ref_edge;
        // The pace: the transition to the neighbouring keypose on this side, OTHER's over REF's
        // (aligned). A transition danced at another pace leaves the hold sooner or later by
        // kStillM: the side whose pace is most like REF's tells the hold's timing best.
        double unlike = kUnknownPaceLog;
        const std::size_t j = side == 0 ? i - 1 : i + 1;
        if ((side == 0 ? i > 0 : i + 1 < kps.size()) && out.keyposes[j].hit) {
          const Still& ref_next = ref_still[j];
          const Still& other_next = *other_still[j];
          const double tr = std::abs(
              ref_edge - al.other_at(song_time(ref, side == 0 ? ref_next.right : ref_next.left)));
          const double to =
              std::abs(song_time(other, other_near) -
                       song_time(other, side == 0 ? other_next.right : other_next.left));
          if (tr > 0.0 && to > 0.0) {
            unlike = std::abs(std::log(to / tr));
          }
        }
        const double w = 1.0 / ((unlike + kPaceLogFloor) * (unlike + kPaceLogFloor));
        sum += w * o;
        sum_w += w;
      }
      k.offset_s = sum / sum_w;
    }
    k.other_time_s = *k.offset_s + k.aligned_s;
    k.other_frame =
        static_cast<std::size_t>(std::clamp(std::lround(frame_at(other, *k.other_time_s)), 0L,
                                            static_cast<long>(other.clip.frames()) - 1));
    if (!obeats.empty()) {
      const auto it = std::lower_bound(obeats.begin(), obeats.end(), *k.other_time_s);
      double d = std::numeric_limits<double>::infinity();
      if (it != obeats.end()) d = *it - *k.other_time_s;
      if (it != obeats.begin() && std::abs(*(it - 1) - *k.other_time_s) < std::abs(d))
        d = *(it - 1) - *k.other_time_s;
      k.beat_offset_s = -d;
    }
    // Poses: the mean over the hold's middle ± one frame.
    const auto rf = static_cast<std::size_t>(
        std::clamp(std::lround(rs.centre()), 0L, static_cast<long>(ref.clip.frames()) - 1));
    const std::vector<double> pr = rb.mean_pose(rf, 1);
    const auto of = static_cast<std::size_t>(
        std::clamp(std::lround(os.centre()), 0L, static_cast<long>(other.clip.frames()) - 1));
    const std::vector<double> po = ob.mean_pose(of, 1);
    std::array<double, kPartCount> sum{};
    std::array<std::size_t, kPartCount> count{};
    double total = 0.0;
    for (std::size_t j = 0; j < part.size(); ++j) {
      double d2 = 0.0;
      for (std::size_t c = 0; c < 3; ++c)
        d2 += (pr[j * 3 + c] - po[j * 3 + c]) * (pr[j * 3 + c] - po[j * 3 + c]);
      total += d2;
      sum[static_cast<std::size_t>(part[j])] += d2;
      ++count[static_cast<std::size_t>(part[j])];
    }
    const double err = std::sqrt(total / static_cast<double>(part.size()));
    if (std::isfinite(err)) {
      k.pose_error_m = err;
      double worst = -1.0;
      for (std::size_t p = 0; p < kPartCount; ++p) {
        if (count[p] == 0) continue;
        const double r = std::sqrt(sum[p] / static_cast<double>(count[p]));
        k.parts.push_back({static_cast<Part>(p), r, count[p]});
        if (r > worst) {
          worst = r;
          k.worst_part = static_cast<Part>(p);
        }
      }
      const double zt = *k.offset_s / kScoreTimingSigmaS;
      const double zp = err / kScorePoseSigmaM;
      k.score = 100.0 * std::exp(-0.5 * zt * zt) * std::exp(-0.5 * zp * zp);
    } else {
      out.warnings.push_back("keypose " + std::to_string(i) +
                             ": a pose with gaps; its pose error is not measured");
    }
  }

  // Ranks: missed first (in order), then by pose error, largest first.
  std::vector<std::size_t> order(out.keyposes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto& x = out.keyposes[a];
    const auto& y = out.keyposes[b];
    if (x.hit != y.hit) return !x.hit;
    const double ex = x.pose_error_m.value_or(-1.0);
    const double ey = y.pose_error_m.value_or(-1.0);
    return ex > ey;
  });
  for (std::size_t r = 0; r < order.size(); ++r) out.keyposes[order[r]].rank = r + 1;

  // Summary.
  Summary& s = out.summary;
  s.keyposes = out.keyposes.size();
  std::vector<double> offs, beat_offs, errs;
  std::array<std::vector<double>, kPartCount> parts;
  double score = 0.0;
  for (const auto& k : out.keyposes) {
    score += k.score;
    if (!k.hit) {
      s.missed.push_back(k.index);
      continue;
    }
    ++s.hits;
    offs.push_back(*k.offset_s);
    if (k.beat_offset_s) beat_offs.push_back(*k.beat_offset_s);
    if (k.pose_error_m) errs.push_back(*k.pose_error_m);
    for (const auto& p : k.parts) parts[static_cast<std::size_t>(p.part)].push_back(p.rms_m);
  }
  auto mean_sd = [](const std::vector<double>& v, double& mean, double& sd) {
    mean = sd = kNaN;
    if (v.empty()) return;
    mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0.0;
    for (double x : v) ss += (x - mean) * (x - mean);
    sd = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  };
  mean_sd(offs, s.mean_offset_s, s.sd_offset_s);
  mean_sd(beat_offs, s.mean_beat_offset_s, s.sd_beat_offset_s);
  s.mean_abs_offset_s = kNaN;
  if (!offs.empty()) {
    s.mean_abs_offset_s = 0.0;
    for (double o : offs) s.mean_abs_offset_s += std::abs(o) / static_cast<double>(offs.size());
  }
  double sd_unused = 0.0;
  mean_sd(errs, s.mean_pose_error_m, sd_unused);
  for (std::size_t p = 0; p < kPartCount; ++p) {
    double m = kNaN;
    mean_sd(parts[p], m, sd_unused);
    s.part_mean_m.push_back(m);
  }
  for (std::size_t r = 0; r < order.size() && s.worst.size() < 5; ++r) {
    if (out.keyposes[order[r]].hit && out.keyposes[order[r]].pose_error_m)
      s.worst.push_back(order[r]);
  }
  s.score = s.keyposes ? score / static_cast<double>(s.keyposes) : 0.0;
  s.grade = s.score >= 90.0   ? "excellent"
            : s.score >= 75.0 ? "good"
            : s.score >= 50.0 ? "fair"
                              : "needs work";

  // For the page.
  out.ref_poses_m.resize(ref.clip.frames() * rb.points() * 3);
  for (std::size_t f = 0; f < ref.clip.frames(); ++f)
    rb.pose(f, out.ref_poses_m.data() + f * rb.points() * 3);
  out.other_poses_m.resize(other.clip.frames() * ob.points() * 3);
  for (std::size_t f = 0; f < other.clip.frames(); ++f)
    ob.pose(f, out.other_poses_m.data() + f * ob.points() * 3);
  return out;
}

Result compare(const std::string& ref, const std::string& other, const Options& options) {
  options.validate();
  // Both analyses at once: each is mostly its song's decoding and the motion's preparation.
  auto ref_job =
      std::async(std::launch::async, [&] { return load(ref, options.ref_analysis, "REF"); });
  auto other_job =
      std::async(std::launch::async, [&] { return load(other, options.other_analysis, "OTHER"); });
  Loaded r = ref_job.get();
  Loaded o = other_job.get();
  Result out = compare(r.result, o.result, options, r.vocabulary);
  out.ref.input = ref;
  out.other.input = other;
  std::vector<std::string> warnings;
  for (const auto& w : r.warnings) warnings.push_back("REF: " + w);
  for (const auto& w : r.result.warnings) warnings.push_back("REF: " + w);
  for (const auto& w : o.warnings) warnings.push_back("OTHER: " + w);
  for (const auto& w : o.result.warnings) warnings.push_back("OTHER: " + w);
  warnings.insert(warnings.end(), out.warnings.begin(), out.warnings.end());
  out.warnings = std::move(warnings);
  return out;
}

}  // namespace keypose::compare
