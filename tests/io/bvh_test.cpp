#include "keypose/io/bvh.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "support/raw_motion.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::distance;
using test::expect_point;
using test::fact;
using test::index_of;
using test::point;
using test::TempDir;
using test::write_text;

/// Hand-computed positions are exact up to the rounding of cos(90°) ≈ 6e-17 times lengths ≤ 400.
constexpr double kExactTolerance = 1e-9;
/// The independent numpy values are printed with 12 significant digits (|x| < 200).
constexpr double kReferenceTolerance = 1e-8;
/// Bone lengths are recomputed from rotated offsets: a few ulps of a length ≤ 2 m (or 100 cm).
constexpr double kBoneLengthTolerance = 1e-9;
constexpr double kCmuUnitM = 0.0254 / 0.45;

/// Reads `text` written to a temporary file and expects an InputError that names the file and
/// `line` and contains `what`.
void expect_input_error(const std::string& text, std::size_t line, const std::string& what) {
  TempDir tmp;
  const fs::path file = tmp / "bad.bvh";
  write_text(file, text);
  try {
    read_bvh(file.string());
    ADD_FAILURE() << "no InputError; expected line " << line << ": " << what;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string() + ": line " + std::to_string(line) + ": "));
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

// ---- Real files -------------------------------------------------------------------------------

// Header facts of the shared BVH files, found independently of the reader:
//   frames_stated / frame time: `grep -a -A2 MOTION FILE`;
//   frame lines: `awk 'f&&NF{n++} /^Frame Time/{f=1} END{print n}' FILE` (2752 and 1901: in these
//     two files the lines agree with "Frames:"; the one-extra-line quirk of other real files is
//     tested on a crafted file below);
//   joints, End Sites, channels: `grep -c -E 'ROOT|JOINT'`, `grep -c 'End Site'`, the sum of the
//     CHANNELS counts (python3 one-liner over re.findall(r'CHANNELS\s+(\d+)')).
// Rotation orders, point names and positions: tests/crosscheck/skeleton_fk.py (numpy).
struct BvhFacts {
  const char* file;
  std::size_t frames;
  double rate_hz;
  std::size_t points;
  const char* first_name;
  std::size_t joints;
  std::size_t end_sites;
  std::size_t channels;
  const char* orders;
  const char* frame_time;
  motion::LengthUnit unit;
  const char* unit_label;
  const char* centre;
  const char* left_hip;
  const char* right_hip;
};
constexpr BvhFacts kSharedBvh[] = {
    {"assimp_cmu_01_01_cgspeed-mb.bvh", 2752, 120.0, 38, "Hips", 31, 7, 96, "ZYX", ".0083333",
     motion::LengthUnit::metre, "CMU units (inches / 0.45) (guessed)", "Hips", "LeftUpLeg",
     "RightUpLeg"},
    {"bandai1_dance-short_normal_001.bvh", 1901, 30.0, 27, "joint_Root", 22, 5, 132, "ZXY",
     "0.0333333", motion::LengthUnit::centimetre, "cm (guessed)", "Hips", "UpperLeg_L",
     "UpperLeg_R"},
};

TEST(BvhShared, ReadsEveryFileWithItsHeaderFacts) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  for (const BvhFacts& f : kSharedBvh) {
    SCOPED_TRACE(f.file);
    const motion::RawMotion m = read_bvh((dir / f.file).string());
    EXPECT_EQ(m.format, "bvh");
    EXPECT_EQ(m.frames, f.frames);
    EXPECT_EQ(m.rate_hz, f.rate_hz);
    EXPECT_EQ(m.names.size(), f.points);
    EXPECT_EQ(m.positions.size(), f.frames * f.points * 3);
    EXPECT_EQ(m.names.front(), f.first_name);
    EXPECT_EQ(m.bones.size(), f.points - 1);  // a tree: every point but the root has a parent
    EXPECT_EQ(fact(m, "joints"), std::to_string(f.joints));
    EXPECT_EQ(fact(m, "end_sites"), std::to_string(f.end_sites));
    EXPECT_EQ(fact(m, "channels_per_frame"), std::to_string(f.channels));
    EXPECT_EQ(fact(m, "rotation_orders"), f.orders);
    EXPECT_EQ(fact(m, "frames_stated"), std::to_string(f.frames));
    EXPECT_EQ(fact(m, "frame_time_s"), f.frame_time);
    EXPECT_EQ(fact(m, "length_unit"), f.unit_label);
    EXPECT_EQ(m.unit, f.unit);
    EXPECT_FALSE(m.unit_stated);
    EXPECT_EQ(m.up_axis, motion::UpAxis::y);
    EXPECT_FALSE(m.up_axis_stated);
    EXPECT_EQ(m.first_time_s, 0.0);
    ASSERT_EQ(m.centre_points.size(), 1u);
    EXPECT_EQ(m.names[m.centre_points[0]], f.centre);
    ASSERT_TRUE(m.heading_pair.has_value());
    EXPECT_EQ(m.names[(*m.heading_pair)[0]], f.left_hip);
    EXPECT_EQ(m.names[(*m.heading_pair)[1]], f.right_hip);
    // Counts agree in these files: the only warning is the unit guess.
    ASSERT_EQ(m.warnings.size(), 1u);
    EXPECT_THAT(m.warnings[0], HasSubstr("states no length unit"));
  }
}

