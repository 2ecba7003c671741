// The built-in example: what it writes is read back by code independent of the writer (JSON by
// hand through nlohmann, WAV by tests/support/riff_wav.hpp) and checked against what the truth
// and the choreography promise.
#include "keypose/demo/synth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "demo/body_internal.hpp"
#include "demo/choreography_internal.hpp"
#include "keypose/error.hpp"
#include "support/riff_wav.hpp"
#include "support/test_data.hpp"

namespace keypose::demo {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Vec3 = std::array<double, 3>;
using Points = std::vector<Vec3>;  // the 23 points of one frame, metres

constexpr std::size_t kPoints = 23;
constexpr double kRateHz = 25.0;
constexpr std::size_t kLeftWaist = 7;
constexpr std::size_t kRightWaist = 16;

// ---- Tolerances ---------------------------------------------------------------------------------
/// Default marker noise of DemoOptions (the tests use the defaults unless they say otherwise).
constexpr double kNoiseM = 0.004;
/// The length between two markers carrying independent noise σ per coordinate fluctuates with a
/// standard deviation of ≈ √2·σ (5.7 mm at 4 mm); 1.3× that leaves room for the spread of the
/// estimate over ~1600 frames but fails for any pose-dependent change of a centimetre.
constexpr double kBoneStdMaxM = 1.3 * std::numbers::sqrt2 * kNoiseM;
/// Mean bone length against the skeleton's design value: noise averages out over the frames,
/// so 2 mm would catch a wrong segment.
constexpr double kBoneMeanTolM = 0.002;
/// Without noise the lengths come from forward kinematics and a %.17g JSON round trip, so they
/// agree to rounding (the cm → m conversion costs ~1e-14 m).
constexpr double kExactM = 1e-9;
/// A keypose frame against its choreography pose, root-relative and heading-aligned, RMS over the
/// 23 points: noise alone gives √3·σ ≈ 7 mm, breathing sway ≤ 1 cm at raised hands (measured:
/// ≤ 11 mm); 2 cm is about twice that, while two different choreography poses are ≥ 22 cm apart.
constexpr double kPoseRmsTolM = 0.02;
/// The same without marker noise: only the breathing sway (±0.5° of spine) remains.
constexpr double kPoseRmsSwayOnlyM = 0.008;
/// Two different choreography poses must be at least this far apart (RMS), to be "clearly
/// different".
constexpr double kDistinctPosesRmsM = 0.20;
/// Local speed (rigid motion removed, RMS over markers, frames f ± 2): noise alone gives
/// √6·σ / 0.16 s ≈ 0.06 m/s. Holds stay under twice that.
constexpr double kHoldLocalSpeedMaxMPerS = 0.12;
/// …and a through beat, danced at full speed, is well above: the smallest transition still moves
/// the markers by ≈ 0.9 m/s RMS.
constexpr double kThroughLocalSpeedMinMPerS = 0.5;
/// Without noise a hold is still apart from the breathing sway (mm/s).
constexpr double kHoldLocalSpeedSwayOnlyMPerS = 0.01;
/// Centre speed over f ± 2 in a glide hold: 0.25 m/s at the beat, ≈ 0.235 m/s averaged over the
/// window. With noise the centre's horizontal speed carries a Rayleigh-distributed error of scale
/// σ_v = σ/√2 · √2 / 0.16 s ≈ 0.025 m/s; the glide stays above 0.13 m/s (4σ_v below) and a standing
/// hold below 0.12 m/s (its 1e-5 tail).
constexpr double kGlideSpeedMinMPerS = 0.13;
constexpr double kStandingSpeedMaxMPerS = 0.12;
/// Without noise the glide speed is measured exactly: between 0.20 and the 0.25 m/s peak (≤ 0.3
/// m/s: "moderate"), and a standing hold only sways (±4 mm at ≤ 0.45 Hz side to side, ±3 mm at
/// ≤ 0.30 Hz fore and aft: at most 1.3 cm/s).
constexpr double kGlideSpeedNoiselessMinMPerS = 0.20;
constexpr double kGlideSpeedNoiselessMaxMPerS = 0.26;
constexpr double kStandingSpeedNoiselessMaxMPerS = 0.015;
/// Kick onsets against the beat grid (the brief: 5 ms). The detector below reports a low tone
/// that starts at a zero crossing 1–3 ms late (SynthOnsetDetector test; on the demo's kicks: mean
/// 1.4 ms, max 2.0 ms), so a kick misplaced by more than ~3 ms fails.
constexpr double kOnsetTolS = 0.005;
/// Accuracy of the detector itself on known onsets (see above).
constexpr double kDetectorTolS = 0.003;
/// No onset of a band may lie further than this from the grid. Wider than kOnsetTolS because
/// bass notes have a soft 8 ms attack, which the detector sees up to ~7 ms after it begins; an
/// off-grid event (a misplaced note, a click where a sound is cut off) is 25 ms or more away.
constexpr double kOffGridTolS = 0.010;
/// Peak level of the song: −1 dBFS, to within the 16-bit quantisation and a little.
constexpr double kPeakDbfs = -1.0;
constexpr double kPeakTolDb = 0.05;

// ---- Reading a demo back ------------------------------------------------------------------------

struct Dance {
  std::size_t frames = 0;
  long start_position = 0;
  long end_position = 0;
  std::vector<Points> world_m;  // per frame
};

Dance read_dance(const fs::path& dir) {
  const json sk = json::parse(test::read_text(dir / "skeletons.json"));
  const json cfg = json::parse(test::read_text(dir / "config.json"));
  Dance d;
  d.frames = sk.at("length").get<std::size_t>();
  d.start_position = cfg.at("start_position").get<long>();
  d.end_position = cfg.at("end_position").get<long>();
  const json& centre = sk.at("center");
  const json& skel = sk.at("skeletons");
  if (centre.size() != d.frames || skel.size() != d.frames) {
    throw std::runtime_error("skeletons.json: length disagrees with the arrays");
  }
  d.world_m.resize(d.frames, Points(kPoints));
  for (std::size_t i = 0; i < d.frames; ++i) {
    if (skel[i].size() != kPoints) throw std::runtime_error("skeletons.json: not 23 points");
    for (std::size_t j = 0; j < kPoints; ++j) {
      for (std::size_t k = 0; k < 3; ++k) {
        d.world_m[i][j][k] = (skel[i][j][k].get<double>() + centre[i][k].get<double>()) / 100.0;
      }
    }
  }
  return d;
}

// ---- Geometry -----------------------------------------------------------------------------------

double distance(const Vec3& a, const Vec3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

Vec3 mid(const Vec3& a, const Vec3& b) {
  return {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])};
}

