// The sync stage (docs/method.md, "One clock for motion and music"): circular statistics, the
// energy lock, the estimate of offset and drift, and when it is applied.
#include "keypose/sync/sync.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "keypose/error.hpp"
#include "support/synthetic.hpp"
#include "sync/grid_internal.hpp"

namespace keypose::sync {
namespace {

using ::testing::HasSubstr;

constexpr double kTwoPi = 2.0 * std::numbers::pi;
/// Sums of a few hundred cosines and sines: rounding well below this.
constexpr double kRoundingTolerance = 1e-12;

std::vector<double> grid(double period_s, std::size_t n, double first_s = 0.0) {
  std::vector<double> b;
  for (std::size_t k = 0; k < n; ++k) b.push_back(first_s + period_s * static_cast<double>(k));
  return b;
}

// ---- circular statistics -----------------------------------------------------------------------

TEST(Circular, RayleighPOfKnownCases) {
  EXPECT_EQ(rayleigh_p(1.0, 1.0), 1.0);      // fewer than 2: no test
  EXPECT_NEAR(rayleigh_p(100.0, 0.0), 1.0, 1e-12);
  // Against the series of Greenwood & Durand (Mardia & Jupp 2000, eq. 6.3.6), an independent
  // approximation of the same p: exp(−Z) (1 + (2Z − Z²)/(4n) − (24Z − 132Z² + 76Z³ − 9Z⁴)/(288n²)),
  // Z = n R².
  for (double n : {50.0, 200.0, 1000.0}) {
    for (double z : {2.0, 5.0, 9.0}) {
      const double r = std::sqrt(z / n);
      const double series = std::exp(-z) * (1.0 + (2.0 * z - z * z) / (4.0 * n) -
                                            (24.0 * z - 132.0 * z * z + 76.0 * z * z * z -
                                             9.0 * z * z * z * z) / (288.0 * n * n));
      EXPECT_NEAR(rayleigh_p(n, r) / series, 1.0, 0.01) << n << " " << z;
    }
  }
  // Zar's formula itself at n = 10, R = 0.5: exp(√(1 + 40 + 4(100 − 25)) − 21).
  EXPECT_NEAR(rayleigh_p(10.0, 0.5), std::exp(std::sqrt(341.0) - 21.0), 1e-15);
  // Monotone: more phases or a larger R give a smaller p.
  EXPECT_LT(rayleigh_p(40.0, 0.3), rayleigh_p(20.0, 0.3));
  EXPECT_LT(rayleigh_p(20.0, 0.5), rayleigh_p(20.0, 0.3));
  EXPECT_EQ(rayleigh_p(20.0, NAN), 1.0);
}

TEST(Circular, PhaseStatsOfKnownPhases) {
  const PhaseStats same = phase_stats(std::vector<double>(10, 0.1), 10);
  EXPECT_NEAR(same.resultant_length, 1.0, kRoundingTolerance);
  EXPECT_NEAR(same.mean_phase, 0.1, kRoundingTolerance);
  EXPECT_NEAR(same.mean_phase_se, 0.0, 1e-7);
  EXPECT_EQ(same.histogram[6], 10u);  // [0.1, 0.2)
  // Opposite phases cancel; phases are taken modulo 1.
  const PhaseStats opposite = phase_stats(std::vector<double>{0.25, -0.25, 1.25, 0.75}, 4);
  EXPECT_NEAR(opposite.resultant_length, 0.0, kRoundingTolerance);
  EXPECT_EQ(opposite.n, 4u);
  // Mean direction across the ±½ seam: 0.45 and −0.45 average to ½ (i.e. −½).
  const PhaseStats seam = phase_stats(std::vector<double>{0.45, -0.45}, 2);
  EXPECT_NEAR(std::abs(seam.mean_phase), 0.5, kRoundingTolerance);
  EXPECT_NEAR(seam.resultant_length, std::cos(kTwoPi * 0.05), kRoundingTolerance);
  // NaN is left out; no phases: n = 0, NaN standard error.
  const PhaseStats none = phase_stats(std::vector<double>{NAN}, 5);
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.mean_phase_se));
  EXPECT_THROW(phase_stats(std::vector<double>{0.0}, 0), OptionError);
}