TEST(BvhShared, PositionsMatchAnIndependentImplementation) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  // tests/crosscheck/skeleton_fk.py: CMU in metres (× 0.0254 / 0.45), Bandai in cm.
  const motion::RawMotion cmu = read_bvh((dir / "assimp_cmu_01_01_cgspeed-mb.bvh").string());
  expect_point(cmu, 0, 0, {0.529008622222, 1.00862271111, -0.977606488889}, kReferenceTolerance);
  expect_point(cmu, 0, 3, {0.627090391561, 0.503861594805, -0.930233231111}, kReferenceTolerance);
  expect_point(cmu, 1376, 3, {0.420993327031, 0.513443389811, 1.66575189492}, kReferenceTolerance);
  expect_point(cmu, 2751, 37, {0.275009733395, 0.902318717586, 2.29892862196},
               kReferenceTolerance);
  EXPECT_EQ(cmu.names[3], "LeftLeg");
  EXPECT_EQ(cmu.names[37], "RThumb_end");

  const motion::RawMotion bandai = read_bvh((dir / "bandai1_dance-short_normal_001.bvh").string());
  expect_point(bandai, 0, 3, {1.89569881335, 117.415745768, -194.235666462}, kReferenceTolerance);
  expect_point(bandai, 950, 3, {-5.15125976239, 137.537502896, -76.978605364},
               kReferenceTolerance);
  expect_point(bandai, 1900, 26, {-42.9209931837, 9.47379513984, -25.6043668792},
               kReferenceTolerance);
  EXPECT_EQ(bandai.names[3], "Chest");
  EXPECT_EQ(bandai.names[26], "Toes_R_end");
  // The root never moves (Hips carries the trajectory).
  for (std::size_t f : {0u, 950u, 1900u}) expect_point(bandai, f, 0, {0, 0, 0}, 0.0);
}

TEST(BvhShared, BoneLengthsStayConstantAcrossFrames) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  for (const BvhFacts& f : kSharedBvh) {
    SCOPED_TRACE(f.file);
    const motion::RawMotion m = read_bvh((dir / f.file).string());
    for (const motion::Bone& b : m.bones) {
      // Bandai's Hips hangs off a static root by its position channels: that "bone" is the
      // trajectory, not a limb.
      if (m.names[b.from.a] == "joint_Root") continue;
      const double first = distance(m, 0, b.from.a, b.to.a);
      for (std::size_t fr = 1; fr < m.frames; ++fr) {
        const double d = distance(m, fr, b.from.a, b.to.a);
        if (std::abs(d - first) > kBoneLengthTolerance * std::max(1.0, first)) {
          ADD_FAILURE() << m.names[b.from.a] << " → " << m.names[b.to.a] << " frame " << fr << ": "
                        << d << " vs " << first;
          break;
        }
      }
    }
  }
  // And they are the OFFSET lengths: CMU LeftUpLeg → LeftLeg, OFFSET 2.44811 -6.72613 0.
  const motion::RawMotion cmu = read_bvh((dir / "assimp_cmu_01_01_cgspeed-mb.bvh").string());
  EXPECT_NEAR(distance(cmu, 100, index_of(cmu, "LeftUpLeg"), index_of(cmu, "LeftLeg")),
              std::hypot(2.44811, 6.72613) * kCmuUnitM, kBoneLengthTolerance);
}

TEST(BvhShared, CrlfAndLfGiveIdenticalResults) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/bvh");
  TempDir tmp;
  for (const BvhFacts& f : kSharedBvh) {
    SCOPED_TRACE(f.file);
    const std::string lf = test::read_text(dir / f.file);
    ASSERT_EQ(lf.find('\r'), std::string::npos);  // both shared files are LF
    std::string crlf;
    for (const char c : lf) {
      if (c == '\n') crlf += '\r';
      crlf += c;
    }
    write_text(tmp / "crlf.bvh", crlf);
    const motion::RawMotion a = read_bvh((dir / f.file).string());
    const motion::RawMotion b = read_bvh((tmp / "crlf.bvh").string());
    EXPECT_EQ(a.frames, b.frames);
    EXPECT_EQ(a.names, b.names);
    EXPECT_EQ(a.positions, b.positions);  // bit for bit
    EXPECT_EQ(a.bones, b.bones);
    EXPECT_EQ(a.rate_hz, b.rate_hz);
  }
}

// ---- Forward kinematics on a crafted hierarchy --------------------------------------------------

