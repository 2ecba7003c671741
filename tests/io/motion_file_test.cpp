// Any motion file: format detection, dispatch, `keypose info`'s description, writing by extension.
#include "keypose/io/motion_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"
#include "keypose/io/trc.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;
using test::write_text;

// A TRC of 3 markers over 4 frames: B has a 2-frame gap, C is dead (0, 0, 0 throughout).
constexpr const char* kSmallTrc =
    "PathFileType\t4\t(X/Y/Z)\tsmall.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
    "50\t50\t4\t3\tmm\n"
    "Frame#\tTime\tA\t\t\tB\t\t\tC\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n"
    "\n"
    "1\t-0.04\t1\t2\t3\t4\t5\t6\t0\t0\t0\n"
    "2\t-0.02\t1\t2\t3\t\t\t\t0\t0\t0\n"
    "3\t0.00\t1\t2\t3\t\t\t\t0\t0\t0\n"
    "4\t0.02\t1\t2\t3\t4\t5\t6\t0\t0\t0\n";

void write_dance(const fs::path& dir) {
  std::vector<double> world(3 * 23 * 3);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] = static_cast<double>(i % 50) + 0.5 * static_cast<double>(i / 69);
  write_dance_folder(dir.string(), world, 3, 0, 3);
}

TEST(MotionFile, DetectFormatByFolderAndExtension) {
  TempDir tmp;
  write_dance(tmp / "dance");
  EXPECT_EQ(detect_format((tmp / "dance").string()), MotionFormat::dance_folder);
  EXPECT_EQ(detect_format((tmp / "dance" / "skeletons.json").string()), MotionFormat::dance_folder);
  const struct {
    const char* name;
    MotionFormat format;
  } cases[] = {{"a.c3d", MotionFormat::c3d}, {"b.C3D", MotionFormat::c3d}, {"c.bvh", MotionFormat::bvh},
               {"d.BvH", MotionFormat::bvh}, {"05_02.amc", MotionFormat::amc}, {"e.trc", MotionFormat::trc},
               {"f.TRC", MotionFormat::trc}, {"g.csv", MotionFormat::csv}, {"h.fbx", MotionFormat::fbx},
               {"i.FBX", MotionFormat::fbx}, {"j.gltf", MotionFormat::gltf}, {"k.glb", MotionFormat::gltf},
               {"l.dae", MotionFormat::collada}};
  for (const auto& c : cases) EXPECT_EQ(detect_format((tmp / c.name).string()), c.format) << c.name;
  for (const char* bad : {"x.txt", "noextension", "y.json"}) {
    try {
      (void)detect_format((tmp / bad).string());
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(bad));
      EXPECT_THAT(e.what(), HasSubstr(".c3d, .bvh, .amc"));
      EXPECT_THAT(e.what(), HasSubstr(".trc, .csv, .fbx, .gltf, .glb or .dae"));
    }
  }
  fs::create_directory(tmp / "empty");
  EXPECT_THROW(detect_format((tmp / "empty").string()), InputError);
  EXPECT_STREQ(to_string(MotionFormat::dance_folder), "dance-folder");
  EXPECT_STREQ(to_string(MotionFormat::trc), "trc");
}

TEST(MotionFile, ReadOptionsValidate) {
  ReadOptions o;
  EXPECT_NO_THROW(o.validate());
  for (double bad : {-1.0, 20000.0, std::nan("")}) {
    o.rate_hz = bad;
    EXPECT_THROW(o.validate(), OptionError) << bad;
  }
}

TEST(MotionFile, ReadMotionDispatches) {
  TempDir tmp;
  write_text(tmp / "small.trc", kSmallTrc);
  const motion::RawMotion trc = read_motion((tmp / "small.trc").string());
  EXPECT_EQ(trc.format, "trc");
  EXPECT_EQ(trc.frames, 4u);
  write_csv((tmp / "small.csv").string(), trc);
  const motion::RawMotion csv = read_motion((tmp / "small.csv").string());
  EXPECT_EQ(csv.format, "csv");
  EXPECT_EQ(csv.rate_hz, 50.0);
  write_dance(tmp / "dance");
  EXPECT_EQ(read_motion((tmp / "dance").string()).format, "dance-folder");
  EXPECT_EQ(read_motion((tmp / "dance" / "skeletons.json").string()).format, "dance-folder");

  // The other readers get the file (whatever they make of junk, they name it).
  for (const char* name : {"junk.c3d", "junk.bvh", "junk.amc"}) {
    write_text(tmp / name, "this is not motion capture\n");
    try {
      (void)read_motion((tmp / name).string());
      ADD_FAILURE() << name;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(name));
    }
  }
  EXPECT_THROW(read_motion((tmp / "missing.trc").string()), InputError);

  // A given rate replaces the file's, with a warning; an ASF only goes with an AMC.
  ReadOptions o;
  o.rate_hz = 25.0;
  const motion::RawMotion slow = read_motion((tmp / "small.trc").string(), o);
  EXPECT_EQ(slow.rate_hz, 25.0);
  EXPECT_THAT(slow.warnings.back(), HasSubstr("replacing the file's 50 Hz"));
  ReadOptions asf;
  asf.asf_path = (tmp / "x.asf").string();
  EXPECT_THROW(read_motion((tmp / "small.trc").string(), asf), OptionError);
}