TEST(Circular, StandardErrorMatchesTheSpreadOfMeans) {
  // von Mises-like phases of concentration ≈ 4 around 0.2: the SE formula predicts the spread of
  // the mean over repeated samples.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.08);
  std::vector<double> means;
  double se = 0.0;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> p;
    for (int i = 0; i < 50; ++i) p.push_back(0.2 + noise(rng));
    const PhaseStats s = phase_stats(p, 1);
    means.push_back(s.mean_phase);
    se += s.mean_phase_se / 400.0;
  }
  double m = 0.0, v = 0.0;
  for (double x : means) m += x / 400.0;
  for (double x : means) v += (x - m) * (x - m) / 399.0;
  EXPECT_NEAR(std::sqrt(v) / se, 1.0, 0.12);
  EXPECT_NEAR(m, 0.2, 0.01);
}

TEST(Grid, IndexAndTimeAreInverse) {
  const std::vector<double> b = {1.0, 1.5, 2.5, 3.0};
  const detail::Grid g(b);
  std::size_t cursor = 0;
  EXPECT_TRUE(std::isnan(g.index(0.99, cursor)));
  EXPECT_TRUE(std::isnan(g.index(3.0, cursor)));  // the last beat closes the grid
  EXPECT_DOUBLE_EQ(g.index(1.25, cursor), 0.5);
  EXPECT_DOUBLE_EQ(g.index(2.0, cursor), 1.5);
  EXPECT_DOUBLE_EQ(g.index(1.0, cursor), 0.0);  // backwards: the cursor restarts
  for (double u : {0.0, 0.5, 1.25, 2.9}) {
    std::size_t c = 0;
    EXPECT_NEAR(g.index(g.time_of(u), c), u, 1e-12);
  }
  EXPECT_DOUBLE_EQ(g.time_of(-1.0), 0.5);  // beyond the ends at the first and last period
  EXPECT_DOUBLE_EQ(g.time_of(4.0), 3.5);
  // Many beats: the jump (bisection) after a few steps finds the same interval.
  const std::vector<double> many = grid(0.5, 1000);
  const detail::Grid gm(many);
  std::size_t c = 0;
  EXPECT_DOUBLE_EQ(gm.index(0.75, c), 1.5);
  EXPECT_DOUBLE_EQ(gm.index(400.25, c), 800.5);
}

// ---- the energy lock and the pauses' phases -----------------------------------------------------

/// A motion at `rate` whose energy peaks `peak_phase` into every cycle of `cycle_s`, with pauses
/// (energy minima) half a cycle from the peaks, plus seeded noise.
MotionSignal periodic(double rate, double duration_s, double cycle_s, double peak_phase,
                      double noise = 0.0, std::uint64_t seed = 1) {
  MotionSignal m;
  m.rate_hz = rate;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const auto n = static_cast<std::size_t>(duration_s * rate) + 1;
  for (std::size_t f = 0; f < n; ++f) {
    const double t = static_cast<double>(f) / rate;
    m.energy.push_back(1.0 + std::cos(kTwoPi * (t / cycle_s - peak_phase)) + noise * gauss(rng));
  }
  for (double t = (peak_phase + 0.5) * cycle_s; t < duration_s; t += cycle_s) m.candidates_s.push_back(t);
  return m;
}

TEST(EnergyLock, APeriodicMotionLocksToItsCycleAndNotToOthers) {
  const std::vector<double> beats = grid(0.5, 130);
  // One energy peak every 3 beats, 0.2 into the bar.
  const MotionSignal m = periodic(25.0, 60.0, 1.5, 0.2, 0.3);
  const Measure s = measure(m, beats, Alignment{0.0, 1.0});
  EXPECT_EQ(s.bar.beats_per_cycle, 3);
  EXPECT_GT(s.bar.lock, 0.95);
  EXPECT_LT(s.bar.p_value, 1e-10);
  EXPECT_NEAR(s.bar.peak_phase, 0.2, 0.01);
  EXPECT_LT(s.beat.lock, 0.2);  // the beat sees a third of the cycle: no consistent phase
  EXPECT_GT(s.bars[0].p_value, 1e-3);  // 2 beats: nor there
  EXPECT_GE(s.bar.cycles, 38u);
  EXPECT_FALSE(s.windows.empty());
  for (const Window& w : s.windows) EXPECT_GT(w.bar.lock, 0.9) << w.start_s;
}

