#include "keypose/audio/decode.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "support/audio_signals.hpp"
#include "support/test_data.hpp"

namespace keypose::audio {
namespace {

using test::TempDir;

/// A decoded 16-bit sample is exactly s / 32768 (libsndfile's float normalisation); the mono
/// average of two of them is exact in float too, so equality is asserted up to float rounding.
constexpr float kExactTolerance = 1e-7f;
/// ±1 %: the bound on a resampled or lossy-coded sine's frequency, length and level. A converter
/// that got the ratio wrong, or a codec that dropped or doubled blocks, misses it by far more.
constexpr double kRelativeTolerance = 0.01;

// 0.25 s of a stereo signal: left a 440 Hz sine, right a 1 kHz sine at another level, as 16-bit.
std::vector<short> stereo_pcm16(int rate_hz, std::size_t frames) {
  std::vector<short> x(frames * 2);
  for (std::size_t i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / rate_hz;
    x[2 * i] =
        static_cast<short>(std::lround(12000.0 * std::sin(2.0 * std::numbers::pi * 440.0 * t)));
    x[2 * i + 1] =
        static_cast<short>(std::lround(-7000.0 * std::sin(2.0 * std::numbers::pi * 1000.0 * t)));
  }
  return x;
}

// Writes a 44-byte WAV header declaring `channels` and `rate_hz`, followed by 64 bytes of data.
void write_wav_header(const std::filesystem::path& path, std::uint16_t channels,
                      std::uint32_t rate_hz) {
  std::ofstream out(path, std::ios::binary);
  const auto u32 = [&out](std::uint32_t v) {
    for (int b = 0; b < 4; ++b) out.put(static_cast<char>((v >> (8 * b)) & 0xff));
  };
  const auto u16 = [&out](std::uint16_t v) {
    out.put(static_cast<char>(v & 0xff));
    out.put(static_cast<char>(v >> 8));
  };
  const std::uint32_t data_bytes = 64;
  out.write("RIFF", 4);
  u32(36 + data_bytes);
  out.write("WAVEfmt ", 8);
  u32(16);
  u16(1);  // PCM
  u16(channels);
  u32(rate_hz);
  u32(rate_hz * channels * 2u);
  u16(static_cast<std::uint16_t>(channels * 2u));
  u16(16);
  out.write("data", 4);
  u32(data_bytes);
  for (std::uint32_t i = 0; i < data_bytes; ++i) out.put(static_cast<char>(i));
}

void expect_input_error_naming(const std::string& path) {
  try {
    (void)read_mono(path);
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("cannot decode audio"), std::string::npos) << what;
  }
}

TEST(DecodeTest, Wav16BitStereoIsAveragedToMono) {
  TempDir dir;
  const auto path = dir / "stereo.wav";
  constexpr int kRate = 44100;
  const std::size_t frames = 11025;
  const std::vector<short> pcm = stereo_pcm16(kRate, frames);
  test::write_pcm16_wav(path, pcm, 2, kRate);

  const Signal mono = read_mono(path.string());
  EXPECT_EQ(mono.rate_hz, kRate);
  ASSERT_EQ(mono.samples.size(), frames);
  for (std::size_t i = 0; i < frames; ++i) {
    const float expected = 0.5f * (static_cast<float>(pcm[2 * i]) / 32768.0f +
                                   static_cast<float>(pcm[2 * i + 1]) / 32768.0f);
    ASSERT_NEAR(mono.samples[i], expected, kExactTolerance) << "sample " << i;
  }
  EXPECT_NEAR(mono.duration_s(), 0.25, 1e-12);
}

TEST(DecodeTest, ResamplingKeepsFrequencyAndLength) {
  TempDir dir;
  const auto path = dir / "sine44k.wav";
  constexpr int kRate = 44100;
  constexpr double kFrequencyHz = 1000.0;
  constexpr double kDurationS = 2.0;
  const std::vector<float> x = test::sine(kFrequencyHz, kDurationS, kRate);
  test::write_sound(path, x, 1, kRate, SF_FORMAT_WAV | SF_FORMAT_FLOAT);

  const Signal y = read_mono(path.string(), 22050.0);
  EXPECT_EQ(y.rate_hz, 22050.0);
  EXPECT_NEAR(static_cast<double>(y.samples.size()), kDurationS * 22050.0,
              kRelativeTolerance * kDurationS * 22050.0);
  EXPECT_NEAR(test::zero_crossing_frequency_hz(y.samples, y.rate_hz), kFrequencyHz,
              kRelativeTolerance * kFrequencyHz);
  // The level survives too (the sine is well inside the pass band): RMS of 0.5 · sin = 0.354.
  double energy = 0.0;
  const std::size_t from = y.samples.size() / 4;
  const std::size_t to = 3 * y.samples.size() / 4;
  for (std::size_t i = from; i < to; ++i)
    energy += static_cast<double>(y.samples[i]) * y.samples[i];
  EXPECT_NEAR(std::sqrt(energy / static_cast<double>(to - from)), 0.5 / std::sqrt(2.0),
              kRelativeTolerance * 0.5 / std::sqrt(2.0));
}

TEST(DecodeTest, UpsamplingKeepsFrequencyAndLength) {
  TempDir dir;
  const auto path = dir / "sine8k.wav";
  const std::vector<float> x = test::sine(440.0, 1.0, 8000);
  test::write_sound(path, x, 1, 8000, SF_FORMAT_WAV | SF_FORMAT_FLOAT);
  const Signal y = read_mono(path.string(), 22050.0);
  EXPECT_NEAR(static_cast<double>(y.samples.size()), 22050.0, kRelativeTolerance * 22050.0);
  EXPECT_NEAR(test::zero_crossing_frequency_hz(y.samples, y.rate_hz), 440.0,
              kRelativeTolerance * 440.0);
}

TEST(DecodeTest, StreamingInSmallPiecesEqualsWholeRead) {
  TempDir dir;
  const auto path = dir / "stream.wav";
  const std::vector<short> pcm = stereo_pcm16(44100, 30000);
  test::write_pcm16_wav(path, pcm, 2, 44100);
  for (const double rate : {0.0, 22050.0}) {
    const Signal whole = read_mono(path.string(), rate);
    Decoder decoder(path.string(), rate, 1000);  // small blocks: many refills and partial reads
    std::vector<float> pieces;
    std::vector<float> buffer(777);
    for (std::size_t got; (got = decoder.read(buffer)) > 0;) {
      pieces.insert(pieces.end(), buffer.begin(),
                    buffer.begin() + static_cast<std::ptrdiff_t>(got));
    }
    EXPECT_EQ(pieces, whole.samples) << "rate " << rate;
    EXPECT_EQ(decoder.read(buffer), 0u);  // stays at the end
  }
}

TEST(DecodeTest, FlacDecodesToTheSameSamplesAsWav) {
  TempDir dir;
  const std::vector<float> x = test::sine(440.0, 0.5, 44100);
  test::write_sound(dir / "a.wav", x, 1, 44100, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  test::write_sound(dir / "a.flac", x, 1, 44100, SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  const Signal wav = read_mono((dir / "a.wav").string());
  const Signal flac = read_mono((dir / "a.flac").string());
  ASSERT_EQ(flac.samples.size(), x.size());
  EXPECT_EQ(flac.samples, wav.samples);  // both lossless encodings of the same 16-bit samples
  EXPECT_NE(probe((dir / "a.flac").string()).format.find("FLAC"), std::string::npos);
}

TEST(DecodeTest, OggVorbisDecodes) {
  TempDir dir;
  const auto path = dir / "a.ogg";
  constexpr double kFrequencyHz = 440.0;
  const std::vector<float> x = test::sine(kFrequencyHz, 1.0, 44100);
  test::write_sound(path, x, 1, 44100, SF_FORMAT_OGG | SF_FORMAT_VORBIS);
  const Signal y = read_mono(path.string());
  EXPECT_EQ(y.rate_hz, 44100.0);
  EXPECT_NEAR(static_cast<double>(y.samples.size()), static_cast<double>(x.size()),
              kRelativeTolerance * static_cast<double>(x.size()));
  EXPECT_NEAR(test::zero_crossing_frequency_hz(y.samples, y.rate_hz), kFrequencyHz,
              kRelativeTolerance * kFrequencyHz);
  EXPECT_NE(probe(path.string()).format.find("OGG"), std::string::npos);
}

TEST(DecodeTest, Mp3DecodesWhenLibsndfileCanEncodeOne) {
  TempDir dir;
  const auto path = dir / "a.mp3";
  const std::vector<float> x = test::sine(440.0, 1.0, 44100);
  try {
    test::write_sound(path, x, 1, 44100, SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "this libsndfile cannot write MP3 (" << e.what()
                 << "); MP3 decoding is covered by the shared dance songs";
  }
  const Signal y = read_mono(path.string(), 22050.0);
  EXPECT_NEAR(y.duration_s(), 1.0, 0.1);  // MP3 pads to whole frames of 1152 samples
  EXPECT_NEAR(test::zero_crossing_frequency_hz(y.samples, y.rate_hz), 440.0,
              kRelativeTolerance * 440.0);
}

// --- MP3 delay (issue 23, item 4) ------------------------------------------------------------

// Clicks (a 2 ms half-sine burst) every half second from 0.5 s: where each lands, at the native
// rate, is where its energy peaks.
constexpr std::size_t kClicks = 6;
std::vector<float> click_track(int rate_hz) {
  std::vector<float> x(static_cast<std::size_t>(rate_hz) * 4, 0.0f);
  const auto width = static_cast<std::size_t>(0.002 * rate_hz);
  for (std::size_t k = 0; k < kClicks; ++k) {
    const auto at = static_cast<std::size_t>((0.5 + 0.5 * static_cast<double>(k)) * rate_hz);
    for (std::size_t i = 0; i < width; ++i) {
      x[at + i] = static_cast<float>(0.8 * std::sin(std::numbers::pi * static_cast<double>(i) / static_cast<double>(width)));
    }
  }
  return x;
}

// The sample of the largest |x| within ±0.1 s of each click's place.
std::vector<double> click_peaks_s(const Signal& y) {
  std::vector<double> out;
  for (std::size_t k = 0; k < kClicks; ++k) {
    const double at = 0.5 + 0.5 * static_cast<double>(k);
    const auto lo = static_cast<std::size_t>((at - 0.1) * y.rate_hz);
    const auto hi = std::min(y.samples.size(), static_cast<std::size_t>((at + 0.1) * y.rate_hz));
    std::size_t best = lo;
    for (std::size_t i = lo; i < hi; ++i) {
      if (std::abs(y.samples[i]) > std::abs(y.samples[best])) best = i;
    }
    out.push_back(static_cast<double>(best) / y.rate_hz);
  }
  return out;
}

/// The peak of a coded click moves by a few samples with the codec's smoothing; 0.5 ms is a
/// fiftieth of the 25 ms the missing compensation cost, and ten times the shift seen.
constexpr double kClickTolerance_s = 0.0005;

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The bit rate of the Layer III frame whose header is at `at`: one table row per MPEG version
// family (MPEG-1; MPEG-2 and 2.5).
int layer3_kbps(const std::string& b, std::size_t at) {
  const auto u = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(b[at + i])); };
  static constexpr std::array<std::array<int, 16>, 2> kKbps{{
      {0, 32, 40, 48, 56, 64, 80, 96, 112, 128, 160, 192, 224, 256, 320, 0},
      {0, 8, 16, 24, 32, 40, 48, 56, 64, 80, 96, 112, 128, 144, 160, 0},
  }};
  const std::size_t row = ((u(1) >> 3) & 3) == 3 ? 0 : 1;
  return kKbps[row][(u(2) >> 4) & 15];
}

// The length of the MPEG-1/2 Layer III frame whose header is at `at` (ISO 11172-3, 13818-3).
std::size_t layer3_frame_bytes(const std::string& b, std::size_t at) {
  const auto u = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(b[at + i])); };
  const bool mpeg1 = ((u(1) >> 3) & 3) == 3;
  static constexpr std::array<int, 4> kRate{44100, 48000, 32000, 0};  // 3 is reserved
  const int version = (u(1) >> 3) & 3;  // 3 MPEG-1, 2 MPEG-2, 0 MPEG-2.5
  const int rate = kRate[(u(2) >> 2) & 3] / (version == 3 ? 1 : version == 2 ? 2 : 4);
  const int kbps = layer3_kbps(b, at);
  if (rate == 0 || kbps == 0) return 0;  // not a frame header this test can step over
  return static_cast<std::size_t>((mpeg1 ? 144 : 72) * kbps * 1000 / rate + static_cast<int>((u(2) >> 1) & 1));
}

