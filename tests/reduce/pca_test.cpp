#include "keypose/reduce/pca.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"

namespace keypose::reduce {
namespace {

using test::make_clip;
using test::make_raw;

// Double-precision PCA of well-conditioned data: errors are rounding, far below 1 µm.
constexpr double kExact_m = 1e-9;

// Poses = mean + a·u + b·v for two fixed orthogonal directions: rank 2 around the mean.
motion::Clip rank_two_clip(std::size_t frames, std::size_t markers) {
  return make_clip(frames, markers, 30.0, [](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f);
    const double a = std::sin(0.37 * t), b = std::cos(0.11 * t) * 0.5;
    const double mm = static_cast<double>(m);
    return std::array<double, 3>{mm + a * std::cos(mm), 1.0 + b * std::sin(mm + 1), 0.3 * mm + a * 0.2 - b * 0.1};
  });
}

TEST(Basis, KnownRankGivesFullContributionAndExactReconstruction) {
  const auto clip = rank_two_clip(200, 5);
  const auto poses = pose_frames(clip, PoseSpace::world);
  std::vector<std::size_t> frames(200);
  for (std::size_t i = 0; i < 200; ++i) frames[i] = i;
  const Basis b = Basis::fit(poses, frames);
  EXPECT_LT(b.contribution(1), 1.0 - 1e-3);
  EXPECT_NEAR(b.contribution(2), 1.0, 1e-12);
  EXPECT_NEAR(b.eigenvalues()[2], 0.0, 1e-12);
  const BasisResult r = evaluate(clip, poses, b, "all", frames, 2, {}, false);
  EXPECT_LT(r.errors.error_total_m, kExact_m * 200);
  const BasisResult r1 = evaluate(clip, poses, b, "all", frames, 1, {}, false);
  EXPECT_GT(r1.errors.error_total_m, 1.0);
}

TEST(Basis, FullDimensionReconstructsExactly) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 0.2);
  const auto clip = make_clip(50, 4, 25.0, [&](std::size_t, std::size_t) {
    return std::array<double, 3>{n(rng), 1.0 + n(rng), n(rng)};
  });
  const auto poses = pose_frames(clip, PoseSpace::world);
  const std::vector<std::size_t> fit_frames = {0, 5, 9, 13, 20, 22, 31, 40};  // 8 < 12 dims
  const Basis b = Basis::fit(poses, fit_frames);
  const BasisResult r = evaluate(clip, poses, b, "x", fit_frames, 12, {}, true);
  EXPECT_LT(r.errors.error_total_m, kExact_m * 50);
  for (std::size_t i = 0; i < r.reconstruction_m.size(); ++i) {
    EXPECT_NEAR(r.reconstruction_m[i], clip.positions_m()[i], kExact_m);
  }
}

TEST(Basis, EigenvaluesOfAKnownCovariance) {
  // One marker moving along x with values ±1 alternately and along y ±0.5: variances 1·M/(M−1)
  // and 0.25·M/(M−1), no covariance.
  const std::size_t m = 10;
  const auto clip = make_clip(m, 1, 10.0, [](std::size_t f, std::size_t) {
    const double s = (f % 2 == 0) ? 1.0 : -1.0;
    const double s2 = ((f / 2) % 2 == 0) ? 0.5 : -0.5;
    return std::array<double, 3>{s, s2, 0.0};
  });
  const auto poses = pose_frames(clip, PoseSpace::world);
  std::vector<std::size_t> frames(8);  // 8 frames: both patterns balanced
  for (std::size_t i = 0; i < 8; ++i) frames[i] = i;
  const Basis b = Basis::fit(poses, frames);
  EXPECT_NEAR(b.eigenvalues()[0], 8.0 / 7.0, 1e-12);
  EXPECT_NEAR(b.eigenvalues()[1], 0.25 * 8.0 / 7.0, 1e-12);
  EXPECT_NEAR(b.eigenvalues()[2], 0.0, 1e-12);
  EXPECT_NEAR(std::abs(b.component(0)[0]), 1.0, 1e-12);
  EXPECT_GT(b.component(0)[0], 0.0) << "sign convention: largest component positive";
  EXPECT_NEAR(b.contribution(1), 0.8, 1e-12);
  for (double v : b.mean()) EXPECT_NEAR(v, 0.0, 1e-12);
  // Projection and reconstruction by hand.
  std::array<double, 1> z{};
  const auto p0 = poses.row(0);
  b.project(p0, 1, z);
  EXPECT_NEAR(z[0], 1.0, 1e-12);
  std::array<double, 3> back{};
  b.reconstruct(z, back);
  EXPECT_NEAR(back[0], 1.0, 1e-12);
  EXPECT_NEAR(back[1], 0.0, 1e-12);
}

