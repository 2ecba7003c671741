// C3D reader and writer, tested as ezc3d tests its reader (pyomeca/ezc3d test/test_ezc3d.cpp):
// real vendor files with header facts asserted exactly, the same trial in six encodings decoding
// to the same numbers, write → read round trips, and malformed files each mapped to an error or
// to a sensible result with a warning (the suite also runs under ASan/UBSan).
#include "keypose/io/c3d.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "io/c3d_internal.hpp"
#include "keypose/error.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using motion::LengthUnit;
using motion::RawMotion;
using motion::UpAxis;
using test::TempDir;
using ::testing::HasSubstr;

constexpr const char* kC3dDir = "motion/c3d";

// --- Helpers (test-side byte access, written from the C3D manual, independent of the reader) ---

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

unsigned byte_at(const std::string& f, std::size_t i) { return static_cast<unsigned char>(f[i]); }

std::uint16_t u16_at(const std::string& f, std::size_t i) {
  return static_cast<std::uint16_t>(byte_at(f, i) | (byte_at(f, i + 1) << 8));
}

void put_u16(std::string& f, std::size_t i, unsigned v) {
  f[i] = static_cast<char>(v & 0xFFu);
  f[i + 1] = static_cast<char>((v >> 8) & 0xFFu);
}

void put_f32(std::string& f, std::size_t i, float v) {
  const auto bits = std::bit_cast<std::uint32_t>(v);
  put_u16(f, i, bits & 0xFFFFu);
  put_u16(f, i + 2, bits >> 16);
}

float f32_at(const std::string& f, std::size_t i) {
  return std::bit_cast<float>(std::uint32_t{u16_at(f, i)} |
                              (std::uint32_t{u16_at(f, i + 2)} << 16));
}

// Where a parameter's record, type byte and values lie in an Intel C3D (walks the records).
struct ParamAt {
  std::size_t record = 0;
  std::size_t offset_word = 0;
  std::size_t type = 0;
  std::size_t values = 0;
};

ParamAt find_param(const std::string& f, const std::string& group, const std::string& name) {
  std::map<int, std::string> groups;
  std::vector<std::pair<std::pair<int, std::string>, ParamAt>> found;
  std::size_t i = (byte_at(f, 0) - 1) * 512 + 4;
  while (i + 2 <= f.size()) {
    const int n = std::abs(static_cast<signed char>(f[i]));
    const int id = static_cast<signed char>(f[i + 1]);
    if (n == 0) break;
    const std::string nm = f.substr(i + 2, static_cast<std::size_t>(n));
    const std::size_t offset_word = i + 2 + static_cast<std::size_t>(n);
    const unsigned next = u16_at(f, offset_word);
    if (id < 0) {
      groups[-id] = nm;
    } else {
      const std::size_t type = offset_word + 2;
      found.push_back({{id, nm}, {i, offset_word, type, type + 2 + byte_at(f, type + 1)}});
    }
    if (next == 0) break;
    i = offset_word + next;
  }
  for (const auto& [key, at] : found) {
    if (groups[key.first] == group && key.second == name) return at;
  }
  ADD_FAILURE() << "no parameter " << group << ":" << name;
  return {};
}

// Reads a file that may be malformed: an InputError must name the file and a byte offset; a
// result must be self-consistent.
std::optional<RawMotion> read_or_error(const fs::path& p) {
  try {
    RawMotion m = read_c3d(p.string());
    EXPECT_GT(m.frames, 0u);
    EXPECT_FALSE(m.names.empty());
    EXPECT_EQ(m.positions.size(), m.frames * m.names.size() * 3);
    EXPECT_TRUE(std::isfinite(m.rate_hz) && m.rate_hz > 0) << m.rate_hz;
    const std::set<std::string> unique(m.names.begin(), m.names.end());
    EXPECT_EQ(unique.size(), m.names.size());
    EXPECT_EQ(unique.count(""), 0u);
    return m;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    EXPECT_THAT(e.what(), HasSubstr("byte "));
    return std::nullopt;
  }
}

std::string error_of(const fs::path& p) {
  try {
    read_c3d(p.string());
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << p << " was read, an InputError was expected";
  return "";
}

bool any_warning(const RawMotion& m, const std::string& part) {
  return std::any_of(m.warnings.begin(), m.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

std::string fact(const RawMotion& m, const std::string& key) {
  for (const auto& [k, v] : m.facts) {
    if (k == key) return v;
  }
  return "";
}

// NaN-aware equality of two decoded motions' positions.
bool same_positions(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) != std::isnan(b[i])) return false;
    if (!std::isnan(a[i]) && a[i] != b[i]) return false;
  }
  return true;
}

std::vector<std::size_t> gaps_per_marker(const RawMotion& m) {
  std::vector<std::size_t> gaps(m.names.size(), 0);
  for (std::size_t f = 0; f < m.frames; ++f) {
    for (std::size_t k = 0; k < m.names.size(); ++k) {
      const double* p = &m.positions[(f * m.names.size() + k) * 3];
      const int nans = std::isnan(p[0]) + std::isnan(p[1]) + std::isnan(p[2]);
      EXPECT_TRUE(nans == 0 || nans == 3) << "a gap is all three coordinates";
      gaps[k] += nans == 3;
    }
  }
  return gaps;
}

// --- Facts of the shared files ------------------------------------------------------------------
//
// Frames, rate, markers, stored first label and gap counts from tests/crosscheck/c3d_facts.py (a
// struct-only decoder written from the C3D manual, sharing no code with the reader; run it to
// regenerate). First frame (header word 4), POINT:UNITS, POINT:Y_SCREEN, the processor byte and
// the sign of POINT:SCALE read off the same decoder's parameter dump. The expected name is the
// stored label cleaned by hand per the documented rules (subject prefix stripped; no labels →
// P1…).
struct SharedFile {
  const char* file;
  std::size_t frames;
  double rate_hz;
  std::size_t markers;
  const char* stored_label;
  const char* first_name;
  std::size_t gaps;
  LengthUnit unit;
  bool unit_stated;
  UpAxis up;
  bool up_stated;
  unsigned first_frame;
  const char* processor;
  const char* storage;
};

