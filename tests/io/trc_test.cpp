// TRC reader and writer, CSV writer and reader: real OpenSim and Pose2Sim files with their header
// facts asserted exactly, the header variants found in the wild, round trips, malformed files.
#include "keypose/io/trc.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "keypose/error.hpp"
#include "support/raw_motion.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using test::fact;
using test::TempDir;
using test::write_text;

bool any_warning(const motion::RawMotion& raw, const std::string& text) {
  for (const auto& w : raw.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

// Bit-identical, NaN included (a gap must stay a gap through a round trip).
void expect_same_positions(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool same = (std::isnan(a[i]) && std::isnan(b[i])) || a[i] == b[i];
    if (!same && differ++ < 5) ADD_FAILURE() << "coordinate " << i << ": " << a[i] << " vs " << b[i];
  }
  EXPECT_EQ(differ, 0u);
}

// ---------------------------------------------------------------------------------------------
// The shared files. Facts read off the files independently of this reader, with awk:
//   awk -F'\t' 'NR==3{print} NR==4{n=0; for(i=3;i<=NF;i++) if($i!="") {n++; if(n==1) f=$i; l=$i};
//              print n, f, l} NR>5 && NF>2 {d++} END{print d}' FILE
// (rate and Units from line 3, the names on line 4, the data lines after the header), and the
// coordinates below with  awk -F'\t' 'NR==LINE{print $COLUMN}' FILE.
struct SharedTrc {
  const char* file;
  std::size_t frames;
  double rate_hz;
  std::size_t markers;
  const char* first_name;
  const char* last_name;
  motion::LengthUnit unit;
  double first_time_s;
  // First data line, first marker, x y z exactly as printed in the file.
  double first_xyz[3];
};
constexpr SharedTrc kShared[] = {
    {"opensim_gait2354_subject01_walk1.trc", 151, 60.0, 41, "R.ASIS", "Top.Head",
     motion::LengthUnit::millimetre, 0.0, {617.247620, 1055.275020, 170.781980}},
    {"opensim_hamner_subject02_running.trc", 600, 60.0, 41, "R.ASIS", "Top.Head",
     motion::LengthUnit::millimetre, 0.0, {809.009400, 1034.518310, -64.610810}},
    // Pose2Sim: time starts at 1/rate, metres, full double precision.
    {"pose2sim_BalancingTrial_0-100.trc", 100, 60.0, 21, "RHip", "LWrist", motion::LengthUnit::metre,
     0.016666666666666666, {-0.06497214796810755, 0.9015045550714222, -1.4005886926185436}},
};

TEST(TrcShared, HeaderFactsOfEverySharedFile) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  for (const auto& s : kShared) {
    SCOPED_TRACE(s.file);
    const motion::RawMotion raw = read_trc((dir / s.file).string());
    EXPECT_EQ(raw.format, "trc");
    EXPECT_EQ(raw.frames, s.frames);
    EXPECT_EQ(raw.rate_hz, s.rate_hz);
    ASSERT_EQ(raw.names.size(), s.markers);
    EXPECT_EQ(raw.names.front(), s.first_name);
    EXPECT_EQ(raw.names.back(), s.last_name);
    EXPECT_EQ(raw.unit, s.unit);
    EXPECT_TRUE(raw.unit_stated);
    EXPECT_EQ(raw.up_axis, motion::UpAxis::y);
    EXPECT_FALSE(raw.up_axis_stated);
    EXPECT_EQ(raw.first_time_s, s.first_time_s);
    ASSERT_EQ(raw.positions.size(), s.frames * s.markers * 3);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(raw.positions[k], s.first_xyz[k]);
    EXPECT_FALSE(any_warning(raw, "time column")) << "rounded or 1/rate-based times are normal";
    EXPECT_FALSE(any_warning(raw, "NumFrames"));
  }
}

TEST(TrcShared, ValuesInsideTheFile) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  // awk -F'\t' 'NR==82{print $123, $124, $125}': line 82 = data line 76 (six header lines).
  const motion::RawMotion gait = read_trc((dir / "opensim_gait2354_subject01_walk1.trc").string());
  const double* top_head = gait.positions.data() + (75 * 41 + 40) * 3;
  EXPECT_EQ(top_head[0], 716.997620);
  EXPECT_EQ(top_head[1], 1751.473390);
  EXPECT_EQ(top_head[2], 51.178550);
  // Pose2Sim has no blank line after the labels: data line 100 is line 105.
  const motion::RawMotion p2s = read_trc((dir / "pose2sim_BalancingTrial_0-100.trc").string());
  const double* wrist = p2s.positions.data() + (99 * 21 + 20) * 3;
  EXPECT_EQ(wrist[0], 0.45750045894711305);
  EXPECT_EQ(wrist[1], 1.5475270757731838);
  EXPECT_EQ(wrist[2], -0.3871462895406637);
}

TEST(TrcShared, DeadMarkerIsMissingWithAWarning) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  // L.Bicep (marker 28) is 0.000000 0.000000 0.000000 on all 600 lines (awk: columns 84–86).
  const motion::RawMotion raw = read_trc((dir / "opensim_hamner_subject02_running.trc").string());
  ASSERT_EQ(raw.names[27], "L.Bicep");
  for (std::size_t f = 0; f < raw.frames; ++f) {
    for (std::size_t k = 0; k < 3; ++k) ASSERT_TRUE(std::isnan(raw.positions[(f * 41 + 27) * 3 + k]));
  }
  EXPECT_EQ(raw.positions[(299 * 41 + 26) * 3], 772.200200);  // R.Bicep, line 306, column 81
  EXPECT_TRUE(any_warning(raw, "L.Bicep"));
  EXPECT_TRUE(any_warning(raw, "dead"));
}

TEST(TrcShared, FactsKeepTheHeader) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  const motion::RawMotion raw = read_trc((dir / "opensim_gait2354_subject01_walk1.trc").string());
  EXPECT_EQ(fact(raw, "PathFileType"), "4");
  EXPECT_EQ(fact(raw, "PathFileType_name"), "subject01_walk1.trc");
  EXPECT_EQ(fact(raw, "DataRate"), "60.00");
  EXPECT_EQ(fact(raw, "NumFrames"), "151");  // written "       151": spaces trimmed
  EXPECT_EQ(fact(raw, "OrigDataStartFrame"), "1");
  EXPECT_EQ(fact(raw, "first_frame_number"), "1");
}

