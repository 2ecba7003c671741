#include "keypose/io/amc.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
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
using test::fact;
using test::point;
using test::TempDir;
using test::write_text;

/// Metres per CMU ASF unit (":units length 0.45": a unit is 1/0.45 inch).
constexpr double kUnitM = 0.0254 / 0.45;
/// Hand-computed ends are exact up to cos(90°) ≈ 6e-17 rounding on lengths ≤ 20 units.
constexpr double kExactToleranceM = 1e-12;
/// The independent numpy values are printed with 12 significant digits (|x| < 3 m).
constexpr double kReferenceToleranceM = 1e-10;
/// Bone lengths recomputed from world positions: a few ulps of lengths ≤ 0.5 m.
constexpr double kBoneLengthToleranceM = 1e-12;

/// `units` are ASF units; the reader returns metres.
void expect_point_units(const motion::RawMotion& m, std::size_t frame, std::size_t p,
                        std::array<double, 3> units) {
  const auto got = point(m, frame, p);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(got[k], units[k] * kUnitM, kExactToleranceM)
        << m.names[p] << " frame " << frame << " axis " << "xyz"[k];
  }
}

void expect_point_m(const motion::RawMotion& m, std::size_t frame, std::size_t p,
                    std::array<double, 3> metres) {
  test::expect_point(m, frame, p, metres, kReferenceToleranceM);
}

std::string strip_cr(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c != '\r') out += c;
  }
  return out;
}

// ---- Real files -------------------------------------------------------------------------------

// Facts of the shared CMU files, found independently of the reader:
//   frames: `grep -c $'^[0-9][0-9]*\r$' FILE.amc` (1123 and 1197; they count from 1 up by one);
//   bones: `grep -c 'begin' FILE.asf` minus the :hierarchy's one (30); dofs per frame: 6 for the
//   root plus the dof tokens of every bone (62); CRLF: `grep -c $'\r$'` equals `wc -l`.
// Positions: tests/crosscheck/skeleton_fk.py (numpy, the CMU viewer's formulation).
struct AmcFacts {
  const char* amc;
  const char* asf;
  std::size_t frames;
};
constexpr AmcFacts kSharedAmc[] = {
    {"cmu_05_02.amc", "cmu_05.asf", 1123},
    {"cmu_60_10.amc", "cmu_60.asf", 1197},
};

TEST(AmcShared, ReadsEveryFileWithItsHeaderFacts) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  for (const AmcFacts& f : kSharedAmc) {
    SCOPED_TRACE(f.amc);
    const motion::RawMotion m = read_amc((dir / f.amc).string());
    EXPECT_EQ(m.format, "amc");
    EXPECT_EQ(m.frames, f.frames);
    EXPECT_EQ(m.rate_hz, 120.0);
    EXPECT_EQ(m.names.size(), 31u);
    EXPECT_EQ(m.positions.size(), f.frames * 31u * 3u);
    EXPECT_EQ(m.names[0], "root");
    EXPECT_EQ(m.names[1], "lhipjoint");
    EXPECT_EQ(m.names[30], "rthumb");
    EXPECT_EQ(m.bones.size(), 30u);
    EXPECT_EQ(fs::path(fact(m, "asf")).filename(), f.asf);  // the "_NN" rule
    EXPECT_EQ(fact(m, "asf_version"), "1.10");
    EXPECT_EQ(fact(m, "asf_name"), "VICON");
    EXPECT_EQ(fact(m, "bones"), "30");
    EXPECT_EQ(fact(m, "dofs_per_frame"), "62");
    EXPECT_EQ(fact(m, "first_frame_number"), "1");
    EXPECT_EQ(fact(m, "angle_unit"), "deg");
    EXPECT_EQ(fact(m, "fully_specified"), "yes");
    EXPECT_THAT(fact(m, "rate_hz"), HasSubstr("AMC stores no frame rate"));
    EXPECT_EQ(std::stod(fact(m, "metres_per_unit")), kUnitM);
    EXPECT_EQ(m.unit, motion::LengthUnit::metre);
    EXPECT_TRUE(m.unit_stated);
    EXPECT_EQ(m.up_axis, motion::UpAxis::y);
    EXPECT_FALSE(m.up_axis_stated);
    EXPECT_EQ(m.first_time_s, 0.0);
    EXPECT_EQ(m.centre_points, (std::vector<std::size_t>{0}));
    ASSERT_TRUE(m.heading_pair);
    EXPECT_EQ(m.names[(*m.heading_pair)[0]], "lhipjoint");
    EXPECT_EQ(m.names[(*m.heading_pair)[1]], "rhipjoint");
    EXPECT_TRUE(m.warnings.empty());
  }
}

