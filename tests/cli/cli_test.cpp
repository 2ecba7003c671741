// The command-line tool as a user meets it: outputs, exit codes, messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "keypose/io/dance_folder.hpp"
#include "support/test_data.hpp"

namespace keypose {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using test::q;
using test::run_cli;
using test::TempDir;

TEST(Cli, HelpForEveryCommand) {
  for (const char* cmd : {"", "analyze ", "beats ", "demo "}) {
    const auto r = run_cli(std::string(cmd) + "--help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("Usage")) << cmd;
  }
}

TEST(Cli, UsageErrorsExitOne) {
  EXPECT_EQ(run_cli("").exit_code, 1);
  EXPECT_EQ(run_cli("frobnicate").exit_code, 1);
  EXPECT_EQ(run_cli("analyze").exit_code, 1);  // MOTION and --out missing
  EXPECT_EQ(run_cli("analyze x --out y --pose hips").exit_code, 1);
}

// The demo end to end through the CLI: every promised file and key.
TEST(Cli, DemoWritesEveryOutput) {
  TempDir tmp;
  const fs::path out = tmp / "demo";
  const auto r = run_cli("demo --out " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("precision"));
  EXPECT_THAT(r.out, HasSubstr("\nclock    span: nominal 25 Hz, song 2.00–66.00 s (1600 frames at 25 Hz)\n"));
  EXPECT_THAT(r.out, HasSubstr("\nsync     auto: the pauses follow the beat"));
  EXPECT_THAT(r.out, HasSubstr("\nevidence beat-locked: "));
  EXPECT_THAT(r.out, HasSubstr("\nlock     beat "));
  for (const char* f : {"result.json", "energy.csv", "keyposes.csv", "latent_keypose.csv", "latent_uniform.csv",
                        "beats.txt", "truth.json", "report.html", "input/skeletons.json", "input/config.json",
                        "input/audio.wav"}) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  }
  // The last line says where the report is.
  const std::string last = r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1);
  EXPECT_EQ(last, "report   " + fs::absolute(out / "report.html").lexically_normal().string() + "\n");
  const auto j = nlohmann::json::parse(test::read_text(out / "result.json"));
  for (const char* k : {"frames", "rate_hz", "tempo_bpm", "tempo_music_bpm", "tempo_choice", "beats_s",
                        "candidates", "keyposes", "sync", "keypose_evidence", "pose_space", "dim"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["pose_space"], "heading");
  EXPECT_EQ(j["dim"], 3);
  ASSERT_FALSE(j["keyposes"].empty());
  EXPECT_TRUE(j["keyposes"][0].contains("frame"));
  EXPECT_TRUE(j["keyposes"][0].contains("time_s"));
  EXPECT_TRUE(j["candidates"][0].contains("frame"));
  for (const char* b : {"keypose", "uniform", "all_frames"}) {
    const auto& p = j["pca"][b];
    ASSERT_TRUE(p.is_object()) << b;
    ASSERT_EQ(p["contribution"].size(), 5u);
    for (const auto& c : p["contribution"]) {
      EXPECT_GE(c.get<double>(), 0.0);
      EXPECT_LE(c.get<double>(), 1.0);
    }
    for (const char* e : {"error_total_m", "mean_marker_error_m", "mean_marker_error_at_keyposes_m"}) {
      EXPECT_TRUE(p[e].is_number()) << b << "." << e;
    }
  }
  // CSVs: a header and one row per frame; beats.txt one per line, same as beats_s.
  std::istringstream energy(test::read_text(out / "energy.csv"));
  std::string header;
  std::getline(energy, header);
  EXPECT_EQ(header.rfind("time_s,", 0), 0u);
  std::size_t rows = 0;
  for (std::string line; std::getline(energy, line);) ++rows;
  EXPECT_EQ(rows, j["frames"].get<std::size_t>());
  std::istringstream latent(test::read_text(out / "latent_keypose.csv"));
  std::getline(latent, header);
  EXPECT_EQ(header, "time_s,z1,z2,z3,valid");
  std::istringstream beats(test::read_text(out / "beats.txt"));
  std::size_t lines = 0;
  for (std::string line; std::getline(beats, line);) ++lines;
  EXPECT_EQ(lines, j["beats_s"].size());
  // No staging folders left behind.
  for (const auto& e : fs::directory_iterator(tmp.path())) {
    EXPECT_EQ(e.path().filename().string().find(".keypose-tmp"), std::string::npos) << e.path();
  }
}

TEST(Cli, ReportAndFigureOptions) {
  TempDir tmp;
  const fs::path out = tmp / "demo";
  const auto a = run_cli("demo --duration-s 16 --out " + q(out) + " --report-audio link --figures svg");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_TRUE(fs::is_regular_file(out / "report.html"));
  EXPECT_EQ(test::read_text(out / "song.wav"), test::read_text(out / "input" / "audio.wav"));
  EXPECT_THAT(test::read_text(out / "report.html"), HasSubstr("\"src\":\"song.wav\""));
  for (const char* f : {"timeline.svg", "keyposes.svg", "latent_keyposes.svg", "latent_keypose_basis.svg",
                        "latent_uniform_basis.svg"}) {
    EXPECT_THAT(test::read_text(out / "figures" / f), HasSubstr("<svg")) << f;
  }
  EXPECT_THAT(a.out, HasSubstr("figures  "));
  // --report none: no page, and the earlier one is gone (it described another run).
  const auto b = run_cli("demo --duration-s 16 --out " + q(out) + " --report none");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_FALSE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(out / "figures" / "timeline.svg"));
  EXPECT_THAT(b.out, Not(HasSubstr("report   ")));
  EXPECT_EQ(run_cli("demo --out " + q(tmp / "x") + " --report pdf").exit_code, 1);
  EXPECT_EQ(run_cli("demo --out " + q(tmp / "x") + " --figures png").exit_code, 1);
}

