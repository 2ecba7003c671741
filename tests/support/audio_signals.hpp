// Test signals made in code (no binary files committed) and a libsndfile writer for them.
#pragma once

#include <sndfile.h>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace keypose::test {

/// Writes interleaved float samples with libsndfile in `format` (e.g. SF_FORMAT_WAV |
/// SF_FORMAT_PCM_16). Throws std::runtime_error when libsndfile refuses (e.g. no encoder).
inline void write_sound(const std::filesystem::path& path, std::span<const float> interleaved,
                        int channels, int rate_hz, int format) {
  SF_INFO info{};
  info.samplerate = rate_hz;
  info.channels = channels;
  info.format = format;
  SNDFILE* file = sf_open(path.c_str(), SFM_WRITE, &info);
  if (file == nullptr) {
    throw std::runtime_error(path.string() + ": cannot write: " + sf_strerror(nullptr));
  }
  const auto frames =
      static_cast<sf_count_t>(interleaved.size() / static_cast<std::size_t>(channels));
  const sf_count_t written = sf_writef_float(file, interleaved.data(), frames);
  sf_close(file);
  if (written != frames) throw std::runtime_error(path.string() + ": short write");
}

/// Writes interleaved 16-bit integers as 16-bit PCM WAV: decoding them must give exactly s / 32768.
inline void write_pcm16_wav(const std::filesystem::path& path, std::span<const short> interleaved,
                            int channels, int rate_hz) {
  SF_INFO info{};
  info.samplerate = rate_hz;
  info.channels = channels;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
  SNDFILE* file = sf_open(path.c_str(), SFM_WRITE, &info);
  if (file == nullptr) {
    throw std::runtime_error(path.string() + ": cannot write: " + sf_strerror(nullptr));
  }
  const auto frames =
      static_cast<sf_count_t>(interleaved.size() / static_cast<std::size_t>(channels));
  const sf_count_t written = sf_writef_short(file, interleaved.data(), frames);
  sf_close(file);
  if (written != frames) throw std::runtime_error(path.string() + ": short write");
}

/// `duration_s` of a sine of `frequency_hz` and `amplitude`, starting at `start_s` (silence
/// before).
inline std::vector<float> sine(double frequency_hz, double duration_s, double rate_hz,
                               double amplitude = 0.5, double start_s = 0.0) {
  std::vector<float> x(static_cast<std::size_t>(std::lround(duration_s * rate_hz)), 0.0f);
  const auto first = static_cast<std::size_t>(std::lround(start_s * rate_hz));
  for (std::size_t i = first; i < x.size(); ++i) {
    const double t = static_cast<double>(i - first) / rate_hz;
    x[i] = static_cast<float>(amplitude * std::sin(2.0 * std::numbers::pi * frequency_hz * t));
  }
  return x;
}

/// Length of one metronome click: a 1 kHz tone decaying with a 5 ms time constant.
constexpr double kClickLength_s = 0.030;

/// Adds a click starting at `time_s` to `x`.
inline void add_click(std::vector<float>& x, double time_s, double rate_hz,
                      double amplitude = 0.5) {
  const auto first = static_cast<std::size_t>(std::lround(time_s * rate_hz));
  const auto length = static_cast<std::size_t>(kClickLength_s * rate_hz);
  for (std::size_t i = first; i < x.size() && i < first + length; ++i) {
    const double t = static_cast<double>(i - first) / rate_hz;
    x[i] += static_cast<float>(amplitude * std::sin(2.0 * std::numbers::pi * 1000.0 * t) *
                               std::exp(-t / 0.005));
  }
}

/// Adds a 40 ms burst of white noise (seeded, decaying with a 10 ms time constant) at `time_s`.
inline void add_noise_burst(std::vector<float>& x, double time_s, double rate_hz, double amplitude,
                            unsigned seed = 7) {
  unsigned state = seed * 2654435761u + static_cast<unsigned>(time_s * 1000.0);
  const auto first = static_cast<std::size_t>(std::lround(time_s * rate_hz));
  const auto length = static_cast<std::size_t>(0.040 * rate_hz);
  for (std::size_t i = first; i < x.size() && i < first + length; ++i) {
    state = state * 1664525u + 1013904223u;  // LCG: deterministic and header-only
    const double u = static_cast<double>(state >> 8) / static_cast<double>(1u << 24) * 2.0 - 1.0;
    const double t = static_cast<double>(i - first) / rate_hz;
    x[i] += static_cast<float>(amplitude * u * std::exp(-t / 0.010));
  }
}

/// Clicks at first_s + k · 60 / bpm over `duration_s`; their times are returned in `times_s`.
inline std::vector<float> click_track(double bpm, double first_s, double duration_s, double rate_hz,
                                      std::vector<double>* times_s = nullptr) {
  std::vector<float> x(static_cast<std::size_t>(std::lround(duration_s * rate_hz)), 0.0f);
  for (std::size_t k = 0;; ++k) {
    const double t = first_s + static_cast<double>(k) * 60.0 / bpm;
    if (t + kClickLength_s > duration_s) break;
    add_click(x, t, rate_hz);
    if (times_s != nullptr) times_s->push_back(t);
  }
  return x;
}

/// Frequency of a steady sine from its upward zero crossings (linearly interpolated).
inline double zero_crossing_frequency_hz(std::span<const float> x, double rate_hz) {
  double first = -1.0;
  double last = -1.0;
  std::size_t crossings = 0;
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (x[i - 1] < 0.0f && x[i] >= 0.0f) {
      const double t = (static_cast<double>(i - 1) +
                        static_cast<double>(-x[i - 1]) / static_cast<double>(x[i] - x[i - 1])) /
                       rate_hz;
      if (crossings == 0) first = t;
      last = t;
      ++crossings;
    }
  }
  return crossings < 2 ? 0.0 : static_cast<double>(crossings - 1) / (last - first);
}

}  // namespace keypose::test
