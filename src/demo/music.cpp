#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <numbers>

#include "demo/music_internal.hpp"
#include "demo/random_internal.hpp"

namespace keypose::demo::detail {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// ---- Mix levels (linear, before peak normalisation) ---------------------------------------------
constexpr double kKickLevel = 1.0;
constexpr double kSnareLevel = 0.55;
constexpr double kHatLevel = 0.20;
constexpr double kClickLevel = 0.40;
constexpr double kBassLevel = 0.30;
constexpr double kChordLevel = 0.065;  // per note and voice; 3 notes × 2 voices per chord
constexpr double kHatVelocityJitter = 0.12;
constexpr double kOffBeatHatVelocity = 0.6;
constexpr double kFadeOutS = 0.6;

/// Am – F – C – G: chord notes (MIDI) voiced around middle C with smooth voice leading, and the
/// bass root of each bar.
constexpr std::array<std::array<int, 3>, 4> kChords = {
    {{57, 60, 64}, {57, 60, 65}, {55, 60, 64}, {55, 59, 62}}};
constexpr std::array<int, 4> kBassRoots = {45, 41, 48, 43};
/// Bass line within a bar, semitones above the root: root, fifth, octave, fifth.
constexpr std::array<int, kBeatsPerBar> kBassLine = {0, 7, 12, 7};
/// Detuning of the two chord voices, cents (a gentle chorus, spread left and right).
constexpr double kChordDetuneCents = 5.0;

double midi_hz(double note) { return 440.0 * std::pow(2.0, (note - 69.0) / 12.0); }

/// Length of the raised-cosine fade that ends every drum sound: cutting a decaying tail off
/// abruptly would leave a click (a broadband onset) where no beat is.
constexpr double kEndFadeS = 0.01;

/// Gain of sample i of an event of `length` samples: 1, then a raised-cosine fade to 0 over the
/// last kEndFadeS.
double end_fade(std::size_t i, std::size_t length, double rate_hz) {
  const double left_s = static_cast<double>(length - i) / rate_hz;
  if (left_s >= kEndFadeS) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * left_s / kEndFadeS));
}

struct Pan {
  double left;
  double right;
};

/// Constant-power pan, p ∈ [−1 (left), 1 (right)].
Pan pan(double p) {
  const double a = (p + 1.0) * 0.25 * std::numbers::pi;
  return {std::cos(a), std::sin(a)};
}

class Stereo {
 public:
  Stereo(std::size_t frames, double rate_hz)
      : left_(frames, 0.0f), right_(frames, 0.0f), rate_hz_(rate_hz) {}

  double rate_hz() const noexcept { return rate_hz_; }
  std::size_t frames() const noexcept { return left_.size(); }
  /// Sample index of song time t (to the nearest sample; negative before the song starts).
  std::int64_t sample_of(double t_s) const noexcept {
    return static_cast<std::int64_t>(std::llround(t_s * rate_hz_));
  }
  /// Adds to sample n0 + i; samples outside the song are dropped (an event that starts before
  /// the song keeps its tail).
  void add(std::int64_t n0, std::size_t i, double value, const Pan& p) noexcept {
    const std::int64_t n = n0 + static_cast<std::int64_t>(i);
    if (n < 0 || static_cast<std::size_t>(n) >= left_.size()) return;
    left_[static_cast<std::size_t>(n)] += static_cast<float>(value * p.left);
    right_[static_cast<std::size_t>(n)] += static_cast<float>(value * p.right);
  }
  std::vector<float>& left() noexcept { return left_; }
  std::vector<float>& right() noexcept { return right_; }

 private:
  std::vector<float> left_;
  std::vector<float> right_;
  double rate_hz_;
};

/// Second-order filter section (the usual bilinear-transform designs, Butterworth Q = 1/√2).
class Biquad {
 public:
  static Biquad high_pass(double cutoff_hz, double rate_hz) { return {cutoff_hz, rate_hz, true}; }
  static Biquad low_pass(double cutoff_hz, double rate_hz) { return {cutoff_hz, rate_hz, false}; }

  double operator()(double x) noexcept {
    const double y = b0_ * x + b1_ * x1_ + b2_ * x2_ - a1_ * y1_ - a2_ * y2_;
    x2_ = x1_;
    x1_ = x;
    y2_ = y1_;
    y1_ = y;
    return y;
  }

