// The BVH document: read → write → read round trips (shared files, AMC takes converted to BVH, a
// synthetic file with every rotation order), and what the writer refuses.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "keypose/io/amc.hpp"
#include "keypose/io/bvh.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::TempDir;
using test::write_text;

/// The issue's bar for a round trip: world positions within a micrometre.
constexpr double kRoundTripTolerance_m = 1e-6;

/// Largest coordinate difference between two motions of the same points (metres for these).
double max_difference(const motion::RawMotion& a, const motion::RawMotion& b) {
  EXPECT_EQ(a.positions.size(), b.positions.size());
  double d = 0.0;
  for (std::size_t k = 0; k < std::min(a.positions.size(), b.positions.size()); ++k) {
    d = std::max(d, std::abs(a.positions[k] - b.positions[k]));
  }
  return d;
}

/// Expects the hierarchy, channels, values and Frame Time of two documents to be the same.
void expect_same_document(const BvhDocument& a, const BvhDocument& b) {
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    SCOPED_TRACE(a.joints[i].name);
    EXPECT_EQ(a.joints[i].name, b.joints[i].name);
    EXPECT_EQ(a.joints[i].parent, b.joints[i].parent);
    EXPECT_EQ(a.joints[i].end_site, b.joints[i].end_site);
    EXPECT_EQ(a.joints[i].offset, b.joints[i].offset);
    EXPECT_EQ(a.joints[i].channels, b.joints[i].channels);
  }
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.frame_time_s, b.frame_time_s);
  EXPECT_TRUE(a.values == b.values) << "frame values differ";
}

// ---- Real files -------------------------------------------------------------------------------

TEST(BvhRoundTrip, EverySharedBvhReadsBackToTheSamePositions) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  TempDir tmp;
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".bvh") continue;
    SCOPED_TRACE(e.path().filename().string());
    ++files;
    const BvhDocument doc = read_bvh_document(e.path().string());
    const fs::path out = tmp / e.path().filename().string();
    write_bvh(out.string(), doc);
    const BvhDocument back = read_bvh_document(out.string());
    expect_same_document(doc, back);
    EXPECT_EQ(back.rate_hz(), doc.rate_hz());
    const motion::RawMotion a = read_bvh(e.path().string());
    const motion::RawMotion b = read_bvh(out.string());
    EXPECT_EQ(a.names, b.names);
    EXPECT_EQ(a.unit, b.unit);
    EXPECT_LE(max_difference(a, b), kRoundTripTolerance_m);
    std::printf("%s: max |read - write - read| = %.3g m\n", e.path().filename().string().c_str(),
                max_difference(a, b));
  }
  EXPECT_GE(files, 2u);
}

TEST(BvhRoundTrip, ReadBvhIsTheDocumentsForwardKinematics) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  const fs::path file = dir / "bandai1_dance-short_normal_001.bvh";
  const BvhDocument doc = read_bvh_document(file.string());
  EXPECT_EQ(doc.frames, 1901u);
  EXPECT_EQ(doc.frame_time_text, "0.0333333");
  EXPECT_EQ(doc.rate_hz(), 30.0);
  EXPECT_EQ(doc.channel_count(), 132u);
  EXPECT_EQ(doc.values.size(), 1901u * 132u);
  ASSERT_EQ(doc.joints.size(), 27u);
  EXPECT_EQ(doc.joints[0].name, "joint_Root");
  EXPECT_EQ(doc.joints[0].parent, -1);
  const motion::RawMotion a = read_bvh(file.string());
  const motion::RawMotion b = bvh_motion(doc);
  EXPECT_TRUE(a.positions == b.positions);
  EXPECT_EQ(a.warnings, b.warnings);
}

/// For the AMC point of each bone (its end): the first child of the BVH joint of that bone; the
/// root is the joint "root" (amc.hpp, amc_to_bvh).
std::vector<std::size_t> amc_points_in_bvh(const motion::RawMotion& amc, const BvhDocument& doc) {
  std::vector<std::size_t> at;
  for (const std::string& name : amc.names) {
    std::size_t joint = doc.joints.size();
    for (std::size_t i = 0; i < doc.joints.size(); ++i) {
      if (!doc.joints[i].end_site && doc.joints[i].name == name) joint = i;
    }
    EXPECT_LT(joint, doc.joints.size()) << "no BVH joint " << name;
    std::size_t point = joint;
    if (name != "root") {
      for (std::size_t i = doc.joints.size(); i-- > 0;) {
        if (doc.joints[i].parent == static_cast<std::ptrdiff_t>(joint)) point = i;
      }
      EXPECT_NE(point, joint) << name << " has no child";
    }
    at.push_back(point);
  }
  return at;
}