Points minus(const Points& p, const Vec3& c) {
  Points q = p;
  for (auto& v : q) {
    for (std::size_t k = 0; k < 3; ++k) v[k] -= c[k];
  }
  return q;
}

/// Relative to the body centre (the midpoint of the waist points).
Points root_relative(const Points& p) { return minus(p, mid(p[kLeftWaist], p[kRightWaist])); }

Vec3 centroid(const Points& p) {
  Vec3 c{0, 0, 0};
  for (const auto& v : p) {
    for (std::size_t k = 0; k < 3; ++k) c[k] += v[k] / static_cast<double>(p.size());
  }
  return c;
}

/// Rotation about +y by `a` (the right-handed sense: +z towards +x).
Points rotate_y(const Points& p, double a) {
  const double c = std::cos(a), s = std::sin(a);
  Points q = p;
  for (auto& v : q) {
    const double x = v[0], z = v[2];
    v[0] = c * x + s * z;
    v[2] = -s * x + c * z;
  }
  return q;
}

/// The rotation about the vertical that best maps `a` onto `b` (least squares; both centred).
double best_yaw(const Points& a, const Points& b) {
  double cs = 0.0, sn = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) {
    cs += a[j][0] * b[j][0] + a[j][2] * b[j][2];
    sn += a[j][2] * b[j][0] - a[j][0] * b[j][2];
  }
  return std::atan2(sn, cs);
}

double rms(const Points& a, const Points& b) {
  double s = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) s += std::pow(distance(a[j], b[j]), 2);
  return std::sqrt(s / static_cast<double>(a.size()));
}

/// RMS distance between a frame and a reference pose, both relative to the body centre, after
/// the best rotation about the vertical (heading-free).
double pose_distance(const Points& frame, const Points& reference) {
  const Points a = root_relative(frame);
  const Points b = root_relative(reference);
  return rms(rotate_y(a, best_yaw(a, b)), b);
}

Points model_pose(std::size_t index) {
  const auto pts = detail::body_points(detail::choreography_poses()[index].pose);
  return Points(pts.begin(), pts.end());
}

/// Speed of the body relative to itself at frame f: frames f − k and f + k are aligned by the best
/// horizontal translation and rotation, and the RMS residual displacement is divided by the time
/// between them. A rigid glide or pivot gives ≈ 0; moving limbs do not.
double local_speed(const Dance& d, std::size_t f, std::size_t k = 2) {
  const Points a = minus(d.world_m[f + k], centroid(d.world_m[f + k]));
  const Points b = minus(d.world_m[f - k], centroid(d.world_m[f - k]));
  return rms(rotate_y(a, best_yaw(a, b)), b) / (2.0 * static_cast<double>(k) / kRateHz);
}

/// Horizontal speed of the body centre at frame f (frames f ± 2).
double centre_speed(const Dance& d, std::size_t f) {
  const Vec3 a = mid(d.world_m[f + 2][kLeftWaist], d.world_m[f + 2][kRightWaist]);
  const Vec3 b = mid(d.world_m[f - 2][kLeftWaist], d.world_m[f - 2][kRightWaist]);
  return std::hypot(a[0] - b[0], a[2] - b[2]) / (4.0 / kRateHz);
}

/// Heading of the pelvis: the direction of the waist line (left − right) about the vertical.
double pelvis_heading(const Points& p) {
  const double x = p[kLeftWaist][0] - p[kRightWaist][0];
  const double z = p[kLeftWaist][2] - p[kRightWaist][2];
  return std::atan2(-z, x);
}

// ---- Audio onsets -------------------------------------------------------------------------------