// Write → read gives the same motion, bit for bit, for every shared file (gaps stay gaps).
TEST(TrcShared, WriteReadRoundTrip) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  TempDir tmp;
  for (const auto& s : kShared) {
    SCOPED_TRACE(s.file);
    const motion::RawMotion a = read_trc((dir / s.file).string());
    const fs::path out = tmp / (std::string("copy_") + s.file);
    write_trc(out.string(), a);
    const motion::RawMotion b = read_trc(out.string());
    EXPECT_EQ(b.frames, a.frames);
    EXPECT_EQ(b.rate_hz, a.rate_hz);
    EXPECT_EQ(b.names, a.names);
    EXPECT_EQ(b.unit, a.unit);
    EXPECT_EQ(b.first_time_s, a.first_time_s);
    expect_same_positions(a.positions, b.positions);
    EXPECT_TRUE(b.warnings.empty()) << b.warnings.front();
  }
}

TEST(TrcShared, CsvRoundTrip) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  TempDir tmp;
  for (const auto& s : kShared) {
    SCOPED_TRACE(s.file);
    const motion::RawMotion a = read_trc((dir / s.file).string());
    const fs::path out = tmp / (std::string(s.file) + ".csv");
    write_csv(out.string(), a);
    const motion::RawMotion b = read_csv(out.string());
    EXPECT_EQ(b.format, "csv");
    EXPECT_EQ(b.frames, a.frames);
    EXPECT_EQ(b.rate_hz, a.rate_hz);
    EXPECT_EQ(b.names, a.names);
    EXPECT_EQ(b.unit, a.unit) << "the columns name it";
    EXPECT_TRUE(b.unit_stated);
    EXPECT_EQ(b.first_time_s, a.first_time_s);
    expect_same_positions(a.positions, b.positions);
  }
}

// ---------------------------------------------------------------------------------------------
// Issue 20: the header variants that OpenSim's and Pose2Sim's own tools write, derived here from
// the shared files by rewriting their header (never copied from anywhere). Each must read as the
// file it came from: the same frames, rate, names, unit, first time, positions bit for bit, and
// the same warnings.

// The lines of a text (split at '\n', kept as written otherwise).
std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      out.push_back(text.substr(start));
      break;
    }
    out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

// The non-blank tab-separated fields of a header line, trimmed of spaces.
std::vector<std::string> nonblank_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= line.size()) {
    std::size_t end = line.find('\t', start);
    if (end == std::string::npos) end = line.size();
    std::string f = line.substr(start, end - start);
    const auto b = f.find_first_not_of(' ');
    if (b != std::string::npos) out.push_back(f.substr(b, f.find_last_not_of(' ') - b + 1));
    start = end + 1;
  }
  return out;
}

std::string joined(const std::vector<std::string>& fields, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? sep : "") + fields[i];
  return out;
}

// The header of a shared TRC: line 1 PathFileType, 2 keys, 3 values, 4 names, then the rest.
struct TrcVariant {
  const char* name;
  void (*edit)(std::vector<std::string>& lines);
};

// The data lines of a shared file: after the names and labels lines, not blank.
template <class F>
void for_each_data_line(std::vector<std::string>& lines, F&& f) {
  for (std::size_t i = 5; i < lines.size(); ++i) {
    if (lines[i].find_first_not_of("\t\r ") == std::string::npos) continue;
    f(lines[i]);
  }
}

void renumber_frames(std::vector<std::string>& lines, long first) {
  long k = first;
  for_each_data_line(lines,
                     [&](std::string& l) { l = std::to_string(k++) + l.substr(l.find('\t')); });
}

void spell_out_units(std::vector<std::string>& lines) {
  std::vector<std::string> keys = nonblank_fields(lines[1]), values = nonblank_fields(lines[2]);
  for (std::size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    if (keys[i] != "Units") continue;
    if (values[i] == "mm") {
      values[i] = "millimeters";
    } else if (values[i] == "m") {
      values[i] = "meters";
    } else {
      ADD_FAILURE() << "unit " << values[i];
    }
  }
  lines[2] = joined(values, "\t");
}

const TrcVariant kToolVariants[] = {
    {"PathFileType, two spaces, 4, a tab",
     [](std::vector<std::string>& l) {
       l[0] = "PathFileType  " + l[0].substr(l[0].find('\t') + 1);
     }},
    {"PathFileType, two spaces and a tab before 4",
     [](std::vector<std::string>& l) {
       l[0] = "PathFileType  \t" + l[0].substr(l[0].find('\t') + 1);
     }},
    {"PathFileType with spaces only",
     [](std::vector<std::string>& l) { l[0] = "PathFileType 4 (X/Y/Z) somewhere.trc"; }},
    {"keys and values two tabs apart, lined up",
     [](std::vector<std::string>& l) {
       l[1] = joined(nonblank_fields(l[1]), "\t\t");
       l[2] = joined(nonblank_fields(l[2]), "\t\t");
     }},
    {"keys one tab apart, values three",
     [](std::vector<std::string>& l) {
       l[1] = joined(nonblank_fields(l[1]), "\t");
       l[2] = joined(nonblank_fields(l[2]), "\t\t\t");
     }},
    {"keys runs of tabs, values one tab apart, both padded",
     [](std::vector<std::string>& l) {
       l[1] = "\t" + joined(nonblank_fields(l[1]), "\t\t\t") + "\t\t";
       l[2] = joined(nonblank_fields(l[2]), "\t") + "\t\t\t\t";
     }},
    {"keys and values separated by spaces",
     [](std::vector<std::string>& l) {
       l[1] = joined(nonblank_fields(l[1]), " ");
       l[2] = joined(nonblank_fields(l[2]), "   ");
     }},
    {"Frame# from 101", [](std::vector<std::string>& l) { renumber_frames(l, 101); }},
    {"Frame# from 0", [](std::vector<std::string>& l) { renumber_frames(l, 0); }},
    {"Frame# from -5", [](std::vector<std::string>& l) { renumber_frames(l, -5); }},
    {"units spelled out", spell_out_units},
    {"all of them (as the tools write)",
     [](std::vector<std::string>& l) {
       l[0] = "PathFileType  " + l[0].substr(l[0].find('\t') + 1);
       spell_out_units(l);
       l[1] = joined(nonblank_fields(l[1]), "\t\t");
       l[2] = joined(nonblank_fields(l[2]), "\t\t\t");
       renumber_frames(l, 2400);
     }},
    {"CRLF",
     [](std::vector<std::string>& l) {
       for (auto& line : l) line += "\r";
     }},
    {"byte-order mark", [](std::vector<std::string>& l) { l[0] = "\xEF\xBB\xBF" + l[0]; }},
};