TEST(EnergyLock, NoiseDoesNotLock) {
  const std::vector<double> beats = grid(0.5, 130);
  MotionSignal m = periodic(25.0, 60.0, 1.5, 0.0, 0.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (double& x : m.energy) x = 1.0 + gauss(rng);
  const Measure s = measure(m, beats, Alignment{0.0, 1.0});
  EXPECT_GT(s.beat.p_value, 0.01);
  for (const Lock& l : s.bars) EXPECT_GT(l.p_value, 0.01) << l.beats_per_cycle;
}

TEST(EnergyLock, ConstantOrMissingEnergyHasNoCycles) {
  const std::vector<double> beats = grid(0.5, 130);
  MotionSignal m = periodic(25.0, 60.0, 1.5, 0.0);
  for (double& x : m.energy) x = 2.0;
  Measure s = measure(m, beats, Alignment{0.0, 1.0});
  EXPECT_EQ(s.beat.lock, 0.0);
  EXPECT_EQ(s.beat.p_value, 1.0);
  for (double& x : m.energy) x = NAN;
  s = measure(m, beats, Alignment{0.0, 1.0});
  EXPECT_EQ(s.beat.cycles, 0u);
  EXPECT_EQ(s.bar.p_value, 1.0);
  // No beats, one beat: nothing to measure, and no crash.
  s = measure(m, std::vector<double>{}, Alignment{0.0, 1.0});
  EXPECT_EQ(s.beat.cycles, 0u);
  s = measure(m, std::vector<double>{1.0}, Alignment{0.0, 1.0});
  EXPECT_EQ(s.pauses_beat.n, 0u);
}

TEST(PausePhases, TheDancersLagIsTheMeanPhaseTimesThePeriod) {
  const std::vector<double> beats = grid(0.5, 130);
  MotionSignal m = periodic(25.0, 60.0, 0.5, 0.0);
  m.candidates_s.clear();
  for (double t = 0.04; t < 60.0; t += 0.5) m.candidates_s.push_back(t);  // 40 ms late
  const Measure s = measure(m, beats, Alignment{0.0, 1.0});
  EXPECT_NEAR(s.lag_s, 0.04, 1e-9);
  EXPECT_NEAR(s.pauses_beat.resultant_length, 1.0, kRoundingTolerance);
  EXPECT_LT(s.pauses_beat.rayleigh_p, 1e-40);
  // A shift of the song moves the measured lag by the same amount.
  const Measure later = measure(m, beats, Alignment{0.01, 1.0});
  EXPECT_NEAR(later.lag_s, 0.05, 1e-9);
}

// ---- the estimate --------------------------------------------------------------------------------

/// Pauses on every beat of a song whose beats are `beats` (song time), recorded on a motion
/// clock where song time s is at motion time (s − offset) · ratio, with timing noise.
MotionSignal dancer_on(const std::vector<double>& beats, double offset, double ratio, double rate,
                       double duration_s, double jitter_s, std::uint64_t seed) {
  MotionSignal m;
  m.rate_hz = rate;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, jitter_s);
  m.energy.assign(static_cast<std::size_t>(duration_s * rate) + 1, 1.0);
  for (double b : beats) {
    const double t = (b - offset) * ratio + gauss(rng);
    if (t >= 0.0 && t <= duration_s) m.candidates_s.push_back(t);
  }
  std::sort(m.candidates_s.begin(), m.candidates_s.end());
  for (std::size_t f = 0; f < m.energy.size(); ++f) {
    const double t = static_cast<double>(f) / rate;
    // The energy dips at each pause.
    for (double c : m.candidates_s) {
      if (std::abs(t - c) < 0.2) m.energy[f] -= 0.8 * std::cos(std::numbers::pi * (t - c) / 0.4);
    }
  }
  return m;
}

