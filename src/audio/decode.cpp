// Decoder: libsndfile reads blocks of interleaved frames, which are averaged to mono and, when the
// target rate differs from the file's, converted by the streaming resampler.
#include "core/text_internal.hpp"
#include "keypose/audio/decode.hpp"

#include <sndfile.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "audio/resampler_internal.hpp"
#include "core/simd_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::audio {

namespace {

// The mean of the channels of each of `frames` interleaved frames (stereo, the usual case, in a
// loop of its own that vectorises; the same sums in the same order either way).
KEYPOSE_HOT_LOOP void mix_to_mono(const float* interleaved, std::size_t frames, std::size_t channels,
                                  float* mono) {
  if (channels == 1) {
    std::copy_n(interleaved, frames, mono);
    return;
  }
  const float scale = 1.0f / static_cast<float>(channels);
  if (channels == 2) {
    for (std::size_t i = 0; i < frames; ++i) {
      mono[i] = (0.0f + interleaved[2 * i] + interleaved[2 * i + 1]) * scale;
    }
    return;
  }
  for (std::size_t i = 0; i < frames; ++i) {
    const float* frame = interleaved + i * channels;
    float sum = 0.0f;
    for (std::size_t c = 0; c < channels; ++c) sum += frame[c];
    mono[i] = sum * scale;
  }
}

}  // namespace

namespace {

constexpr std::size_t kMaxBlockFrames = std::size_t{1} << 20;
constexpr double kMinTargetRateHz = 1000.0;
constexpr double kMaxTargetRateHz = 768000.0;


[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": cannot decode audio: " + what);
}

// "WAV (Microsoft), Signed 16 bit PCM": libsndfile's names of the container and the encoding.
std::string format_name(int format) {
  SF_FORMAT_INFO major{};
  major.format = format & SF_FORMAT_TYPEMASK;
  SF_FORMAT_INFO sub{};
  sub.format = format & SF_FORMAT_SUBMASK;
  std::string name;
  if (sf_command(nullptr, SFC_GET_FORMAT_INFO, &major, sizeof major) == 0 && major.name) {
    name = major.name;
  }
  if (sf_command(nullptr, SFC_GET_FORMAT_INFO, &sub, sizeof sub) == 0 && sub.name) {
    name += name.empty() ? sub.name : std::string(", ") + sub.name;
  }
  return name.empty() ? "unknown" : name;
}

// An open libsndfile handle, closed on destruction.
class SoundFile {
 public:
  explicit SoundFile(const std::string& path) : path_(path) {
    SF_INFO sf_info{};
    file_ = sf_open(path.c_str(), SFM_READ, &sf_info);
    if (file_ == nullptr) fail(path, sf_strerror(nullptr));
    if (sf_info.channels < 1) {
      sf_close(file_);
      fail(path, "the file declares " + std::to_string(sf_info.channels) + " channels");
    }
    if (sf_info.samplerate < 1) {
      sf_close(file_);
      fail(path,
           "the file declares a sample rate of " + std::to_string(sf_info.samplerate) + " Hz");
    }
    info_.path = path;
    info_.format = format_name(sf_info.format);
    info_.rate_hz = static_cast<double>(sf_info.samplerate);
    info_.channels = sf_info.channels;
    info_.frames = sf_info.frames > 0 ? static_cast<std::size_t>(sf_info.frames) : 0;
    info_.duration_s = static_cast<double>(info_.frames) / info_.rate_hz;
  }
  ~SoundFile() {
    if (file_ != nullptr) sf_close(file_);
  }
  SoundFile(const SoundFile&) = delete;
  SoundFile& operator=(const SoundFile&) = delete;

  const FileInfo& info() const noexcept { return info_; }

  /// Reads up to `frames` interleaved frames into `out`; returns how many (0 at the end).
  std::size_t read(float* out, std::size_t frames) {
    const sf_count_t got = sf_readf_float(file_, out, static_cast<sf_count_t>(frames));
    if (got < static_cast<sf_count_t>(frames)) {
      // A short read is the end of the file, unless libsndfile reports an error.
      if (const int error = sf_error(file_); error != SF_ERR_NO_ERROR) {
        fail(path_, sf_strerror(file_));
      }
    }
    return got > 0 ? static_cast<std::size_t>(got) : 0;
  }

 private:
  std::string path_;
  SNDFILE* file_ = nullptr;
  FileInfo info_;
};

}  // namespace

struct Decoder::Impl {
  SoundFile file;
  double out_rate_hz;
  std::size_t block_frames;
  std::vector<float> interleaved;  // block_frames × channels
  std::vector<float> mono;         // block_frames, averaged channels at the native rate
  std::size_t mono_pos = 0;
  std::size_t mono_len = 0;
  bool input_done = false;
  std::optional<detail::Resampler> resampler;  // only when the rates differ
  std::vector<float> resampled;
  std::size_t resampled_pos = 0;
  std::size_t resampled_len = 0;
  bool finished = false;