// Facts that the variants must keep: the header's keys and values, not the first line's parts.
std::vector<std::pair<std::string, std::string>> header_facts(const motion::RawMotion& raw) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& f : raw.facts) {
    if (f.first.rfind("PathFileType", 0) == 0 || f.first == "first_frame_number") continue;
    out.push_back(f);
  }
  return out;
}

TEST(TrcShared, ToolHeaderVariantsReadAsTheOriginal) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  TempDir tmp;
  std::size_t compared = 0;
  for (const auto& s : kShared) {
    const motion::RawMotion original = read_trc((dir / s.file).string());
    const std::vector<std::string> lines = split_lines(test::read_text(dir / s.file));
    for (const auto& v : kToolVariants) {
      SCOPED_TRACE(std::string(s.file) + ": " + v.name);
      std::vector<std::string> edited = lines;
      v.edit(edited);
      const fs::path p = tmp / (std::string("variant_") + s.file);
      write_text(p, join_lines(edited));
      const motion::RawMotion raw = read_trc(p.string());
      EXPECT_EQ(raw.frames, original.frames);
      EXPECT_EQ(raw.rate_hz, original.rate_hz);
      EXPECT_EQ(raw.names, original.names);
      EXPECT_EQ(raw.unit, original.unit);
      EXPECT_TRUE(raw.unit_stated);
      EXPECT_EQ(raw.first_time_s, original.first_time_s);
      expect_same_positions(raw.positions, original.positions);
      EXPECT_EQ(raw.warnings, original.warnings);
      if (std::string(v.name) != "units spelled out" && std::string(v.name).rfind("all", 0) != 0) {
        EXPECT_EQ(header_facts(raw), header_facts(original));
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, std::size(kShared) * std::size(kToolVariants));
}

// The first line's parts, whatever the blanks between them.
TEST(TrcShared, PathFileTypeFactsThroughSpaces) {
  KEYPOSE_REQUIRE_SHARED(dir, "motion/trc");
  TempDir tmp;
  std::vector<std::string> lines =
      split_lines(test::read_text(dir / "opensim_gait2354_subject01_walk1.trc"));
  lines[0] = "PathFileType  4\t(X/Y/Z)\tsubject01_walk1.trc";
  write_text(tmp / "w.trc", join_lines(lines));
  const motion::RawMotion raw = read_trc((tmp / "w.trc").string());
  EXPECT_EQ(fact(raw, "PathFileType"), "4");
  EXPECT_EQ(fact(raw, "PathFileType_coordinates"), "(X/Y/Z)");
  EXPECT_EQ(fact(raw, "PathFileType_name"), "subject01_walk1.trc");
  // A Windows path with spaces stays one name (the Hamner file's first line).
  const motion::RawMotion hamner =
      read_trc((dir / "opensim_hamner_subject02_running.trc").string());
  EXPECT_THAT(fact(hamner, "PathFileType_name"), HasSubstr("Documents and Settings"));
  EXPECT_THAT(fact(hamner, "PathFileType_name"), HasSubstr("running_3001_smoothed.trc"));
}

// ---------------------------------------------------------------------------------------------
// Crafted files. Layout of the default text (line numbers matter to the error tests):
//   1 PathFileType, 2 keys, 3 values, 4 names, 5 X1 Y1 Z1, 6 blank, 7.. data.
struct TrcText {
  std::string path_line = "PathFileType\t4\t(X/Y/Z)\tcrafted.trc";
  std::string keys =
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames";
  std::string values = "100\t100\t3\t2\tmm\t100\t1\t3";
  std::string names = "Frame#\tTime\tLASI\t\t\tRASI";
  std::string labels = "\t\tX1\tY1\tZ1\tX2\tY2\tZ2";
  bool blank_after_labels = true;
  std::vector<std::string> rows = {
      "1\t0.000\t1\t2\t3\t4\t5\t6",
      "2\t0.010\t1.5\t2.5\t3.5\t4.5\t5.5\t6.5",
      "3\t0.020\t2\t3\t4\t5\t6\t7",
  };
  std::string eol = "\n";

  std::string text() const {
    std::string t;
    for (const std::string* l : {&path_line, &keys, &values, &names, &labels}) {
      if (l->empty() && l == &path_line) continue;
      if (l->empty() && l == &labels) continue;
      t += *l + eol;
    }
    if (blank_after_labels) t += eol;
    for (const auto& r : rows) t += r + eol;
    return t;
  }
};

motion::RawMotion read_text(const TempDir& tmp, const std::string& text, const std::string& name = "c.trc") {
  const fs::path p = tmp / name;
  write_text(p, text);
  return read_trc(p.string());
}

// The error of reading `text`: InputError naming the file and `where`.
std::string error_of(const TempDir& tmp, const std::string& text) {
  const fs::path p = tmp / "bad.trc";
  write_text(p, text);
  try {
    (void)read_trc(p.string());
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

const std::vector<double> kCraftedPositions = {1, 2, 3, 4, 5, 6, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 2, 3, 4, 5, 6, 7};

TEST(Trc, ReadsTheDefaultLayout) {
  TempDir tmp;
  const motion::RawMotion raw = read_text(tmp, TrcText{}.text());
  EXPECT_EQ(raw.frames, 3u);
  EXPECT_EQ(raw.rate_hz, 100.0);
  EXPECT_EQ(raw.names, (std::vector<std::string>{"LASI", "RASI"}));
  EXPECT_EQ(raw.unit, motion::LengthUnit::millimetre);
  EXPECT_EQ(raw.positions, kCraftedPositions);
  EXPECT_TRUE(raw.warnings.empty());
}

// Every variant below must decode to the same numbers.
TEST(Trc, HeaderVariantsDecodeAlike) {
  struct Variant {
    const char* name;
    void (*edit)(TrcText&);
  };
  const Variant variants[] = {
      {"CRLF", [](TrcText& t) { t.eol = "\r\n"; }},
      {"no PathFileType line", [](TrcText& t) { t.path_line.clear(); }},
      {"no X1 Y1 Z1 line", [](TrcText& t) { t.labels.clear(); t.blank_after_labels = false; }},
      {"no blank line", [](TrcText& t) { t.blank_after_labels = false; }},
      {"header padded with tabs",
       [](TrcText& t) {
         t.path_line += "\t\t\t\t";
         t.keys += "\t\t\t";
         t.values += "\t\t\t\t\t";
         t.names += "\t\t\t\t";
         t.labels += "\t";
       }},
      {"values padded with spaces", [](TrcText& t) { t.values = "100.00\t100.00\t       3\t2\tmm\t100\t1\t       3"; }},
      {"keys in another order",
       [](TrcText& t) {
         t.keys = "NumMarkers\tUnits\tNumFrames\tDataRate";
         t.values = "2\tmm\t3\t100";
       }},
      {"names one tab apart", [](TrcText& t) { t.names = "Frame#\tTime\tLASI\tRASI"; }},
      {"data lines end with a tab",
       [](TrcText& t) {
         for (auto& r : t.rows) r += "\t";
       }},
      {"byte-order mark", [](TrcText& t) { t.path_line = "\xEF\xBB\xBF" + t.path_line; }},
      {"trailing blank lines", [](TrcText& t) { t.rows.push_back(""); t.rows.push_back(""); }},
  };
  TempDir tmp;
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    TrcText t;
    v.edit(t);
    const motion::RawMotion raw = read_text(tmp, t.text());
    EXPECT_EQ(raw.names, (std::vector<std::string>{"LASI", "RASI"}));
    EXPECT_EQ(raw.rate_hz, 100.0);
    EXPECT_EQ(raw.positions, kCraftedPositions);
    EXPECT_TRUE(raw.warnings.empty()) << raw.warnings.front();
  }
}

// Issue 20: the variants of OpenSim's and Pose2Sim's tools, without the shared data.
TEST(Trc, ToolHeaderVariantsDecodeAlike) {
  struct Variant {
    const char* name;
    void (*edit)(TrcText&);
  };
  const Variant variants[] = {
      {"PathFileType, two spaces, 4, a tab",
       [](TrcText& t) { t.path_line = "PathFileType  4\t(X/Y/Z)\tcrafted.trc"; }},
      {"PathFileType, spaces and tabs everywhere",
       [](TrcText& t) {
         t.path_line = " PathFileType \t  4 \t\t(X/Y/Z)\t\t crafted file.trc\t\t";
       }},
      {"PathFileType alone", [](TrcText& t) { t.path_line = "PathFileType"; }},
      {"keys and values two tabs apart",
       [](TrcText& t) {
         t.keys =
             "DataRate\t\tCameraRate\t\tNumFrames\t\tNumMarkers\t\tUnits\t\tOrigDataRate\t\tOrigDat"
             "aStartFrame\t\tOrigNumFrames";
         t.values = "100\t\t100\t\t3\t\t2\t\tmm\t\t100\t\t1\t\t3";
       }},
      {"keys one tab apart, values runs of tabs",
       [](TrcText& t) { t.values = "100\t\t\t100\t\t3\t\t\t\t2\tmm\t\t100\t\t1\t\t3\t\t"; }},
      {"keys runs of tabs, values one apart",
       [](TrcText& t) {
         t.keys =
             "\tDataRate\t\t\tCameraRate\t\tNumFrames\tNumMarkers\t\t\t\tUnits\t\tOrigDataRate\tOri"
             "gDataStartFrame\t\tOrigNumFrames";
       }},
      {"NumFrames blank, lined up", [](TrcText& t) { t.values = "100\t100\t\t2\tmm\t100\t1\t3"; }},
      {"NumFrames and OrigNumFrames blank, two tabs apart",
       [](TrcText& t) {
         t.keys = "DataRate\t\tCameraRate\t\tNumFrames\t\tNumMarkers\t\tUnits";
         t.values = "100\t\t100\t\t\t\t2\t\tmm";
       }},
      {"Frame# from 7",
       [](TrcText& t) {
         for (std::size_t i = 0; i < t.rows.size(); ++i)
           t.rows[i] = std::to_string(7 + i) + t.rows[i].substr(1);
       }},
      {"Frame# from 0",
       [](TrcText& t) {
         for (std::size_t i = 0; i < t.rows.size(); ++i)
           t.rows[i] = std::to_string(i) + t.rows[i].substr(1);
       }},
      {"Frame# from -1",
       [](TrcText& t) {
         for (std::size_t i = 0; i < t.rows.size(); ++i)
           t.rows[i] = std::to_string(-1 + static_cast<int>(i)) + t.rows[i].substr(1);
       }},
      {"millimeters", [](TrcText& t) { t.values = "100\t100\t3\t2\tmillimeters\t100\t1\t3"; }},
      {"Millimetres", [](TrcText& t) { t.values = "100\t100\t3\t2\tMillimetres\t100\t1\t3"; }},
      {"all of them, CRLF and a byte-order mark",
       [](TrcText& t) {
         t.path_line = "\xEF\xBB\xBFPathFileType  4\t(X/Y/Z)\tcrafted.trc";
         t.keys = "DataRate\t\tCameraRate\t\tNumFrames\t\tNumMarkers\t\tUnits";
         t.values = "100\t100\t3\t2\tmillimeters";
         for (std::size_t i = 0; i < t.rows.size(); ++i)
           t.rows[i] = std::to_string(500 + i) + t.rows[i].substr(1);
         t.eol = "\r\n";
       }},
  };
  TempDir tmp;
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    TrcText t;
    v.edit(t);
    const motion::RawMotion raw = read_text(tmp, t.text());
    EXPECT_EQ(raw.names, (std::vector<std::string>{"LASI", "RASI"}));
    EXPECT_EQ(raw.rate_hz, 100.0);
    EXPECT_EQ(raw.frames, 3u);
    EXPECT_EQ(raw.unit, motion::LengthUnit::millimetre);
    EXPECT_TRUE(raw.unit_stated);
    EXPECT_EQ(raw.first_time_s, 0.0);
    EXPECT_EQ(raw.positions, kCraftedPositions);
    EXPECT_TRUE(raw.warnings.empty()) << raw.warnings.front();
  }
}

// Frame# that does not count up by one (repeated, a jump, going back) is read in line order at
// the rate, and said; one that is not a whole number is refused naming its line.
TEST(Trc, FrameNumbersThatDoNotCountUpAreSaid) {
  TempDir tmp;
  for (const char* second : {"1", "5", "0"}) {
    SCOPED_TRACE(second);
    TrcText t;
    t.rows[1] = std::string(second) + t.rows[1].substr(1);
    const motion::RawMotion raw = read_text(tmp, t.text());
    EXPECT_EQ(raw.positions, kCraftedPositions);
    ASSERT_EQ(raw.warnings.size(), 1u);
    EXPECT_THAT(raw.warnings.front(),
                HasSubstr("Frame# does not count up by one: data line 2 (line 8) has Frame# " +
                          std::string(second) + " after 1"));
  }
  for (const char* bad : {"1.5", "nan", "inf", "1e300", ""}) {
    SCOPED_TRACE(bad);
    TrcText t;
    t.rows[1] = std::string(bad) + t.rows[1].substr(1);
    EXPECT_THAT(error_of(tmp, t.text()), HasSubstr("line 8: Frame#: expected a whole number"));
  }
}

TEST(Trc, TimeStartVariants) {
  TempDir tmp;
  // Starting at 0, at 1/rate (Pose2Sim), below 0 (a take trimmed before its trigger), rounded.
  const struct {
    const char* t0;
    const char* t1;
    const char* t2;
    double first;
  } cases[] = {
      {"0", "0.01", "0.02", 0.0},
      {"0.01", "0.02", "0.03", 0.01},
      {"-0.5", "-0.49", "-0.48", -0.5},
      {"1.333", "1.343", "1.353", 1.333},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.t0);
    TrcText t;
    t.rows = {std::string("1\t") + c.t0 + "\t1\t2\t3\t4\t5\t6", std::string("2\t") + c.t1 + "\t1\t2\t3\t4\t5\t6",
              std::string("3\t") + c.t2 + "\t1\t2\t3\t4\t5\t6"};
    const motion::RawMotion raw = read_text(tmp, t.text());
    EXPECT_EQ(raw.first_time_s, c.first);
    EXPECT_FALSE(any_warning(raw, "time column"));
  }
  // A time column that disagrees with the rate (a dropped frame): the rate wins, with a warning.
  TrcText t;
  t.rows[2] = "3\t0.030\t2\t3\t4\t5\t6\t7";
  const motion::RawMotion raw = read_text(tmp, t.text());
  EXPECT_EQ(raw.rate_hz, 100.0);
  EXPECT_TRUE(any_warning(raw, "time column disagrees"));
}