TEST(Basis, NeedsTwoFrames) {
  const auto clip = rank_two_clip(10, 2);
  const auto poses = pose_frames(clip, PoseSpace::world);
  EXPECT_THROW(Basis::fit(poses, {3}), InputError);
  EXPECT_THROW(Basis::fit(poses, {}), InputError);
}

TEST(PoseFrames, RelativeAndHeadingRemoveTranslationAndTurning) {
  // A rigid figure of 4 markers; hips 0 (left) and 1 (right); it travels and turns.
  const std::array<std::array<double, 3>, 4> body = {{{0.1, 1.0, 0.0}, {-0.1, 1.0, 0.0}, {0.0, 1.6, 0.05}, {0.3, 1.2, 0.2}}};
  auto fn = [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) * 0.05;
    const double yaw = 1.3 * t;  // turning
    const double c = std::cos(yaw), s = std::sin(yaw);
    const auto& p = body[m];
    return std::array<double, 3>{c * p[0] + s * p[2] + 2.0 * t, p[1], -s * p[0] + c * p[2] - t};
  };
  motion::RawMotion raw = make_raw(60, 4, 20.0, fn, {0, 1});
  raw.heading_pair = std::array<std::size_t, 2>{0, 1};
  const auto clip = motion::prepare(raw);
  const auto rel = pose_frames(clip, PoseSpace::relative);
  const auto head = pose_frames(clip, PoseSpace::heading);
  // heading: every frame identical (the figure is rigid) and facing +z.
  for (std::size_t f = 1; f < 60; ++f) {
    for (std::size_t k = 0; k < head.dims; ++k) EXPECT_NEAR(head.row(f)[k], head.row(0)[k], 1e-12);
  }
  EXPECT_NEAR(head.row(0)[0], 0.1, 1e-12);  // left hip at +x when facing +z
  // relative: centred on the hips, but still turning.
  EXPECT_NEAR(rel.row(10)[0] + rel.row(10)[3], 0.0, 1e-12);
  EXPECT_GT(std::abs(rel.row(30)[0] - rel.row(0)[0]), 0.05);
  // to_world inverts.
  for (const auto* p : {&rel, &head}) {
    std::vector<double> w(p->dims);
    for (std::size_t f : {0u, 17u, 59u}) {
      to_world(*p, f, p->row(f), w);
      for (std::size_t k = 0; k < p->dims; ++k) EXPECT_NEAR(w[k], clip.frame(f)[k], 1e-12);
    }
  }
}

TEST(Headings, KabschFallbackMatchesThePair) {
  const std::array<std::array<double, 3>, 4> body = {{{0.1, 1.0, 0.0}, {-0.1, 1.0, 0.0}, {0.0, 1.6, 0.05}, {0.3, 1.2, 0.2}}};
  auto fn = [&](std::size_t f, std::size_t m) {
    const double yaw = 0.2 * static_cast<double>(f);
    const double c = std::cos(yaw), s = std::sin(yaw);
    const auto& p = body[m];
    return std::array<double, 3>{c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]};
  };
  motion::RawMotion raw = make_raw(40, 4, 20.0, fn, {0, 1});
  const auto without = headings(motion::prepare(raw));
  raw.heading_pair = std::array<std::size_t, 2>{0, 1};
  const auto with = headings(motion::prepare(raw));
  for (std::size_t f = 0; f < 40; ++f) {
    EXPECT_NEAR(with[f], 0.2 * static_cast<double>(f), 1e-9) << "unwrapped beyond π";
    EXPECT_NEAR(without[f] - without[0], with[f] - with[0], 1e-9);
  }
}