TEST(AmcShared, PositionsMatchAnIndependentImplementation) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  const motion::RawMotion a = read_amc((dir / "cmu_05_02.amc").string());
  ASSERT_EQ(a.names[3], "ltibia");
  ASSERT_EQ(a.names[16], "head");
  ASSERT_EQ(a.names[22], "lfingers");
  expect_point_m(a, 0, 0, {0.243998608889, 0.936577022222, -0.859998844444});
  expect_point_m(a, 0, 3, {0.134619507035, 0.170953728956, -1.2441507881});
  expect_point_m(a, 561, 16, {0.118090685202, 1.49325527517, -0.871765649739});
  expect_point_m(a, 1122, 22, {0.144911069509, 0.743408591396, 0.544754862111});
  const motion::RawMotion b = read_amc((dir / "cmu_60_10.amc").string());
  expect_point_m(b, 0, 16, {-0.904225389015, 1.62753839043, -0.0357042892118});
  expect_point_m(b, 598, 22, {-0.0489404343685, 0.85665587326, 0.425893285401});
  expect_point_m(b, 1196, 3, {0.183717539079, 0.0975556273566, -0.55346994842});
}

TEST(AmcShared, BoneLengthsAreTheAsfLengthsInEveryFrame) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  for (const AmcFacts& f : kSharedAmc) {
    SCOPED_TRACE(f.amc);
    const motion::RawMotion m = read_amc((dir / f.amc).string());
    for (const motion::Bone& bone : m.bones) {
      const double first = distance(m, 0, bone.from.a, bone.to.a);
      for (std::size_t fr = 1; fr < m.frames; ++fr) {
        const double d = distance(m, fr, bone.from.a, bone.to.a);
        if (std::abs(d - first) > kBoneLengthToleranceM) {
          ADD_FAILURE() << m.names[bone.to.a] << " frame " << fr << ": " << d << " vs " << first;
          break;
        }
      }
    }
  }
  // Against the ASF text: cmu_05.asf lfemur "length 6.57749", lhumerus "length 5.41917".
  const motion::RawMotion m = read_amc((dir / "cmu_05_02.amc").string());
  EXPECT_NEAR(distance(m, 700, 1, 2), 6.57749 * kUnitM, kBoneLengthToleranceM);  // lhipjoint–lfemur
  EXPECT_EQ(m.names[18], "lhumerus");
  EXPECT_EQ(m.names[17], "lclavicle");
  EXPECT_NEAR(distance(m, 700, 17, 18), 5.41917 * kUnitM, kBoneLengthToleranceM);
}

TEST(AmcShared, CrlfAndLfGiveIdenticalResults) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  TempDir tmp;
  const std::string asf = test::read_text(dir / "cmu_05.asf");
  const std::string amc = test::read_text(dir / "cmu_05_02.amc");
  ASSERT_NE(amc.find("\r\n"), std::string::npos);  // the shared files are CRLF
  write_text(tmp / "05.asf", strip_cr(asf));
  write_text(tmp / "05_02.amc", strip_cr(amc));
  const motion::RawMotion crlf = read_amc((dir / "cmu_05_02.amc").string());
  const motion::RawMotion lf = read_amc((tmp / "05_02.amc").string());
  EXPECT_EQ(lf.frames, crlf.frames);
  EXPECT_EQ(lf.names, crlf.names);
  EXPECT_EQ(lf.positions, crlf.positions);  // bit for bit
  EXPECT_EQ(lf.bones, crlf.bones);
}