/// Second-order low- or high-pass (bilinear transform, Q = 1/√2), run over a whole signal.
std::vector<double> filter(const std::vector<double>& x, double rate_hz, double cutoff_hz,
                           bool high_pass) {
  const double w0 = 2.0 * std::numbers::pi * cutoff_hz / rate_hz;
  const double alpha = std::sin(w0) / std::numbers::sqrt2;
  const double c = std::cos(w0);
  const double a0 = 1.0 + alpha;
  const double b0 = (high_pass ? (1.0 + c) : (1.0 - c)) / 2.0 / a0;
  const double b1 = (high_pass ? -(1.0 + c) : (1.0 - c)) / a0;
  const double b2 = b0, a1 = -2.0 * c / a0, a2 = (1.0 - alpha) / a0;
  std::vector<double> y(x.size());
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  for (std::size_t n = 0; n < x.size(); ++n) {
    y[n] = b0 * x[n] + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x[n];
    y2 = y1;
    y1 = y[n];
  }
  return y;
}

/// Onset times (s). The energy of `y` is taken in 1 ms hops; an onset is a hop whose energy is
/// more than `rise_db` above the loudest hop of the 20 ms before it, leaving out the hop just
/// before (so that neither a decaying tail nor the beating of sustained tones counts, while an
/// attack that straddles two hops still does); no onset follows another within 50 ms. The time
/// reported is the middle of the hop.
std::vector<double> onsets(const std::vector<double>& y, double rate_hz, double rise_db = 6.0) {
  const auto hop = static_cast<std::size_t>(std::lround(rate_hz / 1000.0));
  constexpr std::size_t kLookbackHops = 20;
  constexpr std::size_t kRefractoryHops = 50;
  std::vector<double> e(y.size() / hop, 0.0);
  for (std::size_t h = 0; h < e.size(); ++h) {
    for (std::size_t n = h * hop; n < (h + 1) * hop; ++n) e[h] += y[n] * y[n];
  }
  const double loudest = e.empty() ? 0.0 : *std::max_element(e.begin(), e.end());
  // Energy 40 dB below the loudest hop is background: fluctuations of decaying tails down there
  // are no onsets.
  const double floor = 1e-4 * loudest + 1e-30;
  const double ratio = std::pow(10.0, rise_db / 10.0);
  std::vector<double> out;
  for (std::size_t h = 0; h < e.size(); ++h) {
    double before = 0.0;
    for (std::size_t i = h > kLookbackHops ? h - kLookbackHops : 0; i + 1 < h; ++i) {
      before = std::max(before, e[i]);
    }
    if (e[h] > ratio * (before + floor)) {
      out.push_back((static_cast<double>(h) + 0.5) * static_cast<double>(hop) / rate_hz);
      h += kRefractoryHops;
    }
  }
  return out;
}

std::vector<double> mono(const test::Pcm16Wav& wav) {
  std::vector<double> m(wav.frames(), 0.0);
  for (std::size_t i = 0; i < m.size(); ++i) {
    for (std::size_t c = 0; c < wav.channels; ++c) m[i] += wav.at(i, c) / wav.channels;
  }
  return m;
}

/// Distance from t to the nearest element of a sorted list.
double nearest(const std::vector<double>& sorted, double t) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t);
  double best = 1e300;
  if (it != sorted.end()) best = std::min(best, std::abs(*it - t));
  if (it != sorted.begin()) best = std::min(best, std::abs(*(it - 1) - t));
  return best;
}

// ---- The default demo, written once for the suite -----------------------------------------------

class SynthDance : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>();
    dir_ = tmp_->path() / "dance";
    truth_ = write_demo_dance(dir_.string(), options_);
    dance_ = read_dance(dir_);
    wav_ = test::parse_pcm16_wav(test::read_text(dir_ / "audio.wav"));
  }
  static void TearDownTestSuite() { tmp_.reset(); }

  static std::size_t pose_of_keypose(std::size_t j) { return j % detail::kPoseCount; }

  static inline const DemoOptions options_{};
  static inline std::unique_ptr<test::TempDir> tmp_;
  static inline fs::path dir_;
  static inline Truth truth_;
  static inline Dance dance_;
  static inline test::Pcm16Wav wav_;
};

TEST_F(SynthDance, WritesExactlyTheThreeFiles) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"audio.wav", "config.json", "skeletons.json"}));
}

TEST_F(SynthDance, FilesHaveTheFormatShape) {
  const json sk = json::parse(test::read_text(dir_ / "skeletons.json"));
  const auto frames = static_cast<std::size_t>(std::lround(options_.duration_s * kRateHz));
  ASSERT_EQ(sk.at("length").get<std::size_t>(), frames);
  ASSERT_EQ(sk.at("center").size(), frames);
  ASSERT_EQ(sk.at("skeletons").size(), frames);
  for (std::size_t i = 0; i < frames; i += 97) {
    ASSERT_EQ(sk["center"][i].size(), 3u);
    ASSERT_EQ(sk["skeletons"][i].size(), kPoints);
    for (const auto& p : sk["skeletons"][i]) ASSERT_EQ(p.size(), 3u);
    // The centre is the midpoint of the waist points, so their offsets cancel.
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(sk["skeletons"][i][kLeftWaist][k].get<double>() +
                      sk["skeletons"][i][kRightWaist][k].get<double>(),
                  0.0, 1e-9);
    }
  }
  EXPECT_EQ(dance_.start_position, std::lround(options_.intro_s * kRateHz));
  EXPECT_EQ(dance_.end_position, dance_.start_position + static_cast<long>(frames));
  EXPECT_DOUBLE_EQ(truth_.audio_offset_s, static_cast<double>(dance_.start_position) / kRateHz);
}