TEST(MotionFile, DescribeJsonTellsWhatTheFileHolds) {
  TempDir tmp;
  write_text(tmp / "small.trc", kSmallTrc);
  const auto j = nlohmann::json::parse(describe_json(read_motion((tmp / "small.trc").string())));
  for (const char* k : {"source", "format", "frames", "rate_hz", "first_time_s", "duration_s", "last_frame_s", "marker_count",
                        "markers", "units", "units_stated", "up_axis", "up_axis_stated", "missing_samples", "gaps",
                        "bones", "centre_points", "heading_pair", "facts", "warnings"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["format"], "trc");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["rate_hz"], 50.0);
  EXPECT_EQ(j["first_time_s"], -0.04);
  EXPECT_NEAR(j["duration_s"].get<double>(), 0.08, 1e-12) << "frames / rate (issue 23, item 14)";
  EXPECT_NEAR(j["last_frame_s"].get<double>(), 0.06, 1e-12) << "(frames − 1) / rate";
  EXPECT_EQ(j["markers"], (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["up_axis"], "y");
  EXPECT_EQ(j["up_axis_stated"], false);
  EXPECT_EQ(j["gaps"]["A"], 0);
  EXPECT_EQ(j["gaps"]["B"], 2);
  EXPECT_EQ(j["gaps"]["C"], 4) << "the dead marker is missing throughout";
  EXPECT_EQ(j["missing_samples"], 6);
  EXPECT_EQ(j["facts"]["PathFileType_name"], "small.trc");
  ASSERT_FALSE(j["warnings"].empty());
  EXPECT_THAT(j["warnings"][0].get<std::string>(), HasSubstr("dead"));
  EXPECT_TRUE(j["heading_pair"].is_null());

  // A name that is not UTF-8 (old Latin-1 files) does not break the JSON.
  motion::RawMotion odd = read_motion((tmp / "small.trc").string());
  odd.names[0] = "caf\xe9";
  const auto parsed = nlohmann::json::parse(describe_json(odd));
  EXPECT_EQ(parsed["markers"].size(), 3u);
}

// Repeated names keep one gap entry each, in file order, the later ones suffixed; a name that
// looks like a suffixed one is not confused with it. A repeated fact joins its values. Thousands of repeats (found by the C3D
// fuzzer: 5 889 points of one name took seconds) are answered in linear time.
TEST(MotionFile, DescribeJsonKeepsEveryRepeatedNameAndFact) {
  TempDir tmp;
  write_text(tmp / "small.trc", kSmallTrc);
  motion::RawMotion m = read_motion((tmp / "small.trc").string());
  m.names = {"A", "A", "A (2)"};
  const auto j = nlohmann::ordered_json::parse(describe_json(m));
  std::vector<std::string> keys;
  for (const auto& [k, v] : j["gaps"].items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"A", "A (2)", "A (2) (2)"}));
  EXPECT_EQ(j["gaps"]["A (2)"], 2) << "the second A is marker B's column";
  EXPECT_EQ(j["gaps"]["A (2) (2)"], 4);

  // A fact given twice: one key, in its first place, the values joined.
  m.facts = {{"a", "1"}, {"b", "2"}, {"a", "3"}};
  const auto f = nlohmann::ordered_json::parse(describe_json(m))["facts"];
  std::vector<std::string> fact_keys;
  for (const auto& [k, v] : f.items()) fact_keys.push_back(k);
  EXPECT_EQ(fact_keys, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(f["a"], "1; 3");

  constexpr std::size_t kMany = 20000;
  m.names.assign(kMany, "same");
  m.frames = 0;
  m.positions.clear();
  const auto many = nlohmann::ordered_json::parse(describe_json(m));
  ASSERT_EQ(many["gaps"].size(), kMany);
  EXPECT_TRUE(many["gaps"].contains("same (20000)"));
  EXPECT_FALSE(many["gaps"].contains("same (20001)"));
}

TEST(MotionFile, WriteMotionByExtension) {
  TempDir tmp;
  write_text(tmp / "small.trc", kSmallTrc);
  const motion::RawMotion m = read_motion((tmp / "small.trc").string());
  write_motion((tmp / "out.TRC").string(), m);
  write_motion((tmp / "out.csv").string(), m);
  EXPECT_EQ(read_motion((tmp / "out.TRC").string()).names, m.names);
  EXPECT_EQ(read_motion((tmp / "out.csv").string()).frames, m.frames);
  for (const char* bad : {"out.bvh", "out.json", "out"}) {
    try {
      write_motion((tmp / bad).string(), m);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(".trc, .c3d, .csv"));
    }
    EXPECT_FALSE(fs::exists(tmp / bad));
  }
}

}  // namespace
}  // namespace keypose::io
