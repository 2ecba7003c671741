// keypose::audio::write_wav — 16-bit PCM WAV through libsndfile, written to a temporary sibling
// and renamed into place when complete (STYLE.md, Errors: a failed run leaves no half a file).
#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "core/atomic_file_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"

namespace keypose::audio {

namespace {

namespace fs = std::filesystem;

/// Largest sample rate accepted: WAV stores the rate as a 32-bit integer, and nothing real goes
/// beyond 768 kHz.
constexpr double kMaxWavRateHz = 768000.0;
/// Largest channel count accepted (WAVE_FORMAT_EXTENSIBLE names at most 18 speaker positions;
/// libsndfile itself allows more, but nothing in keypose writes more than two).
constexpr int kMaxWavChannels = 64;
/// Frames converted and handed to libsndfile at a time.
constexpr std::size_t kBlockFrames = 4096;

/// Full scale of 16-bit PCM. A sample x ∈ [−1, 1] maps to round(x · 32767) (computed in double,
/// so that no float rounding moves a sample by one step), +1 and −1 symmetric (−32768 is never
/// written).
constexpr double kPcm16FullScale = 32767.0;

/// Clips to [−1, 1] (NaN → 0, a silent sample) and converts to 16-bit PCM.
std::int16_t to_pcm16(float x) noexcept {
  if (std::isnan(x)) return 0;
  const double clipped = std::clamp(static_cast<double>(x), -1.0, 1.0);
  return static_cast<std::int16_t>(std::lround(clipped * kPcm16FullScale));
}

/// Closes a libsndfile handle on every path out of write_wav.
class SndFile {
 public:
  SndFile(const fs::path& path, SF_INFO& info) : file_(sf_open(path.c_str(), SFM_WRITE, &info)) {}
  ~SndFile() {
    if (file_ != nullptr) sf_close(file_);
  }
  SndFile(const SndFile&) = delete;
  SndFile& operator=(const SndFile&) = delete;

  SNDFILE* get() const noexcept { return file_; }
  /// Closes now and reports whether libsndfile flushed everything (0 = success).
  int close() noexcept {
    const int rc = file_ != nullptr ? sf_close(file_) : 0;
    file_ = nullptr;
    return rc;
  }

 private:
  SNDFILE* file_;
};

void remove_quietly(const fs::path& p) noexcept {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

void write_wav(const std::string& path, std::span<const float> interleaved, int channels,
               double rate_hz) {
  if (channels < 1 || channels > kMaxWavChannels) {
    throw OptionError("channels: must be in [1, " + std::to_string(kMaxWavChannels) + "], got " +
                      std::to_string(channels) + " (writing " + path + ")");
  }
  if (!(rate_hz >= 1.0 && rate_hz <= kMaxWavRateHz) || rate_hz != std::round(rate_hz)) {
    throw OptionError("rate_hz: must be a whole number of hertz in [1, 768000], got " +
                      std::to_string(rate_hz) + " (writing " + path + ")");
  }
  const auto ch = static_cast<std::size_t>(channels);
  if (interleaved.size() % ch != 0) {
    throw OptionError("interleaved: holds " + std::to_string(interleaved.size()) +
                      " samples, not a multiple of channels = " + std::to_string(channels) +
                      " (writing " + path + ")");
  }

  const fs::path target(path);
  const fs::path tmp = detail::temporary_sibling(target);
  SF_INFO info{};
  info.samplerate = static_cast<int>(rate_hz);
  info.channels = channels;
  info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;

  {
    SndFile file(tmp, info);
    if (file.get() == nullptr) {
      // sf_strerror(nullptr) reports why the last sf_open failed.
      const std::string why = sf_strerror(nullptr);
      remove_quietly(tmp);
      throw InputError(path + ": cannot create WAV file: " + why);
    }
    std::vector<std::int16_t> block(kBlockFrames * ch);
    const std::size_t frames = interleaved.size() / ch;
    for (std::size_t start = 0; start < frames; start += kBlockFrames) {
      const std::size_t n = std::min(kBlockFrames, frames - start);
      const float* in = interleaved.data() + start * ch;
      for (std::size_t i = 0; i < n * ch; ++i) block[i] = to_pcm16(in[i]);
      const auto written = sf_writef_short(file.get(), block.data(), static_cast<sf_count_t>(n));
      if (written != static_cast<sf_count_t>(n)) {
        const std::string why = sf_strerror(file.get());
        file.close();
        remove_quietly(tmp);
        throw InputError(path + ": write failed after " + std::to_string(start) +
                         " frames: " + why);
      }
    }
    if (file.close() != 0) {
      remove_quietly(tmp);
      throw InputError(path + ": closing the WAV file failed (disk full?)");
    }
  }

  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    remove_quietly(tmp);
    throw InputError(path + ": cannot rename the finished file into place: " + ec.message());
  }
}

}  // namespace keypose::audio