TEST_F(SynthDance, FigureHasHumanProportionsAndStandsOnTheFloor) {
  // Pose 0 ("reach up") stands straight on both feet.
  double head = 0.0, pelvis = 0.0;
  std::size_t n = 0;
  for (std::size_t j = 0; j < truth_.keypose_frames.size(); j += detail::kPoseCount) {
    const Points& p = dance_.world_m[truth_.keypose_frames[j]];
    head += 0.5 * (p[0][1] + p[1][1]);
    pelvis += mid(p[kLeftWaist], p[kRightWaist])[1];
    ++n;
  }
  ASSERT_GT(n, 0u);
  // Head markers of a ~1.70 m adult (the real dances: ≈ 1.62 m); pelvis ≈ 0.95 m.
  EXPECT_GT(head / static_cast<double>(n), 1.55);
  EXPECT_LT(head / static_cast<double>(n), 1.70);
  EXPECT_NEAR(pelvis / static_cast<double>(n), 0.95, 0.03);
  // In every frame the lowest foot marker rests on the floor (4.5 cm: markers sit on the shoe).
  std::vector<double> lowest;
  for (const Points& p : dance_.world_m) {
    lowest.push_back(std::min({p[10][1], p[11][1], p[19][1], p[20][1]}));
  }
  std::sort(lowest.begin(), lowest.end());
  // (The lowest of 2–4 noisy markers reads ≈ 0.6–1 σ low.)
  EXPECT_NEAR(lowest[lowest.size() / 2], detail::kMarkerFloorM, 2.0 * kNoiseM);
  EXPECT_GT(lowest.front(), detail::kMarkerFloorM - 6.0 * kNoiseM);  // never through the floor
}

struct BoneCheck {
  std::size_t a, b;
  double design_m;
};

std::vector<BoneCheck> bones_to_check() {
  using namespace detail;
  const double heel = std::hypot(kHeelDownM, kHeelBackM);
  return {{3, 4, kUpperArmM},
          {12, 13, kUpperArmM},
          {4, 6, kForearmM},
          {13, 15, kForearmM},
          {7, 8, kThighM},
          {16, 17, kThighM},
          {8, 9, kShinM},
          {17, 18, kShinM},
          {9, 10, heel},
          {18, 19, heel},
          {0, 1, 2 * kHalfHeadWidthM},
          {3, 12, 2 * kHalfShoulderWidthM},
          {kLeftWaist, kRightWaist, 2 * kHalfHipWidthM}};
}

TEST_F(SynthDance, BoneLengthsAreConstantWithinNoise) {
  for (const auto& bone : bones_to_check()) {
    double sum = 0.0, sum2 = 0.0;
    for (const Points& p : dance_.world_m) {
      const double l = distance(p[bone.a], p[bone.b]);
      sum += l;
      sum2 += l * l;
    }
    const double n = static_cast<double>(dance_.frames);
    const double mean = sum / n;
    const double sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    EXPECT_LT(sd, kBoneStdMaxM) << "bone " << bone.a << "–" << bone.b;
    EXPECT_NEAR(mean, bone.design_m, kBoneMeanTolM) << "bone " << bone.a << "–" << bone.b;
  }
  // Independent of the design numbers: adult proportions (upper arm ≈ 0.30 m, thigh ≈ 0.49 m).
  EXPECT_GT(distance(dance_.world_m[0][3], dance_.world_m[0][4]), 0.25);
  EXPECT_LT(distance(dance_.world_m[0][3], dance_.world_m[0][4]), 0.36);
  EXPECT_GT(distance(dance_.world_m[0][7], dance_.world_m[0][8]), 0.42);
  EXPECT_LT(distance(dance_.world_m[0][7], dance_.world_m[0][8]), 0.56);
}

TEST_F(SynthDance, ChoreographyPosesAreClearlyDifferent) {
  for (std::size_t a = 0; a < detail::kPoseCount; ++a) {
    for (std::size_t b = a + 1; b < detail::kPoseCount; ++b) {
      EXPECT_GT(pose_distance(model_pose(a), model_pose(b)), kDistinctPosesRmsM)
          << detail::choreography_poses()[a].name << " vs " << detail::choreography_poses()[b].name;
    }
  }
}

TEST_F(SynthDance, KeyposeFramesShowTheirChoreographyPose) {
  ASSERT_GE(truth_.keypose_frames.size(), 2 * detail::kPoseCount);
  for (std::size_t j = 0; j < truth_.keypose_frames.size(); ++j) {
    const Points& frame = dance_.world_m[truth_.keypose_frames[j]];
    const std::size_t expected = pose_of_keypose(j);
    EXPECT_LT(pose_distance(frame, model_pose(expected)), kPoseRmsTolM) << "keypose " << j;
    // …and it is that pose, not another one.
    for (std::size_t other = 0; other < detail::kPoseCount; ++other) {
      if (other == expected) continue;
      EXPECT_GT(pose_distance(frame, model_pose(other)), kDistinctPosesRmsM - kPoseRmsTolM)
          << "keypose " << j << " resembles pose " << other;
    }
  }
  // Instances of one pose in different cycles agree with each other, without the model.
  const Points& first = dance_.world_m[truth_.keypose_frames[2]];
  const Points& later = dance_.world_m[truth_.keypose_frames[2 + 3 * detail::kPoseCount]];
  EXPECT_LT(pose_distance(later, first), 2.0 * kPoseRmsTolM);
}

