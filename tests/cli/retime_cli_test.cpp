// `keypose retime`: what it writes, and what it refuses with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/demo/synth.hpp"
#include "keypose/io/motion_file.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using test::q;
using test::run_cli;
using test::TempDir;

struct DemoDance {
  TempDir dir;
  fs::path folder;
};

const DemoDance& dance() {
  static const DemoDance* d = [] {
    auto* out = new DemoDance;
    out->folder = out->dir / "dance";
    demo::DemoOptions o;
    o.duration_s = 24.0;
    demo::write_demo_dance(out->folder.string(), o);
    return out;
  }();
  return *d;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(test::read_text(p)); }

// A mono click track at 120 BPM, 44.1 kHz: `beats` clicks, one every 0.5 s from 0.
fs::path clicks(const TempDir& dir, const std::string& name, int beats, double seconds) {
  std::vector<float> x(static_cast<std::size_t>(44100.0 * seconds), 0.0f);
  for (int b = 0; b < beats; ++b) {
    for (std::size_t i = 0; i < 400; ++i) {
      const auto at = static_cast<std::size_t>(b) * 22050 + i;
      if (at < x.size()) x[at] = 0.8f * std::exp(-static_cast<float>(i) / 60.0f) * ((i % 7) < 3 ? 1.0f : -1.0f);
    }
  }
  const fs::path p = dir / name;
  audio::write_wav(p.string(), x, 1, 44100.0);
  return p;
}

