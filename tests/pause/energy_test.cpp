#include "keypose/pause/energy.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"

namespace keypose::pause {
namespace {

using test::make_clip;
using test::make_raw;

// Savitzky–Golay derivatives are exact for polynomials up to degree 2: only rounding remains.
constexpr double kExactTolerance_m_s = 1e-9;

TEST(MarkerVelocities, ExactOnLinearAndQuadraticMotion) {
  const double rate = 50.0;
  // marker 0: x = 0.3 t (m), marker 1: y = 0.5 t² → v_y = t.
  const auto clip = make_clip(40, 2, rate, [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    return m == 0 ? std::array<double, 3>{0.3 * t, 0, 0} : std::array<double, 3>{0, 0.5 * t * t, 0};
  });
  for (std::size_t h : {1u, 2u, 5u}) {
    const auto v = marker_velocities(clip, h);
    for (std::size_t f = 0; f < clip.frames(); ++f) {
      const double* vf = v.data() + f * 6;
      if (f < h || f + h >= clip.frames()) {
        EXPECT_TRUE(std::isnan(vf[0])) << "frame " << f << " h " << h;
        continue;
      }
      EXPECT_NEAR(vf[0], 0.3, kExactTolerance_m_s);
      EXPECT_NEAR(vf[4], static_cast<double>(f) / rate, kExactTolerance_m_s);
    }
  }
}

TEST(FindPauses, StillFigureHasZeroEnergyAndNoCandidates) {
  const auto clip = make_clip(100, 4, 25.0, [](std::size_t, std::size_t m) {
    return std::array<double, 3>{static_cast<double>(m), 1.0, 0.0};
  });
  // Not bit-identical repeats would be needed for a real capture; switch the frozen check off.
  motion::RawMotion raw = make_raw(100, 4, 25.0, [](std::size_t, std::size_t m) {
    return std::array<double, 3>{static_cast<double>(m), 1.0, 0.0};
  });
  motion::PrepareOptions po;
  po.frozen_min_frames = 0;
  const auto still = motion::prepare(raw, po);
  const Result r = find_pauses(still);
  for (std::size_t f = 3; f < 97; ++f) {
    EXPECT_EQ(r.energy_global_m_s[f], 0.0);
    EXPECT_EQ(r.energy_local_m_s[f], 0.0);
  }
  EXPECT_TRUE(r.candidates.empty()) << "a flat energy has no strict local minimum";
  // With the default frozen check the still clip is all frozen: nothing defined at all.
  const Result frozen = find_pauses(clip);
  EXPECT_TRUE(frozen.candidates.empty());
  EXPECT_FALSE(frozen.warnings.empty());
}

// Markers that move with speed |sin(π t / T)|, so they stop at t = k T: the candidates must be
// exactly those frames.
TEST(FindPauses, StopsAtKnownFramesAreCandidates) {
  const double rate = 50.0;
  const double period_s = 0.8;  // a stop every 40 frames
  const auto clip = make_clip(400, 5, rate, [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    // position = ∫ sin²-shaped speed: x(t) = t/2 − T sin(2π t/T)/(4π): speed = sin²(π t/T) ≥ 0.
    const double x = t / 2 - period_s * std::sin(2 * std::numbers::pi * t / period_s) / (4 * std::numbers::pi);
    const double k = 1.0 + 0.2 * static_cast<double>(m);
    return std::array<double, 3>{k * x, 1.0 + 0.1 * static_cast<double>(m), 0.05 * static_cast<double>(m)};
  });
  const Result r = find_pauses(clip);
  std::vector<std::size_t> frames;
  for (const auto& c : r.candidates) frames.push_back(c.frame);
  // Stops at frames 40, 80, …, 360 (frame 0 and 400 lie at the edges, where no minimum can be
  // confirmed).
  std::vector<std::size_t> expected;
  for (std::size_t f = 40; f < 400 - 5; f += 40) expected.push_back(f);
  EXPECT_EQ(frames, expected);
  for (const auto& c : r.candidates) {
    // At a stop the true speed is 0; the ±0.1 s differentiation window averages in the speed
    // around it (x − t/2 ∝ t³ there), about 7 % of the median speed. An order of magnitude below.
    EXPECT_LT(c.energy_global_m_s, 0.1 * r.threshold_global_m_s) << "frame " << c.frame;
  }
}

// A dancer who glides (the whole body translating) with the limbs still relative to the body:
// E_G stays high, but E_L drops — the local function must catch it.
TEST(FindPauses, LocalEnergyCatchesAGlide) {
  const double rate = 50.0;
  const auto clip = make_clip(300, 3, rate, [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    const double glide = 0.5 * t;  // constant 0.5 m/s travel
    if (m == 0) return std::array<double, 3>{glide, 1.0, 0.0};  // body centre
    // limbs swing relative to the body and pause at t = 1, 2, 3, 4, 5 s.
    const double swing = 0.3 * (t - std::sin(2 * std::numbers::pi * t) / (2 * std::numbers::pi));
    const double sign = m == 1 ? 1.0 : -1.0;
    return std::array<double, 3>{glide, 1.0 + sign * 0.2, sign * swing};
  }, {0});
  // A fixed threshold of 0.2 m/s: the glide alone is 0.5 m/s, so E_G never gets below it.
  Options o;
  o.threshold_mode = ThresholdMode::absolute;
  o.threshold_m_s = 0.2;
  const Result r = find_pauses(clip, o);
  ASSERT_FALSE(r.candidates.empty());
  std::size_t local = 0;
  for (const auto& c : r.candidates) {
    if ((static_cast<unsigned>(c.source) & static_cast<unsigned>(Source::local)) != 0) {
      ++local;
      const double t = c.time_s;
      EXPECT_NEAR(t, std::round(t), 1.0 / rate) << "local candidates at the limb pauses";
    }
  }
  EXPECT_EQ(local, 5u) << "limb pauses at 1, 2, 3, 4 and 5 s (300 frames = 6 s)";
  // The glide keeps the global energy high: the global function never fires there.
  for (const auto& c : r.candidates) EXPECT_NE(c.source, Source::global);
}

TEST(FindPauses, LiteralVectorSumCancelsOpposedLimbs) {
  // Two markers moving in opposite directions at the same speed.
  const auto clip = make_clip(50, 2, 25.0, [](std::size_t f, std::size_t m) {
    const double x = 0.02 * static_cast<double>(f) * (m == 0 ? 1.0 : -1.0);
    return std::array<double, 3>{x, 1.0, 0.0};
  });
  Options speed, vec;
  vec.form = EnergyForm::vector_sum;
  const Result rs = find_pauses(clip, speed);
  const Result rv = find_pauses(clip, vec);
  EXPECT_NEAR(rs.energy_global_m_s[20], 0.5, 1e-9);  // 0.02 m/frame × 25 Hz
  EXPECT_NEAR(rv.energy_global_m_s[20], 0.0, 1e-12);
}

TEST(FindPauses, WeightsSelectMarkers) {
  const auto clip = make_clip(50, 2, 25.0, [](std::size_t f, std::size_t m) {
    const double x = m == 0 ? 0.04 * static_cast<double>(f) : 0.0;
    return std::array<double, 3>{x, 1.0 + static_cast<double>(m) * 1e-3 * static_cast<double>(f % 3), 0.0};
  });
  Options o;
  o.weights = {0.0, 3.0};  // only the almost still marker
  const Result r = find_pauses(clip, o);
  EXPECT_LT(r.energy_global_m_s[20], 0.1);
  o.weights = {3.0, 0.0};
  EXPECT_NEAR(find_pauses(clip, o).energy_global_m_s[20], 1.0, 1e-9);
}

TEST(FindPauses, FrozenRunsNeverYieldCandidates) {
  const double rate = 50.0;
  motion::RawMotion raw = make_raw(400, 3, rate, [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    const double x = t / 2 - std::sin(2 * std::numbers::pi * t) / (4 * std::numbers::pi);
    return std::array<double, 3>{x * (1 + 0.1 * static_cast<double>(m)), 1.0, 0.1 * static_cast<double>(m)};
  });
  // Freeze frames 170..230 (between two real stops at 150 and 250 — a long still stretch).
  for (std::size_t f = 171; f <= 230; ++f) {
    std::copy_n(raw.positions.begin() + 170 * 9, 9, raw.positions.begin() + static_cast<long>(f * 9));
  }
  const auto clip = motion::prepare(raw);
  const Result r = find_pauses(clip);
  for (const auto& c : r.candidates) {
    EXPECT_FALSE(c.frame >= 160 && c.frame <= 240) << "candidate " << c.frame << " in or beside the frozen run";
    EXPECT_TRUE(clip.valid(c.frame));
  }
  for (std::size_t f = 170; f <= 230; ++f) EXPECT_TRUE(std::isnan(r.energy_global_m_s[f]));
}

TEST(FindPauses, RotationAboutVerticalLeavesEnergiesUnchanged) {
  const double rate = 30.0;
  auto fn = [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    const double a = static_cast<double>(m);
    return std::array<double, 3>{std::sin(t + a), 1.0 + 0.3 * std::cos(2 * t * a), 0.2 * t + 0.1 * a};
  };
  motion::RawMotion raw = make_raw(120, 6, rate, fn, {0, 1});
  const Result a = find_pauses(motion::prepare(raw));
  test::rotate_raw_about_y(raw, 1.1, 3.0, -2.0);
  const Result b = find_pauses(motion::prepare(raw));
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  for (std::size_t i = 0; i < a.candidates.size(); ++i) EXPECT_EQ(a.candidates[i].frame, b.candidates[i].frame);
  for (std::size_t f = 5; f < 115; ++f) {
    EXPECT_NEAR(a.energy_global_m_s[f], b.energy_global_m_s[f], 1e-9);
    EXPECT_NEAR(a.energy_local_m_s[f], b.energy_local_m_s[f], 1e-9);
  }
}

TEST(FindPauses, AbsoluteThreshold) {
  const double rate = 50.0;
  const auto clip = make_clip(200, 2, rate, [&](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate;
    const double x = t / 2 - std::sin(2 * std::numbers::pi * t) / (4 * std::numbers::pi);
    return std::array<double, 3>{x, static_cast<double>(m), 0.0};
  });
  Options o;
  o.threshold_mode = ThresholdMode::absolute;
  o.threshold_m_s = 1e-6;  // below any real minimum of the sampled energy except the stops
  const Result r = find_pauses(clip, o);
  EXPECT_EQ(r.threshold_global_m_s, 1e-6);
  o.threshold_m_s = 10.0;
  EXPECT_GE(find_pauses(clip, o).candidates.size(), r.candidates.size());
}

TEST(LocalMinima, EdgesPlateausAndNaN) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(local_minima({3, 2, 1, 2, 3}, 1, 10), (std::vector<std::size_t>{2}));
  EXPECT_EQ(local_minima({1, 2, 3, 2, 3}, 1, 10), (std::vector<std::size_t>{3}));  // edge 0 not confirmed
  EXPECT_EQ(local_minima({3, 1, 1, 1, 3}, 1, 10), (std::vector<std::size_t>{1}));  // first of a flat bottom
  EXPECT_EQ(local_minima({3, 2, 1, 2, 3}, 1, 0.5), (std::vector<std::size_t>{}));  // above threshold
  EXPECT_EQ(local_minima({3, nan, 1, 2, 3}, 1, 10), (std::vector<std::size_t>{}));
  EXPECT_EQ(local_minima({5, 4, 3, 2, 3, 4, 5}, 3, 10), (std::vector<std::size_t>{3}));
}

TEST(Quantile, KnownValues) {
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({1, std::numeric_limits<double>::quiet_NaN(), 3}, 1.0), 3.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

// Issue 23, item 5: arguments of the public API out of range. A quantile outside [0, 1] read
// outside the values; a half window of 2^63 overflowed 2h + 1 and wrote beyond the result.
TEST(PauseApi, OutOfRangeArgumentsAreRefusedOrFindNothing) {
  EXPECT_THROW((void)quantile({1, 2, 3}, 2.0), OptionError);
  EXPECT_THROW((void)quantile({1, 2, 3}, -0.5), OptionError);
  EXPECT_THROW((void)quantile({1, 2, 3}, std::nan("")), OptionError);
  const std::size_t huge = std::size_t{1} << 63;
  EXPECT_TRUE(local_minima({3, 2, 1, 2, 3}, huge, 10).empty());
  EXPECT_TRUE(local_minima({3, 2, 1, 2, 3}, 3, 10).empty()) << "2h + 1 = 7 > 5 values";
  const auto clip = make_clip(20, 2, 10.0, [](std::size_t f, std::size_t m) {
    return std::array<double, 3>{0.1 * static_cast<double>(f * (m + 1)), 1.0, 0.0};
  });
  for (const std::size_t h : {huge, std::size_t{10}, std::numeric_limits<std::size_t>::max()}) {
    const auto v = marker_velocities(clip, h);
    ASSERT_EQ(v.size(), 20u * 2 * 3);
    for (double x : v) EXPECT_TRUE(std::isnan(x)) << "no window of 2h + 1 frames fits in 20";
  }
  EXPECT_NEAR(marker_velocities(clip, 9)[9 * 6], 1.0, 1e-9) << "h = 9: frames 9 and 10 have a window";
}

// The relative threshold is the median of the energy where it is defined, not over every valid
// frame (docs/method.md): the frames within h of the ends have no energy and count for neither side.
TEST(FindPauses, TheThresholdIsTheMedianOfTheDefinedEnergy) {
  const auto clip = make_clip(60, 2, 20.0, [](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / 20.0;
    return std::array<double, 3>{std::sin(3.0 * t) * static_cast<double>(m + 1), 1.0, 0.2 * t * t};
  });
  const Result r = find_pauses(clip);
  std::vector<double> defined;
  for (double e : r.energy_global_m_s) {
    if (std::isfinite(e)) defined.push_back(e);
  }
  ASSERT_LT(defined.size(), clip.valid_frames()) << "some valid frames have no energy";
  std::sort(defined.begin(), defined.end());
  const std::size_t n = defined.size();
  const double median = n % 2 == 1 ? defined[n / 2] : 0.5 * (defined[n / 2 - 1] + defined[n / 2]);
  EXPECT_NEAR(r.threshold_global_m_s, median, 1e-12 * median);
}

TEST(PauseOptions, InvalidOptionsThrow) {
  auto bad = [](auto mutate, std::size_t markers = 2) {
    Options o;
    mutate(o);
    return [o, markers] { o.validate(markers); };
  };
  EXPECT_THROW(bad([](Options& o) { o.velocity_window_s = -0.1; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.velocity_window_s = std::nan(""); })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.threshold_quantile = 0.0; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.threshold_quantile = 1.5; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.threshold_m_s = 0.0; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.minimum_half_window_s = 2.0; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.weights = {1.0}; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.weights = {1.0, -1.0}; })(), OptionError);
  EXPECT_THROW(bad([](Options& o) { o.weights = {0.0, 0.0}; })(), OptionError);
  EXPECT_NO_THROW(bad([](Options&) {})());
}

TEST(FindPauses, TooShortClipWarnsInsteadOfFailing) {
  const auto clip = make_clip(3, 2, 25.0, [](std::size_t f, std::size_t m) {
    return std::array<double, 3>{static_cast<double>(f), static_cast<double>(m), 0.0};
  });
  const Result r = find_pauses(clip);
  EXPECT_TRUE(r.candidates.empty());
  EXPECT_FALSE(r.warnings.empty());
}

}  // namespace
}  // namespace keypose::pause