TEST(Trc, MillimetresAndMetresGiveTheSameMotion) {
  TempDir tmp;
  TrcText mm;
  TrcText m;
  m.values = "100\t100\t3\t2\tm\t100\t1\t3";
  m.rows = {"1\t0\t0.001\t0.002\t0.003\t0.004\t0.005\t0.006", "2\t0.01\t0.0015\t0.0025\t0.0035\t0.0045\t0.0055\t0.0065",
            "3\t0.02\t0.002\t0.003\t0.004\t0.005\t0.006\t0.007"};
  const motion::Clip a = motion::prepare(read_text(tmp, mm.text(), "mm.trc"));
  const motion::Clip b = motion::prepare(read_text(tmp, m.text(), "m.trc"));
  ASSERT_EQ(a.positions_m().size(), b.positions_m().size());
  for (std::size_t i = 0; i < a.positions_m().size(); ++i) {
    EXPECT_NEAR(a.positions_m()[i], b.positions_m()[i], 1e-15);  // 1 mm × rounding of 0.001
  }
  EXPECT_EQ(a.source_unit(), motion::LengthUnit::millimetre);
  EXPECT_EQ(b.source_unit(), motion::LengthUnit::metre);
  // No Units key: mm assumed, said so.
  TrcText none;
  none.keys = "DataRate\tNumFrames\tNumMarkers";
  none.values = "100\t3\t2";
  const motion::RawMotion raw = read_text(tmp, none.text());
  EXPECT_EQ(raw.unit, motion::LengthUnit::millimetre);
  EXPECT_FALSE(raw.unit_stated);
  EXPECT_TRUE(any_warning(raw, "no Units"));
}