TEST(BvhRoundTrip, EverySharedAmcConvertedToBvhGivesTheAmcPositions) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  TempDir tmp;
  std::size_t takes = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".amc") continue;
    SCOPED_TRACE(e.path().filename().string());
    ++takes;
    const motion::RawMotion amc = read_amc(e.path().string());
    const BvhDocument doc = amc_to_bvh(e.path().string());
    EXPECT_EQ(doc.frames, amc.frames);
    const fs::path out = tmp / (e.path().stem().string() + ".bvh");
    write_bvh(out.string(), doc);
    const motion::RawMotion bvh = read_bvh(out.string());
    EXPECT_EQ(bvh.rate_hz, 120.0);
    EXPECT_EQ(bvh.frames, amc.frames);
    // Both in metres: the BVH reader guesses CMU units from the height, as the ASF says.
    EXPECT_EQ(bvh.unit, motion::LengthUnit::metre);
    const std::vector<std::size_t> at = amc_points_in_bvh(amc, doc);
    const std::size_t n_amc = amc.names.size();
    const std::size_t n_bvh = bvh.names.size();
    double worst = 0.0;
    for (std::size_t f = 0; f < amc.frames; ++f) {
      for (std::size_t p = 0; p < n_amc; ++p) {
        for (std::size_t k = 0; k < 3; ++k) {
          worst = std::max(worst, std::abs(amc.positions[(f * n_amc + p) * 3 + k] -
                                           bvh.positions[(f * n_bvh + at[p]) * 3 + k]));
        }
      }
    }
    EXPECT_LE(worst, kRoundTripTolerance_m);
    std::printf("%s: max |read_amc - read_bvh(amc_to_bvh)| = %.3g m over %zu frames x %zu points\n",
                e.path().filename().string().c_str(), worst, amc.frames, n_amc);
    // And the BVH itself round-trips.
    const fs::path again = tmp / (e.path().stem().string() + "_again.bvh");
    write_bvh(again.string(), read_bvh_document(out.string()));
    EXPECT_LE(max_difference(bvh, read_bvh(again.string())), kRoundTripTolerance_m);
  }
  EXPECT_GE(takes, 2u);
}

TEST(BvhRoundTrip, AmcRotationChannelsFollowTheBonesAxisOrder) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  const BvhDocument doc = amc_to_bvh((dir / "cmu_05_02.amc").string());
  ASSERT_FALSE(doc.joints.empty());
  EXPECT_EQ(doc.joints[0].name, "root");
  // cmu_05.asf: ":root order TX TY TZ RX RY RZ" and every bone "axis … XYZ": Rz · Ry · Rx.
  const std::vector<BvhChannel> root = {BvhChannel::x_position, BvhChannel::y_position,
                                        BvhChannel::z_position, BvhChannel::z_rotation,
                                        BvhChannel::y_rotation, BvhChannel::x_rotation};
  EXPECT_EQ(doc.joints[0].channels, root);
  for (const BvhJoint& j : doc.joints) {
    if (j.parent <= 0 || j.channels.empty()) continue;
    EXPECT_EQ(j.channels, std::vector<BvhChannel>(root.begin() + 3, root.end())) << j.name;
  }
}

// ---- Synthetic: every rotation order, position channels on a non-root joint ----------------

/// A chain with one joint per rotation order, the third with position channels too.
std::string every_order_bvh(std::size_t frames, unsigned seed) {
  static constexpr std::array<const char*, 6> kOrders = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
  std::string s = "HIERARCHY\r\nROOT Hips\r\n{\r\n\tOFFSET 0 90 0\r\n"
                  "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n";
  std::size_t channels = 6;
  for (std::size_t k = 0; k < kOrders.size(); ++k) {
    std::string indent(k + 1, '\t');
    s += indent + "JOINT J" + kOrders[k] + "\r\n" + indent + "{\r\n";
    s += indent + "\tOFFSET 1.5 " + std::to_string(10 + k) + " -0.25\r\n";
    const std::string rot = std::string(1, kOrders[k][0]) + "rotation " + kOrders[k][1] +
                            "rotation " + kOrders[k][2] + "rotation";
    if (k == 2) {
      s += indent + "\tCHANNELS 6 Yposition " + rot + " Zposition Xposition\r\n";
      channels += 6;
    } else {
      s += indent + "\tCHANNELS 3 " + rot + "\r\n";
      channels += 3;
    }
  }
  s += std::string(7, '\t') + "End Site\n" + std::string(7, '\t') + "{\n" + std::string(8, '\t') +
       "OFFSET 0 7 0\n" + std::string(7, '\t') + "}\n";
  for (std::size_t k = kOrders.size() + 1; k-- > 0;) s += std::string(k, '\t') + "}\n";
  s += "MOTION\nFrames:\t" + std::to_string(frames) + "\nFrame Time: .0083333\n";
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-179.0, 179.0);
  std::uniform_real_distribution<double> length(-20.0, 20.0);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < channels; ++c) {
      const bool position = c < 3 || (c >= 12 && c < 18 && c != 13 && c != 14 && c != 15);
      s += (c > 0 ? " " : "") + std::to_string(position ? length(rng) : angle(rng));
    }
    s += "\n";
  }
  return s;
}