 private:
  Biquad(double cutoff_hz, double rate_hz, bool high) {
    const double w0 = kTwoPi * cutoff_hz / rate_hz;
    const double alpha = std::sin(w0) / std::numbers::sqrt2;  // sin(w0) / (2Q)
    const double c = std::cos(w0);
    const double a0 = 1.0 + alpha;
    b0_ = (high ? 1.0 + c : 1.0 - c) / 2.0 / a0;
    b1_ = (high ? -(1.0 + c) : 1.0 - c) / a0;
    b2_ = b0_;
    a1_ = -2.0 * c / a0;
    a2_ = (1.0 - alpha) / a0;
  }

  double b0_, b1_, b2_, a1_, a2_;
  double x1_ = 0.0, x2_ = 0.0, y1_ = 0.0, y2_ = 0.0;
};

/// One period of a tone built from harmonics (amplitudes of partials 1, 2, 3 …), peak 1.
class Wavetable {
 public:
  explicit Wavetable(std::initializer_list<double> harmonics) : table_(kSize + 1) {
    double peak = 0.0;
    for (std::size_t i = 0; i < kSize; ++i) {
      const double x = kTwoPi * static_cast<double>(i) / static_cast<double>(kSize);
      double v = 0.0;
      double h = 1.0;
      for (double a : harmonics) {
        v += a * std::sin(h * x);
        h += 1.0;
      }
      table_[i] = v;
      peak = std::max(peak, std::abs(v));
    }
    for (double& v : table_) v /= peak;
    table_[kSize] = table_[0];
  }
  /// Value at phase ∈ [0, 1), linearly interpolated.
  double at(double phase) const noexcept {
    const double f = phase * static_cast<double>(kSize);
    const auto i = std::min(static_cast<std::size_t>(f), kSize - 1);
    const double w = f - static_cast<double>(i);
    return table_[i] + w * (table_[i + 1] - table_[i]);
  }

 private:
  static constexpr std::size_t kSize = 4096;
  std::vector<double> table_;
};

/// Kick: a sine swept from ≈150 Hz down to 45 Hz with an exponential decay, plus a short noise
/// click for the beater.
void add_kick(Stereo& out, double onset_s, double velocity, Random& rng) {
  const double sr = out.rate_hz();
  const std::int64_t n0 = out.sample_of(onset_s);
  const auto length = static_cast<std::size_t>(1.0 * sr);  // the body has decayed by 43 dB
  const Pan centre = pan(0.0);
  double phase = 0.0;
  for (std::size_t i = 0; i < length; ++i) {
    const double t = static_cast<double>(i) / sr;
    const double f = 45.0 + 105.0 * std::exp(-t / 0.04);
    const double body = std::sin(phase) * (1.0 - std::exp(-t / 0.0005)) * std::exp(-t / 0.20);
    const double click = 0.25 * (2.0 * rng.uniform() - 1.0) * std::exp(-t / 0.0015);
    out.add(n0, i, kKickLevel * velocity * (body + click) * end_fade(i, length, sr), centre);
    phase += kTwoPi * f / sr;
  }
}

/// Snare: a band-passed noise burst (the wires, 1.2–5 kHz: a real snare's noise falls off above
/// that, which leaves the hi-hat's band clear) plus two damped tones (the drum head).
void add_snare(Stereo& out, double onset_s, Random& rng) {
  const double sr = out.rate_hz();
  const std::int64_t n0 = out.sample_of(onset_s);
  const auto length = static_cast<std::size_t>(0.35 * sr);
  const Pan p = pan(0.05);
  Biquad wires_hp = Biquad::high_pass(std::min(1200.0, 0.15 * sr), sr);
  Biquad wires_lp = Biquad::low_pass(std::min(5000.0, 0.4 * sr), sr);
  for (std::size_t i = 0; i < length; ++i) {
    const double t = static_cast<double>(i) / sr;
    const double attack = 1.0 - std::exp(-t / 0.0005);
    const double head = (std::sin(kTwoPi * 185.0 * t) + 0.6 * std::sin(kTwoPi * 330.0 * t)) * 0.45 *
                        std::exp(-t / 0.05);
    const double noise = 0.8 * wires_lp(wires_hp(2.0 * rng.uniform() - 1.0)) * std::exp(-t / 0.085);
    out.add(n0, i, kSnareLevel * attack * (head + noise) * end_fade(i, length, sr), p);
  }
}