// Hips (6 channels) → Chest (3 channels) → Head (6 channels: position channels replace its
// OFFSET) → End Site, every joint with the rotation order under test. Sized like a person in cm,
// so the unit guess is cm and the numbers stay as written.
std::string crafted_bvh(const std::string& order, const std::array<double, 3>& root_xyz_deg,
                        const std::array<double, 3>& chest_xyz_deg,
                        const std::array<double, 3>& head_xyz_deg, const char* eol = "\n",
                        std::string child_order = "") {
  if (child_order.empty()) child_order = order;
  auto channels = [](const std::string& o) {
    std::string s;
    for (const char a : o) s += std::string(" ") + a + "rotation";
    return s;
  };
  const std::string rot = channels(order), child_rot = channels(child_order);
  auto values_in = [](const std::string& o, const std::array<double, 3>& xyz) {
    std::string s;
    for (const char a : o) {
      const double v = xyz[static_cast<std::size_t>(a - 'X')];
      s += " " + std::to_string(static_cast<int>(v));
    }
    return s;
  };
  auto values = [&](const std::array<double, 3>& xyz) { return values_in(order, xyz); };
  auto child_values = [&](const std::array<double, 3>& xyz) { return values_in(child_order, xyz); };
  const std::string e = eol;
  return "HIERARCHY" + e + "ROOT Hips" + e + "{" + e + "\tOFFSET 1 2 3" + e +
         "\tCHANNELS 6 Xposition Yposition Zposition" + rot + e + "\tJOINT Chest" + e + "\t{" + e +
         "\t\tOFFSET 0 100 0" + e + "\t\tCHANNELS 3" + child_rot + e + "\t\tJOINT Head" + e + "\t\t{" +
         e + "\t\t\tOFFSET 0 50 0" + e + "\t\t\tCHANNELS 6 Xposition Yposition Zposition" + child_rot +
         e + "\t\t\tEnd Site" + e + "\t\t\t{" + e + "\t\t\t\tOFFSET 0 0 20" + e + "\t\t\t}" + e +
         "\t\t}" + e + "\t}" + e + "}" + e + "MOTION" + e + "Frames:\t2" + e +
         "Frame Time:\t0.04" + e +
         // Frame 0: the rest pose (Head's position channels equal its OFFSET).
         "10 20 30 0 0 0 0 0 0 0 50 0 0 0 0" + e +
         // Frame 1: Hips at (100, 200, 300) rotated; Chest rotated; Head moved to (0, 70, 0).
         "100 200 300" + values(root_xyz_deg) + child_values(chest_xyz_deg) + " 0 70 0" +
         child_values(head_xyz_deg) + e;
}

