// Decoder: libsndfile reads blocks of interleaved frames, which are averaged to mono and, when the
// target rate differs from the file's, converted by the streaming resampler.
#include "core/text_internal.hpp"
#include "keypose/audio/decode.hpp"

#include <sndfile.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>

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

// --- The start of an MPEG audio file ------------------------------------------------------------
// libsndfile hands a file named .mp3 (or one starting with an ID3 tag or a frame sync) to mpg123,
// which prints its resync notes on stderr when the file is not MPEG audio, and which compensates
// the codec's delay only when the first frame is a Xing/Info header stating it (LAME's tag).

constexpr std::size_t kMpegSearchBytes = std::size_t{64} << 10;  // where the first frame must begin (after ID3)

struct MpegFrame {
  int version = 0;  // 1 (MPEG-1), 2 (MPEG-2), 25 (MPEG-2.5)
  int layer = 0;    // 1, 2, 3
  int rate_hz = 0;
  bool mono = false;
  bool crc = false;
  std::size_t bytes = 0;  // the frame's length, header included
};

// The frame header at `p` (4 bytes), if it is one.
std::optional<MpegFrame> mpeg_frame(const unsigned char* p) {
  if (p[0] != 0xFF || (p[1] & 0xE0) != 0xE0) return std::nullopt;
  const int version_bits = (p[1] >> 3) & 3, layer_bits = (p[1] >> 1) & 3;
  const int bitrate_index = (p[2] >> 4) & 15, rate_index = (p[2] >> 2) & 3;
  if (version_bits == 1 || layer_bits == 0 || bitrate_index == 0 || bitrate_index == 15 || rate_index == 3) {
    return std::nullopt;  // reserved, free format or bad
  }
  MpegFrame f;
  f.version = version_bits == 3 ? 1 : version_bits == 2 ? 2 : 25;
  f.layer = 4 - layer_bits;
  static constexpr int kRates[3] = {44100, 48000, 32000};
  f.rate_hz = kRates[rate_index] / (f.version == 1 ? 1 : f.version == 2 ? 2 : 4);
  static constexpr int kKbps[2][3][16] = {
      {{0, 32, 64, 96, 128, 160, 192, 224, 256, 288, 320, 352, 384, 416, 448, 0},
       {0, 32, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320, 384, 0},
       {0, 32, 40, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320, 0}},
      {{0, 32, 48, 56, 64, 80, 96, 112, 128, 144, 160, 176, 192, 224, 256, 0},
       {0, 8, 16, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 144, 160, 0},
       {0, 8, 16, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 144, 160, 0}}};
  const long bits_per_s = 1000L * kKbps[f.version == 1 ? 0 : 1][f.layer - 1][bitrate_index];
  const long padding = (p[2] >> 1) & 1;
  if (f.layer == 1) {
    f.bytes = static_cast<std::size_t>((12 * bits_per_s / f.rate_hz + padding) * 4);
  } else {
    const long per_frame = f.layer == 3 && f.version != 1 ? 72 : 144;
    f.bytes = static_cast<std::size_t>(per_frame * bits_per_s / f.rate_hz + padding);
  }
  f.mono = ((p[3] >> 6) & 3) == 3;
  f.crc = (p[1] & 1) == 0;
  return f;
}

struct MpegStart {
  bool looks_mpeg = false;      // libsndfile will give it to mpg123
  bool frame_found = false;     // two consecutive frames (or one that ends the file)
  bool id3 = false;
  MpegFrame first;
  bool info_header = false;     // the first frame is a Xing/Info (LAME) or VBRI header
};