constexpr LengthUnit mm = LengthUnit::millimetre;
// clang-format off
constexpr SharedFile kShared[] = {
    {"c3dorg_s00_vicon_pyCGM2_Walking01.c3d", 493, 100.0, 108, "PELO", "PELO", 2958, mm, true, UpAxis::z, true, 63, "Intel", "float"},
    {"c3dorg_s01_Eb015pi.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "Intel", "int16"},
    {"c3dorg_s01_Eb015pr.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "Intel", "float"},
    {"c3dorg_s01_Eb015si.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "MIPS", "int16"},
    {"c3dorg_s01_Eb015sr.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "MIPS", "float"},
    {"c3dorg_s01_Eb015vi.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "DEC", "int16"},
    {"c3dorg_s01_Eb015vr.c3d", 450, 50.0, 26, "RFT1", "RFT1", 226, mm, true, UpAxis::z, true, 1, "DEC", "float"},
    {"c3dorg_s13_phoenix_Dance.c3d", 499, 65.0533447265625, 40, "Channel101", "Channel101", 0, mm, true, UpAxis::z, true, 1, "Intel", "float"},
    {"c3dorg_s16_simi_basketball.c3d", 34, 25.000001907348633, 22, "2000", "2000", 0, LengthUnit::metre, false, UpAxis::z, false, 1, "Intel", "float"},
    {"c3dorg_s20_phasespace_noparams.c3d", 701, 30.0, 40, "", "P1", 1281, mm, false, UpAxis::z, false, 1, "Intel", "float"},
    {"c3dorg_s26_qualisys_Walking_Hybrid_1_1.c3d", 672, 240.0, 25, "R_ASIS", "R_ASIS", 3902, mm, true, UpAxis::z, false, 290, "Intel", "float"},
    {"c3dorg_s34_xsens_Basketball.c3d", 774, 120.0, 64, "pHipOrigin", "pHipOrigin", 0, mm, true, UpAxis::z, true, 1, "Intel", "int16"},
    {"c3dorg_s37_ART-Human_real.c3d", 966, 60.0, 63, "Human1:PELV", "PELV", 0, mm, true, UpAxis::y, true, 1, "Intel", "float"},
    {"choreonet_ll_qq_03_3.c3d", 379, 80.0, 41, "vskvsk:LFHD", "LFHD", 0, mm, true, UpAxis::z, false, 86, "Intel", "float"},
    {"choreonet_mm_tg_02_1.c3d", 321, 80.0, 41, "vskvsk:LFHD", "LFHD", 0, mm, true, UpAxis::z, false, 128, "Intel", "float"},
    {"dartdoc_nick_freeform_001.c3d", 1101, 120.0, 53, "Nick01:ARIEL", "ARIEL", 3874, mm, true, UpAxis::z, false, 1, "Intel", "float"},
    {"ezc3d_BTS.c3d", 675, 100.0, 22, "c7", "c7", 7661, mm, true, UpAxis::y, true, 1, "Intel", "float"},
    {"ezc3d_FP_Type3.c3d", 2, 250.0, 34, "LPSIS", "LPSIS", 0, mm, true, UpAxis::minus_z, true, 1166, "Intel", "float"},
    {"mocaprecovery_cmu_85_02.c3d", 810, 120.0, 41, "Male:LFWT", "LFWT", 0, mm, true, UpAxis::z, false, 1, "Intel", "float"},
};
// clang-format on

// Missing samples per marker (same source). s00: all 0 but markers 53–55 and 69–71 (493 each).
const std::map<std::string, std::vector<std::size_t>> kGapsPerMarker = {
    {"c3dorg_s01_Eb015pi.c3d",
     {0, 0, 0, 30, 6, 4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 6, 0, 2, 41, 0, 0, 0, 19, 59, 47, 12}},
    {"c3dorg_s20_phasespace_noparams.c3d",
     {0,  0,  1, 0, 0, 0, 21, 2, 10, 12, 127, 67, 88, 4, 15, 5, 0, 5, 6, 17,
      77, 65, 1, 9, 0, 0, 4,  0, 5,  6,  13,  1,  12, 0, 4,  3, 0, 0, 0, 701}},
    {"c3dorg_s26_qualisys_Walking_Hybrid_1_1.c3d",
     {178, 156, 63,  184, 147, 144, 176, 147, 166, 179, 137, 245, 161,
      346, 250, 177, 224, 131, 141, 96,  177, 88,  8,   173, 8}},
    {"dartdoc_nick_freeform_001.c3d",
     {0,   0, 0,  0,  2,   0,   3, 1101, 45, 0, 50, 5,  1,  108, 61,  258, 23, 198,
      154, 0, 13, 0,  4,   181, 1, 181,  0,  9, 0,  41, 8,  7,   64,  61,  67, 4,
      3,   4, 2,  21, 116, 0,   0, 0,    20, 0, 37, 86, 77, 181, 169, 383, 125}},
    {"ezc3d_BTS.c3d", {368, 354, 348, 296, 305, 332, 285, 325, 322, 319, 436,
                       475, 304, 392, 366, 274, 301, 419, 384, 390, 276, 390}},
};

TEST(C3dShared, EveryFileReadsWithItsHeaderFacts) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  std::set<std::string> listed;
  for (const auto& s : kShared) listed.insert(s.file);
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".c3d") {
      EXPECT_TRUE(listed.count(entry.path().filename().string()))
          << entry.path().filename() << " is not in the facts table: add it";
    }
  }
  for (const auto& s : kShared) {
    SCOPED_TRACE(s.file);
    const RawMotion m = read_c3d((dir / s.file).string());
    EXPECT_EQ(m.format, "c3d");
    EXPECT_EQ(m.frames, s.frames);
    EXPECT_EQ(m.rate_hz, s.rate_hz);
    ASSERT_EQ(m.names.size(), s.markers);
    EXPECT_EQ(m.names.front(), s.first_name);
    EXPECT_EQ(m.positions.size(), s.frames * s.markers * 3);
    std::size_t gaps = 0;
    for (const std::size_t g : gaps_per_marker(m)) gaps += g;
    EXPECT_EQ(gaps, s.gaps);
    EXPECT_EQ(m.unit, s.unit);
    EXPECT_EQ(m.unit_stated, s.unit_stated);
    EXPECT_EQ(m.up_axis, s.up);
    EXPECT_EQ(m.up_axis_stated, s.up_stated);
    EXPECT_DOUBLE_EQ(m.first_time_s, (s.first_frame - 1) / s.rate_hz);
    EXPECT_EQ(fact(m, "processor"), s.processor);
    EXPECT_EQ(fact(m, "storage"), s.storage);
    EXPECT_EQ(fact(m, "first_frame"), std::to_string(s.first_frame));
    if (std::string(s.stored_label) != s.first_name && *s.stored_label != '\0') {
      EXPECT_THAT(fact(m, "label_prefix_stripped"), HasSubstr(s.stored_label));
    }
  }
}

TEST(C3dShared, GapsPerMarkerMatchAnIndependentCount) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  for (const auto& [file, expected] : kGapsPerMarker) {
    SCOPED_TRACE(file);
    EXPECT_EQ(gaps_per_marker(read_c3d((dir / file).string())), expected);
  }
  // s00 (pyCGM2): gaps are NaN coordinates with residual 0, six whole markers.
  const auto s00 =
      gaps_per_marker(read_c3d((dir / "c3dorg_s00_vicon_pyCGM2_Walking01.c3d").string()));
  ASSERT_EQ(s00.size(), 108u);
  for (std::size_t k = 0; k < s00.size(); ++k) {
    const bool dead = (k >= 53 && k <= 55) || (k >= 69 && k <= 71);
    EXPECT_EQ(s00[k], dead ? 493u : 0u) << "marker " << k;
  }
}

// The same trial in the Intel (p), MIPS (s) and DEC (v) formats, int16 (i) and float (r).
TEST(C3dShared, SixEncodingsOfOneTrialDecodeToTheSameNumbers) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  std::map<std::string, RawMotion> m;
  for (const char* e : {"pi", "si", "vi", "pr", "sr", "vr"}) {
    m[e] = read_c3d((dir / (std::string("c3dorg_s01_Eb015") + e + ".c3d")).string());
  }
  // Same storage across processors: bit-identical (VAX F converts exactly; so do both IEEE orders).
  for (const char* e : {"si", "vi"})
    EXPECT_TRUE(same_positions(m["pi"].positions, m[e].positions)) << e;
  for (const char* e : {"sr", "vr"})
    EXPECT_TRUE(same_positions(m["pr"].positions, m[e].positions)) << e;
  for (const char* e : {"si", "vi", "pr", "sr", "vr"}) EXPECT_EQ(m["pi"].names, m[e].names) << e;
  // int16 × scale against the float file: the float file holds the same products rounded to
  // float, so they agree to one float ulp — far inside the contract of half a scale step.
  const double scale = 0.0833333358168602;  // POINT:SCALE (c3d_facts.py)
  const auto& a = m["pi"].positions;
  const auto& b = m["pr"].positions;
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::isnan(a[i]), std::isnan(b[i])) << i;
    if (std::isnan(a[i])) continue;
    const double one_float_ulp = std::abs(b[i]) * std::numeric_limits<float>::epsilon();
    EXPECT_LE(std::abs(a[i] - b[i]), one_float_ulp) << i;
    worst = std::max(worst, std::abs(a[i] - b[i]));
  }
  EXPECT_LT(worst, 0.5 * scale);
  // A known value, by hand from the first frame of Eb015pi: RFT1 x is the int16 word × scale.
  const std::string pi = read_bytes(dir / "c3dorg_s01_Eb015pi.c3d");
  const auto word = static_cast<std::int16_t>(u16_at(pi, 10 * 512));
  EXPECT_DOUBLE_EQ(a[0], word * static_cast<double>(static_cast<float>(scale)));
}