TEST(Estimate, RecoversAnOffsetAndADriftFromThePauses) {
  const std::vector<double> beats = grid(60.0 / 116.0, 160, 0.3);
  struct Case {
    double offset_error_s, ratio;
  };
  for (const Case c : {Case{0.23, 1.0}, Case{0.23, 1.0 / 1.008}, Case{-0.1, 1.0 / 0.985}, Case{0.0, 1.0}}) {
    SCOPED_TRACE(::testing::Message() << c.offset_error_s << " " << c.ratio);
    const double true_offset = 2.0 + c.offset_error_s;
    const MotionSignal m = dancer_on(beats, true_offset, c.ratio, 25.0, 64.0, 0.012, 5);
    Options o;
    const Estimate e = estimate(m, beats, Alignment{2.0, 1.0}, o);
    EXPECT_EQ(e.basis, "pauses");
    EXPECT_NEAR(e.alignment.offset_s, true_offset, 0.01);
    EXPECT_NEAR(e.alignment.rate_ratio, c.ratio, 2e-4);
    EXPECT_LT(e.p_value, 1e-20);
    EXPECT_FALSE(e.offset_at_bound);
    EXPECT_FALSE(e.drift_at_bound);
    EXPECT_GT(e.offset_se_s, 0.0);
    EXPECT_LT(e.offset_se_s, 0.01);
    EXPECT_GT(e.rate_ratio_se, 0.0);
    EXPECT_LT(e.rate_ratio_se, 3e-4);
    EXPECT_GE(e.statistic, e.statistic_given);
  }
}

TEST(Estimate, RandomPausesGiveNoEstimate) {
  const std::vector<double> beats = grid(0.5, 150);
  MotionSignal m = periodic(25.0, 70.0, 0.5, 0.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 70.0);
  m.candidates_s.clear();
  for (int i = 0; i < 100; ++i) m.candidates_s.push_back(u(rng));
  std::sort(m.candidates_s.begin(), m.candidates_s.end());
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (double& x : m.energy) x = 1.0 + gauss(rng);
  const Estimate e = estimate(m, beats, Alignment{0.0, 1.0}, Options{});
  EXPECT_EQ(e.basis, "none");
  EXPECT_EQ(e.alignment, (Alignment{0.0, 1.0}));
}

TEST(Estimate, AnOffsetBeyondTheSearchEndsOnItsBoundAndSaysSo) {
  const std::vector<double> beats = grid(0.5, 160);
  const MotionSignal m = dancer_on(beats, 1.2, 1.0, 25.0, 60.0, 0.01, 2);
  Options o;
  o.search_s = 0.1;
  const Estimate e = estimate(m, beats, Alignment{1.0, 1.0}, o);
  ASSERT_EQ(e.basis, "pauses");
  EXPECT_TRUE(e.offset_at_bound);
  EXPECT_NEAR(e.alignment.offset_s, 1.1, 1e-12);
  // Without drift search (max_drift 0) the offset alone is estimated.
  o.search_s = 0.0;
  o.max_drift = 0.0;
  const Estimate f = estimate(m, beats, Alignment{1.0, 1.0}, o);
  EXPECT_EQ(f.alignment.rate_ratio, 1.0);
  EXPECT_NEAR(f.alignment.offset_s, 1.2, 0.01);
}

TEST(Estimate, ADriftOutsideTheSearchEndsOnItsBound) {
  const std::vector<double> beats = grid(0.5, 200);
  const MotionSignal m = dancer_on(beats, 1.0, 1.0 / 1.06, 25.0, 80.0, 0.005, 4);
  const Estimate e = estimate(m, beats, Alignment{1.0, 1.0}, Options{});
  // A 6 % drift is outside ±3 %: no estimate, or one that says it hit the bound.
  EXPECT_TRUE(e.basis == "none" || e.drift_at_bound) << e.basis << " " << e.alignment.rate_ratio;
}

TEST(Estimate, TheEnergyGivesTheDriftWhenThePausesDoNot) {
  // A bar-locked motion (one energy cycle per 3 beats) on a clock 1 % fast, with pauses at
  // random phases.
  const std::vector<double> beats = grid(0.69, 150);
  MotionSignal m = periodic(25.0, 90.0, 3 * 0.69 * 0.99, 0.3, 0.2);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 90.0);
  m.candidates_s.clear();
  for (int i = 0; i < 120; ++i) m.candidates_s.push_back(u(rng));
  std::sort(m.candidates_s.begin(), m.candidates_s.end());
  const Estimate e = estimate(m, beats, Alignment{0.0, 1.0}, Options{});
  ASSERT_EQ(e.basis, "energy");
  EXPECT_EQ(e.beats_per_cycle, 3);
  EXPECT_NEAR(e.alignment.rate_ratio, 0.99, 1e-3);
  EXPECT_EQ(e.alignment.offset_s, 0.0);  // a lock cannot tell the offset
  EXPECT_GT(e.statistic, e.statistic_given);
}