TEST(AmcShared, RateIsTheCallersOption) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/amc");
  const std::string path = (dir / "cmu_60_10.amc").string();
  const motion::RawMotion m60 = read_amc(path, 60.0);
  EXPECT_EQ(m60.rate_hz, 60.0);
  EXPECT_THAT(fact(m60, "rate_hz"), HasSubstr("60 (given to the reader"));
  EXPECT_EQ(read_amc(path, 0.0).rate_hz, 120.0);  // 0: the default, CMU's 120 Hz
  EXPECT_THROW(read_amc(path, -1.0), OptionError);
  EXPECT_THROW(read_amc(path, std::nan("")), OptionError);
  EXPECT_THROW(read_amc(path, 20000.0), OptionError);
}

// ---- A crafted pair with hand-computed bone ends ---------------------------------------------------

const char* const kCraftedAsf = R"(# a hand-made skeleton, lines 1 …
:version 1.10
:name crafted
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  Documentation runs to the next keyword: (parentheses), commas, 1 2 3 are not data.
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name lhipjoint
    direction 1 0 0
    length 2
    axis 0 0 0 XYZ
  end
  begin
    id 2
    name lfemur
    direction 0 -0.6 0.8
    length 10
    axis 0 0 90 XYZ
    dof rz rx
    limits (-180.0 180.0)
           (-160.0 20.0)
  end
  begin
    id 3
    name ltibia
    direction 0 -1 0
    length 5
    axis 0 0 0 XYZ
    dof rx
    limits (-10 170)
  end
  begin
    id 4
    name rhipjoint
    direction -1 0 0
    length 2
    axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root lhipjoint rhipjoint
    lhipjoint lfemur
    lfemur ltibia
  end
)";

// lfemur's dof line is "rz rx": its values come rz first.
const char* const kCraftedAmc = R"(#!OML:ASF crafted.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1 2 3 0 0 0
lfemur 0 90
ltibia 0
2
root 1 2 3 0 0 0
lfemur 90 0
ltibia 0
3
root 1 2 3 0 0 0
lfemur 90 90
ltibia 90
4
root 0 0 0 90 90 0
lfemur 0 0
ltibia 0
)";