TEST(Trc, EmptyFieldsAreGapsAndShortLinesEndInGaps) {
  TempDir tmp;
  TrcText t;
  t.rows[1] = "2\t0.010\t\t\t\t4.5\t5.5\t6.5";  // LASI missing
  t.rows[2] = "3\t0.020\t2\t3\t4";              // RASI left out at the end of the line
  const motion::RawMotion raw = read_text(tmp, t.text());
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::isnan(raw.positions[6 + k]));
    EXPECT_TRUE(std::isnan(raw.positions[15 + k]));
  }
  EXPECT_EQ(raw.positions[9], 4.5);
  EXPECT_EQ(raw.positions[12], 2.0);
  EXPECT_TRUE(any_warning(raw, "end before the last marker"));
  // "nan" as text is a gap too.
  t.rows[1] = "2\t0.010\tnan\tnan\tnan\t4.5\t5.5\t6.5";
  EXPECT_TRUE(std::isnan(read_text(tmp, t.text()).positions[6]));
}

TEST(Trc, DeadMarkerInACraftedFile) {
  TempDir tmp;
  TrcText t;
  t.rows = {"1\t0\t1\t2\t3\t0\t0\t0", "2\t0.01\t1\t2\t3\t\t\t", "3\t0.02\t1\t2\t4\t0.000\t0.000\t0.000"};
  const motion::RawMotion raw = read_text(tmp, t.text());
  for (std::size_t f = 0; f < 3; ++f) EXPECT_TRUE(std::isnan(raw.positions[f * 6 + 3]));
  EXPECT_TRUE(any_warning(raw, "RASI"));
  // A marker at the origin in one frame only is data, not a dead marker.
  t.rows[1] = "2\t0.01\t1\t2\t3\t0\t0\t1";
  EXPECT_EQ(read_text(tmp, t.text()).positions[3], 0.0);
}