TEST(Options, InvalidValuesNameTheOptionAndItsRange) {
  const auto message = [](Options o) {
    try {
      o.validate();
    } catch (const OptionError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Options o;
  EXPECT_NO_THROW(o.validate());
  o.search_s = -1.0;
  EXPECT_THAT(message(o), HasSubstr("--sync-search-s: must be in [0, 60]"));
  o = Options{};
  o.search_s = NAN;
  EXPECT_THAT(message(o), HasSubstr("--sync-search-s"));
  o = Options{};
  o.max_drift = 0.2;
  EXPECT_THAT(message(o), HasSubstr("--sync-max-drift: must be in [0, 0.1]"));
  o = Options{};
  o.window_s = 1.0;
  EXPECT_THAT(message(o), HasSubstr("window_s: must be in [4, 600]"));
  o = Options{};
  o.keypose_window_s = 0.0;
  EXPECT_THAT(message(o), HasSubstr("keypose_window_s"));
  EXPECT_EQ(parse_mode("auto"), Mode::automatic);
  EXPECT_EQ(parse_mode("off"), Mode::off);
  EXPECT_THROW(parse_mode("on"), OptionError);
}

}  // namespace
}  // namespace keypose::sync

namespace keypose::sync {
namespace {

TEST(MotionSignal, AFastCaptureIsScannedAtAboutTwentyFiveHertz) {
  // 100 Hz: blocks of 4 frames; a block with an undefined frame is undefined.
  const motion::Clip clip = test::make_clip(41, 1, 100.0, [](std::size_t f, std::size_t) {
    return std::array<double, 3>{0.01 * static_cast<double>(f * f), 0.0, 0.0};
  });
  pause::Result p;
  p.energy_global_m_s.assign(41, 1.0);
  p.energy_local_m_s.assign(41, 0.0);
  for (std::size_t f = 0; f < 41; ++f) p.energy_local_m_s[f] = static_cast<double>(f);
  p.energy_global_m_s[9] = NAN;
  p.candidates = {pause::Candidate{7, 0.07, pause::Source::global, 0.0, 0.0}};
  const MotionSignal m = motion_signal(clip, p);
  EXPECT_DOUBLE_EQ(m.rate_hz, 25.0);
  ASSERT_EQ(m.energy.size(), 10u);
  EXPECT_DOUBLE_EQ(m.energy[0], 1.0 + 1.5);  // frames 0–3
  EXPECT_TRUE(std::isnan(m.energy[2]));      // frames 8–11 hold the undefined frame 9
  EXPECT_DOUBLE_EQ(m.energy[9], 1.0 + 37.5);
  EXPECT_EQ(m.candidates_s, (std::vector<double>{0.07}));  // times stay exact
  // At 25 Hz (or a little below, a dance folder's span clock) every frame is kept.
  const motion::Clip slow = test::make_clip(41, 1, 24.8, [](std::size_t f, std::size_t) {
    return std::array<double, 3>{0.01 * static_cast<double>(f * f), 0.0, 0.0};
  });
  const MotionSignal s = motion_signal(slow, p);
  EXPECT_DOUBLE_EQ(s.rate_hz, 24.8);
  EXPECT_EQ(s.energy.size(), 41u);
}

TEST(Grid, TwoBeatsAtOneTimeHaveNoPhaseBetweenThem) {
  const std::vector<double> b = {1.0, 1.5, 1.5, 2.0};
  const detail::Grid g(b);
  std::size_t c = 0;
  EXPECT_DOUBLE_EQ(g.index(1.25, c), 0.5);
  EXPECT_DOUBLE_EQ(g.index(1.75, c), 2.5);
}

}  // namespace
}  // namespace keypose::sync