TEST(AsfAmcCrafted, BoneEndsMatchHandComputation) {
  TempDir tmp;
  write_text(tmp / "crafted.asf", kCraftedAsf);
  write_text(tmp / "crafted_01.amc", kCraftedAmc);
  const motion::RawMotion m = read_amc((tmp / "crafted_01.amc").string(), 60.0);
  ASSERT_EQ(m.frames, 4u);
  ASSERT_EQ(m.names,
            (std::vector<std::string>{"root", "lhipjoint", "lfemur", "ltibia", "rhipjoint"}));
  EXPECT_EQ(m.bones, (std::vector<motion::Bone>{
                         {{0, 0}, {1, 1}}, {{1, 1}, {2, 2}}, {{2, 2}, {3, 3}}, {{0, 0}, {4, 4}}}));
  EXPECT_EQ(m.rate_hz, 60.0);

  // By hand, ASF units (× 0.0254 / 0.45 m). Rotations act on column vectors:
  //   Rx(90): y→z, z→−y;  Ry(90): x→−z, z→x;  Rz(90): x→y, y→−x.
  // lfemur: C = Rz(90) (axis 0 0 90), so C·x = y and C·z = z: C·Rx(θ)·C⁻¹ = Ry(θ) and
  // C·Rz(θ)·C⁻¹ = Rz(θ). Its bone vector is (0, −0.6, 0.8) · 10 = (0, −6, 8).
  //
  // Frame 1: root at (1, 2, 3), no rotation; lfemur rz 0, rx 90.
  //   lhipjoint end = root + (2, 0, 0) = (3, 2, 3);  rhipjoint end = root − (2, 0, 0) = (−1, 2, 3).
  //   lfemur: R = Ry(90), R·(0, −6, 8) = (8, −6, 0): end (11, −4, 3).
  //   ltibia: rx 0, R = Ry(90), R·(0, −5, 0) = (0, −5, 0): end (11, −9, 3).
  expect_point_units(m, 0, 0, {1, 2, 3});
  expect_point_units(m, 0, 1, {3, 2, 3});
  expect_point_units(m, 0, 2, {11, -4, 3});
  expect_point_units(m, 0, 3, {11, -9, 3});
  expect_point_units(m, 0, 4, {-1, 2, 3});
  // Frame 2: lfemur rz 90, rx 0: R = Rz(90), R·(0, −6, 8) = (6, 0, 8): end (9, 2, 11);
  //   ltibia R·(0, −5, 0) = (5, 0, 0): end (14, 2, 11).
  expect_point_units(m, 1, 2, {9, 2, 11});
  expect_point_units(m, 1, 3, {14, 2, 11});
  // Frame 3: lfemur rz 90 and rx 90; the axis order XYZ applies x first: M = Rz(90)·Rx(90), so
  //   R = C·M·C⁻¹ = Rz(90)·Ry(90); R·(0, −6, 8) = Rz(90)·(8, −6, 0) = (6, 8, 0): end (9, 10, 3).
  //   (The other order, Ry·Rz, would give (8, 0, −6).)
  //   ltibia rx 90: R·Rx(90)·(0, −5, 0) = R·(0, 0, −5) = Rz(90)·(−5, 0, 0) = (0, −5, 0):
  //   end (9, 5, 3).
  expect_point_units(m, 2, 2, {9, 10, 3});
  expect_point_units(m, 2, 3, {9, 5, 3});
  // Frame 4: root at 0 with RX 90 then RY 90 (the :root order): R_root = Ry(90)·Rx(90).
  //   lhipjoint: R_root·(2, 0, 0) = Ry(90)·(2, 0, 0) = (0, 0, −2).
  //   lfemur (no rotation): R_root·(0, −6, 8) = Ry(90)·(0, −8, −6) = (−6, −8, 0): end (−6, −8, −2).
  //   ltibia: R_root·(0, −5, 0) = Ry(90)·(0, 0, −5) = (−5, 0, 0): end (−11, −8, −2).
  //   rhipjoint: R_root·(−2, 0, 0) = (0, 0, 2).
  expect_point_units(m, 3, 0, {0, 0, 0});
  expect_point_units(m, 3, 1, {0, 0, -2});
  expect_point_units(m, 3, 2, {-6, -8, -2});
  expect_point_units(m, 3, 3, {-11, -8, -2});
  expect_point_units(m, 3, 4, {0, 0, 2});
  EXPECT_EQ(m.first_time_s, 0.0);
}

TEST(AsfAmcCrafted, RadiansAndAFirstFrameOtherThanOne) {
  TempDir tmp;
  std::string asf = kCraftedAsf;
  asf.replace(asf.find("angle deg"), 9, "angle rad");
  asf.replace(asf.find("axis 0 0 90"), 11, "axis 0 0 1.5707963267948966");
  write_text(tmp / "r.asf", asf);
  write_text(tmp / "r.amc",
             ":RADIANS\n7\nroot 1 2 3 0 0 0\nlfemur 0 1.5707963267948966\nltibia 0\n"
             "8\nroot 1 2 3 0 0 0\nlfemur 0 0\nltibia 0\n");
  const motion::RawMotion m = read_amc((tmp / "r.amc").string(), 100.0);
  ASSERT_EQ(m.frames, 2u);
  expect_point_units(m, 0, 2, {11, -4, 3});  // as frame 1 above: rx = π/2
  expect_point_units(m, 1, 2, {3, -4, 11});  // rest: (3, 2, 3) + (0, −6, 8)
  EXPECT_EQ(m.first_time_s, 6.0 / 100.0);
  EXPECT_EQ(fact(m, "first_frame_number"), "7");
  EXPECT_EQ(fact(m, "angle_unit"), "rad");
  EXPECT_EQ(fact(m, "fully_specified"), "no");
}

