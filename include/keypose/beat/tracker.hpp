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

/// What p(t,f) of eq. 4 is computed from.
enum class Spectrum {
  /// Log-compressed magnitudes in log-spaced bands: p(t,b) = log(1 + log_gain · Σ_k w_bk |X_k|)
  /// with triangular bands of 1/bands_per_octave octave (default; docs/beat.md, "Onset").
  log_bands,
  /// Power of every FFT bin, p(t,f) = |X_f|²: the paper's literal "spectral power".
  power,
};
const char* to_string(Spectrum spectrum) noexcept;

/// Options of the onset function.
struct OnsetOptions {
  /// Rate the audio is analysed at. 0 (default) = the file's own rate, halved by half-band
  /// filters while half of it stays at least 2 · max_hz (44.1 kHz → 22.05 kHz, 96 kHz → 24 kHz),
  /// with window and hop scaled to keep their durations; otherwise 4000–192000 Hz, reached by a
  /// band-limited resampler first.
  double analysis_rate_hz = 0.0;
  /// Window length; the FFT length is the power of two nearest window_s · rate (at least 64).
  /// Default 1024 samples at 22 050 Hz (46 ms). Range [0.005, 0.5] s.
  double window_s = 1024.0 / 22050.0;
  /// Hop between spectra: round(hop_s · rate) samples. Default 256 samples at 22 050 Hz
  /// (11.6 ms). Range [0.001, window_s].
  double hop_s = 256.0 / 22050.0;
  Spectrum spectrum = Spectrum::log_bands;
  double log_gain = 100.0;         ///< log_bands: compression gain; (0, 1e9]
  double bands_per_octave = 12.0;  ///< log_bands: band resolution; [1, 48]
  double min_hz = 30.0;            ///< log_bands: lowest band centre; [10, max_hz)
  double max_hz = 11000.0;         ///< log_bands: highest band edge (capped at Nyquist)
  friend bool operator==(const OnsetOptions&, const OnsetOptions&) = default;
  void validate() const;
  /// How many 2:1 half-band stages a signal at `signal_rate_hz` goes through (0 when
  /// analysis_rate_hz is set).
  std::size_t halvings(double signal_rate_hz) const noexcept;
  /// The analysis rate for a signal at `signal_rate_hz`.
  double rate_for(double signal_rate_hz) const noexcept {
    return analysis_rate_hz > 0.0 ? analysis_rate_hz
                                  : signal_rate_hz / static_cast<double>(std::size_t{1} << halvings(signal_rate_hz));
  }
  std::size_t window_frames(double rate_hz) const noexcept;
  std::size_t hop_frames(double rate_hz) const noexcept;
  /// Onset values per second at `rate_hz`.
  double value_rate_hz(double rate_hz) const noexcept {
    return rate_hz / static_cast<double>(hop_frames(rate_hz));
  }
  /// Onset value i stands for time value_time_offset_s + i / value_rate_hz: 0 for the power
  /// spectrum, half a hop for log bands, whose compression lifts the first, faint edge of an
  /// onset (docs/beat.md, "Time stamps").
  double value_time_offset_s(double rate_hz) const noexcept {
    return spectrum == Spectrum::log_bands ? 0.5 / value_rate_hz(rate_hz) : 0.0;
  }
};

/// Streaming Goto onset function: allocates in its constructor, then turns each hop of samples
/// into onset values without allocating. D(t) needs p(t+1), so each value comes one hop late.
class GotoOnset {
 public:
  /// `rate_hz`: the rate of the samples that will be pushed (the analysis rate).
  GotoOnset(const OnsetOptions& options, double rate_hz);
  ~GotoOnset();
  GotoOnset(const GotoOnset&) = delete;
  GotoOnset& operator=(const GotoOnset&) = delete;

  /// Pushes exactly hop_frames() samples; returns true and sets `value` to D(t−1) once a value
  /// is complete.
  bool push(std::span<const float> hop, float& value);
  /// Call once at the end of the signal; returns true and sets `value` to the last D, if any.
  bool flush(float& value);

  std::size_t hop_frames() const noexcept;
  std::size_t window_frames() const noexcept;
  std::size_t bands() const noexcept;     ///< number of f (bins or bands) D sums over
  double value_rate_hz() const noexcept;  ///< onset values per second
  /// Value i stands for time time_offset_s() + i / value_rate_hz() of the pushed signal
  /// (OnsetOptions::value_time_offset_s).
  double time_offset_s() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How the tempo is modelled.
enum class TempoMode {
  dynamic,   ///< the tempo may drift along the song (default)
  constant,  ///< one tempo and one phase for the whole song: the paper's literal method
};
const char* to_string(TempoMode mode) noexcept;

/// Options of the beat tracker.
struct TrackOptions {
  OnsetOptions onset;
  /// Tempo range searched, beats per minute: (0, max_bpm). The default range is wide (40–250):
  /// in dynamic mode the tempo prior chooses the metrical level, not the range.
  double min_bpm = 40.0;
  double max_bpm = 250.0;  ///< (min_bpm, 400]
  /// Expected tempo; 0 = none. When set, tempi near it are preferred (a prior, not a constraint);
  /// must lie inside [min_bpm, max_bpm].
  double tempo_hint_bpm = 0.0;
  TempoMode mode = TempoMode::dynamic;
  /// track_file only: decode (and resample) on a thread of its own while this thread computes
  /// the onset function, so that the two overlap on a second core. False: both on the calling
  /// thread, one core — a batch item, whose `--jobs N` means N cores. The beats are the same
  /// either way.
  bool decode_thread = true;
  friend bool operator==(const TrackOptions&, const TrackOptions&) = default;
  void validate() const;
};

/// The local tempo at a time.
struct TempoPoint {
  double time_s = 0.0;
  double bpm = 0.0;
};

/// Beats of a song.
struct BeatResult {
  double tempo_bpm = 0.0;
  double period_s = 0.0;
  double phase_s = 0.0;          ///< time of the first beat
  std::vector<double> beats_s;   ///< audio time, seconds, ascending, within the signal
  std::vector<TempoPoint> tempo_curve;  ///< local tempo along the song (one point per beat)
  std::vector<double> downbeats_s;      ///< first beats of bars, when found (may be empty)
  int beats_per_bar = 0;                ///< with downbeats: the metre found (0 = unknown)
  /// Confidence in [0, 1]: how much the pulse train stands out of the onset function.
  double confidence = 0.0;
  std::vector<float> onset;      ///< D(t), one value per hop
  double onset_rate_hz = 0.0;    ///< values of `onset` per second
  double onset_start_s = 0.0;    ///< onset[i] is at onset_start_s + i / onset_rate_hz
  double duration_s = 0.0;       ///< length of the analysed signal
  std::vector<std::string> warnings;
};

/// Onset function of a whole mono signal at any rate (resampled to the analysis rate).
std::vector<float> onset_function(std::span<const float> mono, double rate_hz,
                                  const OnsetOptions& options = {});

/// Tempo and beats from an onset function whose value i stands for time onset_start_s + i / rate.
BeatResult track_onsets(std::vector<float> onset, double onset_rate_hz,
                        const TrackOptions& options = {}, double onset_start_s = 0.0);

/// Beat tracking of a mono signal. Throws InputError naming the first sample that is NaN or
/// infinite.
BeatResult track_signal(std::span<const float> mono, double rate_hz,
                        const TrackOptions& options = {});

/// Beat tracking of an audio file, decoded and analysed in blocks (streaming).
BeatResult track_file(const std::string& path, const TrackOptions& options = {});

}  // namespace keypose::beat