TEST(C3dShared, QuirksAreReportedAsTheFileStatesThem) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  // Model outputs listed in POINT:ANGLES/FORCES/MOMENTS/POWERS are dropped and listed.
  const RawMotion s00 = read_c3d((dir / "c3dorg_s00_vicon_pyCGM2_Walking01.c3d").string());
  EXPECT_EQ(fact(s00, "model_outputs_dropped"), "63 (ANGLES 24, FORCES 14, MOMENTS 13, POWERS 12)");
  EXPECT_EQ(std::count(s00.names.begin(), s00.names.end(), "LHipAngles"), 0);
  EXPECT_EQ(std::count(s00.names.begin(), s00.names.end(), "LASI"), 1);
  EXPECT_TRUE(any_warning(s00, "model outputs"));
  // 48 labels for 26 points: the first 26.
  const RawMotion s01 = read_c3d((dir / "c3dorg_s01_Eb015pi.c3d").string());
  EXPECT_EQ(s01.names.back(), "pv4");
  EXPECT_THAT(fact(s01, "labels"), HasSubstr("48 stored"));
  EXPECT_THAT(fact(s01, "analog"),
              HasSubstr("64 samples per frame skipped (header words 3, 10: 64, 4); "
                        "ANALOG:USED 16, ANALOG:RATE 200 Hz"));
  // Phoenix: POINT:FRAMES 500, header 499 (the data holds 499); POINT:DATA_START 0.
  const RawMotion s13 = read_c3d((dir / "c3dorg_s13_phoenix_Dance.c3d").string());
  EXPECT_TRUE(any_warning(s13, "POINT:FRAMES 500, header 499"));
  EXPECT_TRUE(any_warning(s13, "POINT:DATA_START is 0"));
  // SIMI: metres without POINT:UNITS, residual −1 on every sample with real coordinates.
  const RawMotion s16 = read_c3d((dir / "c3dorg_s16_simi_basketball.c3d").string());
  EXPECT_TRUE(any_warning(s16, "read as metres"));
  EXPECT_TRUE(any_warning(s16, "did not use residuals"));
  // PhaseSpace: no parameter section.
  const RawMotion s20 = read_c3d((dir / "c3dorg_s20_phasespace_noparams.c3d").string());
  EXPECT_EQ(s20.names.back(), "P40");
  EXPECT_TRUE(any_warning(s20, "no parameters"));
  EXPECT_TRUE(any_warning(s20, "millimetres assumed"));
  // Xsens: no POINT:RATE, int16 storage with a positive scale.
  const RawMotion s34 = read_c3d((dir / "c3dorg_s34_xsens_Basketball.c3d").string());
  EXPECT_EQ(fact(s34, "rate_source"), "header (no POINT:RATE)");
  EXPECT_EQ(fact(s34, "scale"), "0.4701955318450928");
  // ChoreoNet: the Vicon subject prefix goes, and no warning is needed for that.
  const RawMotion cn = read_c3d((dir / "choreonet_ll_qq_03_3.c3d").string());
  EXPECT_EQ(cn.names[4], "C7");
  EXPECT_EQ(cn.names.back(), "RMT5");
  EXPECT_THAT(fact(cn, "label_prefix_stripped"), HasSubstr("vskvsk:"));
  EXPECT_TRUE(cn.warnings.empty()) << cn.warnings.front();
}

// --- VAX F-floating and the processor formats
// ------------------------------------------------------

// The four bytes a DEC file stores for an IEEE float: same fraction, exponent + 2 (VAX has its
// hidden bit after the binary point and an excess of 128), the 16-bit halves swapped.
std::array<unsigned char, 4> vax_bytes_of(float v) {
  const std::uint32_t ieee = std::bit_cast<std::uint32_t>(v);
  const std::uint32_t exponent = (ieee >> 23) & 0xFFu;
  const std::uint32_t vax = (ieee & 0x807FFFFFu) | ((exponent + 2) << 23);
  const std::uint32_t high = vax >> 16, low = vax & 0xFFFFu;
  return {static_cast<unsigned char>(high & 0xFF), static_cast<unsigned char>(high >> 8),
          static_cast<unsigned char>(low & 0xFF), static_cast<unsigned char>(low >> 8)};
}

TEST(C3dVax, KnownValuesDecodeExactly) {
  using c3d_detail::vax_f_to_double;
  const auto v = [](std::array<unsigned char, 4> b) { return vax_f_to_double(b.data()); };
  EXPECT_EQ(v({0x80, 0x40, 0x00, 0x00}), 1.0);
  EXPECT_EQ(v({0x80, 0xC0, 0x00, 0x00}), -1.0);
  EXPECT_EQ(v({0x00, 0x40, 0x00, 0x00}), 0.5);
  EXPECT_EQ(v({0x40, 0x41, 0x00, 0x00}), 3.0);
  EXPECT_EQ(v({0x80, 0x00, 0x00, 0x00}), std::ldexp(1.0, -128));                        // smallest
  EXPECT_EQ(v({0xFF, 0x7F, 0xFF, 0xFF}), std::ldexp(1.0 - std::ldexp(1.0, -24), 127));  // largest
  EXPECT_EQ(v({0x00, 0x00, 0x00, 0x00}), 0.0);
  EXPECT_EQ(v({0x00, 0x00, 0x34, 0x12}), 0.0);  // exponent 0, sign 0: zero whatever the fraction
  EXPECT_TRUE(std::isnan(v({0x00, 0x80, 0x00, 0x00})));  // reserved operand
  // The low word carries the low fraction bits: 1 + 2^-23 (the 0x0001 of word 2).
  EXPECT_EQ(v({0x80, 0x40, 0x01, 0x00}), 1.0 + std::ldexp(1.0, -23));
}

TEST(C3dVax, EveryIeeeFloatInRangeRoundTripsExactly) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<std::uint32_t> bits;
  int tested = 0;
  while (tested < 200000) {
    const std::uint32_t b = bits(rng);
    const std::uint32_t exponent = (b >> 23) & 0xFFu;
    if (exponent == 0 || exponent > 253) continue;  // IEEE subnormals and the top of the range
    const float f = std::bit_cast<float>(b);
    const auto bytes = vax_bytes_of(f);
    ASSERT_EQ(c3d_detail::vax_f_to_double(bytes.data()), static_cast<double>(f)) << f;
    ++tested;
  }
}

TEST(C3dVax, BytesDecodeEachProcessorsOrder) {
  using c3d_detail::Bytes;
  using c3d_detail::Processor;
  const std::string intel("\x34\x12\x00\x00\x80\x3F", 6);  // 0x1234, then 1.0f little-endian
  const std::string mips("\x12\x34\x3F\x80\x00\x00", 6);   // 0x1234, then 1.0f big-endian
  const std::string dec("\x34\x12\x80\x40\x00\x00", 6);    // 0x1234, then VAX 1.0
  EXPECT_EQ(Bytes(intel, Processor::intel).u16(0), 0x1234);
  EXPECT_EQ(Bytes(mips, Processor::mips).u16(0), 0x1234);
  EXPECT_EQ(Bytes(dec, Processor::dec).u16(0), 0x1234);
  EXPECT_EQ(Bytes(intel, Processor::intel).real(2), 1.0);
  EXPECT_EQ(Bytes(mips, Processor::mips).real(2), 1.0);
  EXPECT_EQ(Bytes(dec, Processor::dec).real(2), 1.0);
  const std::string minus_one("\xFF\xFF", 2);
  EXPECT_EQ(Bytes(minus_one, Processor::intel).i16(0), -1);
  EXPECT_FALSE(Bytes(intel, Processor::intel).has(5, 2));
  EXPECT_FALSE(Bytes(intel, Processor::intel).has(std::numeric_limits<std::uint64_t>::max(), 2));
}