TEST(BvhRoundTrip, EveryRotationOrderAndPositionChannelsOnAJoint) {
  TempDir tmp;
  write_text(tmp / "orders.bvh", every_order_bvh(25, 7));
  const BvhDocument doc = read_bvh_document((tmp / "orders.bvh").string());
  ASSERT_EQ(doc.joints.size(), 8u);
  EXPECT_EQ(doc.joints[3].channels.size(), 6u);
  EXPECT_EQ(doc.joints[3].channels[0], BvhChannel::y_position);
  write_bvh((tmp / "out.bvh").string(), doc);
  const BvhDocument back = read_bvh_document((tmp / "out.bvh").string());
  expect_same_document(doc, back);
  EXPECT_LE(max_difference(read_bvh((tmp / "orders.bvh").string()), read_bvh((tmp / "out.bvh").string())),
            kRoundTripTolerance_m);
  // The text: nesting by TABs, LF, the shortest numbers.
  const std::string text = test::read_text(tmp / "out.bvh");
  EXPECT_THAT(text, HasSubstr("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 90 0\n"
                              "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
                              "\tJOINT JXYZ\n\t{\n\t\tOFFSET 1.5 10 -0.25\n"));
  EXPECT_THAT(text, HasSubstr("\t\t\t\tCHANNELS 6 Yposition Yrotation Xrotation Zrotation Zposition Xposition\n"));
  EXPECT_THAT(text, HasSubstr("\t\t\t\t\t\t\tEnd Site\n\t\t\t\t\t\t\t{\n\t\t\t\t\t\t\t\tOFFSET 0 7 0\n"));
  EXPECT_THAT(text, HasSubstr("}\nMOTION\nFrames: 25\nFrame Time: 0.0083333\n"));
  EXPECT_EQ(text.find('\r'), std::string::npos);
}

TEST(BvhRoundTrip, NumbersAreTheShortestThatReadBack) {
  BvhDocument doc;
  doc.joints.push_back(BvhJoint{"R", -1, false, {0.1, -0.0, 1e-300}, {BvhChannel::x_rotation}});
  doc.frames = 3;
  doc.values = {1.0 / 3.0, -1e20, 123456789.125};
  doc.frame_time_s = 1.0 / 120.0;
  TempDir tmp;
  write_bvh((tmp / "n.bvh").string(), doc);
  const std::string text = test::read_text(tmp / "n.bvh");
  EXPECT_THAT(text, HasSubstr("OFFSET 0.1 -0 1e-300\n"));
  EXPECT_THAT(text, HasSubstr("Frame Time: 0.008333333333333333\n"));
  EXPECT_THAT(text, HasSubstr("\n0.3333333333333333\n-1e+20\n123456789.125\n"));
  const BvhDocument back = read_bvh_document((tmp / "n.bvh").string());
  EXPECT_TRUE(back.values == doc.values);
  EXPECT_EQ(back.joints[0].offset, doc.joints[0].offset);
  EXPECT_EQ(back.rate_hz(), 120.0);
}

// ---- What the writer refuses ----------------------------------------------------------------

BvhDocument small_document() {
  BvhDocument doc;
  doc.joints.push_back(BvhJoint{"Hips", -1, false, {0, 0, 0},
                                {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position,
                                 BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_rotation}});
  doc.joints.push_back(BvhJoint{"Chest", 0, false, {0, 10, 0}, {BvhChannel::y_rotation}});
  doc.joints.push_back(BvhJoint{"Chest_end", 1, true, {0, 5, 0}, {}});
  doc.frames = 2;
  doc.values = {0, 1, 2, 3, 4, 5, 6, 0, 1, 2, 3, 4, 5, 6};
  doc.frame_time_s = 0.04;
  return doc;
}

/// Expects write_bvh to refuse `doc` with an InputError naming the file and `what`, and to
/// leave an existing file as it was.
void expect_refused(const BvhDocument& doc, const std::string& what) {
  TempDir tmp;
  const fs::path out = tmp / "out.bvh";
  write_text(out, "old");
  const std::string e = test::input_error([&] { write_bvh(out.string(), doc); });
  EXPECT_THAT(e, HasSubstr(out.string() + ": "));
  EXPECT_THAT(e, HasSubstr(what));
  EXPECT_EQ(test::read_text(out), "old");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& f : fs::directory_iterator(tmp.path())) ++files;
  EXPECT_EQ(files, 1u) << "a temporary was left behind";
}

