// `keypose info`, `keypose convert`, and `keypose analyze` on files other than dance folders.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "keypose/io/motion_file.hpp"
#include "keypose/io/trc.hpp"
#include "support/audio_signals.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;
using test::q;
using test::run_cli;
using test::TempDir;

constexpr const char* kGait = "motion/trc/opensim_gait2354_subject01_walk1.trc";

// A crafted TRC: 12 markers named like a body, 3 s at 50 Hz, stepping while travelling along x
// with arms swinging; marker RFIN has a 3-frame gap, LTOE one of 30 frames.
std::string crafted_trc() {
  const char* names[] = {"LFHD", "RFHD", "LASI", "RASI", "LWRA", "RFIN", "LKNE", "RKNE", "LANK", "RANK", "LTOE", "RTOE"};
  const double base[][3] = {{0.1, 1.7, 0.1}, {-0.1, 1.7, 0.1}, {0.12, 0.95, 0.1}, {-0.12, 0.95, 0.1},
                            {0.3, 0.8, 0.0}, {-0.3, 0.75, 0.0}, {0.1, 0.5, 0.1}, {-0.1, 0.5, 0.1},
                            {0.1, 0.08, 0.0}, {-0.1, 0.08, 0.0}, {0.1, 0.02, 0.15}, {-0.1, 0.02, 0.15}};
  std::string t = "PathFileType\t4\t(X/Y/Z)\tcrafted.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                  "50\t50\t150\t12\tm\nFrame#\tTime";
  for (const char* n : names) t += std::string("\t") + n + "\t\t";
  t += "\n\t";
  for (int k = 1; k <= 12; ++k) t += "\tX" + std::to_string(k) + "\tY" + std::to_string(k) + "\tZ" + std::to_string(k);
  t += "\n\n";
  for (int f = 0; f < 150; ++f) {
    const double s = std::sin(2.0 * 3.14159265358979 * f / 50.0);
    t += std::to_string(f + 1) + "\t" + std::to_string(f * 0.02);
    for (int m = 0; m < 12; ++m) {
      double p[3] = {base[m][0] + 0.006 * f, base[m][1], base[m][2]};
      if (m == 4 || m == 5) p[2] += 0.3 * s * (m == 4 ? 1 : -1), p[1] += 0.2 * s * s;
      if (m == 8 || m == 10) p[1] += 0.1 * std::max(0.0, s);
      if (m == 9 || m == 11) p[1] += 0.1 * std::max(0.0, -s);
      const bool gap = (m == 5 && f >= 40 && f < 43) || (m == 10 && f >= 80 && f < 110);
      for (double v : p) t += gap ? std::string("\t") : "\t" + std::to_string(v);
    }
    t += "\n";
  }
  return t;
}

TEST(InfoConvert, InfoOnASharedTrc) {
  KEYPOSE_REQUIRE_SHARED(file, kGait);
  const auto r = run_cli("info " + q(file));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"format", "frames", "rate_hz", "markers", "units", "up_axis", "up_axis_stated", "gaps",
                        "warnings", "facts", "first_time_s", "duration_s"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  // Header facts of the file (awk, see tests/io/trc_test.cpp): 151 frames, 60 Hz, 41 markers.
  EXPECT_EQ(j["format"], "trc");
  EXPECT_EQ(j["frames"], 151);
  EXPECT_EQ(j["rate_hz"], 60.0);
  EXPECT_EQ(j["markers"].size(), 41u);
  EXPECT_EQ(j["markers"][0], "R.ASIS");
  EXPECT_EQ(j["units"], "mm");
  EXPECT_EQ(j["gaps"]["Top.Head"], 0);
  // Issue 23, item 14: duration_s is the take's length, frames / rate, as in summary.csv and
  // result.json; the last frame's time is last_frame_s.
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 151.0 / 60.0);
  EXPECT_DOUBLE_EQ(j["last_frame_s"].get<double>(), 2.5);
}

