#include "keypose/io/dance_folder.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;
using test::write_text;

// Facts of the shared dances, read off their files independently (python3 json, see the note in
// docs/formats.md): frames, start_position, end_position.
struct DanceFacts {
  const char* name;
  std::size_t frames;
  long start;
  long end;
};
constexpr DanceFacts kDances[] = {
    {"DANCE_C_2", 1890, 156, 2056}, {"DANCE_C_4", 1892, 385, 2285}, {"DANCE_R_2", 2312, 8, 2326},
    {"DANCE_R_3", 2236, 265, 2510}, {"DANCE_W_1", 1430, 0, 1439},   {"DANCE_W_3", 1634, 52, 1699},
};

TEST(DanceFolder, ReadsEverySharedDance) {
  KEYPOSE_REQUIRE_SHARED(root, "dance");
  for (const auto& d : kDances) {
    SCOPED_TRACE(d.name);
    const motion::RawMotion raw = read_dance_folder((root / d.name).string());
    EXPECT_EQ(raw.frames, d.frames);
    EXPECT_EQ(raw.names.size(), kDanceFolderPoints);
    EXPECT_EQ(raw.names[7], "left_waist");
    // The span rule: the frames spread over start … end (0.1–1.0 % fewer than end − start here).
    EXPECT_DOUBLE_EQ(raw.rate_hz, 25.0 * static_cast<double>(d.frames) / static_cast<double>(d.end - d.start));
    EXPECT_EQ(raw.time_base.rule, "span");
    EXPECT_EQ(raw.time_base.nominal_rate_hz, 25.0);
    EXPECT_DOUBLE_EQ(raw.time_base.span_start_s, static_cast<double>(d.start) / 25.0);
    EXPECT_DOUBLE_EQ(raw.time_base.span_end_s, static_cast<double>(d.end) / 25.0);
    EXPECT_TRUE(raw.warnings.empty()) << raw.warnings.front();
    const motion::RawMotion nominal = read_dance_folder((root / d.name).string(), DanceClock::nominal);
    EXPECT_EQ(nominal.rate_hz, 25.0);
    EXPECT_EQ(nominal.time_base.rule, "nominal");
    EXPECT_EQ(nominal.positions, raw.positions);
    EXPECT_EQ(raw.unit, motion::LengthUnit::centimetre);
    EXPECT_EQ(raw.up_axis, motion::UpAxis::y);
    EXPECT_DOUBLE_EQ(raw.audio_offset_s, static_cast<double>(d.start) / 25.0);
    EXPECT_EQ(fs::path(raw.audio_path).filename(), "audio.mp3");
    EXPECT_EQ(raw.centre_points, (std::vector<std::size_t>{7, 16}));
    EXPECT_EQ(raw.bones.size(), 21u);
  }
}

TEST(DanceFolder, WorldIsSkeletonPlusCenter) {
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_C_2");
  const auto doc = nlohmann::json::parse(test::read_text(dir / "skeletons.json"));
  const motion::RawMotion raw = read_dance_folder(dir.string());
  for (std::size_t i : {0u, 917u, 1889u}) {
    for (std::size_t j : {0u, 15u, 22u}) {
      for (std::size_t k = 0; k < 3; ++k) {
        const double expected = doc["skeletons"][i][j][k].get<double>() + doc["center"][i][k].get<double>();
        EXPECT_EQ(raw.positions[(i * 23 + j) * 3 + k], expected);
      }
    }
  }
  const motion::Clip clip = motion::prepare(raw);
  EXPECT_NEAR(clip.frame(917)[15 * 3 + 1],
              0.01 * (doc["skeletons"][917][15][1].get<double>() + doc["center"][917][1].get<double>()), 1e-12);
}

TEST(DanceFolder, FrozenRunsOfBothStreamsAreFlagged) {
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_C_4");
  const motion::Clip clip = motion::prepare(read_dance_folder(dir.string()));
  // DANCE_C_4: the centre track repeats bit for bit over frames 1422–1459, the skeleton over
  // 1423–1451 (found with numpy: frames equal to their predecessor).
  for (std::size_t f = 1422; f <= 1459; ++f) EXPECT_EQ(clip.status()[f], motion::FrameStatus::frozen) << f;
  EXPECT_TRUE(clip.valid(1421));
  EXPECT_TRUE(clip.valid(1460));
  EXPECT_EQ(clip.frames() - clip.valid_frames(), 1459u - 1422u + 1u);
}