struct OrderCase {
  const char* order;
  // Columns of the Hips rotation R0 = R_a(θa) · R_b(θb) · R_c(θc) (a, b, c as listed) for
  // θx = 90°, θy = 90°, θz = −90°, derived by hand from
  //   Rx(90): x→x, y→z, z→−y;   Ry(90): x→−z, y→y, z→x;   Rz(−90): x→−y, y→x, z→z,
  // applying R_c first. E.g. XYZ, R0·x: Rz: x→−y; Ry: −y→−y; Rx: −y→−z, so R0·x = (0, 0, −1).
  std::array<double, 3> r0x, r0y, r0z;
};
// gtest prints the order, not the struct's bytes.
void PrintTo(const OrderCase& c, std::ostream* os) { *os << c.order; }
constexpr OrderCase kOrders[] = {
    {"XYZ", {0, 0, -1}, {0, 1, 0}, {1, 0, 0}},   {"XZY", {0, 1, 0}, {1, 0, 0}, {0, 0, -1}},
    {"YXZ", {-1, 0, 0}, {0, 0, -1}, {0, -1, 0}}, {"YZX", {0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
    {"ZXY", {1, 0, 0}, {0, 0, 1}, {0, -1, 0}},   {"ZYX", {0, 0, -1}, {0, -1, 0}, {-1, 0, 0}},
};

class BvhRotationOrder : public ::testing::TestWithParam<OrderCase> {};

void expect_hand_computed(const OrderCase& c, const std::string& child_order) {
  TempDir tmp;
  const fs::path file = tmp / "fk.bvh";
  // Hips: x 90, y 90, z −90 (written in the listed order). Chest: x 90 only, so Chest·y = z.
  // Head: y 90 only, so Head·z = x.
  write_text(file, crafted_bvh(c.order, {90, 90, -90}, {90, 0, 0}, {0, 90, 0}, "\n", child_order));
  const motion::RawMotion m = read_bvh(file.string());
  ASSERT_EQ(m.frames, 2u);
  ASSERT_EQ(m.names, (std::vector<std::string>{"Hips", "Chest", "Head", "Head_end"}));
  EXPECT_EQ(m.unit, motion::LengthUnit::centimetre);
  const std::string orders = child_order.empty() || child_order == c.order
                                 ? std::string(c.order)
                                 : std::string(c.order) + ", " + child_order;
  EXPECT_EQ(fact(m, "rotation_orders"), orders) << "each order used, in order of first use";

  // Frame 0, no rotation: Hips at its position channels (1 2 3 OFFSET replaced by 10 20 30),
  // Chest 100 above, Head 50 above (position channels = OFFSET), End Site 20 ahead in z.
  expect_point(m, 0, 0, {10, 20, 30}, kExactTolerance);
  expect_point(m, 0, 1, {10, 120, 30}, kExactTolerance);
  expect_point(m, 0, 2, {10, 170, 30}, kExactTolerance);
  expect_point(m, 0, 3, {10, 170, 50}, kExactTolerance);

  // Frame 1: P = (100, 200, 300); Chest = P + R0·(0, 100, 0);
  // Head = Chest + R0·Rx(90)·(0, 70, 0) = Chest + 70·R0·z;
  // End = Head + R0·Rx(90)·Ry(90)·(0, 0, 20) = Head + 20·R0·x.
  auto add = [](std::array<double, 3> p, double s, const std::array<double, 3>& v) {
    for (std::size_t k = 0; k < 3; ++k) p[k] += s * v[k];
    return p;
  };
  const std::array<double, 3> hips = {100, 200, 300};
  const auto chest = add(hips, 100, c.r0y);
  const auto head = add(chest, 70, c.r0z);
  const auto end = add(head, 20, c.r0x);
  expect_point(m, 1, 0, hips, kExactTolerance);
  expect_point(m, 1, 1, chest, kExactTolerance);
  expect_point(m, 1, 2, head, kExactTolerance);
  expect_point(m, 1, 3, end, kExactTolerance);
}

TEST_P(BvhRotationOrder, MatchesHandComputedPositions) { expect_hand_computed(GetParam(), ""); }

// Real files mix rotation orders per joint: Hips in the order under test, Chest and Head in the
// reverse order. Their single-axis rotations are the same in any order, so the expected positions
// are the case's; reading the children's channels in the root's order would put 90° on another axis.
TEST_P(BvhRotationOrder, EachJointKeepsItsOwnOrder) {
  const std::string order = GetParam().order;
  expect_hand_computed(GetParam(), std::string(order.rbegin(), order.rend()));
}

std::string order_name(const ::testing::TestParamInfo<OrderCase>& param) {
  return param.param.order;
}
INSTANTIATE_TEST_SUITE_P(AllSixOrders, BvhRotationOrder, ::testing::ValuesIn(kOrders), order_name);

TEST(BvhRotationOrderExamples, HandComputedExamplesSpelledOut) {
  // Two of the cases above written out in full, independent of the column table.
  TempDir tmp;
  write_text(tmp / "xyz.bvh", crafted_bvh("XYZ", {90, 90, -90}, {90, 0, 0}, {0, 90, 0}));
  write_text(tmp / "zxy.bvh", crafted_bvh("ZXY", {90, 90, -90}, {90, 0, 0}, {0, 90, 0}));
  const motion::RawMotion xyz = read_bvh((tmp / "xyz.bvh").string());
  expect_point(xyz, 1, 1, {100, 300, 300}, kExactTolerance);
  expect_point(xyz, 1, 2, {170, 300, 300}, kExactTolerance);
  expect_point(xyz, 1, 3, {170, 300, 280}, kExactTolerance);
  const motion::RawMotion zxy = read_bvh((tmp / "zxy.bvh").string());
  expect_point(zxy, 1, 1, {100, 200, 400}, kExactTolerance);
  expect_point(zxy, 1, 2, {100, 130, 400}, kExactTolerance);
  expect_point(zxy, 1, 3, {120, 130, 400}, kExactTolerance);
}

TEST(BvhForwardKinematics, PositiveAnglesTurnCounterClockwise) {
  // Zrotation 30 carries the x axis towards y: the child at OFFSET (100, 0, 0) lands at
  // (100 cos 30°, 100 sin 30°, 0) = (86.6025403784, 50, 0). A tall End Site keeps the unit cm.
  TempDir tmp;
  write_text(tmp / "sign.bvh",
             "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Yrotation Xrotation\n"
             " JOINT B\n {\n  OFFSET 100 0 0\n  End Site\n  {\n   OFFSET 0 0 0\n  }\n }\n"
             " End Site\n {\n  OFFSET 0 170 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n"
             "30 0 0\n");
  const motion::RawMotion m = read_bvh((tmp / "sign.bvh").string());
  ASSERT_EQ(m.names, (std::vector<std::string>{"A", "B", "B_end", "A_end"}));
  expect_point(m, 0, 1, {86.6025403784, 50, 0}, 1e-9);
  expect_point(m, 0, 2, {86.6025403784, 50, 0}, 1e-9);
  expect_point(m, 0, 3, {-85, 147.224318643, 0}, 1e-9);  // (−170 sin 30°, 170 cos 30°, 0)
  EXPECT_EQ(m.bones, (std::vector<motion::Bone>{{{0, 0}, {1, 1}}, {{1, 1}, {2, 2}}, {{0, 0}, {3, 3}}}));
}

TEST(BvhForwardKinematics, OnePositionChannelReplacesOnlyItsAxis) {
  TempDir tmp;
  write_text(tmp / "ypos.bvh",
             "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n JOINT S\n {\n"
             "  OFFSET 5 150 7\n  CHANNELS 1 Yposition\n  End Site\n  {\n   OFFSET 0 20 0\n  }\n"
             " }\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0 160\n");
  const motion::RawMotion m = read_bvh((tmp / "ypos.bvh").string());
  expect_point(m, 0, 1, {5, 160, 7}, kExactTolerance);
  expect_point(m, 0, 2, {5, 180, 7}, kExactTolerance);
}

TEST(BvhText, CrlfLfAndCrGiveIdenticalResults) {
  TempDir tmp;
  write_text(tmp / "lf.bvh", crafted_bvh("ZYX", {10, 20, 30}, {5, 6, 7}, {1, 2, 3}, "\n"));
  write_text(tmp / "crlf.bvh", crafted_bvh("ZYX", {10, 20, 30}, {5, 6, 7}, {1, 2, 3}, "\r\n"));
  write_text(tmp / "cr.bvh", crafted_bvh("ZYX", {10, 20, 30}, {5, 6, 7}, {1, 2, 3}, "\r"));
  const motion::RawMotion lf = read_bvh((tmp / "lf.bvh").string());
  const motion::RawMotion crlf = read_bvh((tmp / "crlf.bvh").string());
  const motion::RawMotion cr = read_bvh((tmp / "cr.bvh").string());
  EXPECT_EQ(lf.positions, crlf.positions);
  EXPECT_EQ(lf.positions, cr.positions);
  EXPECT_EQ(lf.names, crlf.names);
  EXPECT_EQ(lf.facts, crlf.facts);
}

TEST(BvhText, GluedBracesTabsAndBlankLinesAreRead) {
  TempDir tmp;
  write_text(tmp / "glued.bvh",
             "\xEF\xBB\xBFHIERARCHY\n\nROOT Hips{\n\tOFFSET\t0 0 0\n\tCHANNELS 3 Xposition Yposition "
             "Zposition\n\tEnd Site{\tOFFSET 0 170 0 }\n}\nMOTION\nFrames:2\nFrame Time:0.5\n"
             "1 2 3\n\n\t4 5 6\t\n\n");
  const motion::RawMotion m = read_bvh((tmp / "glued.bvh").string());
  EXPECT_EQ(m.frames, 2u);
  EXPECT_EQ(m.rate_hz, 2.0);
  expect_point(m, 1, 0, {4, 5, 6}, 0.0);
  expect_point(m, 1, 1, {4, 175, 6}, 0.0);
  EXPECT_EQ(m.warnings.size(), 1u);  // only the unit guess
}

// ---- Frame counts, rate, unit, centre -----------------------------------------------------------

std::string one_joint_bvh(const std::string& frames_line, std::size_t lines,
                          const std::string& frame_time = "0.04", double height = 170) {
  std::string s = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
                  " End Site\n {\n  OFFSET 0 " + std::to_string(height) +
                  " 0\n }\n}\nMOTION\n" + frames_line + "\nFrame Time: " + frame_time + "\n";
  for (std::size_t i = 0; i < lines; ++i) s += std::to_string(i) + " 0 0\n";
  return s;
}

TEST(BvhFrames, TheLinesWinOverFramesWithAWarning) {
  TempDir tmp;
  struct Case {
    const char* frames_line;
    std::size_t lines;
  };
  // One extra frame line (the real-file quirk), one missing, and an absurd count: the reader
  // must not allocate from "Frames:" (ASan would stop a 10^12-frame allocation).
  for (const Case& c : {Case{"Frames: 2", 3}, Case{"Frames: 4", 3}, Case{"Frames: 999999999999", 3},
                        Case{"Frames:\t0", 3}}) {
    SCOPED_TRACE(c.frames_line);
    write_text(tmp / "n.bvh", one_joint_bvh(c.frames_line, c.lines));
    const motion::RawMotion m = read_bvh((tmp / "n.bvh").string());
    EXPECT_EQ(m.frames, 3u);
    EXPECT_EQ(m.positions.size(), 3u * 2u * 3u);
    expect_point(m, 2, 0, {2, 0, 0}, 0.0);
    ASSERT_EQ(m.warnings.size(), 2u);
    EXPECT_THAT(m.warnings[0], HasSubstr("but the file holds 3 frame lines"));
  }
  write_text(tmp / "ok.bvh", one_joint_bvh("Frames: 3", 3));
  EXPECT_EQ(read_bvh((tmp / "ok.bvh").string()).warnings.size(), 1u);  // the unit guess only
}

TEST(BvhFrames, RateIsTheWholeNumberTheFrameTimeRounds) {
  TempDir tmp;
  struct Case {
    const char* frame_time;
    double rate_hz;
  };
  for (const Case& c : {Case{"0.0333333", 30.0}, Case{".0083333", 120.0}, Case{"0.04", 25.0},
                        Case{"0.016667", 60.0}, Case{"0.0123", 1.0 / 0.0123},
                        Case{"0.033", 1.0 / 0.033}, Case{"8.3333e-3", 1.0 / 8.3333e-3}}) {
    SCOPED_TRACE(c.frame_time);
    write_text(tmp / "r.bvh", one_joint_bvh("Frames: 1", 1, c.frame_time));
    const motion::RawMotion m = read_bvh((tmp / "r.bvh").string());
    EXPECT_EQ(m.rate_hz, c.rate_hz);
    EXPECT_EQ(fact(m, "frame_time_s"), c.frame_time);
  }
}

TEST(BvhFrames, AFrameTimeBelowAMicrosecondIsRefusedOnItsLine) {
  // FuzzRegression (csv, the same in BVH): 1 / 1e-300 s reached prepare as a frame rate.
  TempDir tmp;
  write_text(tmp / "fast.bvh", one_joint_bvh("Frames: 1", 1, "1e-300"));
  try {
    (void)read_bvh((tmp / "fast.bvh").string());
    ADD_FAILURE() << "a frame time of 1e-300 s was read";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("fast.bvh"));
    EXPECT_THAT(e.what(), HasSubstr("line 13: "));
    EXPECT_THAT(e.what(), HasSubstr("the frame time '1e-300' s is a rate above 1e+06 Hz"));
  }
  write_text(tmp / "fastest.bvh", one_joint_bvh("Frames: 1", 1, "0.000001"));
  EXPECT_EQ(read_bvh((tmp / "fastest.bvh").string()).rate_hz, 1e6);
}

TEST(BvhUnits, GuessedFromTheStandingHeight) {
  TempDir tmp;
  struct Case {
    double height;
    motion::LengthUnit unit;
    double metres_per_unit;  // 1 when left as stored
    const char* label;
  };
  for (const Case& c : {Case{1.7, motion::LengthUnit::metre, 1.0, "m (guessed)"},
                        Case{165, motion::LengthUnit::centimetre, 1.0, "cm (guessed)"},
                        Case{1800, motion::LengthUnit::millimetre, 1.0, "mm (guessed)"},
                        Case{67, motion::LengthUnit::metre, 0.0254, "inches (guessed)"},
                        Case{30, motion::LengthUnit::metre, kCmuUnitM,
                             "CMU units (inches / 0.45) (guessed)"}}) {
    SCOPED_TRACE(c.label);
    write_text(tmp / "u.bvh", one_joint_bvh("Frames: 1", 1, "0.01", c.height));
    const motion::RawMotion m = read_bvh((tmp / "u.bvh").string());
    EXPECT_EQ(m.unit, c.unit);
    EXPECT_FALSE(m.unit_stated);
    EXPECT_EQ(fact(m, "length_unit"), c.label);
    expect_point(m, 0, 1, {0, c.height * c.metres_per_unit, 0}, 1e-12);
    ASSERT_FALSE(m.warnings.empty());
    EXPECT_THAT(m.warnings.back(), HasSubstr("guessed"));
  }
}

TEST(BvhCentre, StaticRootHandsTheCentreToHips) {
  TempDir tmp;
  // Root static (no channels), Hips carries the trajectory: centre = Hips. Heading pair by name.
  write_text(tmp / "c.bvh",
             "HIERARCHY\nROOT Reference\n{\n OFFSET 0 0 0\n JOINT mixamorig:Hips\n {\n"
             "  OFFSET 0 90 0\n  CHANNELS 3 Xposition Yposition Zposition\n"
             "  JOINT Left_Hip\n  {\n   OFFSET 10 0 0\n   End Site\n   {\n    OFFSET 0 -90 0\n   }\n"
             "  }\n  JOINT Right_Hip\n  {\n   OFFSET -10 0 0\n   End Site\n   {\n    OFFSET 0 -90 0\n"
             "   }\n  }\n  End Site\n  {\n   OFFSET 0 80 0\n  }\n }\n}\nMOTION\nFrames: 2\n"
             "Frame Time: 0.01\n0 90 0\n5 90 0\n");
  const motion::RawMotion m = read_bvh((tmp / "c.bvh").string());
  EXPECT_EQ(m.names[m.centre_points.at(0)], "mixamorig:Hips");
  ASSERT_TRUE(m.heading_pair);
  EXPECT_EQ(m.names[(*m.heading_pair)[0]], "Left_Hip");
  EXPECT_EQ(m.names[(*m.heading_pair)[1]], "Right_Hip");

  // A moving root is the centre; no hip names, no heading pair.
  write_text(tmp / "m.bvh", one_joint_bvh("Frames: 2", 2));
  const motion::RawMotion r = read_bvh((tmp / "m.bvh").string());
  EXPECT_EQ(r.centre_points, (std::vector<std::size_t>{0}));
  EXPECT_FALSE(r.heading_pair);
}

TEST(BvhNames, DuplicatesAreMadeUniqueWithAWarning) {
  TempDir tmp;
  write_text(tmp / "d.bvh",
             "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
             " JOINT Arm\n {\n  OFFSET 0 170 0\n }\n JOINT Arm\n {\n  OFFSET 0 160 0\n }\n}\n"
             "MOTION\nFrames: 1\nFrame Time: 0.01\n0 0 0\n");
  const motion::RawMotion m = read_bvh((tmp / "d.bvh").string());
  EXPECT_EQ(m.names, (std::vector<std::string>{"A", "Arm", "Arm_2"}));
  EXPECT_THAT(m.warnings.front(), HasSubstr("'Arm' appears more than once"));
}

TEST(BvhNames, ManyRepeatsOfOneNameStayLinear) {
  // 30000 siblings all named X: X, X_2 … X_30000, in well under a second.
  std::string s = "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n";
  for (int i = 0; i < 30000; ++i) s += "JOINT X{OFFSET 0 170 0}\n";
  s += "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0\n";
  TempDir tmp;
  write_text(tmp / "many.bvh", s);
  const motion::RawMotion m = read_bvh((tmp / "many.bvh").string());
  ASSERT_EQ(m.names.size(), 30001u);
  EXPECT_EQ(m.names[1], "X");
  EXPECT_EQ(m.names[30000], "X_30000");
  EXPECT_THAT(m.warnings.front(), HasSubstr("29999 later joints get a suffix"));
}

// ---- Malformed files ------------------------------------------------------------------------------

// A small valid file; its line numbers are used below.
const std::vector<std::string> kGoodLines = {
    "HIERARCHY",                                                              // 1
    "ROOT Hips",                                                              // 2
    "{",                                                                      // 3
    "\tOFFSET 0 0 0",                                                         // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",  // 5
    "\tJOINT Chest",                                                          // 6
    "\t{",                                                                    // 7
    "\t\tOFFSET 0 10 0",                                                      // 8
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation",                           // 9
    "\t\tEnd Site",                                                           // 10
    "\t\t{",                                                                  // 11
    "\t\t\tOFFSET 0 5 0",                                                     // 12
    "\t\t}",                                                                  // 13
    "\t}",                                                                    // 14
    "}",                                                                      // 15
    "MOTION",                                                                 // 16
    "Frames: 2",                                                              // 17
    "Frame Time: 0.04",                                                       // 18
    "0 90 0 0 0 0 0 0 0",                                                     // 19
    "1 90 0 0 0 0 0 0 0",                                                     // 20
};

std::string join(const std::vector<std::string>& lines, std::size_t count) {
  std::string s;
  for (std::size_t i = 0; i < count && i < lines.size(); ++i) s += lines[i] + "\n";
  return s;
}

/// The good file with line `number` (from 1) replaced.
std::string with_line(std::size_t number, const std::string& text) {
  std::vector<std::string> lines = kGoodLines;
  lines[number - 1] = text;
  return join(lines, lines.size());
}

TEST(BvhMalformed, GoodFileReads) {
  TempDir tmp;
  write_text(tmp / "good.bvh", join(kGoodLines, kGoodLines.size()));
  EXPECT_EQ(read_bvh((tmp / "good.bvh").string()).frames, 2u);
}

TEST(BvhMalformed, TruncatedAtEverySection) {
  expect_input_error("", 1, "expected HIERARCHY, found the end of the file");
  expect_input_error(join(kGoodLines, 1), 1, "expected ROOT, found the end of the file");
  expect_input_error(join(kGoodLines, 2), 2, "expected '{' opening Hips, found the end of the file");
  expect_input_error(join(kGoodLines, 7), 7,
                     "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint Chest (2 braces "
                     "still open), found the end of the file");
  expect_input_error(join(kGoodLines, 7) + "\t\tOFFSET 0 10", 8,
                     "expected the z of OFFSET (a number), found the end of the file");
  expect_input_error(join(kGoodLines, 8) + "\t\tCHANNELS 3 Zrotation", 9,
                     "expected a channel name (Xposition … Zrotation; CHANNELS says 3, 1 given), "
                     "found the end of the file");
  expect_input_error(join(kGoodLines, 12), 12, "in the End Site of Chest (3 braces still open)");
  expect_input_error(join(kGoodLines, 15), 15, "expected MOTION after the hierarchy, found the end");
  expect_input_error(join(kGoodLines, 16), 16, "expected 'Frames:', found the end of the file");
  expect_input_error(join(kGoodLines, 17), 17, "expected 'Frame Time:', found the end of the file");
  expect_input_error(join(kGoodLines, 18), 18, "expected frame lines after 'Frame Time:'");
  expect_input_error(join(kGoodLines, 19) + "1 90 0 0", 20,
                     "frame 1 holds 4 values, the hierarchy's CHANNELS need 9 (truncated line?)");
}

TEST(BvhMalformed, EveryBytePrefixIsAnInputErrorOrAValidFile) {
  // Never a crash (run under ASan/UBSan too): every cut either reads or is an InputError that
  // names the file and a line.
  const std::string good = join(kGoodLines, kGoodLines.size());
  const std::size_t data_start = good.find("0 90 0");
  TempDir tmp;
  const fs::path file = tmp / "cut.bvh";
  for (std::size_t cut = 0; cut < good.size(); ++cut) {
    write_text(file, good.substr(0, cut));
    try {
      const motion::RawMotion m = read_bvh(file.string());
      // Only whole frame lines read.
      EXPECT_GE(cut, data_start) << "cut at byte " << cut;
      EXPECT_GE(m.frames, 1u);
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ": line ")) << "cut at byte " << cut;
    }
  }
}

