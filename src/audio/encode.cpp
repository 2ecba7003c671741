// keypose::audio::encode_mp3 — a song re-encoded as MP3 in memory (libsndfile with LAME), for a
// page that carries its song inside: a 10-minute WAV is 100 MB, its MP3 about 10 MB.
#include <sndfile.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"

namespace keypose::audio {

namespace {

// A growing byte buffer libsndfile writes into through its virtual I/O.
struct Buffer {
  std::string bytes;
  sf_count_t position = 0;
};

sf_count_t buffer_length(void* user) { return static_cast<sf_count_t>(static_cast<Buffer*>(user)->bytes.size()); }

sf_count_t buffer_seek(sf_count_t offset, int whence, void* user) {
  auto* b = static_cast<Buffer*>(user);
  sf_count_t base = 0;
  if (whence == SEEK_CUR) base = b->position;
  if (whence == SEEK_END) base = static_cast<sf_count_t>(b->bytes.size());
  const sf_count_t to = base + offset;
  if (to < 0) return -1;
  b->position = to;
  return to;
}

sf_count_t buffer_read(void* ptr, sf_count_t count, void* user) {
  auto* b = static_cast<Buffer*>(user);
  const auto size = static_cast<sf_count_t>(b->bytes.size());
  const sf_count_t n = std::clamp<sf_count_t>(size - b->position, 0, count);
  std::memcpy(ptr, b->bytes.data() + b->position, static_cast<std::size_t>(n));
  b->position += n;
  return n;
}

sf_count_t buffer_write(const void* ptr, sf_count_t count, void* user) {
  auto* b = static_cast<Buffer*>(user);
  const auto end = static_cast<std::size_t>(b->position + count);
  if (end > b->bytes.size()) b->bytes.resize(end);
  std::memcpy(b->bytes.data() + b->position, ptr, static_cast<std::size_t>(count));
  b->position += count;
  return count;
}

sf_count_t buffer_tell(void* user) { return static_cast<Buffer*>(user)->position; }

struct Closer {
  void operator()(SNDFILE* f) const noexcept { sf_close(f); }
};

}  // namespace

std::optional<std::string> encode_mp3(const std::string& path, double compression) {
  if (!(compression >= 0.0 && compression <= 1.0)) {
    throw OptionError("encode_mp3: compression must be in [0, 1]");
  }
  SF_INFO in_info{};
  std::unique_ptr<SNDFILE, Closer> in(sf_open(path.c_str(), SFM_READ, &in_info));
  if (!in) throw InputError(path + ": cannot decode audio: " + sf_strerror(nullptr));
  if (in_info.channels < 1 || in_info.channels > 2) return std::nullopt;

  SF_INFO out_info{};
  out_info.samplerate = in_info.samplerate;
  out_info.channels = in_info.channels;
  out_info.format = SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III;
  if (sf_format_check(&out_info) == 0) return std::nullopt;  // a rate MP3 cannot hold
  Buffer buffer;
  SF_VIRTUAL_IO io{buffer_length, buffer_seek, buffer_read, buffer_write, buffer_tell};
  std::unique_ptr<SNDFILE, Closer> out(sf_open_virtual(&io, SFM_WRITE, &out_info, &buffer));
  if (!out) return std::nullopt;
  int mode = SF_BITRATE_MODE_CONSTANT;
  sf_command(out.get(), SFC_SET_BITRATE_MODE, &mode, sizeof mode);
  sf_command(out.get(), SFC_SET_COMPRESSION_LEVEL, &compression, sizeof compression);

  constexpr sf_count_t kBlockFrames = 16384;
  std::vector<float> block(static_cast<std::size_t>(kBlockFrames * in_info.channels));
  for (;;) {
    const sf_count_t got = sf_readf_float(in.get(), block.data(), kBlockFrames);
    if (got <= 0) break;
    if (sf_writef_float(out.get(), block.data(), got) != got) return std::nullopt;
  }
  if (sf_error(in.get()) != SF_ERR_NO_ERROR) {
    throw InputError(path + ": cannot decode audio: " + sf_strerror(in.get()));
  }
  out.reset();  // flushes the encoder
  if (buffer.bytes.empty()) return std::nullopt;
  return std::move(buffer.bytes);
}

}  // namespace keypose::audio