// A small valid folder to corrupt.
void write_small_folder(const fs::path& dir, std::size_t frames = 4) {
  std::vector<double> world(frames * 23 * 3);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = 100.0 + static_cast<double>(i % 97) + 0.1 * static_cast<double>(i / 69);
  write_dance_folder(dir.string(), world, frames, 10, 10 + static_cast<long>(frames));
}

TEST(DanceFolder, TheSpanTimesTheFramesUnlessItDoesNotFitThem) {
  TempDir tmp;
  std::vector<double> world(100 * 23 * 3, 50.0);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] += static_cast<double>(i % 89);
  struct Case {
    long start, end;
    double rate;
    bool warns;
  };
  // 100 frames over 102 frames of span: 24.51 Hz; over 100: exactly 25; over 200 (12.5 Hz) or 0
  // (start = end) the span cannot be the clock: 25 Hz with a warning naming config.json.
  for (const Case c : {Case{10, 112, 25.0 * 100.0 / 102.0, false}, Case{10, 110, 25.0, false},
                       Case{0, 200, 25.0, true}, Case{7, 7, 25.0, true}, Case{0, 95, 25.0 * 100.0 / 95.0, true}}) {
    SCOPED_TRACE(::testing::Message() << c.start << "–" << c.end);
    const fs::path dir = tmp / ("d" + std::to_string(c.end));
    write_dance_folder(dir.string(), world, 100, c.start, c.end);
    const motion::RawMotion raw = read_dance_folder(dir.string());
    EXPECT_DOUBLE_EQ(raw.rate_hz, c.rate);
    EXPECT_DOUBLE_EQ(raw.audio_offset_s, static_cast<double>(c.start) / 25.0);
    EXPECT_EQ(raw.time_base.rule, c.rate == 25.0 && c.warns ? "nominal" : "span");
    bool said = false;
    for (const auto& w : raw.warnings) said = said || w.find("config.json") != std::string::npos;
    if (c.rate == 25.0 && c.warns) {
      EXPECT_TRUE(said);
    }
    EXPECT_EQ(read_dance_folder(dir.string(), DanceClock::nominal).rate_hz, 25.0);
  }
  EXPECT_EQ(parse_dance_clock("span"), DanceClock::span);
  EXPECT_EQ(parse_dance_clock("nominal"), DanceClock::nominal);
  EXPECT_THROW(parse_dance_clock("25"), OptionError);
}

TEST(DanceFolder, WriteReadRoundTrip) {
  TempDir tmp;
  std::vector<double> world(5 * 23 * 3);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = 0.37 * static_cast<double>(i) - 20.0;
  write_dance_folder((tmp / "d").string(), world, 5, 50, 55);
  const motion::RawMotion raw = read_dance_folder((tmp / "d").string());
  ASSERT_EQ(raw.positions.size(), world.size());
  for (std::size_t i = 0; i < world.size(); ++i) EXPECT_NEAR(raw.positions[i], world[i], 1e-12);
  EXPECT_DOUBLE_EQ(raw.audio_offset_s, 2.0);
  EXPECT_TRUE(raw.audio_path.empty());
}

struct BadCase {
  const char* name;
  const char* skeletons;  // nullptr = keep the valid one
  const char* config;     // nullptr = keep the valid one
  const char* expected;   // substring of the message
};