  Impl(const std::string& path, double target_rate_hz, std::size_t block)
      : file(path), out_rate_hz(target_rate_hz), block_frames(block) {
    const FileInfo& info = file.info();
    if (out_rate_hz == 0.0) out_rate_hz = info.rate_hz;
    interleaved.resize(block_frames * static_cast<std::size_t>(info.channels));
    mono.resize(block_frames);
    if (out_rate_hz != info.rate_hz) {
      if (!detail::Resampler::supports(info.rate_hz, out_rate_hz)) {
        fail(path, "cannot resample from " + keypose::detail::to_text(info.rate_hz) + " Hz to " +
                       keypose::detail::to_text(out_rate_hz) + " Hz");
      }
      resampler.emplace(info.rate_hz, out_rate_hz);
      // Room for one block of input converted at the ratio, plus the converter's margin.
      resampled.resize(static_cast<std::size_t>(
                           std::ceil(static_cast<double>(block_frames) * resampler->ratio())) +
                       64);
    }
  }

  // Reads the next block of the file into `mono`; false at the end of the file.
  bool fill_mono() {
    if (input_done) return false;
    const std::size_t channels = static_cast<std::size_t>(file.info().channels);
    const std::size_t got = file.read(interleaved.data(), block_frames);
    if (got == 0) {
      input_done = true;
      return false;
    }
    mix_to_mono(interleaved.data(), got, channels, mono.data());
    mono_pos = 0;
    mono_len = got;
    return true;
  }

  // Converts the next stretch into `resampled`; false when the stream is exhausted.
  bool fill_resampled() {
    while (!finished) {
      if (mono_pos == mono_len) fill_mono();
      const bool end = input_done && mono_pos == mono_len;
      const detail::Resampler::Step step = resampler->process(
          std::span<const float>(mono.data() + mono_pos, mono_len - mono_pos), resampled, end);
      mono_pos += step.used;
      resampled_pos = 0;
      resampled_len = step.generated;
      if (step.generated > 0) return true;
      if (end) finished = true;
    }
    return false;
  }

  std::size_t read(std::span<float> out) {
    std::size_t n = 0;
    while (n < out.size()) {
      const float* src = nullptr;
      std::size_t available = 0;
      if (resampler) {
        if (resampled_pos == resampled_len && !fill_resampled()) break;
        src = resampled.data() + resampled_pos;
        available = resampled_len - resampled_pos;
      } else {
        if (mono_pos == mono_len && !fill_mono()) break;
        src = mono.data() + mono_pos;
        available = mono_len - mono_pos;
      }
      const std::size_t take = std::min(available, out.size() - n);
      std::copy_n(src, take, out.begin() + static_cast<std::ptrdiff_t>(n));
      n += take;
      if (resampler) {
        resampled_pos += take;
      } else {
        mono_pos += take;
      }
    }
    return n;
  }
};

Decoder::Decoder(const std::string& path, double target_rate_hz, std::size_t block_frames) {
  if (!(target_rate_hz == 0.0 ||
        (target_rate_hz >= kMinTargetRateHz && target_rate_hz <= kMaxTargetRateHz))) {
    throw OptionError("target_rate_hz: must be 0 (the file's rate) or in [" +
                      keypose::detail::to_text(kMinTargetRateHz) + ", " + keypose::detail::to_text(kMaxTargetRateHz) + "] Hz, got " +
                      keypose::detail::to_text(target_rate_hz));
  }
  if (block_frames < 1 || block_frames > kMaxBlockFrames) {
    throw OptionError("block_frames: must be in [1, " + std::to_string(kMaxBlockFrames) +
                      "], got " + std::to_string(block_frames));
  }
  impl_ = std::make_unique<Impl>(path, target_rate_hz, block_frames);
}

Decoder::~Decoder() = default;
Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;

const FileInfo& Decoder::info() const noexcept { return impl_->file.info(); }

double Decoder::rate_hz() const noexcept { return impl_->out_rate_hz; }

std::size_t Decoder::read(std::span<float> out) { return impl_->read(out); }

Signal read_mono(const std::string& path, double target_rate_hz) {
  Decoder decoder(path, target_rate_hz);
  Signal signal;
  signal.rate_hz = decoder.rate_hz();
  const FileInfo& info = decoder.info();
  // The frame count may be an estimate (MP3): reserve about that much, then grow as needed.
  signal.samples.reserve(static_cast<std::size_t>(
      static_cast<double>(info.frames) * signal.rate_hz / info.rate_hz + 1024.0));
  constexpr std::size_t kChunk = 16384;
  std::size_t size = 0;
  for (;;) {
    signal.samples.resize(size + kChunk);
    const std::size_t got = decoder.read(std::span<float>(signal.samples.data() + size, kChunk));
    size += got;
    if (got == 0) break;
  }
  signal.samples.resize(size);
  return signal;
}

FileInfo probe(const std::string& path) { return SoundFile(path).info(); }

}  // namespace keypose::audio