TEST(Trc, ClaimsThatDisagreeWithTheFileAreWarnings) {
  TempDir tmp;
  for (const char* frames : {"2", "5", "1000000000"}) {
    SCOPED_TRACE(frames);
    TrcText t;
    t.values = std::string("100\t100\t") + frames + "\t2\tmm\t100\t1\t3";
    const motion::RawMotion raw = read_text(tmp, t.text());
    EXPECT_EQ(raw.frames, 3u) << "the lines win";
    EXPECT_LT(raw.positions.capacity(), 1000u) << "never allocated from the claim";
    EXPECT_TRUE(any_warning(raw, "NumFrames " + std::string(frames)));
  }
  TrcText t;
  t.values = "100\t100\t3\t7\tmm\t100\t1\t3";
  const motion::RawMotion raw = read_text(tmp, t.text());
  EXPECT_EQ(raw.names.size(), 2u);
  EXPECT_TRUE(any_warning(raw, "NumMarkers 7"));
}

TEST(Trc, RepeatedNamesAreMadeUnique) {
  TempDir tmp;
  TrcText t;
  t.names = "Frame#\tTime\tLASI\t\t\tLASI";
  const motion::RawMotion raw = read_text(tmp, t.text());
  EXPECT_EQ(raw.names, (std::vector<std::string>{"LASI", "LASI_2"}));
  EXPECT_TRUE(any_warning(raw, "repeated"));
}

// A file cut after each of its header lines: each an InputError naming the file and the line
// where something was expected.
TEST(TrcMalformed, TruncatedAtEveryLineOfTheHeader) {
  TempDir tmp;
  const std::string full = TrcText{}.text();
  std::vector<std::size_t> ends;  // offsets just after each header line (1..6)
  for (std::size_t i = 0, lines = 0; i < full.size() && lines < 6; ++i) {
    if (full[i] == '\n') {
      ends.push_back(i + 1);
      ++lines;
    }
  }
  EXPECT_THAT(error_of(tmp, ""), HasSubstr("empty"));
  const char* expected[] = {"line 2: the file ends in its header", "line 3: the file ends in its header",
                            "line 4: the file ends in its header", "line 5: the file ends in its header",
                            "no data lines", "no data lines"};
  for (std::size_t k = 0; k < ends.size(); ++k) {
    SCOPED_TRACE(k + 1);
    EXPECT_THAT(error_of(tmp, full.substr(0, ends[k])), HasSubstr(expected[k]));
  }
  // Cut in the middle of a line too.
  EXPECT_THAT(error_of(tmp, full.substr(0, ends[2] + 8)), HasSubstr("line 4"));
}

TEST(TrcMalformed, EachBadFieldNamesItsLine) {
  struct Case {
    const char* name;
    void (*edit)(TrcText&);
    const char* expected;
  };
  const Case cases[] = {
      {"not a TRC",
       [](TrcText& t) {
         t.path_line = "hello world";
         t.keys = "x";
       },
       "line 1: expected a TRC header"},
      {"DataRate text", [](TrcText& t) { t.values = "fast\t100\t3\t2\tmm\t100\t1\t3"; },
       "line 3: DataRate"},
      {"DataRate zero", [](TrcText& t) { t.values = "0\t100\t3\t2\tmm\t100\t1\t3"; },
       "line 3: DataRate"},
      {"no rate at all",
       [](TrcText& t) {
         t.keys = "DataRate\tNumFrames";
         t.values = "\t3";
       },
       "line 3: the header gives no DataRate"},
      {"NumFrames text", [](TrcText& t) { t.values = "100\t100\tmany\t2\tmm\t100\t1\t3"; },
       "line 3: NumFrames"},
      {"NumFrames fraction", [](TrcText& t) { t.values = "100\t100\t2.5\t2\tmm\t100\t1\t3"; },
       "line 3: NumFrames"},
      {"NumFrames absurd", [](TrcText& t) { t.values = "100\t100\t1e300\t2\tmm\t100\t1\t3"; },
       "line 3: NumFrames"},
      {"NumFrames negative", [](TrcText& t) { t.values = "100\t100\t-3\t2\tmm\t100\t1\t3"; },
       "line 3: NumFrames"},
      {"NumMarkers text", [](TrcText& t) { t.values = "100\t100\t3\ttwo\tmm\t100\t1\t3"; },
       "line 3: NumMarkers"},
      {"unknown unit", [](TrcText& t) { t.values = "100\t100\t3\t2\tinch\t100\t1\t3"; },
       "line 3: Units"},
      {"values line missing", [](TrcText& t) { t.values = t.names; },
       "line 3: expected the header values"},
      {"names line wrong", [](TrcText& t) { t.names = "Frame\tT\tLASI"; },
       "line 4: expected the marker names line"},
      {"no names", [](TrcText& t) { t.names = "Frame#\tTime\t\t\t"; },
       "line 4: the marker names line names no marker"},
      {"Frame# text", [](TrcText& t) { t.rows[1] = "two\t0.01\t1\t2\t3\t4\t5\t6"; },
       "line 8: Frame#"},
      {"Time text", [](TrcText& t) { t.rows[2] = "3\tnoon\t1\t2\t3\t4\t5\t6"; }, "line 9: Time"},
      {"coordinate text", [](TrcText& t) { t.rows[0] = "1\t0\t1\t2\t3\t4\tfive\t6"; },
       "line 7: RASI Y (column 7)"},
      {"coordinate infinite", [](TrcText& t) { t.rows[0] = "1\t0\tinf\t2\t3\t4\t5\t6"; },
       "line 7: LASI X"},
      {"coordinate with junk", [](TrcText& t) { t.rows[0] = "1\t0\t1.0.0\t2\t3\t4\t5\t6"; },
       "line 7: LASI X"},
      {"too many values", [](TrcText& t) { t.rows[1] = "2\t0.01\t1\t2\t3\t4\t5\t6\t7\t8\t9"; },
       "line 8: holds 9 coordinate columns"},
      {"no tabs", [](TrcText& t) { t.rows[1] = "2 0.01 1 2 3 4 5 6"; },
       "line 8: expected Frame#, Time"},
      {"no data", [](TrcText& t) { t.rows.clear(); }, "no data lines"},
      {"only tabs",
       [](TrcText& t) {
         t.path_line = "\t\t\t";
         t.keys = "\t\t";
       },
       "line 1: expected a TRC header"},
      {"PathFileType glued to a word",
       [](TrcText& t) {
         t.path_line = "PathFileTypes\t4";
         t.keys = "x";
       },
       "line 1: expected a TRC header"},
      {"values that no pairing explains",
       [](TrcText& t) {
         t.keys = "DataRate\t\tCameraRate\t\tNumFrames\t\tNumMarkers";
         t.values = "100\t100\t\t2";  // NumFrames blank, and the runs do not line up
       },
       "line 3: the values do not line up with the keys of line 2: 3 values for 4 keys"},
      {"a value past the last key", [](TrcText& t) { t.values += "\t7"; },
       "line 3: the values do not line up with the keys of line 2: 9 values for 8 keys"},
      {"only tabs on the values line", [](TrcText& t) { t.values = "\t\t\t"; },
       "line 3: the header gives no DataRate"},
  };
  TempDir tmp;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    TrcText t;
    c.edit(t);
    EXPECT_THAT(error_of(tmp, t.text()), HasSubstr(c.expected));
  }
}