// A figure turning at 0.2 rad per frame, hips 0 (left) and 1 (right); `blank` frames lose the
// left hip (no gap filling, so they stay missing).
motion::Clip turning_with_hip_gap(std::size_t first_blank, std::size_t last_blank) {
  const std::array<std::array<double, 3>, 4> body = {{{0.1, 1.0, 0.0}, {-0.1, 1.0, 0.0}, {0.0, 1.6, 0.05}, {0.3, 1.2, 0.2}}};
  auto fn = [&](std::size_t f, std::size_t m) {
    const double yaw = 0.2 * static_cast<double>(f);
    const double c = std::cos(yaw), s = std::sin(yaw);
    const auto& p = body[m];
    return std::array<double, 3>{c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]};
  };
  motion::RawMotion raw = make_raw(40, 4, 20.0, fn, {0, 1});
  raw.heading_pair = std::array<std::size_t, 2>{0, 1};
  for (std::size_t f = first_blank; f <= last_blank; ++f) {
    for (std::size_t k = 0; k < 3; ++k) raw.positions[f * 12 + k] = std::nan("");
  }
  motion::PrepareOptions keep_gaps;
  keep_gaps.gap_fill = motion::GapFill::none;
  return motion::prepare(raw, keep_gaps);
}

// Issue 23, item 1: a frame without its hip point had the heading −atan2(NaN, NaN), which unwrap
// carried into every later frame, and to_world made every later reconstruction NaN.
TEST(Headings, AFrameWithoutItsHipKeepsTheHeadingBeforeIt) {
  const auto clip = turning_with_hip_gap(20, 29);
  const auto h = headings(clip);
  for (std::size_t f = 0; f < 40; ++f) {
    const double expected = 0.2 * static_cast<double>(f < 20 || f > 29 ? f : 19);
    EXPECT_NEAR(h[f], expected, 1e-9) << "frame " << f;
  }
  // The reconstructions of every valid frame are finite, before and after the gap.
  Options o;
  o.keep_reconstructions = true;
  o.dim = 2;
  const Result r = reduce(clip, {2, 9, 15, 33, 38}, o);
  ASSERT_TRUE(r.keypose && r.uniform);
  const auto poses = pose_frames(clip, PoseSpace::heading);
  for (std::size_t f = 0; f < 40; ++f) {
    EXPECT_TRUE(std::isfinite(poses.heading_rad[f])) << "frame " << f;
    if (!clip.valid(f)) continue;
    for (std::size_t k = 0; k < 12; ++k) {
      ASSERT_TRUE(std::isfinite(r.keypose->reconstruction_m[f * 12 + k])) << "frame " << f;
      ASSERT_TRUE(std::isfinite(r.uniform->reconstruction_m[f * 12 + k])) << "frame " << f;
    }
  }
}

// Frames before the first one with a heading take that first heading (none is before them).
TEST(Headings, LeadingFramesWithoutTheirHipTakeTheFirstHeading) {
  const auto clip = turning_with_hip_gap(0, 1);
  const auto h = headings(clip);
  EXPECT_NEAR(h[0], 0.4, 1e-9);
  EXPECT_NEAR(h[1], 0.4, 1e-9);
  for (std::size_t f = 2; f < 40; ++f) EXPECT_NEAR(h[f], 0.2 * static_cast<double>(f), 1e-9) << "frame " << f;
}