TEST(BvhMalformed, LyingCountsAndBadValues) {
  // CHANNELS says 6, three names follow, then a keyword.
  expect_input_error(with_line(9, "\t\tCHANNELS 6 Zrotation Xrotation Yrotation"), 10,
                     "expected a channel name (Xposition … Zrotation; CHANNELS says 6, 3 given), "
                     "found 'End'");
  expect_input_error(with_line(9, "\t\tCHANNELS 7 Zrotation Xrotation Yrotation"), 9,
                     "expected a channel count (0 to 6), found '7'");
  expect_input_error(with_line(9, "\t\tCHANNELS three Zrotation Xrotation Yrotation"), 9,
                     "expected a channel count (0 to 6), found 'three'");
  expect_input_error(with_line(9, "\t\tCHANNELS 3 Zrotation Wrotation Yrotation"), 9,
                     "found 'Wrotation'");
  expect_input_error(with_line(9, "\t\tCHANNELS 3 Zrotation Xrotation Zrotation"), 9,
                     "joint Chest lists channel Zrotation twice");
  // A frame line with one value too many, and one with too few.
  expect_input_error(with_line(19, "0 90 0 0 0 0 0 0 0 0"), 19,
                     "frame 0 holds 10 values, the hierarchy's CHANNELS need 9");
  expect_input_error(with_line(20, "1 90 0 0 0 0 0 0"), 20, "frame 1 holds 8 values");
  // Values that are not finite numbers.
  expect_input_error(with_line(20, "1 90 abc 0 0 0 0 0 0"), 20,
                     "value 3 of frame 1 (Hips Zposition): expected a number, found 'abc'");
  expect_input_error(with_line(19, "0 90 0 0 0 0 0 nan 0"), 19,
                     "value 8 of frame 0 (Chest Xrotation): expected a number, found 'nan'");
  expect_input_error(with_line(19, "0 90 0 0 0 0 0 inf 0"), 19, "found 'inf'");
  expect_input_error(with_line(19, "0 90 0 0 0 1.0.0 0 0 0"), 19, "found '1.0.0'");
  expect_input_error(with_line(19, "0 90 0 0 0 1e999 0 0 0"), 19, "found '1e999'");
  expect_input_error(with_line(8, "\t\tOFFSET 0 ten 0"), 8,
                     "expected the y of OFFSET (a number), found 'ten'");
  // Frame counts and frame times that are not what they must be.
  expect_input_error(with_line(17, "Frames: 1e12"), 17,
                     "expected a whole number of frames after 'Frames:', found '1e12'");
  expect_input_error(with_line(17, "Frames: -3"), 17, "found '-3'");
  expect_input_error(with_line(17, "Frames: 99999999999999999999999999"), 17,
                     "expected a whole number of frames");
  expect_input_error(with_line(17, "Frame: 2"), 17, "expected 'Frames:', found 'Frame:'");
  expect_input_error(with_line(18, "Frame Time: 0"), 18, "expected a frame time in seconds (> 0)");
  expect_input_error(with_line(18, "Frame Time: -0.04"), 18, "found '-0.04'");
  expect_input_error(with_line(18, "Frame Time: fast"), 18, "found 'fast'");
  expect_input_error(with_line(18, "Frame Time: 0.04 0 90"), 18,
                     "expected the end of the line after the frame time, found '0'");
  expect_input_error(with_line(18, "Frame Tim: 0.04"), 18, "expected 'Frame Time:', found 'Tim:'");
}