// --- Writer round trips
// ---------------------------------------------------------------------------

RawMotion synthetic(std::size_t frames, std::size_t markers, double rate_hz) {
  RawMotion m;
  m.rate_hz = rate_hz;
  m.frames = frames;
  for (std::size_t k = 0; k < markers; ++k) m.names.push_back("M" + std::to_string(k));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2000.0, 2000.0);
  m.positions.resize(frames * markers * 3);
  for (double& v : m.positions) v = u(rng);
  m.unit = LengthUnit::millimetre;
  m.up_axis = UpAxis::z;
  return m;
}

// What the writer stores for a value: a float.
double as_float(double v) { return static_cast<double>(static_cast<float>(v)); }

TEST(C3dRoundTrip, SyntheticMotionWithGapsAndANonIntegerRate) {
  TempDir tmp;
  RawMotion m = synthetic(50, 3, 65.05);
  m.unit = LengthUnit::centimetre;
  m.up_axis = UpAxis::y;
  m.names = {"head", "left hand", "RTOE"};
  m.first_time_s = 10 / 65.05;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.positions[(4 * 3 + 1) * 3 + 0] = nan;  // frame 4, marker 1: x only missing → the whole sample
  for (std::size_t f = 20; f < 30; ++f) std::fill_n(&m.positions[(f * 3 + 2) * 3], 3, nan);
  const fs::path out = tmp / "synthetic.c3d";
  write_c3d(out.string(), m);

  // The file as the manual says, checked byte by byte (independent of the reader).
  const std::string f = read_bytes(out);
  EXPECT_EQ(f.size() % 512, 0u);
  EXPECT_EQ(byte_at(f, 0), 2u);
  EXPECT_EQ(byte_at(f, 1), 0x50u);
  EXPECT_EQ(u16_at(f, 2), 3u);      // points
  EXPECT_EQ(u16_at(f, 6), 11u);     // first frame: 1 + 10
  EXPECT_EQ(u16_at(f, 8), 60u);     // last frame
  EXPECT_EQ(f32_at(f, 12), -1.0f);  // scale: float storage
  EXPECT_EQ(f32_at(f, 20), static_cast<float>(65.05));
  EXPECT_EQ(byte_at(f, 512 + 1), 0x50u);
  EXPECT_EQ(byte_at(f, 512 + 3), 84u);  // Intel
  const std::size_t data = (u16_at(f, 16) - 1u) * 512u;
  EXPECT_EQ(f32_at(f, data + 16 * (4 * 3 + 1) + 12), -1.0f);  // the gap's residual
  EXPECT_EQ(f32_at(f, data + 16 * (4 * 3 + 0) + 12), 0.0f);   // a present sample's

  const RawMotion r = read_c3d(out.string());
  EXPECT_EQ(r.names, m.names);
  EXPECT_EQ(r.frames, m.frames);
  EXPECT_EQ(r.rate_hz, as_float(65.05));
  EXPECT_EQ(r.unit, LengthUnit::centimetre);
  EXPECT_TRUE(r.unit_stated);
  EXPECT_EQ(r.up_axis, UpAxis::y);
  EXPECT_TRUE(r.up_axis_stated);
  EXPECT_DOUBLE_EQ(r.first_time_s, 10 / as_float(65.05));  // (first frame − 1) / rate
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  ASSERT_EQ(r.positions.size(), m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const std::size_t sample = i / 3;
    const bool gap =
        sample == 4 * 3 + 1 || (sample % 3 == 2 && sample / 3 >= 20 && sample / 3 < 30);
    if (gap) {
      EXPECT_TRUE(std::isnan(r.positions[i])) << i;
    } else {
      EXPECT_EQ(r.positions[i], as_float(m.positions[i])) << i;
    }
  }
}

TEST(C3dRoundTrip, MoreThan255MarkersGoToLabels2AndBack) {
  TempDir tmp;
  const RawMotion m = synthetic(4, 600, 100.0);
  const fs::path out = tmp / "many.c3d";
  write_c3d(out.string(), m);
  const std::string f = read_bytes(out);
  EXPECT_NE(f.find("LABELS2"), std::string::npos);
  EXPECT_NE(f.find("LABELS3"), std::string::npos);
  EXPECT_EQ(u16_at(f, 2), 600u);
  const RawMotion r = read_c3d(out.string());
  EXPECT_EQ(r.names, m.names);
  ASSERT_EQ(r.positions.size(), m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    EXPECT_EQ(r.positions[i], as_float(m.positions[i]));
}

TEST(C3dRoundTrip, MoreThan65535FramesUseTheTrialFields) {
  TempDir tmp;
  const RawMotion m = synthetic(70000, 1, 240.0);
  const fs::path out = tmp / "long.c3d";
  write_c3d(out.string(), m);
  const std::string f = read_bytes(out);
  EXPECT_EQ(u16_at(f, 8), 65535u);  // the header's last frame saturates
  const ParamAt end = find_param(f, "TRIAL", "ACTUAL_END_FIELD");
  EXPECT_EQ(u16_at(f, end.values) + 65536u * u16_at(f, end.values + 2), 70000u);
  const RawMotion r = read_c3d(out.string());
  EXPECT_EQ(r.frames, 70000u);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_EQ(r.positions.back(), as_float(m.positions.back()));
}

TEST(C3dRoundTrip, SaturatedHeaderWithoutLongCountsReadsEveryFrame) {
  TempDir tmp;
  // 70016 frames × 16 bytes fill whole blocks: no padding that could pass for frames.
  const RawMotion m = synthetic(70016, 1, 240.0);
  const fs::path out = tmp / "long.c3d";
  write_c3d(out.string(), m);
  std::string f = read_bytes(out);
  // Make the 32-bit counts unreadable (type 3): only the saturated 16-bit ones remain.
  for (const char* name : {"ACTUAL_START_FIELD", "ACTUAL_END_FIELD"})
    f[find_param(f, "TRIAL", name).type] = 3;
  f[find_param(f, "POINT", "LONG_FRAMES").type] = 3;
  write_bytes(out, f);
  const RawMotion r = read_c3d(out.string());
  EXPECT_EQ(r.frames, 70016u);
  EXPECT_TRUE(any_warning(r, "65535 (saturated)"));
  EXPECT_EQ(r.positions.back(), as_float(m.positions.back()));
}

TEST(C3dRoundTrip, SharedFilesReadBackTheSame) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  for (const char* file :
       {"choreonet_ll_qq_03_3.c3d", "c3dorg_s01_Eb015vi.c3d", "ezc3d_FP_Type3.c3d"}) {
    SCOPED_TRACE(file);
    const RawMotion a = read_c3d((dir / file).string());
    const fs::path out = tmp / file;
    write_c3d(out.string(), a);
    const RawMotion b = read_c3d(out.string());
    EXPECT_EQ(b.names, a.names);
    EXPECT_EQ(b.frames, a.frames);
    EXPECT_EQ(b.rate_hz, a.rate_hz);
    EXPECT_EQ(b.unit, a.unit);
    EXPECT_EQ(b.up_axis, a.up_axis);
    EXPECT_DOUBLE_EQ(b.first_time_s, a.first_time_s);
    ASSERT_EQ(b.positions.size(), a.positions.size());
    std::vector<double> expected = a.positions;
    for (double& v : expected) v = std::isnan(v) ? v : as_float(v);
    EXPECT_TRUE(same_positions(b.positions, expected));
  }
}