TEST(TrcMalformed, MissingFile) {
  TempDir tmp;
  try {
    (void)read_trc((tmp / "nope.trc").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("nope.trc"));
  }
}

// ---------------------------------------------------------------------------------------------
// Writers.
motion::RawMotion small_motion() {
  motion::RawMotion m;
  m.source = "mem";
  m.format = "test";
  m.rate_hz = 120.0;
  m.frames = 4;
  m.names = {"LFHD", "a, \"quoted\" name"};
  m.unit = motion::LengthUnit::centimetre;
  m.first_time_s = -0.25;
  for (std::size_t i = 0; i < 4 * 2 * 3; ++i) m.positions.push_back(0.1 * static_cast<double>(i) - 1.0 / 3.0);
  m.positions[4] = std::nan("");  // a gap
  m.positions[3] = std::nan("");
  m.positions[5] = std::nan("");
  return m;
}

TEST(TrcWriter, OpenSimLayout) {
  TempDir tmp;
  motion::RawMotion m = small_motion();
  m.names[1] = "RFHD";
  write_trc((tmp / "w.trc").string(), m);
  const std::string text = test::read_text(tmp / "w.trc");
  std::vector<std::string> lines;
  for (std::size_t i = 0, j; i < text.size(); i = j + 1) {
    j = text.find('\n', i);
    lines.push_back(text.substr(i, j - i));
  }
  ASSERT_GE(lines.size(), 10u);
  EXPECT_EQ(lines[0], "PathFileType\t4\t(X/Y/Z)\tw.trc");
  EXPECT_EQ(lines[1], "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
  EXPECT_EQ(lines[2], "120\t120\t4\t2\tcm\t120\t1\t4");
  EXPECT_EQ(lines[3], "Frame#\tTime\tLFHD\t\t\tRFHD");
  EXPECT_EQ(lines[4], "\t\tX1\tY1\tZ1\tX2\tY2\tZ2");
  EXPECT_EQ(lines[5], "");
  EXPECT_EQ(lines[6], "1\t-0.25\t-0.3333333333333333\t-0.2333333333333333\t-0.1333333333333333\t\t\t");
  const motion::RawMotion back = read_trc((tmp / "w.trc").string());
  expect_same_positions(back.positions, m.positions);
  EXPECT_EQ(back.first_time_s, -0.25);
  EXPECT_EQ(back.unit, motion::LengthUnit::centimetre);
}

TEST(TrcWriter, APointAtTheOriginInEveryFrameIsWrittenWithAWarning) {
  TempDir tmp;
  motion::RawMotion m = small_motion();
  EXPECT_TRUE(write_trc((tmp / "ok.trc").string(), m).empty());
  for (std::size_t f = 0; f < m.frames; ++f) {
    for (std::size_t k = 0; k < 3; ++k) m.positions[(f * 2 + 1) * 3 + k] = f == 2 ? std::nan("") : 0.0;
  }
  const std::vector<std::string> w = write_trc((tmp / "zero.trc").string(), m);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0], HasSubstr("zero.trc: 1 points are 0, 0, 0 in every frame"));
  EXPECT_THAT(w[0], HasSubstr("dead marker"));
  EXPECT_THAT(w[0], HasSubstr("a, \"quoted\" name"));
  const std::string text = test::read_text(tmp / "zero.trc");
  EXPECT_THAT(text, HasSubstr("\t0\t0\t0\n")) << "the numbers are written as they are";
  const motion::RawMotion back = read_trc((tmp / "zero.trc").string());
  ASSERT_EQ(back.warnings.size(), 1u) << "and read back as the warning said";
  EXPECT_THAT(back.warnings[0], HasSubstr("dead"));
}

TEST(TrcWriter, RefusesWhatTrcCannotHoldAndWritesNothing) {
  TempDir tmp;
  motion::RawMotion m = small_motion();
  m.names[1] = "tab\there";
  EXPECT_THROW(write_trc((tmp / "x.trc").string(), m), InputError);
  m = small_motion();
  m.positions.pop_back();
  EXPECT_THROW(write_trc((tmp / "x.trc").string(), m), InputError);
  EXPECT_THROW(write_csv((tmp / "x.csv").string(), m), InputError);
  m = small_motion();
  m.rate_hz = 0.0;
  EXPECT_THROW(write_csv((tmp / "x.csv").string(), m), InputError);
  EXPECT_THROW(write_trc((tmp / "no" / "such" / "dir.trc").string(), small_motion()), InputError);
  EXPECT_TRUE(fs::is_empty(tmp.path())) << "nothing, not even a temporary, is left";
}

TEST(TrcCsv, HeaderAsDocumentedAndQuotedNames) {
  TempDir tmp;
  const motion::RawMotion m = small_motion();
  write_csv((tmp / "m.csv").string(), m);
  const std::string text = test::read_text(tmp / "m.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "time_s,LFHD_x_cm,LFHD_y_cm,LFHD_z_cm,\"a, \"\"quoted\"\" name_x_cm\",\"a, \"\"quoted\"\" name_y_cm\","
            "\"a, \"\"quoted\"\" name_z_cm\"");
  const motion::RawMotion back = read_csv((tmp / "m.csv").string());
  EXPECT_EQ(back.names, m.names);
  EXPECT_EQ(back.unit, m.unit);
  EXPECT_TRUE(back.unit_stated);
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.rate_hz, 120.0);
  EXPECT_EQ(back.first_time_s, -0.25);
  expect_same_positions(back.positions, m.positions);
}

