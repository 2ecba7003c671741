// Written BVH files opened by another program: Debian's Blender, headless, imports a converted
// BVH, a resampled one (another frame count) and what `keypose retime` writes, and reports the
// frames of each (issue 18).
// Skipped visibly ("SKIPPED:") when blender is not installed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "keypose/audio/decode.hpp"
#include "keypose/io/amc.hpp"
#include "keypose/io/bvh.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// Imports each BVH after "--" into an empty scene and prints, per file, the frames of the
// armature's action, the scene's frame range the importer set, the bones and the scene's rate.
// Debian 12's blender 3.4.1 runs Python 3.11, where the importer's open(path, 'rU') fails
// ("invalid mode: 'rU'", the 'U' mode was removed in 3.11): the script drops the 'U' for the
// importer's module. The scene starts at frame_end 1 so that the importer extends it (it only
// extends) to frame_start + Frames.
constexpr const char* kImportScript = R"PY(
import builtins
import sys
import bpy
for path in sys.argv[sys.argv.index("--") + 1:]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import io_anim_bvh.import_bvh as importer
    importer.open = lambda f, mode="r", *a, **k: builtins.open(f, mode.replace("U", ""), *a, **k)
    bpy.context.scene.frame_end = 1
    bpy.ops.import_anim.bvh(filepath=path, frame_start=1, use_fps_scale=False,
                            update_scene_fps=True, update_scene_duration=True)
    obj = bpy.context.view_layer.objects.active
    start, end = obj.animation_data.action.frame_range
    scene = bpy.context.scene
    print("KEYPOSE_BVH", path, int(round(end - start + 1)), scene.frame_start, scene.frame_end,
          len(obj.data.bones), scene.render.fps, flush=True)
)PY";

struct Imported {
  long action_frames = -1;
  long scene_start = -1;
  long scene_end = -1;
  long bones = -1;
  long fps = -1;
};

std::map<std::string, Imported> import_in_blender(const TempDir& tmp, const std::vector<fs::path>& files) {
  test::write_text(tmp / "import.py", kImportScript);
  std::string cmd = "blender -b --factory-startup -noaudio --python-exit-code 3 --python " +
                    test::q(tmp / "import.py") + " --";
  for (const fs::path& f : files) cmd += " " + test::q(f);
  cmd += " 2>&1";
  std::map<std::string, Imported> out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    ADD_FAILURE() << "cannot run " << cmd;
    return out;
  }
  std::string all;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) all += buf;
  const int status = pclose(pipe);
  EXPECT_EQ(status, 0) << all;
  std::istringstream lines(all);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream ss(line);
    std::string tag;
    std::string path;
    Imported i;
    if (ss >> tag >> path >> i.action_frames >> i.scene_start >> i.scene_end >> i.bones >> i.fps && tag == "KEYPOSE_BVH") {
      out[path] = i;
    }
  }
  if (out.size() != files.size()) ADD_FAILURE() << "blender said:\n" << all;
  return out;
}

BvhDocument chain_document() {
  BvhDocument doc;
  doc.joints.push_back(BvhJoint{"Hips", -1, false, {0, 90, 0},
                                {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position,
                                 BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_rotation}});
  doc.joints.push_back(BvhJoint{"Spine", 0, false, {0, 20, 0},
                                {BvhChannel::y_rotation, BvhChannel::z_rotation, BvhChannel::x_rotation}});
  doc.joints.push_back(BvhJoint{"Spine_end", 1, true, {0, 30, 0}, {}});
  doc.frames = 40;
  doc.frame_time_s = 1.0 / 30.0;
  for (std::size_t f = 0; f < doc.frames; ++f) {
    const double t = static_cast<double>(f);
    doc.values.insert(doc.values.end(), {t, 90.0, -t, 9.0 * t, 20.0, -4.0 * t, 30.0, 7.0 * t, 45.0});
  }
  return doc;
}