TEST_F(SynthDance, ReachUpAndOpenArmsLookLikeTheirNames) {
  // Checks on raw geometry, independent of the body model's code: in pose 0 both wrists are above
  // the head; in pose 1 the wrists are far apart sideways (arm span ≈ 1.5 m) at shoulder height.
  const Points& up = dance_.world_m[truth_.keypose_frames[0]];
  EXPECT_GT(up[6][1], up[0][1] + 0.15);
  EXPECT_GT(up[15][1], up[1][1] + 0.15);
  const Points& open = dance_.world_m[truth_.keypose_frames[1]];
  EXPECT_GT(distance(open[6], open[15]), 1.3);
  EXPECT_NEAR(open[6][1], open[3][1], 0.1);
  EXPECT_NEAR(open[15][1], open[12][1], 0.1);
}

TEST_F(SynthDance, LimbsAreStillAtKeyposesAndFastAtThroughBeats) {
  std::vector<double> hold, through;
  for (std::size_t f : truth_.keypose_frames) {
    hold.push_back(local_speed(dance_, f));
    EXPECT_LT(hold.back(), kHoldLocalSpeedMaxMPerS) << "keypose frame " << f;
  }
  for (std::size_t f : truth_.through_frames) {
    if (f < 2 || f + 2 >= dance_.frames) continue;
    through.push_back(local_speed(dance_, f));
    EXPECT_GT(through.back(), kThroughLocalSpeedMinMPerS) << "through frame " << f;
  }
  ASSERT_FALSE(through.empty());
}

TEST_F(SynthDance, GlideHoldsMoveTheBodyWhileTheLimbsHold) {
  std::size_t glides = 0;
  for (std::size_t j = 0; j < truth_.keypose_frames.size(); ++j) {
    const std::size_t f = truth_.keypose_frames[j];
    const double v = centre_speed(dance_, f);
    if (detail::choreography_poses()[pose_of_keypose(j)].glide) {
      ++glides;
      EXPECT_GT(v, kGlideSpeedMinMPerS) << "glide keypose " << j;
      EXPECT_LT(local_speed(dance_, f), kHoldLocalSpeedMaxMPerS) << "glide keypose " << j;
    } else {
      EXPECT_LT(v, kStandingSpeedMaxMPerS) << "standing keypose " << j;
    }
  }
  EXPECT_GE(glides, truth_.keypose_frames.size() / 4);
}

TEST_F(SynthDance, TransitionsAreClearlyFasterThanHolds) {
  std::vector<double> v;
  for (std::size_t f : truth_.through_frames) {
    if (f >= 2 && f + 2 < dance_.frames) v.push_back(centre_speed(dance_, f));
  }
  std::sort(v.begin(), v.end());
  // The body centre crosses a through beat at ≈ 1 m/s, four times the fastest glide.
  EXPECT_GT(v[v.size() / 2], 3.0 * detail::kGlideSpeedMPerS);
}

TEST_F(SynthDance, TravelsAlongACurvedPathAndTurns) {
  // Path length on 5-frame steps (0.2 s: long enough for the noise not to add length).
  double path = 0.0;
  double min_x = 1e9, max_x = -1e9, min_z = 1e9, max_z = -1e9;
  for (std::size_t f = 0; f + 5 < dance_.frames; f += 5) {
    const Vec3 a = mid(dance_.world_m[f][kLeftWaist], dance_.world_m[f][kRightWaist]);
    const Vec3 b = mid(dance_.world_m[f + 5][kLeftWaist], dance_.world_m[f + 5][kRightWaist]);
    path += std::hypot(b[0] - a[0], b[2] - a[2]);
    min_x = std::min(min_x, a[0]);
    max_x = std::max(max_x, a[0]);
    min_z = std::min(min_z, a[2]);
    max_z = std::max(max_z, a[2]);
  }
  EXPECT_GT(path, 10.0);                                     // several metres…
  EXPECT_GT(std::hypot(max_x - min_x, max_z - min_z), 3.0);  // …across the floor
  // Net turning of the pelvis, unwrapped frame to frame.
  double turned = 0.0;
  for (std::size_t f = 1; f < dance_.frames; ++f) {
    double d = pelvis_heading(dance_.world_m[f]) - pelvis_heading(dance_.world_m[f - 1]);
    d = std::remainder(d, 2.0 * std::numbers::pi);
    turned += d;
  }
  EXPECT_GT(std::abs(turned), 2.0 * std::numbers::pi);  // well over 180°: several revolutions
}