TEST(TrcCsv, MalformedFilesNameTheLine) {
  TempDir tmp;
  const struct {
    const char* text;
    const char* expected;
  } cases[] = {
      {"", "empty"},
      {"t,a_x,a_y,a_z\n0,1,2,3\n", "line 1: expected the header"},
      {"time_s,a_x,a_y\n0,1,2\n", "line 1: expected time_s then three columns"},
      {"time_s,a_x,b_y,a_z\n0,1,2,3\n", "line 1: column 3: expected \"a_y\""},
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n0.1,1,2\n", "line 3: holds 3 fields"},
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n0.1,1,x,3\n", "line 3: a_y (column 3)"},
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n0,1,2,3\n", "line 3: time_s must increase"},
      {"time_s,a_x,a_y,a_z\n", "no rows"},
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n", "one row only"},
      {"time_s,\"a_x,a_y,a_z\n0,1,2,3\n", "line 1: a quoted field is not closed"},
      {"time_s,a_x_mm,a_y_mm,a_z_mm,b_x_m,b_y_m,b_z_m\n0,1,2,3,4,5,6\n0.1,1,2,3,4,5,6\n",
       "line 1: column 5: expected <name>_x_mm (as column 2), found \"b_x_m\""},
      {"time_s,a_x_mm,a_y_mm,a_z\n0,1,2,3\n0.1,1,2,3\n", "line 1: column 4: expected \"a_z_mm\""},
      // FuzzRegression (csv): rows closer than a microsecond (a rate of 1e300 Hz reached
      // prepare, undefined behaviour there) or spanning more than a double holds.
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n1e-300,1,2,3\n",
       "time_s: 2 rows from 0 s to 1e-300 s make a frame rate of 9.999999999999999e+299 Hz, "
       "outside (0, 1e+06] Hz"},
      {"time_s,a_x,a_y,a_z\n0,1,2,3\n5e-324,1,2,3\n", "make a frame rate of ∞ Hz"},
      {"time_s,a_x,a_y,a_z\n-1e308,1,2,3\n1e308,1,2,3\n", "make a frame rate of 0 Hz"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const fs::path p = tmp / "bad.csv";
    write_text(p, c.text);
    try {
      (void)read_csv(p.string());
      ADD_FAILURE();
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(c.expected));
      EXPECT_THAT(e.what(), HasSubstr("bad.csv"));
    }
  }
  // Columns without a unit are read too (a spreadsheet's export): the unit is guessed and said.
  write_text(tmp / "plain.csv", "time_s,a_x,a_y,a_z,b_x,b_y,b_z\n0,0,0,0,1500,0,0\n0.01,0,0,0,1500,0,0\n");
  const motion::RawMotion plain = read_csv((tmp / "plain.csv").string());
  EXPECT_EQ(plain.names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(plain.unit, motion::LengthUnit::millimetre);
  EXPECT_FALSE(plain.unit_stated);
  ASSERT_EQ(plain.warnings.size(), 1u);
  EXPECT_THAT(plain.warnings[0], HasSubstr("mm guessed"));
  // A marker whose name ends like a unit column is still read by the first triple's form.
  write_text(tmp / "named.csv", "time_s,q_x_m_x,q_x_m_y,q_x_m_z\n0,1,2,3\n0.5,1,2,3\n");
  EXPECT_EQ(read_csv((tmp / "named.csv").string()).names, (std::vector<std::string>{"q_x_m"}));
  // One row reads when the rate is given.
  write_text(tmp / "one.csv", "time_s,a_x,a_y,a_z\n0,1,2,3\n");
  EXPECT_EQ(read_csv((tmp / "one.csv").string(), 50.0).rate_hz, 50.0);
}

// Issue 23, item 16: a time column rounded to 3 decimals at 120 Hz read as 119.994067 Hz, with a
// warning that it is not sampled at that rate (the TRC reader accepts the same rounding).
TEST(TrcCsv, TimesRoundedToThreeDecimalsKeepARoundRate) {
  TempDir tmp;
  const auto write_times = [&](const fs::path& p, double rate, std::size_t rows, const char* format,
                               std::size_t skip_row = static_cast<std::size_t>(-1)) {
    std::string text = "time_s,a_x_m,a_y_m,a_z_m\n";
    char buf[64];
    for (std::size_t i = 0; i < rows; ++i) {
      if (i == skip_row) continue;
      std::snprintf(buf, sizeof buf, format, static_cast<double>(i) / rate);
      text += std::string(buf) + "," + std::to_string(i) + ",1,2\n";
    }
    write_text(p, text);
  };
  for (const double rate : {120.0, 100.0, 60.0, 25.0, 240.0}) {
    SCOPED_TRACE(rate);
    write_times(tmp / "r.csv", rate, 1430, "%.3f");
    const motion::RawMotion m = read_csv((tmp / "r.csv").string());
    EXPECT_EQ(m.rate_hz, rate);
    EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  }
  // NTSC's 29.97 (30000 / 1001) rounded to milliseconds.
  write_times(tmp / "ntsc.csv", 30000.0 / 1001.0, 900, "%.3f");
  EXPECT_DOUBLE_EQ(read_csv((tmp / "ntsc.csv").string()).rate_hz, 30.0 / 1.001);
  // Printed in full (write_csv's shortest form): the rate is the time column's, as before.
  write_times(tmp / "full.csv", 65.0533, 499, "%.17g");
  EXPECT_NEAR(read_csv((tmp / "full.csv").string()).rate_hz, 65.0533, 1e-9);
  // A row missing is more than rounding: the warning stays.
  write_times(tmp / "gap.csv", 120.0, 400, "%.3f", 200);
  const motion::RawMotion gap = read_csv((tmp / "gap.csv").string());
  ASSERT_FALSE(gap.warnings.empty());
  EXPECT_THAT(gap.warnings.front(), HasSubstr("not sampled at"));
}

// Issue 23, item 11 (every text reader): a UTF-8 byte-order mark is skipped.
TEST(TrcCsv, AByteOrderMarkIsSkipped) {
  TempDir tmp;
  write_text(tmp / "bom.csv", "\xEF\xBB\xBFtime_s,a_x_m,a_y_m,a_z_m\n0,1,2,3\n0.5,1,2,3\n");
  const motion::RawMotion m = read_csv((tmp / "bom.csv").string());
  EXPECT_EQ(m.names, (std::vector<std::string>{"a"}));
  EXPECT_EQ(m.rate_hz, 2.0);
}

}  // namespace
}  // namespace keypose::io
