// Music rhythm (paper section 2.2, eq. 4 and the text after it; Goto's onset method).
//
//   p(t,f)  spectral power of hop t, bin f
//   p'      = max(p(t−1,f), p(t−1,f±1))
//   d(t,f)  = max(p(t,f), p(t+1,f)) − p'   if min(p(t,f), p(t+1,f)) ≥ p',  else 0
//   D(t)    = Σ_f d(t,f)                                           (GotoOnset)
//   period  = argmax of the autocorrelation of D within the tempo range
//   phase   = argmax of the cross-correlation of D with a pulse train of that period
//   beats   = phase + k · period                                   (track_beats)
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace keypose::beat {

/// Options of the onset function.
struct OnsetOptions {
  double analysis_rate_hz = 22050.0;  ///< audio is resampled to this rate; range [4000, 96000]
  std::size_t window_frames = 1024;   ///< FFT length (Hann window); power of two, [64, 16384]
  std::size_t hop_frames = 256;       ///< hop between spectra; [16, window_frames]
  void validate() const;
  double hop_s() const noexcept { return static_cast<double>(hop_frames) / analysis_rate_hz; }
};

/// Streaming Goto onset function: allocates in its constructor, then turns each hop of samples
/// into onset values without allocating. D(t) needs p(t+1), so each value comes one hop late.
class GotoOnset {
 public:
  explicit GotoOnset(const OnsetOptions& options);
  ~GotoOnset();
  GotoOnset(const GotoOnset&) = delete;
  GotoOnset& operator=(const GotoOnset&) = delete;

  /// Pushes exactly hop_frames() samples; returns true and sets `value` to D(t−1) once a value
  /// is complete.
  bool push(std::span<const float> hop, float& value);
  /// Call once at the end of the signal; returns true and sets `value` to the last D, if any.
  bool flush(float& value);

  std::size_t hop_frames() const noexcept;
  double value_rate_hz() const noexcept;  ///< onset values per second

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Options of the beat tracker.
struct TrackOptions {
  OnsetOptions onset;
  double min_bpm = 60.0;   ///< tempo range searched; (0, max_bpm)
  double max_bpm = 180.0;  ///< (min_bpm, 400]
  void validate() const;
};

/// Beats of a song.
struct BeatResult {
  double tempo_bpm = 0.0;
  double period_s = 0.0;
  double phase_s = 0.0;          ///< time of the first beat
  std::vector<double> beats_s;   ///< audio time, seconds, ascending, within the signal
  /// Confidence in [0, 1]: how much the pulse train stands out of the onset function.
  double confidence = 0.0;
  std::vector<float> onset;      ///< D(t), one value per hop
  double onset_rate_hz = 0.0;    ///< values of `onset` per second; onset[i] is at i / rate
  double duration_s = 0.0;       ///< length of the analysed signal
  std::vector<std::string> warnings;
};

/// Onset function of a whole mono signal at any rate (resampled to the analysis rate).
std::vector<float> onset_function(std::span<const float> mono, double rate_hz,
                                  const OnsetOptions& options = {});

/// Tempo and beats from an onset function (period by autocorrelation, phase by pulse train).
BeatResult track_onsets(std::vector<float> onset, double onset_rate_hz,
                        const TrackOptions& options = {});

/// Beat tracking of a mono signal.
BeatResult track_signal(std::span<const float> mono, double rate_hz,
                        const TrackOptions& options = {});

/// Beat tracking of an audio file, decoded and analysed in blocks (streaming).
BeatResult track_file(const std::string& path, const TrackOptions& options = {});

}  // namespace keypose::beat