TEST(C3dRoundTrip, WriteReplacesAtomicallyAndRefusesInconsistentMotion) {
  TempDir tmp;
  const fs::path out = tmp / "m.c3d";
  write_bytes(out, "old content");
  write_c3d(out.string(), synthetic(3, 2, 50.0));
  EXPECT_EQ(read_c3d(out.string()).frames, 3u);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++files;
  EXPECT_EQ(files, 1u) << "no temporary file is left behind";

  const auto refuses = [&](RawMotion m, const std::string& why) {
    const fs::path bad = tmp / "bad.c3d";
    try {
      write_c3d(bad.string(), m);
      ADD_FAILURE() << "written: " << why;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(bad.string()));
      EXPECT_THAT(e.what(), HasSubstr(why));
    }
    EXPECT_FALSE(fs::exists(bad));
  };
  RawMotion m = synthetic(3, 2, 50.0);
  m.positions.pop_back();
  refuses(m, "positions hold");
  m = synthetic(3, 2, 50.0);
  m.rate_hz = std::numeric_limits<double>::quiet_NaN();
  refuses(m, "frame rate");
  m = synthetic(3, 2, 50.0);
  m.names.clear();
  m.positions.clear();
  refuses(m, "0 points");
  m = synthetic(3, 2, 50.0);
  m.names[0] = std::string(300, 'x');
  refuses(m, "longer than 255");
  EXPECT_THROW(write_c3d((tmp / "no" / "such" / "dir.c3d").string(), synthetic(3, 2, 50.0)),
               InputError);
}

// --- Labels
// ---------------------------------------------------------------------------------------

// Sets the int16 value of the writer's SUBJECTS:USES_PREFIXES in the file at `path` (1: a file of
// a subject whose labels carry its prefix, as Vicon writes them). The record: name, then the
// offset to the next record (2 bytes), the type (1), the number of dimensions (1, here 0), the
// value (2, little-endian).
void set_uses_prefixes(const fs::path& path, int value) {
  std::string bytes = read_bytes(path);
  const auto at = bytes.find("USES_PREFIXES");
  ASSERT_NE(at, std::string::npos);
  const std::size_t v = at + 13 + 2 + 1 + 1;
  ASSERT_EQ(static_cast<unsigned char>(bytes[v - 1]), 0u) << "no dimensions";
  bytes[v] = static_cast<char>(value & 0xFF);
  bytes[v + 1] = static_cast<char>((value >> 8) & 0xFF);
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(C3dLabels, DuplicatesEmptiesAndSubjectPrefixes) {
  TempDir tmp;
  const fs::path out = tmp / "labels.c3d";
  RawMotion m = synthetic(5, 5, 100.0);
  m.names = {"A", "A", "", "B", "A_2"};
  write_c3d(out.string(), m);
  RawMotion r = read_c3d(out.string());
  EXPECT_EQ(r.names, (std::vector<std::string>{"A", "A_3", "P3", "B", "A_2"}));
  EXPECT_TRUE(any_warning(r, "duplicate label"));
  EXPECT_TRUE(any_warning(r, "empty labels"));

  // A file of one subject as Vicon writes it (SUBJECTS:USES_PREFIXES 1, no LABEL_PREFIXES): the
  // prefix goes, Vicon's unlabelled "*5" has none.
  m.names = {"Sub:LFHD", "Sub:RFHD", "Sub:C7", "*5", "Sub:RFHD"};
  write_c3d(out.string(), m);
  set_uses_prefixes(out, 1);
  r = read_c3d(out.string());
  EXPECT_EQ(r.names, (std::vector<std::string>{"LFHD", "RFHD", "C7", "*5", "RFHD_2"}));
  EXPECT_THAT(fact(r, "label_prefix_stripped"), HasSubstr("Sub:"));

  m.names = {"Ann:LFHD", "Bob:LFHD", "Ann:C7", "Bob:C7", "Ann:T10"};
  write_c3d(out.string(), m);
  set_uses_prefixes(out, 1);
  r = read_c3d(out.string());
  EXPECT_EQ(r.names, m.names) << "two subjects keep their prefixes";
  EXPECT_TRUE(any_warning(r, "several subjects"));
}

// Issue 23, item 3: names holding ':' were renamed on reading back ("LFHD:x" → "x"; "Bob:LFHD",
// "LFHD" → "LFHD", "LFHD_2"), with no warning.
TEST(C3dLabels, AWrittenFileReadsBackWithTheSameNames) {
  TempDir tmp;
  const fs::path out = tmp / "colons.c3d";
  for (const std::vector<std::string>& names :
       {std::vector<std::string>{"LFHD:x", "a", "b", "c"}, std::vector<std::string>{"Bob:LFHD", "LFHD"},
        std::vector<std::string>{"Bob:A", "Bob:B", "Bob:C"}, std::vector<std::string>{"Bob:A"},
        std::vector<std::string>{"a:b:c", "a:b:d"}}) {
    RawMotion m = synthetic(4, names.size(), 100.0);
    m.names = names;
    write_c3d(out.string(), m);
    const RawMotion r = read_c3d(out.string());
    EXPECT_EQ(r.names, names);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    EXPECT_EQ(fact(r, "label_prefix_stripped"), "") << "no prefix stripped";
  }
}

// Without the writer's SUBJECTS:USES_PREFIXES 0 (a file from elsewhere): a prefix is a subject's
// only when every label carries it, and never when one label alone does or when stripping merges
// two labels.
TEST(C3dLabels, APrefixIsStrippedOnlyWhenEveryLabelCarriesIt) {
  TempDir tmp;
  const fs::path out = tmp / "prefixes.c3d";
  const auto read_back = [&](const std::vector<std::string>& names) {
    RawMotion m = synthetic(4, names.size(), 100.0);
    m.names = names;
    write_c3d(out.string(), m);
    set_uses_prefixes(out, 1);
    return read_c3d(out.string());
  };
  EXPECT_EQ(read_back({"LFHD:x", "a", "b", "c"}).names, (std::vector<std::string>{"LFHD:x", "a", "b", "c"}));
  EXPECT_EQ(read_back({"Bob:LFHD", "LFHD"}).names, (std::vector<std::string>{"Bob:LFHD", "LFHD"}));
  EXPECT_EQ(read_back({"Bob:LFHD"}).names, (std::vector<std::string>{"Bob:LFHD"})) << "one label alone";
  EXPECT_EQ(read_back({"Bob:LFHD", "Bob:RFHD", "", "*12"}).names,
            (std::vector<std::string>{"LFHD", "RFHD", "P3", "*12"}));
}

// --- Malformed files -----------------------------------------------------------------------------

struct Base {
  const char* file;
  std::size_t data_offset;  ///< (DATA_START − 1) × 512
  std::size_t frame_bytes;  ///< (4 × points + analog words) × (2 or 4)
  std::size_t frames;       ///< frames announced
};
// From the header words (c3d_facts.py): float Intel with no analog; int16 Intel with 16 analog
// channels × 4; the same as DEC.
constexpr Base kBases[] = {
    {"choreonet_ll_qq_03_3.c3d", 9 * 512, 41 * 16, 379},
    {"c3dorg_s01_Eb015pi.c3d", 10 * 512, (26 * 4 + 64) * 2, 450},
    {"c3dorg_s01_Eb015vi.c3d", 10 * 512, (26 * 4 + 64) * 2, 450},
};

TEST(C3dMalformed, EmptyTextAndTinyFiles) {
  TempDir tmp;
  const fs::path empty = tmp / "empty.c3d";
  write_bytes(empty, "");
  EXPECT_THAT(error_of(empty), HasSubstr("byte 0: the file is empty"));
  const fs::path text = tmp / "text.c3d";
  write_bytes(text, "TRC\tthis is a text file, not C3D\n1\t2\t3\n");
  EXPECT_THAT(error_of(text), HasSubstr("byte 1: expected the C3D key 0x50"));
  const fs::path one = tmp / "one.c3d";
  write_bytes(one, "\x02");
  EXPECT_THAT(error_of(one), HasSubstr("byte 1"));
  const fs::path header_only = tmp / "header.c3d";
  write_bytes(header_only, std::string("\x02\x50", 2) + std::string(100, '\0'));
  EXPECT_THAT(error_of(header_only), HasSubstr("header is incomplete"));
  EXPECT_THROW(read_c3d((tmp / "missing.c3d").string()), InputError);
}

// Truncated at every section boundary and at seeded random offsets: an error while not one frame
// is complete; then exactly the complete frames, equal to the full file's, with a warning.
TEST(C3dMalformed, TruncatedAnywhere) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  std::mt19937 rng(99);
  for (const Base& base : kBases) {
    SCOPED_TRACE(base.file);
    const std::string full = read_bytes(dir / base.file);
    const RawMotion whole = read_c3d((dir / base.file).string());
    const std::size_t d = base.data_offset, fb = base.frame_bytes;
    std::vector<std::size_t> cuts = {1,
                                     2,
                                     100,
                                     511,
                                     512,
                                     513,
                                     514,
                                     515,
                                     516,
                                     600,
                                     1024,
                                     d - 1,
                                     d,
                                     d + 1,
                                     d + fb - 1,
                                     d + fb,
                                     d + fb + 1,
                                     d + 10 * fb + 7,
                                     full.size() - 1};
    std::uniform_int_distribution<std::size_t> anywhere(0, full.size() - 1);
    for (int i = 0; i < 60; ++i) cuts.push_back(anywhere(rng));
    for (const std::size_t cut : cuts) {
      SCOPED_TRACE("cut at byte " + std::to_string(cut));
      const fs::path p = tmp / "cut.c3d";
      write_bytes(p, full.substr(0, cut));
      const auto r = read_or_error(p);
      const std::size_t complete = cut < d ? 0 : std::min(base.frames, (cut - d) / fb);
      if (complete == 0) {
        EXPECT_FALSE(r.has_value());
        continue;
      }
      ASSERT_TRUE(r.has_value());
      EXPECT_EQ(r->frames, complete);
      EXPECT_EQ(r->names, whole.names);
      const std::vector<double> prefix(
          whole.positions.begin(),
          whole.positions.begin() + static_cast<std::ptrdiff_t>(r->positions.size()));
      EXPECT_TRUE(same_positions(r->positions, prefix));
      if (complete < base.frames) {
        EXPECT_TRUE(any_warning(*r, "shorter than announced"));
      }
    }
  }
}