TEST(BvhWriter, TheSmallDocumentIsWritable) {
  TempDir tmp;
  write_bvh((tmp / "ok.bvh").string(), small_document());
  EXPECT_EQ(read_bvh_document((tmp / "ok.bvh").string()).frames, 2u);
}

TEST(BvhWriter, RefusesWhatBvhCannotState) {
  {
    BvhDocument d = small_document();
    d.joints[1].channels = {BvhChannel::x_rotation, BvhChannel::y_rotation, BvhChannel::x_rotation};
    d.values = {0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 1, 2, 3, 4, 5, 6, 7, 8};
    expect_refused(d, "joint Chest lists channel Xrotation twice");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].channels.assign(7, BvhChannel::x_position);
    expect_refused(d, "joint Chest has 7 channels: BVH states at most 6");
  }
  {
    BvhDocument d = small_document();
    d.joints[2].channels = {BvhChannel::x_rotation};
    d.values = {0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7};
    expect_refused(d, "the End Site Chest_end has channels");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].name = "Left Arm";
    expect_refused(d, "the joint name 'Left Arm' cannot be written");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].name = "";
    expect_refused(d, "the joint name '' cannot be written");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].name = "a{b";
    expect_refused(d, "cannot be written");
  }
  {
    BvhDocument d = small_document();
    d.frames = 0;
    d.values.clear();
    expect_refused(d, "no frames");
  }
  {
    BvhDocument d = small_document();
    d.values[8] = std::nan("");
    expect_refused(d, "frame 1, Hips Yposition: the value nan is not a finite number");
  }
  {
    BvhDocument d = small_document();
    d.values[13] = HUGE_VAL;
    expect_refused(d, "frame 1, Chest Yrotation: the value inf is not a finite number");
  }
  {
    BvhDocument d = small_document();
    d.joints[2].offset[1] = std::nan("");
    expect_refused(d, "Chest_end has an OFFSET that is not a finite number");
  }
  {
    BvhDocument d = small_document();
    d.values.pop_back();
    expect_refused(d, "13 values for 2 frames × 7 channels");
  }
  for (const double t : {0.0, -1.0, HUGE_VAL, std::nan("")}) {
    BvhDocument d = small_document();
    d.frame_time_s = t;
    expect_refused(d, "is not a finite number > 0");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].parent = -1;
    expect_refused(d, "joint Chest is a second root");
  }
  {
    BvhDocument d = small_document();
    d.joints[1].parent = 2;
    expect_refused(d, "not an earlier joint");
  }
  {
    BvhDocument d = small_document();
    d.joints.push_back(BvhJoint{"Tail", 2, false, {0, 0, 0}, {}});
    expect_refused(d, "joint Tail is a child of an End Site");
  }
  {
    // Hips → Chest → Chest_end, then Neck under Chest after Leg closed Chest: not nestable.
    BvhDocument d = small_document();
    d.joints.push_back(BvhJoint{"Leg", 0, false, {0, -10, 0}, {}});
    d.joints.push_back(BvhJoint{"Neck", 1, false, {0, 3, 0}, {}});
    expect_refused(d, "not a depth-first walk");
  }
  {
    BvhDocument d = small_document();
    d.joints[0].end_site = true;
    expect_refused(d, "is not a root");
  }
  {
    BvhDocument d;
    expect_refused(d, "no joints");
  }
  {
    BvhDocument d = small_document();
    d.joints[0].channels.clear();
    d.joints[1].channels.clear();
    d.values.clear();
    expect_refused(d, "no CHANNELS");
  }
}

TEST(BvhWriter, AFileWithAChannelTwiceIsRefusedWhenRead) {
  // The reader takes 0 to 6 channels in any order but each type once: a layout with a channel
  // twice (a rotation of four turns) is refused there, so no document of it reaches the writer.
  TempDir tmp;
  write_text(tmp / "twice.bvh",
             "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 4 Xrotation Yrotation Zrotation Xrotation\n"
             "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4\n");
  EXPECT_THAT(test::input_error([&] { read_bvh_document((tmp / "twice.bvh").string()); }),
              HasSubstr("twice.bvh: line 5: joint R lists channel Xrotation twice"));
}

TEST(BvhWriter, ANameWithABlankReadsButIsNotWritten) {
  TempDir tmp;
  write_text(tmp / "blank.bvh",
             "HIERARCHY\nROOT Left  Hip\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n"
             "}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1\n");
  const BvhDocument doc = read_bvh_document((tmp / "blank.bvh").string());
  EXPECT_EQ(doc.joints[0].name, "Left Hip");
  expect_refused(doc, "'Left Hip' cannot be written");
}

}  // namespace
}  // namespace keypose::io