TEST(InfoConvert, InfoOnACraftedFile) {
  TempDir tmp;
  test::write_text(tmp / "crafted.trc", crafted_trc());
  const auto r = run_cli("info " + q(tmp / "crafted.trc"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 150);
  EXPECT_EQ(j["units"], "m");
  EXPECT_EQ(j["gaps"]["RFIN"], 3);
  EXPECT_EQ(j["gaps"]["LTOE"], 30);
  EXPECT_EQ(j["gaps"]["LFHD"], 0);
  EXPECT_EQ(j["missing_samples"], 33);
  // --rate-hz replaces the rate.
  const auto slow = run_cli("info " + q(tmp / "crafted.trc") + " --rate-hz 25");
  ASSERT_EQ(slow.exit_code, 0) << slow.err;
  EXPECT_EQ(nlohmann::json::parse(slow.out)["rate_hz"], 25.0);
}

TEST(InfoConvert, ConvertTrcCsvTrcRoundTrip) {
  KEYPOSE_REQUIRE_SHARED(file, kGait);
  TempDir tmp;
  const auto a = run_cli("convert " + q(file) + " " + q(tmp / "walk.csv"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_THAT(a.out, HasSubstr("151 frames"));
  const auto b = run_cli("convert " + q(tmp / "walk.csv") + " " + q(tmp / "walk.trc"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_THAT(b.err, Not(HasSubstr("guessed"))) << "the CSV columns name the unit (<name>_x_mm)";
  EXPECT_THAT(test::read_text(tmp / "walk.csv"), StartsWith("time_s,R.ASIS_x_mm,R.ASIS_y_mm,R.ASIS_z_mm,"));
  const motion::RawMotion original = io::read_trc(file.string());
  const motion::RawMotion back = io::read_trc((tmp / "walk.trc").string());
  EXPECT_EQ(back.frames, original.frames);
  EXPECT_EQ(back.rate_hz, original.rate_hz);
  EXPECT_EQ(back.names, original.names);
  EXPECT_EQ(back.unit, original.unit);
  EXPECT_EQ(back.positions, original.positions) << "raw in, raw out: the same numbers";
}

TEST(InfoConvert, YUpTurnsAZUpC3dForOpenSim) {
  KEYPOSE_REQUIRE_SHARED(file, "motion/c3d/c3dorg_s01_Eb015pr.c3d");
  TempDir tmp;
  const auto r = run_cli("convert " + q(file) + " " + q(tmp / "walk.trc") + " --y-up");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("turned from z up to y up"));
  const motion::RawMotion original = io::read_motion(file.string());
  const motion::RawMotion turned = io::read_trc((tmp / "walk.trc").string());
  ASSERT_EQ(turned.positions.size(), original.positions.size());
  for (std::size_t i = 0; i < original.positions.size(); i += 3) {
    const double* a = &original.positions[i];
    const double* b = &turned.positions[i];
    if (std::isnan(a[0])) {
      EXPECT_TRUE(std::isnan(b[0]) && std::isnan(b[1]) && std::isnan(b[2]));
      continue;
    }
    // z up → y up by −90° about x: (x, y, z) → (x, z, −y).
    EXPECT_EQ(b[0], a[0]);
    EXPECT_EQ(b[1], a[2]);
    EXPECT_EQ(b[2], -a[1]);
  }
  // The option names the file's axis; it needs --y-up.
  const auto x = run_cli("convert " + q(file) + " " + q(tmp / "x.trc") + " --y-up --up-axis x");
  ASSERT_EQ(x.exit_code, 0) << x.err;
  EXPECT_THAT(x.out, HasSubstr("turned from x up"));
  EXPECT_EQ(run_cli("convert " + q(file) + " " + q(tmp / "y.trc") + " --up-axis x").exit_code, 1);
  EXPECT_FALSE(fs::exists(tmp / "y.trc"));
}

TEST(InfoConvert, ErrorsExitTwoAndWriteNothing) {
  TempDir tmp;
  test::write_text(tmp / "bad.trc", "PathFileType\t4\t(X/Y/Z)\tbad.trc\nDataRate\tNumFrames\nfast\t3\n");
  const auto bad = run_cli("convert " + q(tmp / "bad.trc") + " " + q(tmp / "out.csv"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("bad.trc: line 3: DataRate"));
  EXPECT_FALSE(fs::exists(tmp / "out.csv"));
  const auto missing = run_cli("info " + q(tmp / "nope.trc"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("nope.trc"));
  EXPECT_TRUE(missing.out.empty());
  test::write_text(tmp / "motion.xyz", "1 2 3\n");
  const auto unknown = run_cli("info " + q(tmp / "motion.xyz"));
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("supported"));
  test::write_text(tmp / "good.trc", crafted_trc());
  const auto wrong_out = run_cli("convert " + q(tmp / "good.trc") + " " + q(tmp / "out.bvh"));
  EXPECT_EQ(wrong_out.exit_code, 2);
  EXPECT_THAT(wrong_out.err, HasSubstr("out.bvh"));
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "bad.trc" || name == "good.trc" || name == "motion.xyz") << "left behind: " << name;
  }
}

TEST(InfoConvert, UsageErrorsExitOne) {
  EXPECT_EQ(run_cli("info").exit_code, 1);
  EXPECT_EQ(run_cli("convert only-one.trc").exit_code, 1);
  TempDir tmp;
  test::write_text(tmp / "good.trc", crafted_trc());
  const auto r = run_cli("info " + q(tmp / "good.trc") + " --rate-hz -5");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("--rate-hz: must be"));  // the option as typed (issue 23, item 17)
  EXPECT_EQ(run_cli("info " + q(tmp / "good.trc") + " --asf x.asf").exit_code, 1);
}

TEST(InfoConvert, HelpSaysConversionIsRaw) {
  const auto r = run_cli("convert --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("raw"));
  EXPECT_THAT(r.out, HasSubstr("same unit"));
  EXPECT_EQ(run_cli("info --help").exit_code, 0);
}

// A click track to analyse a motion file against.
fs::path write_song(const TempDir& tmp) {
  const fs::path song = tmp / "song.wav";
  const auto x = test::click_track(120.0, 0.25, 4.0, 22050.0);
  test::write_sound(song, x, 1, 22050, SF_FORMAT_WAV | SF_FORMAT_PCM_16);
  return song;
}

TEST(CliAnalyzeFiles, TrcWithEveryPreparationFlag) {
  TempDir tmp;
  test::write_text(tmp / "crafted.trc", crafted_trc());
  const fs::path song = write_song(tmp);
  const auto r = run_cli("analyze " + q(tmp / "crafted.trc") + " --audio " + q(song) + " --out " + q(tmp / "out") +
                         " --gap-fill linear --max-gap-s 0.1 --lowpass-hz 6 --centre LASI,RASI"
                         " --heading LASI,RASI --weights-preset extremities --up-axis=y");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_text(tmp / "out" / "result.json"));
  const auto& m = j["input"]["motion"];
  EXPECT_EQ(m["format"], "trc");
  EXPECT_EQ(m["up_axis"], "y");
  EXPECT_EQ(m["up_axis_detected"], false);
  EXPECT_EQ(m["filled_samples"], 3) << "RFIN's 3-frame gap; LTOE's 30 frames stay";
  EXPECT_EQ(m["centre_markers"], (std::vector<int>{2, 3}));
  EXPECT_EQ(j["options"]["gap_fill"], "linear");
  EXPECT_EQ(j["options"]["lowpass_hz"], 6.0);
  EXPECT_EQ(j["options"]["centre_names"], (std::vector<std::string>{"LASI", "RASI"}));
  const auto& w = j["options"]["weights"];
  ASSERT_TRUE(w.is_array());
  EXPECT_EQ(w[0], 2.0);  // LFHD: head
  EXPECT_EQ(w[2], 1.0);  // LASI
  EXPECT_EQ(w[11], 2.0);  // RTOE: foot
}

TEST(CliAnalyzeFiles, UpAxisIsDetectedFromTheData) {
  // The crafted TRC is y up; say it is z up and the data is still right, with a warning.
  TempDir tmp;
  test::write_text(tmp / "crafted.trc", crafted_trc());
  const fs::path song = write_song(tmp);
  const auto ok = run_cli("analyze " + q(tmp / "crafted.trc") + " --audio " + q(song) + " --out " + q(tmp / "a"));
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto j = nlohmann::json::parse(test::read_text(tmp / "a" / "result.json"));
  EXPECT_EQ(j["input"]["motion"]["up_axis"], "y");
  EXPECT_EQ(j["input"]["motion"]["up_axis_detected"], true);
  const auto forced = run_cli("analyze " + q(tmp / "crafted.trc") + " --audio " + q(song) + " --out " +
                              q(tmp / "b") + " --up-axis -z");
  ASSERT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(nlohmann::json::parse(test::read_text(tmp / "b" / "result.json"))["input"]["motion"]["up_axis"], "-z");
}

TEST(CliAnalyzeFiles, BadPreparationFlagsExitOne) {
  TempDir tmp;
  test::write_text(tmp / "crafted.trc", crafted_trc());
  const fs::path song = write_song(tmp);
  const std::string base = "analyze " + q(tmp / "crafted.trc") + " --audio " + q(song) + " --out " + q(tmp / "o");
  const struct {
    const char* flags;
    const char* message;  // "" = CLI11's own
  } cases[] = {
      {" --centre LASI,Pelvis", "\"Pelvis\""},
      {" --heading LASI", "--heading"},
      {" --gap-fill spline", ""},
      {" --up-axis up", ""},
      {" --max-gap-s 11", "--max-gap-s: must be in [0, 10] s"},
      {" --lowpass-hz 30", "--lowpass-hz: "},  // 50 Hz: must be below 25
      {" --weights-preset heavy", ""},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.flags);
    const auto r = run_cli(base + c.flags);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_FALSE(fs::exists(tmp / "o"));
  }
}

}  // namespace
}  // namespace keypose