TEST(BvhMalformed, UnbalancedBracesAndMisplacedKeywords) {
  // A missing '}': MOTION arrives while Hips is still open.
  std::vector<std::string> lines = kGoodLines;
  lines.erase(lines.begin() + 13);  // line 14 "\t}"
  expect_input_error(join(lines, lines.size()), 15,
                     "expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint Hips (1 braces "
                     "still open), found 'MOTION'");
  // One '}' too many.
  expect_input_error(with_line(15, "}\n}"), 16,
                     "expected MOTION, found '}': unbalanced braces (one '}' too many)");
  // A missing '{'.
  expect_input_error(with_line(7, ""), 8, "expected '{' opening Chest, found 'OFFSET'");
  // JOINT inside an End Site; CHANNELS inside an End Site.
  expect_input_error(with_line(12, "\t\t\tJOINT Hand"), 12,
                     "expected OFFSET or '}' in the End Site of Chest");
  expect_input_error(with_line(12, "\t\t\tCHANNELS 0"), 12, "found 'CHANNELS'");
  // A joint without OFFSET; two OFFSETs.
  expect_input_error(with_line(8, ""), 14, "joint Chest (line 6) closes without an OFFSET");
  expect_input_error(with_line(8, "\t\tOFFSET 0 10 0 OFFSET 1 1 1"), 8, "a second OFFSET in Chest");
  // "End" not followed by "Site"; an unknown keyword; no joint name.
  expect_input_error(with_line(10, "\t\tEnd Sight"), 10, "expected 'Site' after 'End', found 'Sight'");
  expect_input_error(with_line(10, "\t\tSCALE 2"), 10, "found 'SCALE'");
  expect_input_error(with_line(6, "\tJOINT"), 6, "expected a joint name after JOINT, found the end of the line");
  // A second skeleton; no hierarchy header; binary garbage.
  expect_input_error(with_line(16, "ROOT Other"), 16, "found a second ROOT");
  expect_input_error(with_line(1, "HIERACHY"), 1, "expected HIERARCHY, found 'HIERACHY'");
  expect_input_error(std::string("\x01\x02\xff garbage"), 1, "expected HIERARCHY, found '\\x01\\x02\\xff'");
  // No channels at all.
  expect_input_error(
      "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n", 2,
      "the hierarchy declares no CHANNELS");
}