/// Closed hi-hat: white noise through two high-pass sections, a very short decay.
void add_hat(Stereo& out, double onset_s, double velocity, Random& rng) {
  const double sr = out.rate_hz();
  const std::int64_t n0 = out.sample_of(onset_s);
  const auto length = static_cast<std::size_t>(0.09 * sr);
  const Pan p = pan(0.35);
  const double cutoff = std::min(7500.0, 0.42 * sr);
  Biquad hp1 = Biquad::high_pass(cutoff, sr);
  Biquad hp2 = Biquad::high_pass(cutoff, sr);
  for (std::size_t i = 0; i < length; ++i) {
    const double t = static_cast<double>(i) / sr;
    const double env =
        (1.0 - std::exp(-t / 0.0002)) * std::exp(-t / 0.02) * end_fade(i, length, sr);
    out.add(n0, i, kHatLevel * velocity * env * hp2(hp1(2.0 * rng.uniform() - 1.0)), p);
  }
}

/// Count-in click: a short, high, damped sine (higher on beat 1).
void add_click(Stereo& out, double onset_s, bool accent) {
  const double sr = out.rate_hz();
  const std::int64_t n0 = out.sample_of(onset_s);
  const auto length = static_cast<std::size_t>(0.06 * sr);
  const double f = std::min(accent ? 2000.0 : 1500.0, 0.4 * sr);
  const Pan p = pan(-0.2);
  for (std::size_t i = 0; i < length; ++i) {
    const double t = static_cast<double>(i) / sr;
    const double env =
        (1.0 - std::exp(-t / 0.0003)) * std::exp(-t / 0.012) * end_fade(i, length, sr);
    out.add(n0, i, kClickLevel * (accent ? 1.0 : 0.7) * env * std::sin(kTwoPi * f * t), p);
  }
}

struct ToneShape {
  double attack_s;   ///< raised-cosine rise
  double decay_s;    ///< exponential decay time constant while the note sounds
  double release_s;  ///< raised-cosine fall after the note's length
};

/// A pitched note from a wavetable: soft attack, decay, release after `length_s`.
void add_tone(Stereo& out, const Wavetable& wave, double onset_s, double length_s, double freq_hz,
              double level, const Pan& p, const ToneShape& shape) {
  const double sr = out.rate_hz();
  const std::int64_t n0 = out.sample_of(onset_s);
  const auto total = static_cast<std::size_t>((length_s + shape.release_s) * sr);
  const double step = freq_hz / sr;
  const double decay_per_sample = std::exp(-1.0 / (shape.decay_s * sr));
  double phase = 0.0;
  double decay = 1.0;
  for (std::size_t i = 0; i < total; ++i) {
    const double t = static_cast<double>(i) / sr;
    double env = decay;
    if (t < shape.attack_s) env *= 0.5 * (1.0 - std::cos(std::numbers::pi * t / shape.attack_s));
    if (t > length_s) {
      env *= 0.5 *
             (1.0 + std::cos(std::numbers::pi * std::min(1.0, (t - length_s) / shape.release_s)));
    }
    out.add(n0, i, level * env * wave.at(phase), p);
    phase += step;
    phase -= std::floor(phase);
    decay *= decay_per_sample;
  }
}

}  // namespace