MpegStart mpeg_start(const std::string& path) {
  MpegStart m;
  std::ifstream in(path, std::ios::binary);
  std::string head(10, '\0');
  in.read(head.data(), 10);
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto* h = reinterpret_cast<const unsigned char*>(head.data());
  m.id3 = head.size() == 10 && head.compare(0, 3, "ID3") == 0;
  const bool sync = head.size() >= 2 && h[0] == 0xFF && (h[1] & 0xE0) == 0xE0;
  // A container libsndfile knows by its first bytes is read as that, whatever its name says.
  bool other_container = false;
  for (const char* magic : {"RIFF", "RIFX", "RF64", "fLaC", "OggS", "FORM", "caff", ".snd", "wvpk"}) {
    other_container = other_container || (head.size() >= 4 && head.compare(0, 4, magic) == 0);
  }
  const bool mpeg_name = ext == ".mp3" || ext == ".mp2" || ext == ".mp1" || ext == ".mpga";
  m.looks_mpeg = m.id3 || sync || (mpeg_name && !other_container);
  if (!m.looks_mpeg) return m;
  std::uint64_t skip = 0;  // an ID3v2 tag: 10 bytes, its size in four 7-bit bytes, a footer
  if (m.id3) {
    skip = 10 + ((std::uint64_t{h[6]} & 0x7F) << 21 | (std::uint64_t{h[7]} & 0x7F) << 14 |
                 (std::uint64_t{h[8]} & 0x7F) << 7 | (std::uint64_t{h[9]} & 0x7F));
    if ((h[5] & 0x10) != 0) skip += 10;
  }
  in.clear();
  in.seekg(static_cast<std::streamoff>(skip));
  std::string data(kMpegSearchBytes + 8192, '\0');
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  data.resize(in ? data.size() : static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  const bool whole = !in;  // the buffer holds the rest of the file
  const auto* d = reinterpret_cast<const unsigned char*>(data.data());
  for (std::size_t at = 0; at + 4 <= data.size() && at < kMpegSearchBytes; ++at) {
    const auto f = mpeg_frame(d + at);
    if (!f || f->bytes < 24) continue;
    const std::size_t next = at + f->bytes;
    bool confirmed = whole && next == data.size();
    if (!confirmed && next + 4 <= data.size()) {
      const auto g = mpeg_frame(d + next);
      confirmed = g && g->version == f->version && g->layer == f->layer && g->rate_hz == f->rate_hz;
    }
    if (!confirmed) continue;
    m.frame_found = true;
    m.first = *f;
    const std::size_t side = f->version == 1 ? (f->mono ? 17 : 32) : (f->mono ? 9 : 17);
    const std::size_t tag = at + 4 + (f->crc ? 2 : 0) + side;
    const auto holds = [&](std::size_t pos, const char* word) {
      return pos + 4 <= data.size() && data.compare(pos, 4, word) == 0;
    };
    m.info_header = f->layer == 3 && (holds(tag, "Xing") || holds(tag, "Info") || holds(at + 36, "VBRI"));
    break;
  }
  return m;
}

// An open libsndfile handle, closed on destruction.
class SoundFile {
 public:
  explicit SoundFile(const std::string& path) : path_(path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) fail(path, "no such file");
    if (std::filesystem::is_directory(status)) fail(path, "a folder, not an audio file");
    if (!std::filesystem::is_regular_file(status)) fail(path, "not a regular file (a pipe or a device?)");
    const MpegStart mpeg = mpeg_start(path);
    if (mpeg.looks_mpeg && !mpeg.frame_found) {
      fail(path, std::string("not an MP3 (MPEG audio) file: no MPEG audio frame in its first ") +
                     std::to_string(kMpegSearchBytes / 1024) + " KiB" + (mpeg.id3 ? " after its ID3 tag" : ""));
    }
    SF_INFO sf_info{};
    file_ = sf_open(path.c_str(), SFM_READ, &sf_info);
    if (file_ == nullptr) {
      // libsndfile's words say what is wrong in a file of a format it knows ("Error in WAV file.
      // No 'data' chunk marker."); for one it does not know, say which formats it reads.
      std::string what = sf_strerror(nullptr);
      if (what == "Format not recognised.") what += " It is not a WAV, FLAC, OGG/Vorbis or MP3 file.";
      fail(path, what);
    }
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
    if ((sf_info.format & SF_FORMAT_TYPEMASK) == SF_FORMAT_MPEG && mpeg.frame_found && mpeg.first.layer == 3 &&
        !mpeg.info_header) {
      // No header states the delay: mpg123 keeps it, and every sample would play 1105 late.
      info_.delay_frames_dropped = kMp3StandardDelayFrames;
      info_.frames -= std::min(info_.frames, kMp3StandardDelayFrames);
    }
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
  std::size_t to_drop = 0;  // of the delay, native frames still to drop
  bool input_done = false;
  std::optional<detail::Resampler> resampler;  // only when the rates differ
  std::vector<float> resampled;
  std::size_t resampled_pos = 0;
  std::size_t resampled_len = 0;
  bool finished = false;

  Impl(const std::string& path, double target_rate_hz, std::size_t block)
      : file(path), out_rate_hz(target_rate_hz), block_frames(block) {
    const FileInfo& info = file.info();
    to_drop = info.delay_frames_dropped;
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

  // Reads the next block of the file into `mono`; false at the end of the file. The delay to drop
  // (FileInfo::delay_frames_dropped) goes first.
  bool fill_mono() {
    if (input_done) return false;
    const std::size_t channels = static_cast<std::size_t>(file.info().channels);
    const std::size_t got = file.read(interleaved.data(), block_frames);
    if (got == 0) {
      input_done = true;
      return false;
    }
    mix_to_mono(interleaved.data(), got, channels, mono.data());
    const std::size_t drop = std::min(got, to_drop);
    to_drop -= drop;
    mono_pos = drop;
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