TEST(DanceFolder, BadInputNamesFileAndPlace) {
  const BadCase cases[] = {
      {"truncated", R"({"length": 2, "center": [[1,2,3],[1,2)", nullptr, "truncated"},
      {"not json", "hello", nullptr, "byte 1: malformed JSON"},
      {"empty", "", nullptr, "empty"},
      {"top level array", "[1,2]", nullptr, "expected a JSON object"},
      {"missing key", R"({"length": 1, "center": [[0,0,0]]})", nullptr, "missing key \"skeletons\""},
      {"string coordinate", R"({"length": 1, "center": [[0,0,0]], "skeletons": [[[0,"x",0]]]})", nullptr,
       "skeletons[0][0][1]: expected a number, found string"},
      {"null coordinate", R"({"length": 1, "center": [[0,null,0]], "skeletons": [[[0,1,0]]]})", nullptr,
       "center[0][1]: expected a number, found null"},
      {"two coordinates", R"({"length": 1, "center": [[0,0]], "skeletons": [[[0,1,0]]]})", nullptr,
       "center[0]: expected [x, y, z]"},
      {"mismatched", R"({"length": 2, "center": [[0,0,0]], "skeletons": [[[0,1,0]],[[0,1,0]]]})", nullptr,
       "mismatched lengths: center holds 1 frames, skeletons 2"},
      {"wrong length", R"({"length": 3, "center": [[0,0,0]], "skeletons": [[[0,1,0]]]})", nullptr,
       "length: says 3 frames"},
      {"ragged", R"({"length": 2, "center": [[0,0,0],[0,0,0]], "skeletons": [[[0,1,0],[1,1,1]],[[0,1,0]]]})",
       nullptr, "skeletons[1]: holds 1 points, frame 0 holds 2"},
      {"no frames", R"({"length": 0, "center": [], "skeletons": []})", nullptr, "holds no frames"},
      {"length text", R"({"length": "1", "center": [[0,0,0]], "skeletons": [[[0,1,0]]]})", nullptr,
       "length: expected an integer"},
      {"config truncated", nullptr, R"({"start_position": 3)", "config.json: byte"},
      {"config missing key", nullptr, R"({"start_position": 3})", "missing key \"end_position\""},
      {"config negative", nullptr, R"({"start_position": -3, "end_position": 5})", "start_position: must be ≥ 0"},
      {"config reversed", nullptr, R"({"start_position": 9, "end_position": 5})", "end_position: must be ≥"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    TempDir tmp;
    const fs::path dir = tmp / "dance";
    write_small_folder(dir);
    if (c.skeletons != nullptr) write_text(dir / "skeletons.json", c.skeletons);
    if (c.config != nullptr) write_text(dir / "config.json", c.config);
    try {
      (void)read_dance_folder(dir.string());
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(c.expected));
      EXPECT_THAT(e.what(), HasSubstr(c.config != nullptr ? "config.json" : "skeletons.json"));
    }
  }
}

// Found by fuzz/dance_folder_fuzz.cpp: a number beyond a double's range is valid JSON syntax that
// nlohmann refuses with out_of_range (not parse_error), which escaped the reader.
TEST(DanceFolderFuzzRegression, NumberBeyondADoubleNamesFileAndByte) {
  TempDir tmp;
  const fs::path dir = tmp / "dance";
  write_small_folder(dir);
  write_text(dir / "skeletons.json",
             R"({"length": 1, "center": [[0,-1e999,0]], "skeletons": [[[0,1,0]]]})");
  try {
    (void)read_dance_folder(dir.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "skeletons.json").string() +
                  ": byte 34: malformed JSON: [json.exception.out_of_range.406] number overflow "
                  "parsing '-1e999'");
  }
  write_small_folder(dir);
  write_text(dir / "config.json", R"({"start_position": 1E400, "end_position": 5})");
  try {
    (void)read_dance_folder(dir.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "config.json").string() +
                  ": byte 24: malformed JSON: [json.exception.out_of_range.406] number overflow "
                  "parsing '1E400'");
  }
}

TEST(DanceFolder, MissingFilesAndFolders) {
  TempDir tmp;
  EXPECT_THROW(read_dance_folder((tmp / "nope").string()), InputError);
  const fs::path dir = tmp / "d";
  write_small_folder(dir);
  fs::remove(dir / "config.json");
  try {
    (void)read_dance_folder(dir.string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("config.json is missing"));
  }
  fs::remove(dir / "skeletons.json");
  EXPECT_THROW(read_dance_folder(dir.string()), InputError);
  EXPECT_FALSE(is_dance_folder(dir.string()));
}

TEST(DanceFolder, OtherPointCountsReadWithAWarning) {
  TempDir tmp;
  const fs::path dir = tmp / "d";
  write_small_folder(dir);
  write_text(dir / "skeletons.json",
             R"({"length": 2, "center": [[0,0,0],[1,0,0]], "skeletons": [[[0,1,0],[1,1,1]],[[0,1,0],[2,2,2]]]})");
  const motion::RawMotion raw = read_dance_folder(dir.string());
  EXPECT_EQ(raw.names.size(), 2u);
  EXPECT_TRUE(raw.bones.empty());
  EXPECT_FALSE(raw.warnings.empty());
  EXPECT_DOUBLE_EQ(raw.positions[3 * 3 + 0], 3.0);  // frame 1, point 1, x = 2 + 1
}

}  // namespace
}  // namespace keypose::io