TEST(AsfAmcCrafted, TranslationAndLengthDofsFollowTheBoneAxes) {
  // tail: axis 0 0 90 (C = Rz(90)), dof "tx l": the start moves by C·(tx, 0, 0) in the root's
  // frame and the bone stretches by l. With tx 2, l 3, root at (1, 2, 3):
  //   start = (1, 2, 3) + Rz(90)·(2, 0, 0) = (1, 4, 3); end = start + (0, 0, 1)·(1 + 3) = (1, 4, 7).
  TempDir tmp;
  write_text(tmp / "t.asf",
             ":units\n length 0.45\n angle deg\n:root\n order TX TY TZ RX RY RZ\n axis XYZ\n"
             " position 0 0 0\n orientation 0 0 0\n:bonedata\n begin\n  name tail\n"
             "  direction 0 0 1\n  length 1\n  axis 0 0 90 XYZ\n  dof tx l\n end\n"
             ":hierarchy\n begin\n  root tail\n end\n");
  write_text(tmp / "t.amc", "1\nroot 1 2 3 0 0 0\ntail 2 3\n");
  const motion::RawMotion m = read_amc((tmp / "t.amc").string());
  expect_point_units(m, 0, 1, {1, 4, 7});
  EXPECT_FALSE(m.heading_pair);
}

TEST(AsfAmcCrafted, CrlfAndLfGiveIdenticalResults) {
  TempDir tmp;
  auto crlf = [](const std::string& s) {
    std::string out;
    for (const char c : s) {
      if (c == '\n') out += '\r';
      out += c;
    }
    return out;
  };
  write_text(tmp / "a.asf", kCraftedAsf);
  write_text(tmp / "a.amc", kCraftedAmc);
  write_text(tmp / "b.asf", crlf(kCraftedAsf));
  write_text(tmp / "b.amc", crlf(kCraftedAmc));
  const motion::RawMotion a = read_amc((tmp / "a.amc").string(), 120.0, (tmp / "a.asf").string());
  const motion::RawMotion b = read_amc((tmp / "b.amc").string(), 120.0, (tmp / "b.asf").string());
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.names, b.names);
}

// ---- Finding the ASF ----------------------------------------------------------------------------------

TEST(AmcLookup, FindsTheSkeletonByTheRules) {
  TempDir tmp;
  // 05_02.amc → 05.asf (CMU's rule), even with another .asf beside it.
  write_text(tmp / "05.asf", kCraftedAsf);
  write_text(tmp / "other.asf", kCraftedAsf);
  write_text(tmp / "05_02.amc", kCraftedAmc);
  EXPECT_EQ(fs::path(fact(read_amc((tmp / "05_02.amc").string()), "asf")).filename(), "05.asf");
  // cmu_05_02.amc → cmu_05.asf: only the last "_NN" goes.
  write_text(tmp / "cmu_05.asf", kCraftedAsf);
  write_text(tmp / "cmu_05_02.amc", kCraftedAmc);
  EXPECT_EQ(fs::path(fact(read_amc((tmp / "cmu_05_02.amc").string()), "asf")).filename(),
            "cmu_05.asf");
  // walk.amc → walk.asf (same name).
  write_text(tmp / "walk.asf", kCraftedAsf);
  write_text(tmp / "walk.amc", kCraftedAmc);
  EXPECT_EQ(fs::path(fact(read_amc((tmp / "walk.amc").string()), "asf")).filename(), "walk.asf");
  // asf_path wins.
  EXPECT_EQ(fact(read_amc((tmp / "walk.amc").string(), 120.0, (tmp / "other.asf").string()), "asf"),
            (tmp / "other.asf").string());

  // The only .asf in the folder.
  TempDir one;
  write_text(one / "skeleton.asf", kCraftedAsf);
  write_text(one / "trial_07.amc", kCraftedAmc);
  EXPECT_EQ(fs::path(fact(read_amc((one / "trial_07.amc").string()), "asf")).filename(),
            "skeleton.asf");
}