class C3dMalformedEdits : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto d = test::shared_path(kC3dDir);
    if (!d) GTEST_SKIP() << "shared test data '" << kC3dDir << "' not found";
    original_ = read_bytes(*d / "choreonet_ll_qq_03_3.c3d");
    whole_ = read_c3d((*d / "choreonet_ll_qq_03_3.c3d").string());
  }
  // Writes an edited copy and reads it.
  std::optional<RawMotion> read_edited(const std::string& bytes) {
    write_bytes(path(), bytes);
    return read_or_error(path());
  }
  std::string error_edited(const std::string& bytes) {
    write_bytes(path(), bytes);
    return error_of(path());
  }
  // Read, with the original's numbers and one warning containing `part`.
  void expect_same_with_warning(const std::string& bytes, const std::string& part) {
    const auto r = read_edited(bytes);
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->names, whole_.names);
    EXPECT_EQ(r->frames, whole_.frames);
    EXPECT_TRUE(same_positions(r->positions, whole_.positions));
    EXPECT_TRUE(any_warning(*r, part))
        << "no warning with \"" << part
        << "\"; first: " << (r->warnings.empty() ? "none" : r->warnings.front());
  }
  fs::path path() const { return tmp_ / "edited.c3d"; }

  TempDir tmp_;
  std::string original_;
  RawMotion whole_;
};

TEST_F(C3dMalformedEdits, LyingPointCounts) {
  std::string f = original_;
  put_u16(f, find_param(f, "POINT", "USED").values, 30000);
  expect_same_with_warning(
      f, "the header says 41, the parameters 30000; the data size agrees with the header");
  f = original_;
  put_u16(f, 2, 30000);
  expect_same_with_warning(
      f, "the header says 30000, the parameters 41; the data size agrees with the parameters");
  put_u16(f, find_param(f, "POINT", "USED").values, 30000);
  EXPECT_THAT(error_edited(f), HasSubstr("less than one frame"));
  f = original_;
  put_u16(f, 2, 0);
  put_u16(f, find_param(f, "POINT", "USED").values, 0);
  EXPECT_THAT(error_edited(f), HasSubstr("byte 2: the header announces 0 3-D points"));
  // Header DATA_START wrong and POINT:USED wrong: each field is taken from where the data agrees.
  f = original_;
  put_u16(f, 16, 3);
  put_u16(f, find_param(f, "POINT", "USED").values, 30000);
  expect_same_with_warning(
      f, "the header says 3, the parameters 10; the data size agrees with the parameters");
}

TEST_F(C3dMalformedEdits, LyingFrameCounts) {
  std::string f = original_;
  put_u16(f, 8, 65000);  // header last frame
  expect_same_with_warning(f, "frame counts disagree");
  // Every count huge: the data is shorter than announced; its complete frames are read.
  put_u16(f, find_param(f, "POINT", "FRAMES").values, 60000);
  put_u16(f, find_param(f, "TRIAL", "ACTUAL_END_FIELD").values, 60000);
  put_u16(f, find_param(f, "TRIAL", "ACTUAL_END_FIELD").values + 2, 300);
  expect_same_with_warning(f, "shorter than announced");
  // First frame: TRIAL:ACTUAL_START_FIELD wins over header word 4, with a warning.
  f = original_;
  put_u16(f, 6, 5);
  const auto r = read_edited(f);
  ASSERT_TRUE(r.has_value());
  EXPECT_DOUBLE_EQ(r->first_time_s, whole_.first_time_s);
  EXPECT_TRUE(any_warning(*r, "TRIAL:ACTUAL_START_FIELD"));
}

TEST_F(C3dMalformedEdits, DataStartPastTheEndOrInsideTheParameters) {
  std::string f = original_;
  put_u16(f, 16, 60000);
  put_u16(f, find_param(f, "POINT", "DATA_START").values, 60000);
  EXPECT_THAT(error_edited(f), HasSubstr("past the end of the file"));
  f = original_;
  put_u16(f, 16, 60000);  // the header alone is wrong
  expect_same_with_warning(f, "the header says 60000, the parameters 10");
  f = original_;
  put_u16(f, 16, 3);  // inside the parameter section
  expect_same_with_warning(f, "the header says 3, the parameters 10");
  f = original_;
  put_u16(f, 16, 9);  // one block early: both fit the data size; the exact fit wins
  expect_same_with_warning(f, "the header says 9, the parameters 10");
  f = original_;
  put_u16(f, 16, 3);
  put_u16(f, find_param(f, "POINT", "DATA_START").values, 0);
  EXPECT_THAT(error_edited(f), HasSubstr("inside the header or the parameter section"));
}

TEST_F(C3dMalformedEdits, ParameterBlockCounts) {
  std::string f = original_;
  f[514] = 0;
  expect_same_with_warning(f, "block count at byte 514 is 0, yet");
  f[514] = static_cast<char>(255);
  expect_same_with_warning(f, "reaches past the start of the data");
  f = original_;
  f[0] = 0;
  EXPECT_THAT(error_edited(f), HasSubstr("byte 0: the parameter section starts at block 0"));
  f.resize(4096);
  f[0] = 20;
  EXPECT_THAT(error_edited(f),
              HasSubstr("byte 9728: the parameter section (block 20) starts past the end"));
}