TEST(UniformFrames, EvenlySpacedOverValidFrames) {
  motion::RawMotion raw = make_raw(11, 1, 10.0, [](std::size_t f, std::size_t) {
    return std::array<double, 3>{static_cast<double>(f), 0, 0};
  });
  EXPECT_EQ(uniform_frames(motion::prepare(raw), 3), (std::vector<std::size_t>{0, 5, 10}));
  raw.positions[4 * 3] = std::nan("");  // frame 4 missing
  motion::PrepareOptions keep_gaps;  // a one-frame gap would be filled by default
  keep_gaps.gap_fill = motion::GapFill::none;
  const auto clip = motion::prepare(raw, keep_gaps);
  const auto u = uniform_frames(clip, 10);
  EXPECT_EQ(u, (std::vector<std::size_t>{0, 1, 2, 3, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(uniform_frames(clip, 1).size(), 1u);
  EXPECT_TRUE(uniform_frames(clip, 0).empty());
}

TEST(Reduce, ThreeBasesAndErrorsOverValidFramesOnly) {
  motion::RawMotion raw = make_raw(100, 3, 25.0, [](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) * 0.1;
    const double mm = static_cast<double>(m);
    return std::array<double, 3>{std::sin(t * (mm + 1)), 1 + std::cos(t + mm), std::sin(0.3 * t * mm)};
  });
  raw.positions[50 * 9 + 2] = std::nan("");
  motion::PrepareOptions keep_gaps;  // a one-frame gap would be filled by default
  keep_gaps.gap_fill = motion::GapFill::none;
  const auto clip = motion::prepare(raw, keep_gaps);
  Options o;
  o.space = PoseSpace::world;
  o.dim = 2;
  const std::vector<std::size_t> keys = {3, 14, 25, 36, 47, 58, 69, 80, 91};
  const Result r = reduce(clip, keys, o);
  ASSERT_TRUE(r.keypose && r.uniform && r.all_frames);
  EXPECT_EQ(r.uniform->frames.size(), keys.size());
  EXPECT_EQ(r.all_frames->frames.size(), 99u);
  EXPECT_EQ(r.keypose->errors.frames, 99u);
  EXPECT_TRUE(std::isfinite(r.keypose->errors.error_total_m));
  for (const auto* b : {r.keypose.get(), r.uniform.get(), r.all_frames.get()}) {
    for (std::size_t d = 1; d < 5; ++d) EXPECT_LE(b->contribution[d - 1], b->contribution[d] + 1e-15);
    EXPECT_LE(b->contribution[4], 1.0 + 1e-12);
    EXPECT_EQ(b->latent.size(), 100u * 2);
  }
  EXPECT_GT(r.keypose->errors.mean_marker_error_at_keyposes_m, 0.0);
  // Keyposes on invalid frames are a programmer error upstream: refused.
  EXPECT_THROW(reduce(clip, {50, 60}, o), InputError);
  // Fewer than two keyposes: no keypose/uniform basis, a warning, still the all-frames one.
  const Result one = reduce(clip, {10}, o);
  EXPECT_FALSE(one.keypose);
  EXPECT_FALSE(one.uniform);
  EXPECT_TRUE(one.all_frames);
  EXPECT_FALSE(one.warnings.empty());
}

TEST(Reduce, ErrorsAreTheSameInEveryPoseSpaceAtFullDimension) {
  const auto clip = rank_two_clip(80, 4);
  for (auto space : {PoseSpace::world, PoseSpace::relative, PoseSpace::heading}) {
    Options o;
    o.space = space;
    o.dim = 12;
    const Result r = reduce(clip, {1, 9, 17, 25, 33, 41, 49, 57, 65, 73, 79, 2, 4}, o);
    EXPECT_LT(r.keypose->errors.error_total_m, 1e-8) << to_string(space);
  }
}

// Issue 23, item 7: with M keyposes the keypose and uniform bases have rank M − 1; the components
// beyond it are whatever the eigen-solver returns, and they entered the latents and the errors.
TEST(Reduce, TheDimensionIsCappedAtTheRankOfTheKeyposes) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 0.3);
  const auto clip = make_clip(60, 4, 25.0, [&](std::size_t, std::size_t) {
    return std::array<double, 3>{n(rng), 1.0 + n(rng), n(rng)};
  });
  Options o;
  o.space = PoseSpace::world;
  o.dim = 3;
  for (const std::vector<std::size_t>& keys : {std::vector<std::size_t>{5, 40}, std::vector<std::size_t>{5, 20, 40}}) {
    SCOPED_TRACE(keys.size());
    const Result r = reduce(clip, keys, o);
    ASSERT_TRUE(r.keypose && r.uniform && r.all_frames);
    const std::size_t rank = keys.size() - 1;
    EXPECT_EQ(r.dim, 3u) << "the dimension asked";
    EXPECT_EQ(r.keypose->rank, rank);
    EXPECT_EQ(r.keypose->dim, rank);
    EXPECT_EQ(r.uniform->dim, rank) << "the same dimension as the keypose basis";
    EXPECT_EQ(r.keypose->latent.size(), 60u * rank);
    EXPECT_EQ(r.all_frames->dim, 3u) << "59 frames of 12 coordinates: rank 12";
    bool warned = false;
    for (const auto& w : r.warnings) warned |= w.find("both are evaluated at d = " + std::to_string(rank)) != std::string::npos;
    EXPECT_TRUE(warned);
    // The errors are those of the determined components alone: the same as asking for d = rank.
    Options at_rank = o;
    at_rank.dim = rank;
    const Result exact = reduce(clip, keys, at_rank);
    EXPECT_DOUBLE_EQ(r.keypose->errors.error_total_m, exact.keypose->errors.error_total_m);
    EXPECT_DOUBLE_EQ(r.uniform->errors.error_total_m, exact.uniform->errors.error_total_m);
  }
  // evaluate() caps alike; the whole space (d = 12) is exact whatever the rank.
  const auto poses = pose_frames(clip, PoseSpace::world);
  const Basis b = Basis::fit(poses, {1, 2, 3});
  EXPECT_EQ(b.rank(), 2u);
  EXPECT_EQ(evaluate(clip, poses, b, "x", {1, 2, 3}, 3, {}, false).dim, 2u);
  EXPECT_EQ(evaluate(clip, poses, b, "x", {1, 2, 3}, 12, {}, false).dim, 12u);
}