TEST(AmcLookup, SaysWhatItLookedFor) {
  TempDir tmp;
  write_text(tmp / "a.asf", kCraftedAsf);
  write_text(tmp / "b.asf", kCraftedAsf);
  write_text(tmp / "trial_07.amc", kCraftedAmc);
  const std::string amc = (tmp / "trial_07.amc").string();
  try {
    read_amc(amc);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(amc + ": no skeleton (.asf) for this AMC: looked for " +
                                    (tmp / "trial.asf").string() + " and " +
                                    (tmp / "trial_07.asf").string()));
    EXPECT_THAT(e.what(), HasSubstr("found 2 (a.asf, b.asf)"));
    EXPECT_THAT(e.what(), HasSubstr("asf_path"));
  }
  TempDir none;
  write_text(none / "x.amc", kCraftedAmc);
  try {
    read_amc((none / "x.amc").string());
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("found 0"));
  }
  try {
    read_amc(amc, 120.0, (tmp / "missing.asf").string());
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr((tmp / "missing.asf").string() + ": no such skeleton file"));
  }
  EXPECT_THROW(read_amc((tmp / "absent.amc").string()), InputError);
}

// ---- Malformed files ----------------------------------------------------------------------------------

/// Writes the pair and expects an InputError naming `file` ("asf" or "amc") and `line`.
void expect_error(const std::string& asf, const std::string& amc, const char* file,
                  std::size_t line, const std::string& what) {
  TempDir tmp;
  const fs::path asf_path = tmp / "s.asf";
  const fs::path amc_path = tmp / "s_01.amc";
  write_text(asf_path, asf);
  write_text(amc_path, amc);
  const std::string named = (std::string(file) == "asf" ? asf_path : amc_path).string();
  try {
    read_amc(amc_path.string());
    ADD_FAILURE() << "no InputError; expected " << file << " line " << line << ": " << what;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(named + ": line " + std::to_string(line) + ": "));
    EXPECT_THAT(e.what(), HasSubstr(what));
  }
}

/// The crafted ASF with line `number` (from 1) replaced by `text` (which may hold several lines).
std::string asf_with_line(std::size_t number, const std::string& text) {
  std::string s = kCraftedAsf;
  std::size_t start = 0;
  for (std::size_t i = 1; i < number; ++i) start = s.find('\n', start) + 1;
  const std::size_t end = s.find('\n', start);
  return s.substr(0, start) + text + s.substr(end);
}

std::string asf_first_lines(std::size_t count) {
  std::string s = kCraftedAsf;
  std::size_t end = 0;
  for (std::size_t i = 0; i < count; ++i) end = s.find('\n', end) + 1;
  return s.substr(0, end);
}

std::string amc_with_line(std::size_t number, const std::string& text) {
  std::string s = kCraftedAmc;
  std::size_t start = 0;
  for (std::size_t i = 1; i < number; ++i) start = s.find('\n', start) + 1;
  const std::size_t end = s.find('\n', start);
  return s.substr(0, start) + text + s.substr(end);
}

TEST(AsfMalformed, GoodPairReads) {
  TempDir tmp;
  write_text(tmp / "s.asf", kCraftedAsf);
  write_text(tmp / "s_01.amc", kCraftedAmc);
  EXPECT_EQ(read_amc((tmp / "s_01.amc").string()).frames, 4u);
}

TEST(AsfMalformed, TruncatedAndUnbalanced) {
  const std::string amc = kCraftedAmc;
  // Cut inside lfemur's block (lines 23–32; line 29 is its dof line).
  expect_error(asf_first_lines(29), amc, "asf", 29,
               "expected 'end' closing the bone block begun at line 23, found the end of the file");
  // Cut before :hierarchy, and inside it.
  expect_error(asf_first_lines(48), amc, "asf", 48, "no :hierarchy section");
  expect_error(asf_first_lines(53), amc, "asf", 53,
               "expected 'end' closing the :hierarchy begun at line 49, found the end of the file");
  // Cut before :root.
  expect_error(asf_first_lines(9), amc, "asf", 9, "no :root section");
  // A block's "end" missing before the next "begin"; an "end" without "begin".
  expect_error(asf_with_line(22, "  "), amc, "asf", 23,
               "expected 'end' closing the bone block begun at line 16, found 'begin'");
  expect_error(asf_with_line(22, "  end\n  end"), amc, "asf", 23,
               "expected 'begin' (a bone block) in :bonedata, found 'end' without 'begin'");
  // A bone block still open at the next keyword.
  expect_error(asf_with_line(48, "  "), amc, "asf", 49,
               "expected 'end' closing the bone block begun at line 42, found ':hierarchy'");
  // A data line before any keyword.
  expect_error(asf_with_line(2, "version 1.10"), amc, "asf", 2,
               "expected a keyword (:version, :name");
}