TEST_F(C3dMalformedEdits, BadScaleRateAndProcessor) {
  std::string f = original_;
  put_f32(f, 12, std::numeric_limits<float>::quiet_NaN());
  expect_same_with_warning(f, "header's POINT scale (byte 12) is nan");
  put_f32(f, find_param(f, "POINT", "SCALE").values, std::numeric_limits<float>::infinity());
  EXPECT_THAT(error_edited(f), HasSubstr("byte 12: the POINT scale"));
  f = original_;
  put_f32(f, 20, std::numeric_limits<float>::infinity());
  expect_same_with_warning(f, "header's frame rate (byte 20) is inf");
  put_f32(f, find_param(f, "POINT", "RATE").values, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(error_edited(f), HasSubstr("byte 20: the frame rate"));
  f = original_;
  put_f32(f, find_param(f, "POINT", "RATE").values, -80.0f);
  expect_same_with_warning(f, "POINT:RATE is -80");
  for (const char processor : {'\0', 'S', 'W'}) {  // 0, 83, 87
    f = original_;
    f[515] = processor;
    EXPECT_THAT(error_edited(f), HasSubstr("byte 515: expected the processor type"));
  }
}

TEST_F(C3dMalformedEdits, BrokenParameterRecords) {
  // The first record's chain offset is 1: the walk stops; what the header says is read.
  std::string f = original_;
  const std::size_t first_offset_word = 512 + 4 + 2 + 5;  // "TRIAL", the first group
  ASSERT_EQ(f.substr(512 + 6, 5), "TRIAL");
  put_u16(f, first_offset_word, 1);
  auto r = read_edited(f);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->frames, whole_.frames);
  EXPECT_EQ(r->names.front(), "P1");
  EXPECT_TRUE(any_warning(*r, "offset to the next record is 1"));
  // A chain offset into the data section, and one past the end of the file.
  f = original_;
  put_u16(f, first_offset_word, 65000);
  r = read_edited(f);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(any_warning(*r, "leaves the parameter section"));
  f.resize(20000);
  put_u16(f, 8, 86 + 20 - 1);  // header: 20 frames, as many as the cut file holds
  r = read_edited(f);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->frames, 20u);
  // An unknown type: that one parameter is skipped (POINT:USED: the header's count stands).
  f = original_;
  f[find_param(f, "POINT", "USED").type] = 3;
  expect_same_with_warning(f, "malformed parameter(s) ignored; the first at byte");
  // Values running past the record: a dimension of 255 × 255 on POINT:LABELS.
  f = original_;
  const ParamAt labels = find_param(f, "POINT", "LABELS");
  f[labels.type + 2] = static_cast<char>(255);
  f[labels.type + 3] = static_cast<char>(255);
  r = read_edited(f);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(any_warning(*r, "run past the record's end"));
  EXPECT_EQ(r->names.front(), "P1") << "no usable labels: the points are named P<n>";
}

// Seeded random damage to the header and the parameter section: never a crash; an error naming
// a byte, or a self-consistent result.
TEST_F(C3dMalformedEdits, RandomDamageNeverCrashes) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<std::size_t> header_byte(0, 511);
  std::uniform_int_distribution<std::size_t> param_byte(512, 9 * 512 - 1);
  std::uniform_int_distribution<int> value(0, 255);
  std::uniform_int_distribution<int> how_many(1, 8);
  int read = 0, errors = 0;
  for (int i = 0; i < 400; ++i) {
    std::string f = original_;
    const int n = how_many(rng);
    for (int k = 0; k < n; ++k) {
      const std::size_t at = i % 2 == 0 ? header_byte(rng) : param_byte(rng);
      f[at] = static_cast<char>(value(rng));
    }
    (read_edited(f) ? read : errors)++;
  }
  EXPECT_GT(read, 0);
  EXPECT_GT(errors, 0);
}

// --- Issue 20: a parameter section that the data cuts (c3d.org's "bad parameter section") ------
//
// Built here from the shared files and from the writer (never copied from anywhere): the header's
// DATA_START moved to block k inside the parameter records and the frames moved up to follow it
// (the file loses the blocks from k to the old DATA_START), the block count left as it was. The
// section then announces more blocks than lie before DATA_START and its last records are cut,
// mid-group or mid-record; what lies past DATA_START is frames. The header still holds what a
// reader needs: the frames must decode exactly as the undamaged file's.

// Where the parameter section and the data are, from the header and the parameter header alone.
struct Sections {
  std::size_t parameter_block = 0;
  std::size_t data_start = 0;  ///< block
  bool big_endian = false;     ///< MIPS
  std::size_t count_at() const { return (parameter_block - 1) * 512 + 2; }
};

Sections sections_of(const std::string& f) {
  Sections s;
  s.parameter_block = byte_at(f, 0);
  s.big_endian = byte_at(f, s.count_at() + 1) == 86;
  s.data_start = s.big_endian ? (byte_at(f, 16) << 8) | byte_at(f, 17) : u16_at(f, 16);
  return s;
}

// The file with its data moved up to block `k` (header word 9 = k); the block count unchanged.
std::string cut_at_block(const std::string& f, std::size_t k) {
  const Sections s = sections_of(f);
  std::string out = f.substr(0, (k - 1) * 512) + f.substr((s.data_start - 1) * 512);
  if (s.big_endian) {
    out[16] = static_cast<char>((k >> 8) & 0xFFu);
    out[17] = static_cast<char>(k & 0xFFu);
  } else {
    put_u16(out, 16, static_cast<unsigned>(k));
  }
  return out;
}

// The frames of two reads are the same: rate, count, first time and every coordinate.
void expect_same_frames(const RawMotion& r, const RawMotion& whole) {
  EXPECT_EQ(r.frames, whole.frames);
  EXPECT_EQ(r.rate_hz, whole.rate_hz);
  EXPECT_EQ(r.first_time_s, whole.first_time_s);
  ASSERT_EQ(r.names.size(), whole.names.size());
  EXPECT_TRUE(same_positions(r.positions, whole.positions));
}

// Every shared file cut at every block between its parameter header and its DATA_START.
TEST(C3dBadParameterSection, CutByTheDataEverySharedFileReadsItsFrames) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  std::size_t variants = 0, recovered = 0, same_points = 0;
  for (const auto& sf : kShared) {
    const std::string f = read_bytes(dir / sf.file);
    const RawMotion whole = read_c3d((dir / sf.file).string());
    const Sections s = sections_of(f);
    for (std::size_t k = s.parameter_block + 1; k < s.data_start; ++k) {
      SCOPED_TRACE(std::string(sf.file) + " cut at block " + std::to_string(k));
      const fs::path p = tmp / "cut.c3d";
      write_bytes(p, cut_at_block(f, k));
      const auto r = read_or_error(p);
      ASSERT_TRUE(r.has_value());
      ++variants;
      recovered += any_warning(*r, "the parameter section is cut by the data");
      // Points named model outputs (pyCGM2's angles, forces…) by a parameter that was cut are
      // kept as points: the frames are the same, the point set is larger.
      if (r->names.size() != whole.names.size()) {
        EXPECT_FALSE(fact(whole, "model_outputs_dropped").empty());
        EXPECT_EQ(r->frames, whole.frames);
        continue;
      }
      ++same_points;
      expect_same_frames(*r, whole);
    }
  }
  // Measured: 216 cuts of the 19 files (all read), 201 of them inside the records (the others
  // fall after the terminator), 168 keeping the point set (pyCGM2's 48 cuts lose its model
  // output lists).
  EXPECT_EQ(variants, 216u);
  EXPECT_EQ(recovered, 201u);
  EXPECT_EQ(same_points, 168u);
}