TEST(BvhInBlender, ConvertedAndResampledFilesOpenWithTheirFrameCounts) {
  if (std::system("command -v blender >/dev/null 2>&1") != 0) {
    std::printf("SKIPPED: blender is not installed (apt-get install blender): written BVH files "
                "not opened in Blender\n");
    GTEST_SKIP() << "blender is not installed";
  }
  TempDir tmp;
  std::vector<fs::path> files;
  struct Expected {
    std::size_t frames;
    long fps;
  };
  std::map<std::string, Expected> expected;
  auto add = [&](const std::string& name, const BvhDocument& doc) {
    const fs::path p = tmp / name;
    write_bvh(p.string(), doc);
    files.push_back(p);
    expected[p.string()] = Expected{doc.frames, std::lround(doc.rate_hz())};
  };
  const BvhDocument chain = chain_document();
  add("chain.bvh", chain);
  // Retimed: 40 frames at 30 Hz shown over 57 frames at 30 Hz (slower by 56/39).
  std::vector<double> t;
  for (std::size_t i = 0; i < 57; ++i) t.push_back(static_cast<double>(i) * (39.0 / 56.0) / 30.0);
  add("chain_retimed.bvh", resample_bvh(chain, t, 1.0 / 30.0));
  if (const auto amc = test::shared_path("motion/amc/cmu_05_02.amc")) {
    // An AMC-converted skeleton, its first 2 s retimed to 97 frames at 60 Hz.
    const BvhDocument doc = amc_to_bvh(amc->string());
    add("cmu_05_02.bvh", doc);
    std::vector<double> times;
    for (std::size_t i = 0; i < 97; ++i) times.push_back(static_cast<double>(i) * 2.0 / 96.0);
    add("cmu_05_02_retimed.bvh", resample_bvh(doc, times, 1.0 / 60.0));
  } else {
    std::printf("SKIPPED: shared data motion/amc not found: the AMC-converted case not opened in Blender\n");
  }
  if (const auto bandai = test::shared_path("motion/bvh/bandai1_dance-short_normal_001.bvh")) {
    // What `keypose retime` writes: the shared dance on a 120-BPM click track, moved to 104 BPM.
    std::vector<float> clicks(static_cast<std::size_t>(22050 * 66), 0.0f);
    for (std::size_t b = 0; b < 130; ++b) {
      for (std::size_t i = 0; i < 300; ++i) {
        clicks[b * 11025 + 5512 + i] = static_cast<float>(0.8 * std::exp(-static_cast<double>(i) / 50.0) *
                                                          std::sin(0.9 * static_cast<double>(i)));
      }
    }
    audio::write_wav((tmp / "clicks.wav").string(), clicks, 1, 22050.0);
    const auto run = test::run_cli("retime " + test::q(*bandai) + " --audio " + test::q(tmp / "clicks.wav") +
                                   " --tempo-bpm 104 --report none --out " + test::q(tmp / "retimed"));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const auto map = nlohmann::json::parse(test::read_text(tmp / "retimed" / "retime.json"));
    const fs::path p = tmp / "retimed" / "motion.bvh";
    files.push_back(p);
    expected[p.string()] = Expected{map["frames"].get<std::size_t>(), 30};
  } else {
    std::printf("SKIPPED: shared data motion/bvh not found: a retimed shared BVH not opened in Blender\n");
  }
  const auto imported = import_in_blender(tmp, files);
  for (const auto& [path, want] : expected) {
    SCOPED_TRACE(path);
    const auto it = imported.find(path);
    ASSERT_NE(it, imported.end());
    EXPECT_EQ(it->second.action_frames, static_cast<long>(want.frames));
    EXPECT_EQ(it->second.scene_start, 1);
    // Blender's importer sets frame_end = frame_start + Frames (one past the last keyframe).
    EXPECT_EQ(it->second.scene_end, static_cast<long>(want.frames) + 1);
    EXPECT_EQ(it->second.fps, want.fps);
  }
  EXPECT_EQ(imported.at((tmp / "chain.bvh").string()).bones, 2);
}

}  // namespace
}  // namespace keypose::io