TEST(AsfMalformed, BadFieldsAndHierarchy) {
  const std::string amc = kCraftedAmc;
  expect_error(asf_with_line(26, "    direction 0 -0.6 abc"), amc, "asf", 26,
               "expected a direction coordinate (a number), found 'abc'");
  expect_error(asf_with_line(26, "    direction 0 -0.6"), amc, "asf", 26,
               "expected three numbers after 'direction', found 2");
  expect_error(asf_with_line(26, "    direction 0 0 0"), amc, "asf", 23,
               "bone lfemur: direction must not be the zero vector");
  expect_error(asf_with_line(27, "    length -1"), amc, "asf", 27, "expected a bone length ≥ 0");
  expect_error(asf_with_line(27, "    "), amc, "asf", 32,
               "bone lfemur: the bone block begun at line 23 has no 'length'");
  expect_error(asf_with_line(28, "    axis 0 0 90 XXY"), amc, "asf", 28,
               "expected an axis order (XYZ, XZY, YXZ, YZX, ZXY, ZYX), found 'XXY'");
  expect_error(asf_with_line(29, "    dof rz rw"), amc, "asf", 29,
               "expected a dof (rx ry rz tx ty tz l), found 'rw'");
  expect_error(asf_with_line(29, "    dof rz rz"), amc, "asf", 29, "lists 'rz' twice");
  // Two dofs, one limit pair: a lying count.
  expect_error(asf_with_line(31, "    "), amc, "asf", 30,
               "bone lfemur has 2 dofs, so expected 4 limit values, found 2");
  expect_error(asf_with_line(31, "           (-160.0 twenty)"), amc, "asf", 31,
               "expected a limit (a number or inf), found 'twenty'");
  expect_error(asf_with_line(6, "  length 0"), amc, "asf", 6, "expected a length multiplier > 0");
  expect_error(asf_with_line(7, "  angle grad"), amc, "asf", 7,
               "expected 'deg' or 'rad' after 'angle', found 'grad'");
  expect_error(asf_with_line(11, "  order TX TY TZ RX RY RW"), amc, "asf", 11,
               "expected a root order token (TX TY TZ RX RY RZ), found 'RW'");
  expect_error(asf_with_line(25, "    name lhipjoint"), amc, "asf", 23,
               "bone name 'lhipjoint' is used twice (also at line 16)");
  expect_error(asf_with_line(25, "    name root"), amc, "asf", 32, "may not be named 'root'");
  expect_error(asf_with_line(25, "    "), amc, "asf", 32, "the bone block begun at line 23 has no 'name'");
  // Hierarchy: unknown names, two parents, a bone left out, a cycle.
  expect_error(asf_with_line(52, "    lhipjoint lfemurr"), amc, "asf", 52,
               "expected a child bone name, found 'lfemurr' (not in :bonedata)");
  expect_error(asf_with_line(52, "    lhipjointt lfemur"), amc, "asf", 52,
               "expected a bone name or 'root' as parent, found 'lhipjointt'");
  expect_error(asf_with_line(52, "    lhipjoint lfemur\n    rhipjoint lfemur"), amc, "asf", 53,
               "bone lfemur has a second parent (its first is given at line 52)");
  expect_error(asf_with_line(52, "    "), amc, "asf", 23, "bone lfemur is not in the :hierarchy");
  expect_error(asf_with_line(52, "    ltibia lfemur"), amc, "asf", 49,
               "is not connected to the root (a cycle in the :hierarchy)");
  expect_error(asf_with_line(51, "    root lhipjoint rhipjoint root"), amc, "asf", 51,
               "found 'root' (the root has no parent)");
}