// The six encodings of one trial cut at each block: recovered with the warning that names the
// damage, the labels kept when POINT:LABELS lies before the cut, else P1…P26, said so.
TEST(C3dBadParameterSection, CutSixEncodingsSayWhatWasDropped) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  for (const char* file :
       {"c3dorg_s01_Eb015pi.c3d", "c3dorg_s01_Eb015pr.c3d", "c3dorg_s01_Eb015si.c3d",
        "c3dorg_s01_Eb015sr.c3d", "c3dorg_s01_Eb015vi.c3d", "c3dorg_s01_Eb015vr.c3d"}) {
    const std::string f = read_bytes(dir / file);
    const RawMotion whole = read_c3d((dir / file).string());
    ASSERT_EQ(sections_of(f).data_start, 11u);
    for (std::size_t k = 3; k <= 10; ++k) {
      SCOPED_TRACE(std::string(file) + " cut at block " + std::to_string(k));
      const fs::path p = tmp / "cut.c3d";
      write_bytes(p, cut_at_block(f, k));
      const RawMotion r = read_c3d(p.string());
      expect_same_frames(r, whole);
      EXPECT_TRUE(any_warning(
          r,
          "the parameter section is cut by the data: its block count at byte 514 is 9, but "
          "DATA_START (header word 9) is block " +
              std::to_string(k) + ", which leaves room for " + std::to_string(k - 2)));
      EXPECT_TRUE(
          any_warning(r, "fits the data from block " + std::to_string(k) + ", which is read"));
      EXPECT_FALSE(any_warning(r, "reaches past the start of the data"))
          << "one warning names the damage";
      if (k >= 9) {
        EXPECT_EQ(r.names, whole.names);  // POINT:LABELS ends in block 8
      } else {
        EXPECT_EQ(r.names.front(), "P1");
        EXPECT_TRUE(any_warning(r, "named P"));
      }
    }
  }
  // Cut in the middle of a record: its name is given.
  const std::string f = read_bytes(dir / "c3dorg_s01_Eb015pi.c3d");
  write_bytes(tmp / "cut8.c3d", cut_at_block(f, 8));
  const RawMotion r = read_c3d((tmp / "cut8.c3d").string());
  EXPECT_TRUE(
      any_warning(r, "the records reaching past byte 3584 (OBJ) hold frames, not parameters"));
  EXPECT_THAT(fact(r, "parameter_section"), HasSubstr("cut at DATA_START (byte 3584)"));
}

// The block count alone too large (the records end before DATA_START), 0 or 255, on the whole
// file and on a cut one: the same frames, and a warning.
TEST(C3dBadParameterSection, BlockCountsThatDisagreeWithDataStart) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  std::size_t compared = 0;
  for (const auto& sf : kShared) {
    const std::string f = read_bytes(dir / sf.file);
    const RawMotion whole = read_c3d((dir / sf.file).string());
    const Sections s = sections_of(f);
    const std::size_t room = s.data_start - s.parameter_block;
    for (const std::size_t count :
         {room + 1, std::min<std::size_t>(room + 7, 255), std::size_t{255}, std::size_t{0}}) {
      SCOPED_TRACE(std::string(sf.file) + " block count " + std::to_string(count));
      std::string g = f;
      g[s.count_at()] = static_cast<char>(count);
      write_bytes(tmp / "count.c3d", g);
      const RawMotion r = read_c3d((tmp / "count.c3d").string());
      EXPECT_EQ(r.names, whole.names);
      expect_same_frames(r, whole);
      if (count > room && byte_at(f, s.count_at()) > 0) {
        EXPECT_TRUE(any_warning(r, "reaches past the start of the data (block " +
                                       std::to_string(s.data_start) + ", room for " +
                                       std::to_string(room) + " blocks)"));
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, std::size(kShared) * 4);
  // On a cut file: 0 (no count at all) and 255 (past the end of the file) recover alike.
  const std::string f = read_bytes(dir / "c3dorg_s01_Eb015pi.c3d");
  const RawMotion whole = read_c3d((dir / "c3dorg_s01_Eb015pi.c3d").string());
  for (const int count : {0, 255}) {
    SCOPED_TRACE(count);
    std::string g = cut_at_block(f, 8);
    g[514] = static_cast<char>(count);
    write_bytes(tmp / "cut.c3d", g);
    const RawMotion r = read_c3d((tmp / "cut.c3d").string());
    expect_same_frames(r, whole);
    EXPECT_TRUE(any_warning(r, "the parameter section is cut by the data"));
  }
}

// Where the two really conflict, the file is refused: DATA_START (header and POINT:DATA_START
// alike) inside records that go on, well-formed, to a clean end. The message names the file,
// the byte and both sides. With POINT:DATA_START intact, the data size decides, as before.
TEST(C3dBadParameterSection, ARealConflictIsRefusedNamingTheOffset) {
  KEYPOSE_REQUIRE_SHARED(dir, kC3dDir);
  TempDir tmp;
  const std::string f = read_bytes(dir / "c3dorg_s01_Eb015pi.c3d");
  const RawMotion whole = read_c3d((dir / "c3dorg_s01_Eb015pi.c3d").string());
  for (const unsigned block : {8u, 9u, 10u}) {
    SCOPED_TRACE(block);
    std::string g = f;
    put_u16(g, 16, block);
    put_u16(g, find_param(g, "POINT", "DATA_START").values, block);
    const fs::path p = tmp / "conflict.c3d";
    write_bytes(p, g);
    const std::string e = error_of(p);
    EXPECT_THAT(e, HasSubstr(p.string() + ": byte " + std::to_string((block - 1) * 512) +
                             ": the data section starts at block " + std::to_string(block)));
    EXPECT_THAT(e, HasSubstr("well-formed parameter records go on past it"));
    EXPECT_THAT(e, HasSubstr("the header and the parameter section conflict"));
    // The header alone moved: POINT:DATA_START and the data size agree; read, said.
    g = f;
    put_u16(g, 16, block);
    write_bytes(p, g);
    const RawMotion r = read_c3d(p.string());
    EXPECT_EQ(r.names, whole.names);
    expect_same_frames(r, whole);
    EXPECT_TRUE(any_warning(r, "the header says " + std::to_string(block) + ", the parameters 11"));
  }
}

// Without the shared data: a file of the writer with a parameter section of several blocks
// (600 labels), cut at each of its blocks.
TEST(C3dBadParameterSection, CutWrittenFileReadsItsFrames) {
  TempDir tmp;
  const RawMotion m = synthetic(6, 600, 100.0);
  const fs::path out = tmp / "many.c3d";
  write_c3d(out.string(), m);
  const std::string f = read_bytes(out);
  const RawMotion whole = read_c3d(out.string());
  const Sections s = sections_of(f);
  ASSERT_GE(s.data_start, s.parameter_block + 3) << "a parameter section of several blocks";
  for (std::size_t k = s.parameter_block + 1; k < s.data_start; ++k) {
    SCOPED_TRACE(k);
    write_bytes(tmp / "cut.c3d", cut_at_block(f, k));
    const RawMotion r = read_c3d((tmp / "cut.c3d").string());
    expect_same_frames(r, whole);
    EXPECT_TRUE(any_warning(r, "the parameter section is cut by the data"));
  }
  // The same block count check on the synthetic file: 255 and 0.
  for (const int count : {0, 255}) {
    std::string g = f;
    g[s.count_at()] = static_cast<char>(count);
    write_bytes(tmp / "count.c3d", g);
    const RawMotion r = read_c3d((tmp / "count.c3d").string());
    EXPECT_EQ(r.names, whole.names);
    expect_same_frames(r, whole);
  }
}

}  // namespace
}  // namespace keypose::io
