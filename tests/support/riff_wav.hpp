// A minimal, independent reader of 16-bit PCM WAV files for tests: it parses the RIFF chunks by
// hand (no libsndfile), so that what keypose writes is checked by code that shares nothing with
// the writer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace keypose::test {

struct Pcm16Wav {
  std::uint16_t format_tag = 0;  ///< 1 = PCM, 0xFFFE = WAVE_FORMAT_EXTENSIBLE (with PCM inside)
  std::uint16_t channels = 0;
  std::uint32_t rate_hz = 0;
  std::uint16_t bits_per_sample = 0;
  std::vector<std::int16_t> samples;  ///< interleaved
  std::size_t frames() const noexcept { return channels == 0 ? 0 : samples.size() / channels; }
  /// Sample of `channel` at `frame`, as a float in [−1, 1] (÷ 32767, the writer's full scale).
  double at(std::size_t frame, std::size_t channel) const {
    return static_cast<double>(samples[frame * channels + channel]) / 32767.0;
  }
};

namespace wav_detail {

inline std::uint32_t u32(const std::string& b, std::size_t at) {
  if (at + 4 > b.size()) throw std::runtime_error("WAV: truncated at byte " + std::to_string(at));
  return static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3])) << 24;
}

inline std::uint16_t u16(const std::string& b, std::size_t at) {
  if (at + 2 > b.size()) throw std::runtime_error("WAV: truncated at byte " + std::to_string(at));
  return static_cast<std::uint16_t>(static_cast<unsigned char>(b[at]) |
                                    static_cast<unsigned char>(b[at + 1]) << 8);
}

}  // namespace wav_detail

/// Parses a little-endian RIFF/WAVE file holding 16-bit PCM. Throws std::runtime_error otherwise.
inline Pcm16Wav parse_pcm16_wav(const std::string& bytes) {
  using wav_detail::u16;
  using wav_detail::u32;
  if (bytes.size() < 12 || bytes.compare(0, 4, "RIFF") != 0 || bytes.compare(8, 4, "WAVE") != 0) {
    throw std::runtime_error("WAV: not a RIFF/WAVE file");
  }
  if (u32(bytes, 4) + 8 != bytes.size()) {
    throw std::runtime_error("WAV: RIFF size " + std::to_string(u32(bytes, 4)) +
                             " does not match the file size " + std::to_string(bytes.size()));
  }
  Pcm16Wav wav;
  bool have_fmt = false, have_data = false;
  std::size_t at = 12;
  while (at + 8 <= bytes.size()) {
    const std::string id = bytes.substr(at, 4);
    const std::uint32_t size = u32(bytes, at + 4);
    const std::size_t body = at + 8;
    if (body + size > bytes.size()) throw std::runtime_error("WAV: chunk '" + id + "' overruns");
    if (id == "fmt ") {
      wav.format_tag = u16(bytes, body);
      wav.channels = u16(bytes, body + 2);
      wav.rate_hz = u32(bytes, body + 4);
      const std::uint32_t byte_rate = u32(bytes, body + 8);
      const std::uint16_t block_align = u16(bytes, body + 12);
      wav.bits_per_sample = u16(bytes, body + 14);
      std::uint16_t sub_format = wav.format_tag;
      if (wav.format_tag == 0xFFFE) sub_format = u16(bytes, body + 24);  // GUID's first 2 bytes
      if (sub_format != 1 || wav.bits_per_sample != 16) {
        throw std::runtime_error("WAV: not 16-bit PCM");
      }
      if (block_align != wav.channels * 2u || byte_rate != wav.rate_hz * block_align) {
        throw std::runtime_error("WAV: inconsistent block align or byte rate");
      }
      have_fmt = true;
    } else if (id == "data") {
      if (size % 2 != 0) throw std::runtime_error("WAV: odd-sized data chunk");
      wav.samples.resize(size / 2);
      for (std::size_t i = 0; i < wav.samples.size(); ++i) {
        wav.samples[i] = static_cast<std::int16_t>(u16(bytes, body + 2 * i));
      }
      have_data = true;
    }
    at = body + size + (size % 2);  // chunks are padded to an even length
  }
  if (!have_fmt || !have_data) throw std::runtime_error("WAV: missing fmt or data chunk");
  if (wav.channels == 0 || wav.samples.size() % wav.channels != 0) {
    throw std::runtime_error("WAV: data is not a whole number of frames");
  }
  return wav;
}

}  // namespace keypose::test
