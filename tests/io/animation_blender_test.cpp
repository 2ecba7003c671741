// Animation files another program wrote in other conventions: Debian's Blender, headless, imports
// the committed glTF fixture and exports it as a z-up FBX (Blender's own axes, no conversion) and
// as Collada (Z_UP, <unit meter="1">); keypose reads all three to the same joints (issue 20).
// Skipped visibly ("SKIPPED:") when blender is not installed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "keypose/io/motion_file.hpp"
#include "support/raw_motion.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using test::fact;
using test::point;
using test::TempDir;

constexpr const char* kExportScript = R"PY(
import sys, bpy
src, fbx, dae = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps, scene.render.fps_base = 120, 1.0  # before the import: it keys at the scene's rate
bpy.ops.import_scene.gltf(filepath=src)
scene.frame_start, scene.frame_end = 0, 119
bpy.ops.export_scene.fbx(filepath=fbx, object_types={'ARMATURE'}, add_leaf_bones=False,
                         bake_anim=True, bake_anim_step=1.0, bake_anim_simplify_factor=0.0,
                         bake_anim_use_nla_strips=False, bake_anim_use_all_actions=False,
                         axis_forward='-Y', axis_up='Z', apply_unit_scale=True,
                         apply_scale_options='FBX_SCALE_NONE')
bpy.ops.wm.collada_export(filepath=dae, include_animations=True, sampling_rate=1,
                          keep_keyframes=False)
)PY";

bool have_blender() { return std::system("command -v blender >/dev/null 2>&1") == 0; }

/// The largest distance between the points of `a` (mapped by `map`) and the same-named points of
/// `b` over all frames; -1 when a name is missing.
template <typename Map>
double max_distance(const motion::RawMotion& a, const motion::RawMotion& b, Map map) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.names.size(); ++i) {
    const auto it = std::find(b.names.begin(), b.names.end(), a.names[i]);
    if (it == b.names.end()) return -1.0;
    const auto j = static_cast<std::size_t>(it - b.names.begin());
    for (std::size_t f = 0; f < a.frames && f < b.frames; ++f) {
      const auto p = map(point(a, f, i));
      const auto r = point(b, f, j);
      worst = std::max(worst, std::hypot(p[0] - r[0], p[1] - r[1], p[2] - r[2]));
    }
  }
  return worst;
}

TEST(AnimationBlenderExport, AZUpFbxAndAColladaFileReadToTheGltfsJoints) {
  if (!have_blender()) GTEST_SKIP() << "blender not installed (scripts/install-deps installs it)";
  TempDir tmp;
  const fs::path gltf = fs::path(KEYPOSE_SOURCE_DIR) / "tests" / "data" / "animation" / "cmu_01_01.gltf";
  const fs::path fbx = tmp / "zup.fbx";
  const fs::path dae = tmp / "zup.dae";
  test::write_text(tmp / "export.py", kExportScript);
  const std::string cmd = "blender -b --factory-startup -noaudio --python-exit-code 3 --python " +
                          test::q(tmp / "export.py") + " -- " + test::q(gltf) + " " + test::q(fbx) + " " +
                          test::q(dae) + " >" + test::q(tmp / "blender.log") + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << test::read_text(tmp / "blender.log");

  const motion::RawMotion ref = read_motion(gltf.string());
  const motion::RawMotion z = read_motion(fbx.string());
  EXPECT_EQ(z.up_axis, motion::UpAxis::z);
  EXPECT_TRUE(z.up_axis_stated);
  EXPECT_EQ(fact(z, "fbx_up_axis"), "z");
  EXPECT_EQ(z.frames, ref.frames);
  EXPECT_DOUBLE_EQ(z.rate_hz, ref.rate_hz);
  EXPECT_EQ(z.names, ref.names);
  // The z-up file's (x, y, z) is the y-up glTF's (−x, z, y): its z is the glTF's up, and
  // Blender's −Y forward turns the floor half a turn.
  const double fbx_m = max_distance(z, ref, [](std::array<double, 3> p) {
    return std::array<double, 3>{-p[0], p[2], p[1]};
  });
  EXPECT_GE(fbx_m, 0.0);
  EXPECT_LT(fbx_m, 1e-5);

  const motion::RawMotion c = read_motion(dae.string());
  EXPECT_EQ(c.format, "collada");
  EXPECT_EQ(c.up_axis, motion::UpAxis::y);  // assimp turns Collada's Z_UP onto y
  EXPECT_EQ(c.frames, ref.frames);
  EXPECT_DOUBLE_EQ(c.rate_hz, ref.rate_hz);
  EXPECT_EQ(c.names, ref.names);  // Collada names, not ids
  const double dae_m = max_distance(c, ref, [](std::array<double, 3> p) { return p; });
  EXPECT_GE(dae_m, 0.0);
  EXPECT_LT(dae_m, 1e-5);
  std::cout << "[ measured ] z-up FBX " << fbx_m * 1e6 << " µm, Collada " << dae_m * 1e6
            << " µm from the glTF\n";

  // prepare() turns the z-up file's up onto y: the heights of the prepared points are the glTF's.
  const motion::Clip pz = motion::prepare(z);
  const motion::Clip pr = motion::prepare(ref);
  ASSERT_EQ(pz.positions_m().size(), pr.positions_m().size());
  double height = 0.0;
  for (std::size_t i = 1; i < pz.positions_m().size(); i += 3) {
    height = std::max(height, std::abs(pz.positions_m()[i] - pr.positions_m()[i]));
  }
  EXPECT_LT(height, 1e-5);
}

}  // namespace
}  // namespace keypose::io