TEST(AmcMalformed, EveryMistakeNamesTheAmcAndLine) {
  const std::string asf = kCraftedAsf;
  // Unknown bone; value counts that disagree with the dofs; values that are not numbers.
  expect_error(asf, amc_with_line(6, "lfoot 0 90"), "amc", 6, "unknown bone 'lfoot' (not in ");
  expect_error(asf, amc_with_line(6, "lfemur 0"), "amc", 6,
               "bone lfemur has 2 dofs in the ASF, so expected 2 values, found 1 (truncated line?)");
  expect_error(asf, amc_with_line(6, "lfemur 0 90 5"), "amc", 6, "expected 2 values, found 3");
  expect_error(asf, amc_with_line(5, "root 1 2 3 0 0"), "amc", 5,
               "bone root has 6 dofs in the ASF, so expected 6 values, found 5");
  expect_error(asf, amc_with_line(6, "lfemur 0 ninety"), "amc", 6,
               "value 2 of bone lfemur: expected a number, found 'ninety'");
  expect_error(asf, amc_with_line(6, "lfemur 0 nan"), "amc", 6, "found 'nan'");
  // A bone twice in a frame; a frame missing a bone; a truncated last frame.
  expect_error(asf, amc_with_line(7, "lfemur 0 90"), "amc", 7, "bone lfemur appears twice in frame 1");
  expect_error(asf, amc_with_line(7, ""), "amc", 8,
               "frame 1 (line 4) has no line for bone ltibia, which the ASF gives 1 dofs");
  const std::string amc = kCraftedAmc;
  expect_error(asf, amc.substr(0, amc.rfind("ltibia")), "amc", 18,
               "frame 4 (line 16) has no line for bone ltibia");
  expect_error(asf, amc.substr(0, amc.rfind("ltibia") - 3), "amc", 18,  // "lfemur 0" cut mid-line
               "bone lfemur has 2 dofs in the ASF, so expected 2 values, found 1 (truncated line?)");
  // Frame numbers: skipped, repeated, absurd, not a number.
  expect_error(asf, amc_with_line(8, "3"), "amc", 8,
               "expected frame number 2, found 3 (frame numbers must count up by one)");
  expect_error(asf, amc_with_line(8, "1"), "amc", 8, "expected frame number 2, found 1");
  expect_error(asf, amc_with_line(8, "99999999999999999999999"), "amc", 8,
               "expected a frame number, found '99999999999999999999999'");
  expect_error(asf, amc_with_line(8, "2.5"), "amc", 8, "expected a frame number, found '2.5'");
  // A bone line before any frame; no frames at all; a keyword among the frames.
  expect_error(asf, amc_with_line(4, "root 1 2 3 0 0 0"), "amc", 4,
               "expected a frame number (or a ':' keyword before the first frame), found 'root'");
  expect_error(asf, ":FULLY-SPECIFIED\n:DEGREES\n", "amc", 2,
               "expected frames (a frame number line, then bone lines), found the end of the file");
  expect_error(asf, "", "amc", 1, "expected frames");
  expect_error(asf, amc_with_line(8, ":DEGREES"), "amc", 8,
               "expected a bone line or a frame number, found the keyword ':DEGREES'");
}

TEST(AmcMalformed, EveryBytePrefixIsAnInputErrorOrAValidFile) {
  // Never a crash (ASan/UBSan run this too).
  TempDir tmp;
  const std::string asf = kCraftedAsf;
  const std::string amc = kCraftedAmc;
  write_text(tmp / "s.asf", asf);
  for (std::size_t cut = 0; cut < amc.size(); ++cut) {
    write_text(tmp / "s_01.amc", amc.substr(0, cut));
    try {
      const motion::RawMotion m = read_amc((tmp / "s_01.amc").string());
      EXPECT_GE(m.frames, 1u);
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(": line ")) << "cut at byte " << cut;
    }
  }
  write_text(tmp / "s_01.amc", amc);
  for (std::size_t cut = 0; cut < asf.size(); ++cut) {
    write_text(tmp / "s.asf", asf.substr(0, cut));
    try {
      read_amc((tmp / "s_01.amc").string());
      // Only a complete skeleton reads: the cut must be past the :hierarchy's "end".
      EXPECT_GE(cut, asf.rfind("end")) << "cut at byte " << cut;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(": line ")) << "cut at byte " << cut;
    }
  }
}

}  // namespace
}  // namespace keypose::io