TEST(BvhMalformed, MissingFileNamesThePath) {
  TempDir tmp;
  const std::string path = (tmp / "absent.bvh").string();
  try {
    read_bvh(path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
}

TEST(BvhMalformed, DeepNestingDoesNotExhaustTheStack) {
  // 20000 nested joints: the parser and forward kinematics are iterative.
  constexpr std::size_t kDepth = 20000;
  std::string s = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
  for (std::size_t i = 1; i < kDepth; ++i) s += "JOINT J" + std::to_string(i) + " { OFFSET 0 1 0\n";
  for (std::size_t i = 1; i < kDepth; ++i) s += "}";
  s += "\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n0\n";
  TempDir tmp;
  write_text(tmp / "deep.bvh", s);
  const motion::RawMotion m = read_bvh((tmp / "deep.bvh").string());
  EXPECT_EQ(m.names.size(), kDepth);
  // 19999 units tall: as mm that is 20 m, the guess nearest 1.7 m (cm would be 200 m).
  EXPECT_EQ(m.unit, motion::LengthUnit::millimetre);
}

TEST(BvhMalformed, ProvenButAbsurdSizesAreRefused) {
  // 3000 joints without channels and 100000 one-value frame lines: 3·10^8 points, more than
  // the reader allows, refused before allocating them.
  std::string s = "HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n";
  for (int i = 0; i < 3000; ++i) s += "JOINT J" + std::to_string(i) + "{OFFSET 0 1 0}\n";
  s += "}\nMOTION\nFrames: 100000\nFrame Time: 0.01\n";
  for (int i = 0; i < 100000; ++i) s += "0\n";
  TempDir tmp;
  write_text(tmp / "big.bvh", s);
  try {
    read_bvh((tmp / "big.bvh").string());
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("exceed the reader's limit"));
  }
}

}  // namespace
}  // namespace keypose::io