TEST_F(SynthDance, TruthBeatsFollowTheTempoExactly) {
  const double period = 60.0 / options_.tempo_bpm;
  const double last_s = static_cast<double>(dance_.frames - 1) / kRateHz;
  ASSERT_FALSE(truth_.beats_s.empty());
  EXPECT_DOUBLE_EQ(truth_.tempo_bpm, options_.tempo_bpm);
  EXPECT_GE(truth_.beats_s.front(), 0.0);
  EXPECT_LT(truth_.beats_s.front(), period);
  EXPECT_LE(truth_.beats_s.back(), last_s);
  EXPECT_GT(truth_.beats_s.back() + period, last_s);
  for (double b : truth_.beats_s) {
    const double k = (b + truth_.audio_offset_s) / period;  // song beat index
    EXPECT_NEAR(k, std::round(k), 1e-9);
  }
  // Keyposes and through frames are frames of distinct beats: round(beat · rate).
  std::set<std::size_t> beat_frames;
  for (double b : truth_.beats_s)
    beat_frames.insert(static_cast<std::size_t>(std::lround(b * kRateHz)));
  std::set<std::size_t> seen;
  for (std::size_t f : truth_.keypose_frames) {
    EXPECT_TRUE(beat_frames.count(f)) << f;
    EXPECT_TRUE(seen.insert(f).second) << f;
  }
  for (std::size_t f : truth_.through_frames) {
    EXPECT_TRUE(beat_frames.count(f)) << f;
    EXPECT_TRUE(seen.insert(f).second) << f;
  }
  EXPECT_TRUE(std::is_sorted(truth_.keypose_frames.begin(), truth_.keypose_frames.end()));
  // 8 holds and 4 through beats per 12: all beats but a hold cut by either end are listed.
  const double beats = static_cast<double>(truth_.beats_s.size());
  EXPECT_NEAR(static_cast<double>(truth_.keypose_frames.size()), beats * 8.0 / 12.0, 3.0);
  EXPECT_NEAR(static_cast<double>(truth_.through_frames.size()), beats * 4.0 / 12.0, 2.0);
  EXPECT_LE(seen.size(), truth_.beats_s.size());
  EXPECT_GE(seen.size() + 3, truth_.beats_s.size());
}

TEST_F(SynthDance, AudioHasTheRequestedRateAndCoversTheMotion) {
  EXPECT_EQ(wav_.rate_hz, static_cast<std::uint32_t>(options_.audio_rate_hz));
  EXPECT_EQ(wav_.channels, 2);
  const double seconds = static_cast<double>(wav_.frames()) / options_.audio_rate_hz;
  const double motion_end_s = truth_.audio_offset_s + static_cast<double>(dance_.frames) / kRateHz;
  EXPECT_GT(seconds, motion_end_s + 0.5);  // the song outlasts the dance by about a second
  EXPECT_LT(seconds, motion_end_s + 1.5);
  int peak = 0;
  for (std::int16_t s : wav_.samples) peak = std::max(peak, std::abs(static_cast<int>(s)));
  EXPECT_NEAR(20.0 * std::log10(peak / 32767.0), kPeakDbfs, kPeakTolDb);
}

TEST(SynthOnsetDetector, FindsKnownLowTonesWithinThreeMilliseconds) {
  // The test's own detector, on decaying low tones at known times over a steady bass: a detector
  // that could not find these would make the grid tests below meaningless.
  constexpr double kRate = 44100.0;
  std::vector<double> x(static_cast<std::size_t>(3.0 * kRate));
  const std::vector<double> at = {0.0 /* the steady tone's own start */, 0.3001, 0.8123, 1.5,
                                  2.2377};
  for (std::size_t n = 0; n < x.size(); ++n) {
    const double t = static_cast<double>(n) / kRate;
    x[n] = 0.1 * std::sin(2.0 * std::numbers::pi * 70.0 * t);
    for (double t0 : at) {
      if (t >= t0)
        x[n] += std::exp(-(t - t0) / 0.1) * std::sin(2.0 * std::numbers::pi * 60.0 * (t - t0));
    }
  }
  const auto found = onsets(filter(x, kRate, 150.0, false), kRate);
  ASSERT_EQ(found.size(), at.size());
  for (std::size_t i = 0; i < at.size(); ++i) EXPECT_NEAR(found[i], at[i], kDetectorTolS);
}

TEST_F(SynthDance, KickOnsetsSitOnTheBeatGrid) {
  const double rate = options_.audio_rate_hz;
  const double period = 60.0 / options_.tempo_bpm;
  const auto low = onsets(filter(mono(wav_), rate, 150.0, false), rate);
  const double end_s = truth_.audio_offset_s + static_cast<double>(dance_.frames) / kRateHz;
  // The kick plays on beats 1 and 3 of every bar (even beats), the first at song time 0.
  std::size_t kicks = 0;
  for (long k = 0; static_cast<double>(k) * period < end_s; k += 2, ++kicks) {
    EXPECT_LT(nearest(low, static_cast<double>(k) * period), kOnsetTolS) << "kick on beat " << k;
  }
  EXPECT_GT(kicks, 50u);
  // And no low-frequency onset falls off the beat grid.
  for (double t : low) {
    if (t > end_s) break;
    const double k = std::round(t / period);
    EXPECT_LT(std::abs(t - k * period), kOffGridTolS) << "low-band onset at " << t << " s";
  }
}

TEST_F(SynthDance, HiHatsMarkTheEighthNotes) {
  const double rate = options_.audio_rate_hz;
  const double period = 60.0 / options_.tempo_bpm;
  const auto high = onsets(filter(mono(wav_), rate, 6000.0, true), rate);
  const double end_s = truth_.audio_offset_s + static_cast<double>(dance_.frames) / kRateHz;
  // From bar 1 on (after the count-in bar), a hat on every eighth note.
  for (long e = 8; static_cast<double>(e) * 0.5 * period < end_s; ++e) {
    EXPECT_LT(nearest(high, static_cast<double>(e) * 0.5 * period), kOnsetTolS) << "eighth " << e;
  }
  for (double t : high) {
    if (t > end_s) break;
    const double e = std::round(t / (0.5 * period));
    EXPECT_LT(std::abs(t - e * 0.5 * period), kOffGridTolS) << "high-band onset at " << t << " s";
  }
}