TEST(Basis, RankOfDataOfKnownRank) {
  const auto clip = rank_two_clip(200, 5);
  const auto poses = pose_frames(clip, PoseSpace::world);
  std::vector<std::size_t> frames(200);
  for (std::size_t i = 0; i < 200; ++i) frames[i] = i;
  EXPECT_EQ(Basis::fit(poses, frames).rank(), 2u);
  EXPECT_EQ(Basis::fit(poses, {0, 50}).rank(), 1u);
}

// Issue 23, item 15: fit([0, 0, 0]) was accepted and claimed ρ = 1.
TEST(Basis, RefusesARepeatedFrame) {
  const auto clip = rank_two_clip(10, 2);
  const auto poses = pose_frames(clip, PoseSpace::world);
  try {
    (void)Basis::fit(poses, {0, 0, 0});
    ADD_FAILURE() << "repeated frames were fitted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("frame 0 is given twice"));
  }
  EXPECT_THROW(Basis::fit(poses, {3, 4, 3}), InputError);
  EXPECT_THROW(reduce(clip, {2, 5, 2}), InputError) << "keypose frames too";
}

// Issue 23, item 5: indices entering the public API are checked (is_keypose[f] = 1 wrote out of
// bounds for a keypose frame beyond the clip).
TEST(Evaluate, IndicesOutsideTheClipAreRefused) {
  const auto clip = rank_two_clip(20, 2);
  const auto poses = pose_frames(clip, PoseSpace::world);
  const Basis b = Basis::fit(poses, {1, 5, 9});
  EXPECT_THROW(evaluate(clip, poses, b, "x", {1, 5, 9}, 2, {5, 1000000000}, true), InputError);
  EXPECT_THROW(evaluate(clip, poses, b, "x", {1, 5, 20}, 2, {}, true), InputError);
  EXPECT_THROW(evaluate(clip, poses, b, "x", {1, 5, 9}, 0, {}, true), OptionError);
  EXPECT_THROW(evaluate(clip, poses, b, "x", {1, 5, 9}, 7, {}, true), OptionError);
  const auto other = pose_frames(rank_two_clip(21, 2), PoseSpace::world);
  EXPECT_THROW(evaluate(clip, other, b, "x", {1}, 2, {}, true), InputError);
  EXPECT_NO_THROW(evaluate(clip, poses, b, "x", {1, 5, 9}, 2, {0, 19}, true));
  EXPECT_THROW(Basis::fit(poses, {1, 20}), InputError);
  EXPECT_THROW(Basis::fit(poses, {1, static_cast<std::size_t>(-1)}), InputError);
  std::vector<double> w(6);
  EXPECT_THROW(to_world(poses, 20, poses.row(0), w), InputError);
  std::vector<double> short_out(5);
  EXPECT_THROW(to_world(poses, 0, poses.row(0), short_out), InputError);
  PoseFrames broken = poses;
  broken.heading_rad.pop_back();
  EXPECT_THROW(to_world(broken, 0, poses.row(0), w), InputError);
  EXPECT_THROW(Basis::fit(broken, {1, 2}), InputError);
  std::vector<double> z(2);
  EXPECT_THROW(b.project(poses.row(0), 0, z), OptionError);
  EXPECT_THROW(b.project(poses.row(0), 7, z), OptionError);
  EXPECT_THROW(b.project(poses.row(0), 3, z), InputError) << "room for 2, not 3";
  EXPECT_THROW(b.reconstruct(std::vector<double>(7), w), InputError);
  EXPECT_THROW((void)b.component(6), InputError);
  EXPECT_THROW((void)b.contribution(0), OptionError);
}

TEST(ReduceOptions, InvalidDimAndPoseSpace) {
  Options o;
  o.dim = 0;
  EXPECT_THROW(o.validate(3), OptionError);
  o.dim = 10;
  EXPECT_THROW(o.validate(3), OptionError);
  o.dim = 9;
  EXPECT_NO_THROW(o.validate(3));
  EXPECT_THROW(parse_pose_space("hips"), OptionError);
  EXPECT_EQ(parse_pose_space("relative"), PoseSpace::relative);
}

}  // namespace
}  // namespace keypose::reduce