TEST(Cli, BeatsPrintsOneTimePerLine) {
  TempDir tmp;
  const auto d = run_cli("demo --out " + q(tmp / "demo") + " --duration-s 20");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const auto r = run_cli("beats " + q(tmp / "demo" / "input" / "audio.wav"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::vector<double> beats;
  for (std::string line; std::getline(in, line);) beats.push_back(std::stod(line));
  ASSERT_GT(beats.size(), 20u);
  for (std::size_t i = 1; i < beats.size(); ++i) EXPECT_NEAR(beats[i] - beats[i - 1], 60.0 / 116.0, 0.02);
}

// Bad input: a clear message naming the file, exit 2, and no output folder at all.
TEST(Cli, BadInputExitsTwoAndWritesNothing) {
  TempDir tmp;
  const fs::path dance = tmp / "dance";
  std::vector<double> world(40 * 23 * 3, 1.0);
  for (std::size_t i = 0; i < world.size(); ++i) world[i] += 0.01 * static_cast<double>(i);
  io::write_dance_folder(dance.string(), world, 40, 0, 40);
  struct Case {
    const char* name;
    std::string args;
    const char* message;
  };
  test::write_text(tmp / "not-audio.wav", "this is not a RIFF file");
  const Case cases[] = {
      {"missing folder", q(tmp / "nope"), "no such file"},
      {"no song", q(dance), "--audio"},
      {"bad song", q(dance) + " --audio " + q(tmp / "not-audio.wav"), "not-audio.wav"},
      {"missing song", q(dance) + " --audio " + q(tmp / "none.mp3"), "none.mp3"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path out = tmp / (std::string("out-") + c.name);
    const auto r = run_cli("analyze " + c.args + " --out " + q(out));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one clear line: " << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // Malformed JSON in a folder that has a song.
  TempDir tmp2;
  const auto d = run_cli("demo --out " + q(tmp2 / "demo") + " --duration-s 12");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const fs::path in = tmp2 / "demo" / "input";
  const std::string good = test::read_text(in / "skeletons.json");
  test::write_text(in / "skeletons.json", good.substr(0, good.size() / 2));
  const auto r = run_cli("analyze " + q(in) + " --out " + q(tmp2 / "out"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("skeletons.json: byte"));
  EXPECT_FALSE(fs::exists(tmp2 / "out"));
  // An audio offset past the end of the song.
  test::write_text(in / "skeletons.json", good);
  const auto late = run_cli("analyze " + q(in) + " --audio-offset-s 500 --out " + q(tmp2 / "out"));
  EXPECT_EQ(late.exit_code, 2);
  EXPECT_THAT(late.err, HasSubstr("past the end of the song"));
  EXPECT_FALSE(fs::exists(tmp2 / "out"));
}

TEST(Cli, BadOptionValuesExitOne) {
  TempDir tmp;
  const auto d = run_cli("demo --out " + q(tmp / "demo") + " --duration-s 12");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const fs::path in = tmp / "demo" / "input";
  for (const char* opt : {"--dim 0", "--dim 1000", "--window-s 0", "--min-bpm 200 --max-bpm 100",
                          "--threshold-quantile 2", "--velocity-window-s -1", "--sync-search-s -1",
                          "--sync-search-s 61", "--sync-max-drift 0.2", "--sync-max-drift -0.01"}) {
    const auto r = run_cli("analyze " + q(in) + " " + opt + " --out " + q(tmp / "out"));
    EXPECT_EQ(r.exit_code, 1) << opt << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr("bad option")) << opt;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  // Words outside their set are usage errors naming the option.
  for (const char* opt : {"--sync on", "--beat-level half", "--window-centre bar", "--dance-clock 25"}) {
    const auto r = run_cli("analyze " + q(in) + " " + opt + " --out " + q(tmp / "out"));
    EXPECT_EQ(r.exit_code, 1) << opt << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr(std::string(opt).substr(0, std::string(opt).find(' ')))) << opt;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
}

TEST(Cli, AnalyzeASharedDance) {
  KEYPOSE_REQUIRE_SHARED(dir, "dance/DANCE_W_1");
  TempDir tmp;
  const auto r = run_cli("analyze " + q(dir) + " --out " + q(tmp / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_text(tmp / "out" / "result.json"));
  EXPECT_EQ(j["frames"], 1430);
  // The span rule: 1430 frames over start_position 0 … end_position 1439 (docs/formats.md).
  EXPECT_DOUBLE_EQ(j["input"]["motion"]["rate_hz"].get<double>(), 25.0 * 1430.0 / 1439.0);
  EXPECT_EQ(j["input"]["motion"]["time_base"]["rule"], "span");
  EXPECT_EQ(j["input"]["motion"]["time_base"]["nominal_rate_hz"], 25.0);
  EXPECT_DOUBLE_EQ(j["input"]["motion"]["time_base"]["span_end_s"].get<double>(), 1439.0 / 25.0);
  // The rate used is the effective one: the reader's, times the sync's ratio.
  EXPECT_DOUBLE_EQ(j["rate_hz"].get<double>(),
                   25.0 * 1430.0 / 1439.0 * j["sync"]["rate_ratio"].get<double>());
  EXPECT_GT(j["keyposes"].size(), 0u);
  EXPECT_THAT(r.out, HasSubstr("clock    span: nominal 25 Hz, song 0.00–57.56 s (1439 frames at 25 Hz)"));

  const auto nominal =
      run_cli("analyze " + q(dir) + " --dance-clock nominal --sync off --out " + q(tmp / "nominal"));
  ASSERT_EQ(nominal.exit_code, 0) << nominal.err;
  const auto n = nlohmann::json::parse(test::read_text(tmp / "nominal" / "result.json"));
  EXPECT_EQ(n["rate_hz"], 25.0);
  EXPECT_EQ(n["input"]["motion"]["time_base"]["rule"], "nominal");
  EXPECT_EQ(n["sync"]["applied"], false);
}

}  // namespace
}  // namespace keypose