TEST(RetimeCli, WritesTheMotionItsAnalysisAndTheMap) {
  TempDir out;
  const auto r = run_cli("retime " + q(dance().folder) + " --tempo-bpm 128 --report none --out " + q(out / "r"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("tempo    115.9 -> 128.0 BPM"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out / "r" / "motion" / "skeletons.json"));
  EXPECT_TRUE(fs::exists(out / "r" / "motion" / "audio.wav"));
  EXPECT_TRUE(fs::exists(out / "r" / "song.wav"));
  const auto map = read_json(out / "r" / "retime.json");
  EXPECT_NEAR(map["tempo_ratio"].get<double>(), 128.0 / 116.0, 0.01);
  ASSERT_GT(map["knots"].size(), 40u);
  for (const auto& k : map["knots"]) {
    ASSERT_TRUE(k.contains("source_s") && k.contains("target_s"));
  }
  for (const auto& k : map["keyposes"]) EXPECT_LE(std::abs(k["frame_offset"].get<double>()), 0.5 + 1e-9);
  EXPECT_GT(map["source_frames_per_frame"]["min"].get<double>(), 0.0);
  // The retimed dance on its new song: its keyposes still beat-locked, at the new tempo.
  const auto result = read_json(out / "r" / "analysis" / "result.json");
  EXPECT_NEAR(result["tempo_bpm"].get<double>(), 128.0, 1.0);
  EXPECT_TRUE(result["keypose_evidence"]["locked"].get<bool>());
  EXPECT_GT(result["keyposes"].size(), map["keyposes"].size() * 8 / 10);
}

TEST(RetimeCli, AFileStaysItsFormatAndAnAnalysisFolderIsAnInput) {
  TempDir out;
  const auto raw = io::read_motion(dance().folder.string());
  const fs::path c3d = out / "take.c3d";
  io::write_motion(c3d.string(), raw);
  const std::string song = (dance().folder / "audio.wav").string();
  char offset[64];
  std::snprintf(offset, sizeof offset, "%.17g", raw.audio_offset_s);
  auto r = run_cli("retime " + q(c3d) + " --audio " + q(song) + " --audio-offset-s " + offset +
                   " --tempo-bpm 104 --report none --out " + q(out / "r"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "r" / "motion.c3d"));
  const auto back = io::read_motion((out / "r" / "motion.c3d").string());
  EXPECT_EQ(back.names, raw.names);
  const auto map = read_json(out / "r" / "retime.json");
  EXPECT_EQ(back.frames, map["frames"].get<std::size_t>());
  // An analysis folder: its result.json names the motion, the song and the options.
  r = run_cli("analyze " + q(c3d) + " --audio " + q(song) + " --audio-offset-s " + offset + " --report none --out " +
              q(out / "a"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("retime " + q(out / "a") + " --tempo-bpm 104 --report none --out " + q(out / "r2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_text(out / "r2" / "motion.c3d").size(), test::read_text(out / "r" / "motion.c3d").size());
  EXPECT_EQ(read_json(out / "r2" / "retime.json")["knots"], map["knots"]);
}

TEST(RetimeCli, ATempoFarFromTheDancesIsWarnedAbout) {
  TempDir out;
  const auto r = run_cli("retime " + q(dance().folder) + " --tempo-bpm 70 --report none --out " + q(out / "r"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("tempo ratio 0.60"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside [0.7, 1.4]"), std::string::npos) << r.err;
}

TEST(RetimeCli, BadInputIsRefusedWithNothingWritten) {
  TempDir out;
  const std::string in = q(dance().folder);
  const fs::path silence = out / "silence.wav";
  audio::write_wav(silence.string(), std::vector<float>(44100 * 20, 0.0f), 1, 44100.0);
  // Four seconds of clicks at 120 BPM: 8 beats, fewer than the dance's 40-odd.
  const fs::path short_song = clicks(out, "short.wav", 8, 4.0);
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"--tempo-bpm 0", 1, "--tempo-bpm"},
      {"--tempo-bpm -5", 1, "--tempo-bpm"},
      {"--tempo-bpm 1e9", 1, "30 to 300 BPM"},
      {"--tempo-bpm nan", 1, "--tempo-bpm"},
      {"", 1, "--to SONG"},
      {"--to " + q(silence) + " --tempo-bpm 120", 1, "excludes"},
      {"--to " + q(silence), 2, "beats found"},
      {"--to " + q(out / "absent.wav"), 2, "no such song"},
      {"--tempo-bpm 120 --start-beat -1", 1, "--start-beat"},
      {"--to " + q(short_song) + " --start-beat 1000", 2, "past the new song's last beat"},
      {"--to " + q(short_song), 2, "--truncate"},
      {"--tempo-bpm 120 --out-rate-hz -1", 1, "--out-rate-hz"},
      {"--tempo-bpm 120 --out-rate-hz 1e6", 1, "--out-rate-hz"},
  };
  for (const auto& c : cases) {
    const auto r = run_cli("retime " + in + " " + c.args + " --report none --out " + q(out / "r"));
    EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out / "r")) << c.args;
  }
  // A folder holding someone else's files is left alone.
  fs::create_directories(out / "mine");
  test::write_text(out / "mine" / "notes.txt", "keep me");
  const auto r = run_cli("retime " + in + " --tempo-bpm 120 --report none --out " + q(out / "mine"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::read_text(out / "mine" / "notes.txt"), "keep me");
  EXPECT_EQ(std::distance(fs::directory_iterator(out / "mine"), fs::directory_iterator()), 1);
  // Nothing staged is left beside the output folder.
  for (const auto& e : fs::directory_iterator(out.path())) {
    EXPECT_EQ(e.path().filename().string().find(".retime-"), std::string::npos) << e.path();
  }
}

TEST(RetimeCli, TruncateCutsTheDanceAfterTheNewSongsLastBeat) {
  TempDir out;
  const fs::path song = clicks(out, "short.wav", 12, 6.0);
  const auto r = run_cli("retime " + q(dance().folder) + " --to " + q(song) +
                         " --start-beat 0 --truncate --report none --out " + q(out / "r"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("--truncate"), std::string::npos) << r.err;
  const auto map = read_json(out / "r" / "retime.json");
  EXPECT_LE(map["knots"].size(), 12u);
  EXPECT_LT(map["frames"].get<std::size_t>(), 25u * 8u);
}


TEST(RetimeCli, AMotionWithoutKeyposesAndABvhTheWriterCannotStateAreRefused) {
  TempDir out;
  // A click track, and a dancer who never stops: points whose speeds, and their speeds about their centre, only ever grow (x = c t³), so
  // that the energies have no pause.
  const fs::path song = clicks(out, "clicks.wav", 24, 12.0);
  motion::RawMotion m;
  m.rate_hz = 50.0;
  m.frames = 500;
  for (int p = 0; p < 8; ++p) m.names.push_back("p" + std::to_string(p));
  for (std::size_t i = 0; i < m.frames; ++i) {
    const double t = static_cast<double>(i) / 50.0;
    for (int p = 0; p < 8; ++p) {
      m.positions.insert(m.positions.end(), {0.01 * (1 + p) * t * t * t + 0.1 * p, 0.2 * p, 0.005 * (8 - p) * t * t * t});
    }
  }
  const fs::path csv = out / "speeding.csv";
  io::write_motion(csv.string(), m);
  auto r = run_cli("retime " + q(csv) + " --audio " + q(song) + " --tempo-bpm 110 --report none --out " + q(out / "r"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no keyposes"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("speeding.csv"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "r"));

  // A BVH joint with two rotation channels: the rotation between two of its poses is in general
  // not one it can state, so it cannot be resampled as a rotation.
  std::string bvh =
      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
      "  JOINT Knee\n  {\n    OFFSET 0 -40 0\n    CHANNELS 2 Zrotation Xrotation\n"
      "    End Site\n    {\n      OFFSET 0 -40 0\n    }\n  }\n}\nMOTION\nFrames: 300\nFrame Time: 0.02\n";
  for (int i = 0; i < 300; ++i) {
    const double hold = (i % 25) < 8 ? 0.0 : static_cast<double>(i % 25);
    bvh += std::to_string(0.3 * i) + " 90 0 0 " + std::to_string(hold) + " 0 " + std::to_string(2.0 * hold) + " 5\n";
  }
  test::write_text(out / "two.bvh", bvh);
  r = run_cli("retime " + q(out / "two.bvh") + " --audio " + q(song) + " --tempo-bpm 110 --report none --out " + q(out / "r"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("two.bvh"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("two of its poses"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "r"));
}


TEST(RetimeCli, AnEmptyOutputFolderNameIsRefusedBeforeAnyWork) {
  // A shell variable that was not set: `--out "$OUT"`. Refused, never the current folder, never
  // an internal error.
  const std::vector<std::string> commands = {"retime " + q(dance().folder) + " --tempo-bpm 120",
                                             "analyze " + q(dance().folder), "demo --duration-s 10"};
  for (const std::string& cmd : commands) {
    const auto r = run_cli(cmd + " --report none --out ''");
    EXPECT_EQ(r.exit_code, 1) << cmd << "\n" << r.err;
    EXPECT_NE(r.err.find("--out: an output folder is needed"), std::string::npos) << cmd << "\n" << r.err;
  }
  const auto r = run_cli("retime " + q(dance().folder) + " --to " + q(dance().dir.path()) + " --report none --out " +
                         q(dance().dir / "never"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("is not a file"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace keypose