// libsndfile (LAME) writes an Info frame first, which states the delay; the same file without it is
// an MP3 with no header, as many encoders and ffmpeg's -write_xing 0 write them.
TEST(DecodeMp3Delay, WithOrWithoutTheInfoHeaderTheClicksLandOnTheirTime) {
  TempDir dir;
  for (const int rate : {44100, 22050}) {
    SCOPED_TRACE(rate);
    const auto wav = dir / "clicks.wav";
    test::write_sound(wav, click_track(rate), 1, rate, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
    const auto coded = encode_mp3(wav.string());
    if (!coded) GTEST_SKIP() << "this libsndfile cannot write MP3: the delay test needs it";
    const auto with_info = dir / "with_info.mp3";
    std::ofstream(with_info, std::ios::binary) << *coded;
    const std::size_t side = rate == 44100 ? 17 : 9;  // mono side information
    ASSERT_EQ(coded->substr(4 + side, 4), "Info") << "libsndfile's LAME writes an Info frame first";
    const std::size_t first = layer3_frame_bytes(*coded, 0);
    ASSERT_GT(first, 0u) << "the coded file does not start with a Layer III frame header";
    const auto without = dir / "without_info.mp3";
    std::ofstream(without, std::ios::binary) << coded->substr(first);
    ASSERT_NE(bytes_of(without).substr(4 + side, 4), "Info");

    const Signal reference = read_mono(wav.string());
    const auto expected = click_peaks_s(reference);
    EXPECT_EQ(probe(with_info.string()).delay_frames_dropped, 0u);
    EXPECT_EQ(probe(without.string()).delay_frames_dropped, kMp3StandardDelayFrames);
    for (const auto& file : {with_info, without}) {
      SCOPED_TRACE(file.filename().string());
      const auto got = click_peaks_s(read_mono(file.string()));
      for (std::size_t k = 0; k < kClicks; ++k) EXPECT_NEAR(got[k], expected[k], kClickTolerance_s) << "click " << k;
    }
    // Streaming at another rate (the resampler after the dropped delay) agrees.
    const auto resampled = click_peaks_s(read_mono(without.string(), 16000.0));
    for (std::size_t k = 0; k < kClicks; ++k) EXPECT_NEAR(resampled[k], expected[k], 2 * kClickTolerance_s) << k;
  }
}

// A WAV named .mp3 is a WAV (libsndfile reads its RIFF header, whatever the name): not refused as
// "not an MP3", no delay dropped.
TEST(DecodeMp3Delay, AWavNamedMp3IsReadAsAWav) {
  TempDir dir;
  const auto path = dir / "song.mp3";
  test::write_sound(path, click_track(22050), 1, 22050, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const FileInfo info = probe(path.string());
  EXPECT_NE(info.format.find("WAV"), std::string::npos) << info.format;
  EXPECT_EQ(info.delay_frames_dropped, 0u);
  EXPECT_EQ(read_mono(path.string()).samples.size(), 4u * 22050);
}

// As the issue made it: ffmpeg with -write_xing 0 (LAME inside, no Xing/Info frame). Skipped
// visibly where ffmpeg is not installed (scripts/install-deps installs it).
TEST(DecodeMp3Delay, AnFfmpegMp3WithoutAXingHeader) {
  if (std::system("ffmpeg -version > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "ffmpeg not found: the hermetic test above covers the same file layout";
  }
  TempDir dir;
  const auto wav = dir / "clicks.wav";
  test::write_sound(wav, click_track(44100), 1, 44100, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  const auto mp3 = dir / "noxing.mp3";
  const std::string cmd = "ffmpeg -loglevel error -y -i '" + wav.string() + "' -c:a libmp3lame -b:a 128k -write_xing 0 '" +
                          mp3.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  EXPECT_EQ(probe(mp3.string()).delay_frames_dropped, kMp3StandardDelayFrames);
  const auto expected = click_peaks_s(read_mono(wav.string()));
  const auto got = click_peaks_s(read_mono(mp3.string()));
  for (std::size_t k = 0; k < kClicks; ++k) EXPECT_NEAR(got[k], expected[k], kClickTolerance_s) << "click " << k;
}

// Issue 23, item 17: report.md said "160 kbit/s MP3"; a 22-kHz mono clip gets 80 kbit/s.
TEST(EncodeMp3, KeepsTheBitratesDocsReportMdStates) {
  TempDir dir;
  // The page's words with its comment marks and line breaks folded into single spaces.
  std::string page = bytes_of(std::filesystem::path(KEYPOSE_SOURCE_DIR) / "docs" / "report.md");
  for (std::size_t at = page.find("//"); at != std::string::npos; at = page.find("//", at)) page.replace(at, 2, " ");
  std::string doc;
  for (const char ch : page) {
    const bool blank = ch == ' ' || ch == '\n';
    if (!blank) {
      doc += ch;
    } else if (!doc.empty() && doc.back() != ' ') {
      doc += ' ';
    }
  }
  const struct {
    int rate;
    int channels;
    int kbps;
    const char* documented;
  } cases[] = {{44100, 2, 160, "160 kbit/s for 32-48 kHz"}, {48000, 1, 160, "160 kbit/s for 32-48 kHz"},
               {22050, 1, 80, "80 kbit/s for 16-24 kHz"},
               {11025, 1, 32, "32 kbit/s for 8-12 kHz"}};
  for (const auto& c : cases) {
    SCOPED_TRACE(std::to_string(c.rate) + " Hz, " + std::to_string(c.channels) + " channels");
    const auto wav = dir / "song.wav";
    const std::vector<float> x = test::sine(440.0, 1.0, c.rate);
    std::vector<float> interleaved;
    for (float v : x) interleaved.insert(interleaved.end(), static_cast<std::size_t>(c.channels), v);
    test::write_sound(wav, interleaved, c.channels, c.rate, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
    const auto coded = encode_mp3(wav.string());
    if (!coded) GTEST_SKIP() << "this libsndfile cannot write MP3";
    const std::size_t second = layer3_frame_bytes(*coded, 0);  // after the Info frame
    ASSERT_GT(second, 0u) << "the coded file does not start with a Layer III frame header";
    EXPECT_EQ(layer3_kbps(*coded, second), c.kbps);
    EXPECT_NE(doc.find(c.documented), std::string::npos) << "docs/report.md does not say " << c.documented;
  }
}

TEST(DecodeTest, ProbeReportsTheStoredFacts) {
  TempDir dir;
  const auto path = dir / "stereo.wav";
  test::write_pcm16_wav(path, stereo_pcm16(48000, 24000), 2, 48000);
  const FileInfo info = probe(path.string());
  EXPECT_EQ(info.path, path.string());
  EXPECT_EQ(info.rate_hz, 48000.0);
  EXPECT_EQ(info.channels, 2);
  EXPECT_EQ(info.frames, 24000u);
  EXPECT_DOUBLE_EQ(info.duration_s, 0.5);
  EXPECT_EQ(info.format, "WAV (Microsoft), Signed 16 bit PCM");

  Decoder decoder(path.string(), 22050.0);
  EXPECT_EQ(decoder.info().rate_hz, 48000.0);  // what the file says
  EXPECT_EQ(decoder.rate_hz(), 22050.0);       // what read() yields
}

TEST(DecodeTest, MissingFileIsAnInputErrorNamingIt) {
  TempDir dir;
  expect_input_error_naming((dir / "no-such-song.wav").string());
  EXPECT_THROW((void)probe((dir / "no-such-song.wav").string()), InputError);
}

TEST(DecodeTest, EmptyFileIsAnInputErrorNamingIt) {
  TempDir dir;
  test::write_text(dir / "empty.wav", "");
  expect_input_error_naming((dir / "empty.wav").string());
}

TEST(DecodeTest, TextFileWithWavExtensionIsAnInputErrorNamingIt) {
  TempDir dir;
  test::write_text(dir / "notes.wav", "this is not audio, just some text\n");
  expect_input_error_naming((dir / "notes.wav").string());
}

TEST(DecodeTest, CorruptFlacIsAnInputErrorNamingIt) {
  TempDir dir;
  const auto path = dir / "corrupt.flac";
  test::write_sound(path, test::sine(440.0, 2.0, 44100), 1, 44100,
                    SF_FORMAT_FLAC | SF_FORMAT_PCM_16);
  {
    // Overwrite 5000 bytes in the middle of the stream: the header is intact, so the file opens
    // and the error comes while decoding.
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(20000);
    for (int i = 0; i < 5000; ++i) io.put(static_cast<char>(i * 37));
  }
  EXPECT_NO_THROW((void)probe(path.string()));
  expect_input_error_naming(path.string());
}

TEST(DecodeTest, ZeroChannelsOrZeroRateIsAnInputError) {
  TempDir dir;
  write_wav_header(dir / "zero-channels.wav", 0, 44100);
  expect_input_error_naming((dir / "zero-channels.wav").string());
  write_wav_header(dir / "zero-rate.wav", 1, 0);
  expect_input_error_naming((dir / "zero-rate.wav").string());
  write_wav_header(dir / "fine.wav", 1, 44100);  // the same header with sane fields decodes
  EXPECT_EQ(read_mono((dir / "fine.wav").string()).samples.size(), 32u);
}

TEST(DecodeTest, InvalidOptionsThrowOptionError) {
  TempDir dir;
  const auto path = dir / "a.wav";
  test::write_sound(path, test::sine(440.0, 0.1, 22050), 1, 22050,
                    SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  EXPECT_THROW(Decoder(path.string(), -1.0), OptionError);
  EXPECT_THROW(Decoder(path.string(), 10.0), OptionError);
  EXPECT_THROW(Decoder(path.string(), std::nan("")), OptionError);
  EXPECT_THROW(Decoder(path.string(), 0.0, 0), OptionError);
  try {
    Decoder(path.string(), 0.0, 0);
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("block_frames"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace keypose::audio
