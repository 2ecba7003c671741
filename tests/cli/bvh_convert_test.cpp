// `keypose convert … OUT.bvh`: BVH from a BVH (the document unchanged) and from an AMC with its
// ASF; refused, with nothing written, from points and for what BVH cannot state.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "keypose/io/amc.hpp"
#include "keypose/io/bvh.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::q;
using test::run_cli;
using test::TempDir;

constexpr const char* kSmallBvh =
    "HIERARCHY\r\nROOT Hips\r\n{\r\n  OFFSET 0 90 0\r\n  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation\r\n"
    "  JOINT Chest\r\n  {\r\n\tOFFSET 0 20 0\r\n\tCHANNELS 3 Xrotation Zrotation Yrotation\r\n"
    "\tEnd Site\r\n\t{\r\n\t\tOFFSET 0 30 0\r\n\t}\r\n  }\r\n}\r\nMOTION\r\nFrames: 2\r\nFrame Time: 0.04\r\n"
    "1 2 3 10 20 30 40 50 60\r\n-1 -2 -3.5 -10 -20 -30 -40 -50 -60.125\r\n";

std::size_t files_in(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(ConvertBvh, BvhToBvhKeepsTheDocument) {
  TempDir tmp;
  test::write_text(tmp / "in.bvh", kSmallBvh);
  const auto r = run_cli("convert " + q(tmp / "in.bvh") + " " + q(tmp / "out.bvh"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("2 frames at 25 Hz, 2 joints, 9 channels per frame"));
  const io::BvhDocument a = io::read_bvh_document((tmp / "in.bvh").string());
  const io::BvhDocument b = io::read_bvh_document((tmp / "out.bvh").string());
  EXPECT_TRUE(a.values == b.values);
  EXPECT_EQ(a.frame_time_s, b.frame_time_s);
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
    EXPECT_EQ(a.joints[i].offset, b.joints[i].offset);
  }
  // --rate-hz replaces the Frame Time, with a warning.
  const auto rated = run_cli("convert " + q(tmp / "in.bvh") + " " + q(tmp / "rated.bvh") + " --rate-hz 50");
  ASSERT_EQ(rated.exit_code, 0) << rated.err;
  EXPECT_THAT(rated.err, HasSubstr("frame rate 50 Hz given, replacing the file's 25 Hz"));
  EXPECT_EQ(io::read_bvh_document((tmp / "rated.bvh").string()).frame_time_s, 0.02);
}

TEST(ConvertBvh, SharedBvhToBvhReadsBackTheSame) {
  KEYPOSE_REQUIRE_SHARED(file, "motion/bvh/assimp_cmu_01_01_cgspeed-mb.bvh");
  TempDir tmp;
  const auto r = run_cli("convert " + q(file) + " " + q(tmp / "cmu.bvh"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("2752 frames at 120 Hz, 31 joints, 96 channels per frame"));
  const motion::RawMotion a = io::read_bvh(file.string());
  const motion::RawMotion b = io::read_bvh((tmp / "cmu.bvh").string());
  EXPECT_TRUE(a.positions == b.positions);
}

TEST(ConvertBvh, AmcWithItsAsfToBvh) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  TempDir tmp;
  const auto r = run_cli("convert " + q(dir / "cmu_60_10.amc") + " " + q(tmp / "salsa.bvh") + " --asf " +
                         q(dir / "cmu_60.asf") + " --rate-hz 60");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("at 60 Hz, 31 joints"));
  EXPECT_THAT(r.err, HasSubstr("written in the ASF's units"));
  const io::BvhDocument doc = io::read_bvh_document((tmp / "salsa.bvh").string());
  EXPECT_EQ(doc.rate_hz(), 60.0);
  EXPECT_EQ(doc.frames, io::read_amc((dir / "cmu_60_10.amc").string(), 60.0).frames);
  // The ASF found beside the AMC gives the same file.
  const auto found = run_cli("convert " + q(dir / "cmu_60_10.amc") + " " + q(tmp / "found.bvh") + " --rate-hz 60");
  ASSERT_EQ(found.exit_code, 0) << found.err;
  EXPECT_EQ(test::read_text(tmp / "found.bvh"), test::read_text(tmp / "salsa.bvh"));
}

TEST(ConvertBvh, PointsAreRefusedAndNothingIsWritten) {
  KEYPOSE_REQUIRE_SHARED(c3d, "motion/c3d/c3dorg_s01_Eb015pr.c3d");
  TempDir tmp;
  const auto r = run_cli("convert " + q(c3d) + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("out.bvh"));
  EXPECT_THAT(r.err, HasSubstr("a c3d motion holds points, not a skeleton hierarchy"));
  EXPECT_EQ(files_in(tmp.path()), 0u);
}

TEST(ConvertBvh, WhatBvhCannotStateIsRefusedAndNothingIsWritten) {
  TempDir tmp;
  // A name with a blank: read, but not writable as one token.
  std::string blank = kSmallBvh;
  blank.replace(blank.find("JOINT Chest"), 11, "JOINT Upper Chest");
  test::write_text(tmp / "blank.bvh", blank);
  const auto a = run_cli("convert " + q(tmp / "blank.bvh") + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(a.exit_code, 2);
  EXPECT_THAT(a.err, HasSubstr("out.bvh: the joint name 'Upper Chest' cannot be written"));
  // A channel layout with a channel twice: refused where it is read.
  std::string twice = kSmallBvh;
  twice.replace(twice.find("CHANNELS 3 Xrotation Zrotation Yrotation"), 40, "CHANNELS 3 Xrotation Zrotation Xrotation");
  test::write_text(tmp / "twice.bvh", twice);
  const auto b = run_cli("convert " + q(tmp / "twice.bvh") + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(b.exit_code, 2);
  EXPECT_THAT(b.err, HasSubstr("twice.bvh: line 9: joint Chest lists channel Xrotation twice"));
  // A .bvh that is really something else; a NaN field; zero frames.
  test::write_text(tmp / "c3d.bvh", std::string("\x02\x50\x00\x00binary", 10));
  EXPECT_EQ(run_cli("convert " + q(tmp / "c3d.bvh") + " " + q(tmp / "out.bvh")).exit_code, 2);
  std::string nan_field = kSmallBvh;
  nan_field.replace(nan_field.find("-60.125"), 7, "nan");
  test::write_text(tmp / "nan.bvh", nan_field);
  const auto c = run_cli("convert " + q(tmp / "nan.bvh") + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_THAT(c.err, HasSubstr("(Chest Yrotation): expected a number, found 'nan'"));
  std::string none = kSmallBvh;
  none.erase(none.find("1 2 3 10"));
  test::write_text(tmp / "none.bvh", none);
  const auto d = run_cli("convert " + q(tmp / "none.bvh") + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(d.exit_code, 2);
  EXPECT_THAT(d.err, HasSubstr("expected frame lines"));
  // --y-up has nothing to turn in a BVH output.
  test::write_text(tmp / "in.bvh", kSmallBvh);
  EXPECT_EQ(run_cli("convert " + q(tmp / "in.bvh") + " " + q(tmp / "out.bvh") + " --y-up").exit_code, 1);
  EXPECT_FALSE(fs::exists(tmp / "out.bvh"));
  EXPECT_EQ(files_in(tmp.path()), 6u);  // the inputs only
}

}  // namespace
}  // namespace keypose