TEST_F(SynthDance, CountInEstablishesTheBeatBeforeTheDance) {
  const double rate = options_.audio_rate_hz;
  const double period = 60.0 / options_.tempo_bpm;
  // Above 1 kHz: the count-in clicks, and the beater click of the kick.
  const auto all = onsets(filter(mono(wav_), rate, 1000.0, true), rate);
  std::size_t beats = 0;
  for (long k = 0; static_cast<double>(k) * period < truth_.audio_offset_s; ++k, ++beats) {
    EXPECT_LT(nearest(all, static_cast<double>(k) * period), kOnsetTolS) << "intro beat " << k;
  }
  EXPECT_GE(beats, 3u);  // 2 s at 116 BPM
}

// ---- Variants -----------------------------------------------------------------------------------

TEST(SynthDemo, OtherTempoRateAndAFractionalIntro) {
  test::TempDir tmp;
  DemoOptions o;
  o.tempo_bpm = 150.0;
  o.duration_s = 20.0;
  o.intro_s = 1.3;  // 32.5 frames: rounded to 33, and the truth says so
  o.audio_rate_hz = 22050.0;
  const Truth truth = write_demo_dance(tmp.path().string(), o);
  const Dance d = read_dance(tmp.path());
  EXPECT_EQ(d.start_position, 33);
  EXPECT_DOUBLE_EQ(truth.audio_offset_s, 33.0 / kRateHz);
  ASSERT_GE(truth.beats_s.size(), 2u);
  for (std::size_t i = 1; i < truth.beats_s.size(); ++i) {
    EXPECT_NEAR(truth.beats_s[i] - truth.beats_s[i - 1], 0.4, 1e-9);
  }
  for (std::size_t f : truth.keypose_frames) {
    EXPECT_LT(local_speed(d, f), kHoldLocalSpeedMaxMPerS) << "keypose frame " << f;
  }
  for (std::size_t f : truth.through_frames) {
    if (f >= 2 && f + 2 < d.frames) {
      EXPECT_GT(local_speed(d, f), kThroughLocalSpeedMinMPerS) << "through frame " << f;
    }
  }
  for (std::size_t j = 0; j < truth.keypose_frames.size(); ++j) {
    EXPECT_LT(pose_distance(d.world_m[truth.keypose_frames[j]], model_pose(j % detail::kPoseCount)),
              kPoseRmsTolM)
        << "keypose " << j;
  }
  const auto wav = test::parse_pcm16_wav(test::read_text(tmp / "audio.wav"));
  EXPECT_EQ(wav.rate_hz, 22050u);
  const auto low = onsets(filter(mono(wav), 22050.0, 150.0, false), 22050.0);
  for (long k = 0; static_cast<double>(k) * 0.4 < truth.audio_offset_s + 20.0; k += 2) {
    EXPECT_LT(nearest(low, static_cast<double>(k) * 0.4), kOnsetTolS) << "kick on beat " << k;
  }
}

TEST(SynthDemo, WithoutNoiseTheFigureIsExact) {
  test::TempDir tmp;
  DemoOptions o;
  o.duration_s = 15.0;
  o.marker_noise_m = 0.0;
  const Truth truth = write_demo_dance(tmp.path().string(), o);
  const Dance d = read_dance(tmp.path());
  for (const auto& bone : bones_to_check()) {
    double lo = 1e9, hi = -1e9;
    for (const Points& p : d.world_m) {
      const double l = distance(p[bone.a], p[bone.b]);
      lo = std::min(lo, l);
      hi = std::max(hi, l);
    }
    EXPECT_LT(hi - lo, kExactM) << "bone " << bone.a << "–" << bone.b;
    EXPECT_NEAR(lo, bone.design_m, kExactM) << "bone " << bone.a << "–" << bone.b;
  }
  ASSERT_FALSE(truth.keypose_frames.empty());
  for (std::size_t j = 0; j < truth.keypose_frames.size(); ++j) {
    const std::size_t f = truth.keypose_frames[j];
    const std::size_t pose = j % detail::kPoseCount;
    EXPECT_LT(pose_distance(d.world_m[f], model_pose(pose)), kPoseRmsSwayOnlyM);
    if (detail::choreography_poses()[pose].glide) {
      EXPECT_GT(centre_speed(d, f), kGlideSpeedNoiselessMinMPerS) << "glide keypose " << j;
      EXPECT_LT(centre_speed(d, f), kGlideSpeedNoiselessMaxMPerS) << "glide keypose " << j;
    } else {
      EXPECT_LT(centre_speed(d, f), kStandingSpeedNoiselessMaxMPerS) << "standing keypose " << j;
    }
    // Still over the frames around the beat: frame-to-frame speeds from f − 2 to f + 2 span
    // 160 ms, 31 % of a beat at 116 BPM (the hold lasts 36 %).
    for (std::size_t g = f - 1; g <= f + 1; ++g) {
      EXPECT_LT(local_speed(d, g, 1), kHoldLocalSpeedSwayOnlyMPerS) << "keypose frame " << f;
    }
  }
}

