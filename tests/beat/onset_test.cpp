#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/error.hpp"
#include "support/audio_signals.hpp"

namespace keypose::beat {
namespace {

constexpr double kRateHz = 22050.0;
/// One hop at the defaults, 256 / 22050 s = 11.6 ms: the time resolution of D, hence the
/// tolerance on where an onset shows in it.
constexpr double kHopS = 256.0 / 22050.0;

std::size_t argmax(const std::vector<float>& d) {
  return static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
}

std::vector<float> stream_onsets(const std::vector<float>& x, const OnsetOptions& options) {
  GotoOnset onset(options, kRateHz);
  std::vector<float> values;
  std::vector<float> hop(onset.hop_frames(), 0.0f);
  for (std::size_t i = 0; i < x.size(); i += hop.size()) {
    std::fill(hop.begin(), hop.end(), 0.0f);
    std::copy_n(x.begin() + static_cast<std::ptrdiff_t>(i), std::min(hop.size(), x.size() - i),
                hop.begin());
    float value = 0.0f;
    if (onset.push(hop, value)) values.push_back(value);
  }
  float value = 0.0f;
  if (onset.flush(value)) values.push_back(value);
  EXPECT_FALSE(onset.flush(value));  // flush gives the last value once
  return values;
}

TEST(OnsetTest, ZeroInputGivesZeroOnsets) {
  const std::vector<float> zeros(static_cast<std::size_t>(kRateHz), 0.0f);
  const std::vector<float> d = onset_function(zeros, kRateHz);
  // One value per hop, less the last half window that no complete window reaches.
  EXPECT_GE(d.size(), zeros.size() / 256 - 2);
  EXPECT_LE(d.size(), zeros.size() / 256 + 1);
  for (float v : d) ASSERT_EQ(v, 0.0f);
}

TEST(OnsetTest, ImpulsePeaksWithinOneHopOfIt) {
  // On the hop grid and between hops.
  for (const double click_s : {1.0, 1.0 + 0.25 * kHopS, 1.0 + 0.5 * kHopS, 1.0 + 0.8 * kHopS}) {
    std::vector<float> x(static_cast<std::size_t>(2.0 * kRateHz), 0.0f);
    x[static_cast<std::size_t>(std::lround(click_s * kRateHz))] = 1.0f;
    const std::vector<float> d = onset_function(x, kRateHz);
    const double peak_s = static_cast<double>(argmax(d)) * kHopS;  // onset[i] is at i · hop
    EXPECT_NEAR(peak_s, click_s, kHopS) << "impulse at " << click_s << " s";
    // Nothing before the window first reaches the impulse (window 1024 = 4 hops).
    for (std::size_t i = 0; static_cast<double>(i) * kHopS < click_s - 4 * kHopS; ++i) {
      ASSERT_EQ(d[i], 0.0f) << i;
    }
  }
}

TEST(OnsetTest, ClickPeaksWithinOneHopOfIt) {
  std::vector<float> x(static_cast<std::size_t>(2.0 * kRateHz), 0.0f);
  constexpr double kClickS = 0.7777;
  test::add_click(x, kClickS, kRateHz);
  const std::vector<float> d = onset_function(x, kRateHz);
  EXPECT_NEAR(static_cast<double>(argmax(d)) * kHopS, kClickS, kHopS);
}

TEST(OnsetTest, SteadySineHasNoOnsetAfterItsStart) {
  constexpr double kStartS = 0.5;
  const std::vector<float> x = test::sine(440.0, 3.0, kRateHz, 0.5, kStartS);
  const std::vector<float> d = onset_function(x, kRateHz);
  const std::size_t peak = argmax(d);
  const double offset_s = OnsetOptions{}.value_time_offset_s(kRateHz);  // value i at offset + i·hop
  EXPECT_NEAR(offset_s + static_cast<double>(peak) * kHopS, kStartS, kHopS);
  // Once the window (46 ms) has passed the start, the spectrum does not grow any more: D is
  // float rounding only. Measured: below 1.3e-5 of the onset peak. (The abrupt end at 3 s is a
  // broadband transient of its own, hence the last 0.1 s are left out.)
  constexpr float kSteadyFraction = 1e-3f;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double t = static_cast<double>(i) * kHopS;
    if (t > kStartS + 0.1 && t < 3.0 - 0.1) {
      ASSERT_LT(d[i], kSteadyFraction * d[peak]) << "value " << i;
    }
  }
  // And before it: silence.
  for (std::size_t i = 0; static_cast<double>(i) * kHopS < kStartS - 0.05; ++i) {
    ASSERT_EQ(d[i], 0.0f);
  }
}

TEST(OnsetTest, StreamingEqualsBatchExactly) {
  std::mt19937 rng(1234);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  std::vector<float> x = test::click_track(123.0, 0.1, 3.0, kRateHz);
  for (float& v : x) v += noise(rng);
  x.resize(x.size() - 77);  // not a whole number of hops
  OnsetOptions odd;         // a hop that does not divide the window, and hop = window
  odd.window_s = 512.0 / kRateHz;
  odd.hop_s = 300.0 / kRateHz;
  OnsetOptions whole;
  whole.window_s = 256.0 / kRateHz;
  whole.hop_s = 256.0 / kRateHz;
  OnsetOptions power;
  power.spectrum = Spectrum::power;
  for (const OnsetOptions& options : {OnsetOptions{}, odd, whole, power}) {
    const std::vector<float> batch = onset_function(x, kRateHz, options);
    const std::vector<float> streamed = stream_onsets(x, options);
    ASSERT_FALSE(batch.empty());
    EXPECT_EQ(streamed, batch) << "window " << options.window_frames(kRateHz) << " hop "
                               << options.hop_frames(kRateHz) << " " << to_string(options.spectrum);
  }
}

TEST(OnsetTest, StreamingRatesAndSizes) {
  OnsetOptions options;
  options.hop_s = 0.01;
  GotoOnset onset(options, 16000.0);
  EXPECT_EQ(onset.hop_frames(), 160u);
  EXPECT_EQ(onset.window_frames(), 1024u);  // 46 ms at 16 kHz = 743 samples: 1024 is nearer in ratio than 512
  EXPECT_DOUBLE_EQ(onset.value_rate_hz(), 100.0);
  float value = 0.0f;
  EXPECT_FALSE(onset.flush(value));  // nothing pushed: no value
  // The defaults at 22 050 Hz are the paper-era 1024 / 256; at 44 100 Hz the same durations.
  const OnsetOptions defaults;
  EXPECT_EQ(defaults.window_frames(22050.0), 1024u);
  EXPECT_EQ(defaults.hop_frames(22050.0), 256u);
  EXPECT_EQ(defaults.window_frames(44100.0), 2048u);
  EXPECT_EQ(defaults.hop_frames(44100.0), 512u);
  EXPECT_EQ(defaults.hop_frames(48000.0), 557u);
  // Log bands: the lowest bands are single bins, 12 per octave above; up to 11 kHz.
  const GotoOnset bands(defaults, 22050.0);
  EXPECT_GT(bands.bands(), 60u);
  EXPECT_LT(bands.bands(), 110u);
  OnsetOptions power;
  power.spectrum = Spectrum::power;
  EXPECT_EQ(GotoOnset(power, 22050.0).bands(), 513u);
}

TEST(OnsetTest, OtherInputRatesAreAnalysedNativelyOrResampled) {
  // The same click at 44.1 kHz (analysed at 44.1 kHz with a 2048 window and a 512 hop, or
  // resampled to 22.05 kHz) and at 22.05 kHz shows at the same time.
  std::vector<float> a(static_cast<std::size_t>(2.0 * 44100), 0.0f);
  std::vector<float> b(static_cast<std::size_t>(2.0 * kRateHz), 0.0f);
  test::add_click(a, 1.2345, 44100);
  test::add_click(b, 1.2345, kRateHz);
  OnsetOptions resample;
  resample.analysis_rate_hz = kRateHz;
  const std::vector<float> db = onset_function(b, kRateHz);
  for (const OnsetOptions& options : {OnsetOptions{}, resample}) {
    const std::vector<float> da = onset_function(a, 44100, options);
    EXPECT_NEAR(static_cast<double>(da.size()), static_cast<double>(db.size()), 1.0);
    EXPECT_NEAR(static_cast<double>(argmax(da)) * kHopS, static_cast<double>(argmax(db)) * kHopS,
                kHopS);
  }
}

TEST(OnsetTest, InvalidOptionsThrowOptionErrorNamingTheOption) {
  const auto expect_option_error = [](const OnsetOptions& o, const std::string& name) {
    try {
      o.validate();
      ADD_FAILURE() << name << ": no OptionError";
    } catch (const OptionError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
    EXPECT_THROW((GotoOnset{o, kRateHz}), OptionError);
  };
  EXPECT_NO_THROW(OnsetOptions{}.validate());
  OnsetOptions o;
  for (double bad : {3999.0, 192001.0, -1.0, std::nan("")}) {
    o.analysis_rate_hz = bad;
    expect_option_error(o, "analysis_rate_hz");
  }
  o = {};
  for (double bad : {0.004, 0.6, std::nan("")}) {
    o.window_s = bad;
    expect_option_error(o, "window_s");
  }
  o = {};
  for (double bad : {0.0005, 0.05, std::nan("")}) {  // 0.05 s: longer than the 46 ms window
    o.hop_s = bad;
    expect_option_error(o, "hop_s");
  }
  o = {};
  o.log_gain = 0.0;
  expect_option_error(o, "log_gain");
  o = {};
  o.bands_per_octave = 0.5;
  expect_option_error(o, "bands_per_octave");
  o = {};
  o.min_hz = 5.0;
  expect_option_error(o, "min_hz");
  o.min_hz = 12000.0;  // above max_hz
  expect_option_error(o, "min_hz");
  o = {};
  o.hop_s = o.window_s;
  EXPECT_NO_THROW(o.validate());
  // A rate GotoOnset cannot analyse directly.
  EXPECT_THROW((GotoOnset{OnsetOptions{}, 1000.0}), OptionError);
}

TEST(OnsetTest, BadSampleRateIsAnInputError) {
  const std::vector<float> x(1000, 0.0f);
  EXPECT_THROW((void)onset_function(x, 0.0), InputError);
  EXPECT_THROW((void)onset_function(x, -44100.0), InputError);
  EXPECT_THROW((void)onset_function(x, std::nan("")), InputError);
}

TEST(OnsetTest, EmptyAndTinyInputsGiveNoValues) {
  EXPECT_TRUE(onset_function({}, kRateHz).empty());
  const std::vector<float> tiny(100, 0.5f);  // shorter than half a window
  EXPECT_TRUE(onset_function(tiny, kRateHz).empty());
}

}  // namespace
}  // namespace keypose::beat
