// Audio input: decode WAV, FLAC, OGG and MP3 (libsndfile), mix to mono, resample (libsamplerate).
//
// Streaming: a Decoder yields mono blocks at the analysis rate, so a song is never held whole at
// full resolution unless the caller asks for it (read_mono()).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace keypose::audio {

/// Facts about an audio file, as stored.
struct FileInfo {
  std::string path;
  std::string format;        ///< e.g. "WAV (Microsoft)", "MPEG Layer 3"
  double rate_hz = 0.0;      ///< native sample rate
  int channels = 0;
  std::size_t frames = 0;    ///< samples per channel (may be an estimate for MP3)
  double duration_s = 0.0;
  /// Samples per channel dropped at the start: an MP3 (Layer III) whose first frame is no
  /// Xing/Info header, so that no one states the codec's delay, loses kMp3StandardDelayFrames
  /// (docs/beat.md, "Decoding"); 0 otherwise. `frames` and `duration_s` are without them.
  std::size_t delay_frames_dropped = 0;
};

/// The delay of an MP3 with no header stating it: LAME's encoder delay (576 samples) plus the
/// decoder's (529): 1105 samples, 25.06 ms at 44.1 kHz, at which its first sample plays late.
inline constexpr std::size_t kMp3StandardDelayFrames = 576 + 529;

/// Streams a file as mono float samples at `target_rate_hz` (0 = the file's own rate).
/// Channels are averaged. Throws InputError naming the file and what is wrong when it cannot be
/// opened or decoded (missing, not a regular file, not audio, an .mp3 with no MPEG audio frame).
class Decoder {
 public:
  explicit Decoder(const std::string& path, double target_rate_hz = 0.0,
                   std::size_t block_frames = 4096);
  ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;
  Decoder(Decoder&&) noexcept;
  Decoder& operator=(Decoder&&) noexcept;

  const FileInfo& info() const noexcept;
  double rate_hz() const noexcept;  ///< rate of the samples read() yields

  /// Fills `out` with up to out.size() mono samples; returns how many. 0 means the end.
  std::size_t read(std::span<float> out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A whole mono signal.
struct Signal {
  std::vector<float> samples;
  double rate_hz = 0.0;
  double duration_s() const noexcept {
    return rate_hz > 0 ? static_cast<double>(samples.size()) / rate_hz : 0.0;
  }
};

/// Decodes a whole file to mono at `target_rate_hz` (0 = native).
Signal read_mono(const std::string& path, double target_rate_hz = 0.0);

/// Reads the facts of a file without decoding it.
FileInfo probe(const std::string& path);

/// Writes a mono or interleaved multichannel signal as 16-bit PCM WAV (for the demo and tests),
/// to a temporary name renamed when complete.
void write_wav(const std::string& path, std::span<const float> interleaved, int channels,
               double rate_hz);

/// The song re-encoded as a constant-bitrate MP3 in memory (libsndfile with LAME), its rate and
/// channels kept: for a page that carries the song inside it (report.html). `compression` is
/// libsndfile's level, 0 (320 kbit/s) … 1 (32 kbit/s) at 32–48 kHz; lower rates keep less (at
/// 0.5: 160 kbit/s at 32–48 kHz, 80 at 16–24 kHz, 32 at 8–12 kHz; docs/report.md). std::nullopt when MP3 cannot hold the
/// song (more than two channels, a rate MP3 has not) — the caller keeps the original then.
/// Throws InputError naming the file when it cannot be read.
std::optional<std::string> encode_mp3(const std::string& path, double compression = 0.5);

}  // namespace keypose::audio
