// write_wav: checked against an independent RIFF parser (tests/support/riff_wav.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "support/riff_wav.hpp"
#include "support/test_data.hpp"

namespace keypose::audio {
namespace {

namespace fs = std::filesystem;
using test::parse_pcm16_wav;
using test::TempDir;

/// The writer's documented quantisation: round(x · 32767) after clipping to [−1, 1].
std::int16_t expected_pcm(double x) {
  const double c = std::clamp(x, -1.0, 1.0);
  return static_cast<std::int16_t>(std::lround(c * 32767.0));
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  return names;
}

TEST(WriteWav, MonoRoundTripIsExactAfterQuantisation) {
  TempDir tmp;
  const fs::path path = tmp / "sine.wav";
  std::vector<float> x(1000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<float>(
        0.8 * std::sin(2.0 * std::numbers::pi * 440.0 * static_cast<double>(i) / 8000.0));
  }
  write_wav(path.string(), x, 1, 8000.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  EXPECT_EQ(wav.format_tag, 1);
  EXPECT_EQ(wav.channels, 1);
  EXPECT_EQ(wav.rate_hz, 8000u);
  EXPECT_EQ(wav.bits_per_sample, 16);
  ASSERT_EQ(wav.frames(), x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    ASSERT_EQ(wav.samples[i], expected_pcm(x[i])) << "sample " << i;
  }
}

TEST(WriteWav, StereoKeepsChannelOrderAcrossBlocks) {
  // 10 000 frames: more than one of the writer's internal blocks.
  TempDir tmp;
  const fs::path path = tmp / "stereo.wav";
  constexpr std::size_t kFrames = 10000;
  std::vector<float> x(kFrames * 2);
  for (std::size_t i = 0; i < kFrames; ++i) {
    const double ramp = static_cast<double>(i) / kFrames;
    x[2 * i] = static_cast<float>(ramp);
    x[2 * i + 1] = static_cast<float>(-0.5 * ramp);
  }
  write_wav(path.string(), x, 2, 44100.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  EXPECT_EQ(wav.channels, 2);
  EXPECT_EQ(wav.rate_hz, 44100u);
  ASSERT_EQ(wav.frames(), kFrames);
  for (std::size_t i = 0; i < kFrames; i += 997) {
    EXPECT_EQ(wav.samples[2 * i], expected_pcm(x[2 * i])) << "frame " << i;
    EXPECT_EQ(wav.samples[2 * i + 1], expected_pcm(x[2 * i + 1])) << "frame " << i;
  }
  EXPECT_EQ(wav.samples[2 * (kFrames - 1)], expected_pcm(x[2 * (kFrames - 1)]));
}

TEST(WriteWav, ThreeChannelsAreWrittenInterleaved) {
  TempDir tmp;
  const fs::path path = tmp / "three.wav";
  std::vector<float> x;
  for (int i = 0; i < 5000; ++i) {
    x.push_back(0.1f);
    x.push_back(-0.2f);
    x.push_back(0.3f);
  }
  write_wav(path.string(), x, 3, 16000.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  EXPECT_EQ(wav.channels, 3);
  ASSERT_EQ(wav.frames(), 5000u);
  EXPECT_EQ(wav.samples[3 * 4321 + 0], expected_pcm(0.1f));
  EXPECT_EQ(wav.samples[3 * 4321 + 1], expected_pcm(-0.2f));
  EXPECT_EQ(wav.samples[3 * 4321 + 2], expected_pcm(0.3f));
}

TEST(WriteWav, ClipsToFullScaleAndSilencesNaN) {
  TempDir tmp;
  const fs::path path = tmp / "clip.wav";
  const std::vector<float> x = {1.5f,
                                -2.0f,
                                1.0f,
                                -1.0f,
                                std::numeric_limits<float>::quiet_NaN(),
                                std::numeric_limits<float>::infinity(),
                                0.0f};
  write_wav(path.string(), x, 1, 8000.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  const std::vector<std::int16_t> expected = {32767, -32767, 32767, -32767, 0, 32767, 0};
  EXPECT_EQ(wav.samples, expected);
}

TEST(WriteWav, EmptySignalIsAValidFile) {
  TempDir tmp;
  const fs::path path = tmp / "empty.wav";
  write_wav(path.string(), {}, 2, 48000.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  EXPECT_EQ(wav.channels, 2);
  EXPECT_EQ(wav.rate_hz, 48000u);
  EXPECT_EQ(wav.frames(), 0u);
}

TEST(WriteWav, ReplacesAnExistingFileAndLeavesNoTemporary) {
  TempDir tmp;
  const fs::path path = tmp / "song.wav";
  write_wav(path.string(), std::vector<float>(100, 0.25f), 1, 8000.0);
  write_wav(path.string(), std::vector<float>(50, -0.25f), 1, 8000.0);
  const auto wav = parse_pcm16_wav(test::read_text(path));
  ASSERT_EQ(wav.frames(), 50u);
  EXPECT_EQ(wav.samples[0], expected_pcm(-0.25));
  EXPECT_EQ(names_in(tmp.path()), std::vector<std::string>{"song.wav"});
}

TEST(WriteWav, UnwritablePathThrowsInputErrorNamingIt) {
  TempDir tmp;
  const fs::path path = tmp / "no-such-folder" / "song.wav";
  try {
    write_wav(path.string(), std::vector<float>(10, 0.0f), 1, 8000.0);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(names_in(tmp.path()).empty());
}

TEST(WriteWav, InvalidArgumentsThrowOptionErrorNamingThem) {
  TempDir tmp;
  const std::string path = (tmp / "x.wav").string();
  const std::vector<float> five(5, 0.0f);
  auto message = [&](auto&& call) -> std::string {
    try {
      call();
    } catch (const OptionError& e) {
      return e.what();
    }
    return "(no OptionError)";
  };
  EXPECT_NE(message([&] { write_wav(path, five, 0, 8000.0); }).find("channels"), std::string::npos);
  EXPECT_NE(message([&] { write_wav(path, five, 2, 8000.0); }).find("multiple"), std::string::npos);
  EXPECT_NE(message([&] { write_wav(path, five, 1, 0.0); }).find("rate_hz"), std::string::npos);
  EXPECT_NE(message([&] { write_wav(path, five, 1, 44100.5); }).find("rate_hz"), std::string::npos);
  EXPECT_NE(message([&] { write_wav(path, five, 1, std::nan("")); }).find("rate_hz"),
            std::string::npos);
  EXPECT_TRUE(names_in(tmp.path()).empty());
}

}  // namespace
}  // namespace keypose::audio