std::vector<float> render_song(double tempo_bpm, double duration_s, double rate_hz,
                               std::uint64_t seed, const SongStyle& style) {
  assert(tempo_bpm > 0.0 && duration_s > 0.0 && rate_hz > 0.0);
  assert(style.beats_per_bar == 3 || style.beats_per_bar == 4);
  assert(style.time_scale > 0.0);
  const double song_s = std::max(1.0, style.time_shift_s + style.time_scale * duration_s);
  const auto frames = static_cast<std::size_t>(std::ceil(song_s * rate_hz));
  Stereo out(frames, rate_hz);
  Random rng(seed);
  // Times on the song's clock.
  const double beat_s = style.time_scale * 60.0 / tempo_bpm;
  const auto at = [&](double dance_s) { return style.time_shift_s + style.time_scale * dance_s; };
  const long per_bar = style.beats_per_bar;

  const Wavetable bass_wave({1.0, 0.55, 0.32, 0.20, 0.12, 0.07});
  const Wavetable chord_wave({1.0, 0.40, 0.22, 0.12, 0.06});
  const ToneShape bass_shape{0.008, 0.6, 0.04};
  const ToneShape chord_shape{0.06, 4.0, 0.15};
  const Pan centre = pan(0.0);
  const Pan chord_left = pan(-0.6);
  const Pan chord_right = pan(0.6);
  const double detune = std::pow(2.0, kChordDetuneCents / 1200.0);

  for (long k = 0;; ++k) {
    const double t = at(static_cast<double>(k) * 60.0 / tempo_bpm);
    if (t >= song_s) break;
    if (t + beat_s < 0.0) continue;  // before the song starts (a negative shift)
    const long bar = k / per_bar;
    const long beat_in_bar = k % per_bar;
    const bool count_in = bar < kCountInBars;
    if (per_bar == 4) {
      if (beat_in_bar == 0 || beat_in_bar == 2) add_kick(out, t, beat_in_bar == 0 ? 1.0 : 0.85, rng);
    } else if (beat_in_bar == 0) {
      add_kick(out, t, 1.0, rng);
    }
    if (count_in) {
      add_click(out, t, beat_in_bar == 0);
      continue;
    }
    const bool backbeat = per_bar == 4 ? (beat_in_bar == 1 || beat_in_bar == 3) : beat_in_bar != 0;
    if (backbeat) add_snare(out, t, rng);
    add_hat(out, t, 1.0 + kHatVelocityJitter * rng.uniform(-1.0, 1.0), rng);
    const double off = t + 0.5 * beat_s;
    if (style.eighth_accents) {
      // The off-beat as loud as the beat: kick, snare and hat on every eighth note.
      if (per_bar != 4 || (beat_in_bar != 0 && beat_in_bar != 2)) add_kick(out, t, 0.85, rng);
      if (!backbeat) add_snare(out, t, rng);
      add_kick(out, off, 0.85, rng);
      add_snare(out, off, rng);
      add_hat(out, off, 1.0 + kHatVelocityJitter * rng.uniform(-1.0, 1.0), rng);
    } else {
      add_hat(out, off, kOffBeatHatVelocity * (1.0 + kHatVelocityJitter * rng.uniform(-1.0, 1.0)),
              rng);
    }
    const auto chord = static_cast<std::size_t>((bar - kCountInBars) % 4);
    const int bass_note = kBassRoots[chord] + kBassLine[static_cast<std::size_t>(beat_in_bar)];
    add_tone(out, bass_wave, t, 0.85 * beat_s, midi_hz(bass_note), kBassLevel, centre, bass_shape);
    if (beat_in_bar == 0) {
      const double bar_s = static_cast<double>(per_bar) * beat_s;
      for (int note : kChords[chord]) {
        const double f = midi_hz(note);
        add_tone(out, chord_wave, t, bar_s, f / detune, kChordLevel, chord_left, chord_shape);
        add_tone(out, chord_wave, t, bar_s, f * detune, kChordLevel, chord_right, chord_shape);
      }
    }
  }

  // Fade out, then normalise the peak.
  const auto fade = std::min(frames, static_cast<std::size_t>(kFadeOutS * rate_hz));
  for (std::size_t i = 0; i < fade; ++i) {
    const double w =
        0.5 *
        (1.0 - std::cos(std::numbers::pi * static_cast<double>(i) / static_cast<double>(fade)));
    const std::size_t n = frames - 1 - i;
    out.left()[n] *= static_cast<float>(w);
    out.right()[n] *= static_cast<float>(w);
  }
  float peak = 0.0f;
  for (std::size_t n = 0; n < frames; ++n) {
    peak = std::max({peak, std::abs(out.left()[n]), std::abs(out.right()[n])});
  }
  const double gain = peak > 0.0f ? std::pow(10.0, kSongPeakDbfs / 20.0) / peak : 1.0;
  std::vector<float> interleaved(frames * kSongChannels);
  for (std::size_t n = 0; n < frames; ++n) {
    interleaved[2 * n] = static_cast<float>(out.left()[n] * gain);
    interleaved[2 * n + 1] = static_cast<float>(out.right()[n] * gain);
  }
  return interleaved;
}

}  // namespace keypose::demo::detail