TEST(SynthDemo, DeterministicForAFixedSeed) {
  test::TempDir a, b, c;
  DemoOptions o;
  o.duration_s = 12.0;
  o.audio_rate_hz = 16000.0;
  const Truth ta = write_demo_dance(a.path().string(), o);
  const Truth tb = write_demo_dance(b.path().string(), o);
  for (const char* name : {"skeletons.json", "config.json", "audio.wav"}) {
    EXPECT_EQ(test::read_text(a / name), test::read_text(b / name)) << name;
  }
  EXPECT_EQ(truth_to_json(ta, kRateHz), truth_to_json(tb, kRateHz));
  // Another seed changes the noise (and the sway, and the drums' noise), not the truth.
  o.seed += 1;
  const Truth tc = write_demo_dance(c.path().string(), o);
  EXPECT_NE(test::read_text(a / "skeletons.json"), test::read_text(c / "skeletons.json"));
  EXPECT_NE(test::read_text(a / "audio.wav"), test::read_text(c / "audio.wav"));
  EXPECT_EQ(truth_to_json(ta, kRateHz), truth_to_json(tc, kRateHz));
}

TEST(SynthDemo, TruthToJsonHasTheDocumentedKeys) {
  Truth t;
  t.tempo_bpm = 120.0;
  t.beats_s = {0.25, 0.75};
  t.keypose_frames = {6, 19};
  t.keypose_poses = {0, 1};
  t.through_frames = {31};
  t.audio_offset_s = 1.5;
  const json j = json::parse(truth_to_json(t, 25.0));
  EXPECT_DOUBLE_EQ(j.at("tempo_bpm").get<double>(), 120.0);
  EXPECT_EQ(j.at("beats_s").get<std::vector<double>>(), t.beats_s);
  EXPECT_EQ(j.at("keyposes").at("frames").get<std::vector<std::size_t>>(), t.keypose_frames);
  EXPECT_EQ(j.at("keyposes").at("time_s").get<std::vector<double>>(),
            (std::vector<double>{6.0 / 25.0, 19.0 / 25.0}));
  EXPECT_EQ(j.at("through_frames").get<std::vector<std::size_t>>(), t.through_frames);
  EXPECT_DOUBLE_EQ(j.at("audio_offset_s").get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j.at("rate_hz").get<double>(), 25.0);
  EXPECT_EQ(j.at("beats_per_bar").get<int>(), 4);
  EXPECT_DOUBLE_EQ(j.at("sync").at("offset_error_s").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("sync").at("drift").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("sync").at("rate_ratio").get<double>(), 1.0);
  EXPECT_EQ(j.at("vocabulary").get<std::vector<std::size_t>>(), t.keypose_poses);
  EXPECT_EQ(j.size(), 9u);
}

TEST(SynthDemo, DefaultOptionsAreValid) { EXPECT_NO_THROW(DemoOptions{}.validate()); }

TEST(SynthDemo, InvalidOptionsThrowOptionErrorNamingTheOption) {
  struct Case {
    const char* option;
    void (*spoil)(DemoOptions&);
  };
  const std::vector<Case> cases = {
      {"tempo_bpm", [](DemoOptions& o) { o.tempo_bpm = 59.9; }},
      {"tempo_bpm", [](DemoOptions& o) { o.tempo_bpm = 200.1; }},
      {"tempo_bpm", [](DemoOptions& o) { o.tempo_bpm = std::nan(""); }},
      {"duration_s", [](DemoOptions& o) { o.duration_s = 9.0; }},
      {"duration_s", [](DemoOptions& o) { o.duration_s = 601.0; }},
      {"intro_s", [](DemoOptions& o) { o.intro_s = -0.1; }},
      {"intro_s", [](DemoOptions& o) { o.intro_s = 31.0; }},
      {"motion_rate_hz", [](DemoOptions& o) { o.motion_rate_hz = 30.0; }},
      {"audio_rate_hz", [](DemoOptions& o) { o.audio_rate_hz = 7999.0; }},
      {"audio_rate_hz", [](DemoOptions& o) { o.audio_rate_hz = 192001.0; }},
      {"audio_rate_hz", [](DemoOptions& o) { o.audio_rate_hz = 44100.5; }},
      {"marker_noise_m", [](DemoOptions& o) { o.marker_noise_m = -0.001; }},
      {"marker_noise_m", [](DemoOptions& o) { o.marker_noise_m = 0.051; }},
      {"marker_noise_m", [](DemoOptions& o) { o.marker_noise_m = std::nan(""); }},
  };
  test::TempDir tmp;
  for (const Case& c : cases) {
    DemoOptions o;
    c.spoil(o);
    try {
      o.validate();
      ADD_FAILURE() << c.option << ": no OptionError";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(c.option), std::string::npos) << e.what();
    }
    // write_demo_dance validates before it writes anything.
    const fs::path dir = tmp / "never";
    EXPECT_THROW(write_demo_dance(dir.string(), o), OptionError) << c.option;
    EXPECT_FALSE(fs::exists(dir)) << c.option;
  }
  // The edges of the ranges are allowed.
  DemoOptions edges;
  edges.tempo_bpm = 200.0;
  edges.duration_s = 10.0;
  edges.intro_s = 0.0;
  edges.audio_rate_hz = 8000.0;
  edges.marker_noise_m = 0.05;
  EXPECT_NO_THROW(edges.validate());
}

TEST(SynthDemo, UnwritableFolderThrowsInputError) {
  test::TempDir tmp;
  const fs::path file = tmp / "a-file";
  test::write_text(file, "x");
  DemoOptions o;
  o.duration_s = 10.0;
  EXPECT_THROW(write_demo_dance((file / "dance").string(), o), InputError);
}

}  // namespace
}  // namespace keypose::demo
