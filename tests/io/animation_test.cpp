#include "keypose/io/animation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"
#include "keypose/io/motion_file.hpp"
#include "support/raw_motion.hpp"
#include "support/test_data.hpp"

namespace keypose::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;
using test::fact;
using test::index_of;
using test::point;
using test::q;
using test::run_cli;
using test::TempDir;

const fs::path kModels = "/usr/share/assimp/models";

#define KEYPOSE_REQUIRE_MODELS()                                                                   \
  if (!fs::exists(kModels)) GTEST_SKIP() << "assimp-testmodels not installed (" << kModels.string() \
                                         << "): scripts/install-deps installs it"

fs::path fixtures() { return fs::path(KEYPOSE_SOURCE_DIR) / "tests" / "data" / "animation"; }

// ---- A small glTF 2.0 writer: nodes, their animations, a camera, a mesh --------------------------

struct GltfChannel {
  int node = 0;
  std::string path;  // "translation", "rotation", "scale"
  std::vector<float> times;
  std::vector<float> values;  // 3 or 4 per time
};

struct GltfAnimation {
  std::string name;
  std::vector<GltfChannel> channels;
};

struct GltfNode {
  std::string name;
  std::array<float, 3> translation{0, 0, 0};
  std::vector<int> children;
  bool camera = false;
  bool mesh = false;
};

/// Writes `name`.gltf and `name`.bin into `dir`; returns the .gltf's path.
std::string write_gltf(const fs::path& dir, const std::string& name, const std::vector<GltfNode>& nodes,
                       const std::vector<GltfAnimation>& animations) {
  std::string bin;
  json accessors = json::array();
  json views = json::array();
  auto add = [&](const std::vector<float>& v, const char* type, std::size_t width, bool minmax) {
    const std::size_t offset = bin.size();
    bin.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
    while (bin.size() % 4 != 0) bin.push_back('\0');
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", v.size() * sizeof(float)}});
    json a = {{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", v.size() / width}, {"type", type}};
    if (minmax) {
      std::vector<float> lo(width, 1e30f), hi(width, -1e30f);
      for (std::size_t i = 0; i < v.size(); ++i) {
        lo[i % width] = std::min(lo[i % width], v[i]);
        hi[i % width] = std::max(hi[i % width], v[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return accessors.size() - 1;
  };
  json doc = {{"asset", {{"version", "2.0"}}}, {"scene", 0}};
  json jnodes = json::array();
  std::vector<bool> is_child(nodes.size(), false);
  for (const auto& n : nodes) {
    for (int c : n.children) is_child[static_cast<std::size_t>(c)] = true;
  }
  bool any_mesh = false;
  bool any_camera = false;
  for (const auto& n : nodes) {
    json j = {{"name", n.name}, {"translation", n.translation}};
    if (!n.children.empty()) j["children"] = n.children;
    if (n.camera) {
      j["camera"] = 0;
      any_camera = true;
    }
    if (n.mesh) {
      j["mesh"] = 0;
      any_mesh = true;
    }
    jnodes.push_back(j);
  }
  json roots = json::array();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!is_child[i]) roots.push_back(i);
  }
  doc["nodes"] = jnodes;
  doc["scenes"] = json::array({{{"nodes", roots}}});
  if (any_camera) {
    doc["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}});
  }
  if (any_mesh) {
    const std::size_t pos = add({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3, true);
    doc["meshes"] = json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", pos}}}}})}}});
  }
  json janims = json::array();
  for (const auto& a : animations) {
    json samplers = json::array();
    json channels = json::array();
    for (const auto& c : a.channels) {
      const std::size_t in = add(c.times, "SCALAR", 1, true);
      const std::size_t out = add(c.values, c.path == "rotation" ? "VEC4" : "VEC3", c.path == "rotation" ? 4 : 3, false);
      samplers.push_back({{"input", in}, {"output", out}, {"interpolation", "LINEAR"}});
      channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", c.node}, {"path", c.path}}}});
    }
    json ja = {{"samplers", samplers}, {"channels", channels}};
    if (!a.name.empty()) ja["name"] = a.name;
    janims.push_back(ja);
  }
  if (!janims.empty()) doc["animations"] = janims;
  doc["accessors"] = accessors;
  doc["bufferViews"] = views;
  doc["buffers"] = json::array({{{"uri", name + ".bin"}, {"byteLength", bin.size()}}});
  std::ofstream(dir / (name + ".bin"), std::ios::binary).write(bin.data(), static_cast<std::streamsize>(bin.size()));
  test::write_text(dir / (name + ".gltf"), doc.dump(1));
  return (dir / (name + ".gltf")).string();
}

// Hips at (0, 1, 0) with Spine 0.5 m above it. "walk": Hips moves along x, 2 m/s (keys at 0, 0.5
// and 1 s), and turns 90° about z between 0 and 1 s.
std::vector<GltfNode> two_joints() {
  return {{"Hips", {0, 1, 0}, {1}}, {"Spine", {0, 0.5f, 0}, {}}};
}

GltfAnimation walk(std::vector<float> times = {0, 0.5f, 1}) {
  GltfAnimation a{"walk", {}};
  std::vector<float> xs;
  for (float t : times) xs.insert(xs.end(), {2 * t, 1, 0});
  a.channels.push_back({0, "translation", times, xs});
  const float h = static_cast<float>(std::sqrt(0.5));
  a.channels.push_back({0, "rotation", {0, 1}, {0, 0, 0, 1, 0, 0, h, h}});
  return a;
}

// The true positions of walk at time t: Hips (2t, 1, 0); Spine Hips + Rz(90° t) (0, 0.5, 0).
std::array<double, 6> walk_at(double t) {
  const double a = t * M_PI / 2;
  return {2 * t, 1, 0, 2 * t - 0.5 * std::sin(a), 1 + 0.5 * std::cos(a), 0};
}

// glTF stores floats: positions are exact to float rounding.
constexpr double kFloatTolerance = 2e-6;

void expect_walk(const motion::RawMotion& m) {
  ASSERT_EQ(m.names.size(), 2u);
  for (std::size_t f = 0; f < m.frames; ++f) {
    const double t = static_cast<double>(f) / m.rate_hz;
    const auto want = walk_at(t);
    for (std::size_t p = 0; p < 2; ++p) {
      const auto got = point(m, f, p);
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_NEAR(got[k], want[p * 3 + k], kFloatTolerance) << "frame " << f << " point " << m.names[p] << " axis " << k;
      }
    }
  }
}

TEST(AnimationGltf, KnownAnswerTwoJointsSampledAtTheKeyRate) {
  TempDir tmp;
  const std::string path = write_gltf(tmp.path(), "walk", two_joints(), {walk()});
  const motion::RawMotion m = read_motion(path);
  EXPECT_EQ(m.format, "gltf");
  EXPECT_EQ(m.names, (std::vector<std::string>{"Hips", "Spine"}));
  EXPECT_DOUBLE_EQ(m.rate_hz, 2.0);  // keys every 0.5 s
  EXPECT_EQ(m.frames, 3u);
  EXPECT_EQ(m.time_base.rule, "file");
  EXPECT_EQ(m.unit, motion::LengthUnit::metre);
  EXPECT_TRUE(m.unit_stated);
  EXPECT_EQ(m.up_axis, motion::UpAxis::y);
  ASSERT_EQ(m.bones.size(), 1u);
  EXPECT_EQ(m.bones[0].from.a, 0u);
  EXPECT_EQ(m.bones[0].to.a, 1u);
  EXPECT_EQ(m.centre_points, (std::vector<std::size_t>{0}));
  EXPECT_EQ(fact(m, "take"), "walk");
  EXPECT_EQ(fact(m, "key_rate_hz"), "2");
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  expect_walk(m);
}

TEST(AnimationGltf, AGivenRateSamplesBetweenKeysRotatingTheShorterWay) {
  TempDir tmp;
  const std::string path = write_gltf(tmp.path(), "walk", two_joints(), {walk()});
  ReadOptions o;
  o.rate_hz = 10;
  const motion::RawMotion m = read_motion(path, o);
  EXPECT_EQ(m.frames, 11u);
  EXPECT_EQ(m.time_base.rule, "given");
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_THAT(m.warnings.front(), HasSubstr("sampled at the given 10 Hz"));
  expect_walk(m);  // slerp of a rotation about one axis turns at a constant rate
}

TEST(AnimationGltf, KeysOffAnyGridAreSampledAt30HzWithAWarning) {
  TempDir tmp;
  const std::string path = write_gltf(tmp.path(), "walk", two_joints(), {walk({0, 0.3f, 1})});
  const motion::RawMotion m = read_motion(path);
  EXPECT_DOUBLE_EQ(m.rate_hz, 30.0);
  EXPECT_EQ(m.frames, 31u);
  EXPECT_EQ(m.time_base.rule, "assumed");
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_THAT(m.warnings.front(), HasSubstr("no uniform grid"));
  EXPECT_THAT(m.warnings.front(), HasSubstr("--rate-hz"));
  expect_walk(m);  // the translation is linear in time whatever its keys
}

TEST(AnimationGltf, TakeByNameAndAnUnknownTakeListsTheFilesTakes) {
  TempDir tmp;
  GltfAnimation still{"stand", {{0, "translation", {0, 2}, {0, 1, 0, 0, 1, 0}}}};
  const std::string path = write_gltf(tmp.path(), "two", two_joints(), {still, walk()});
  EXPECT_EQ(read_motion(path).frames, 2u);  // the first: "stand", keys at 0 and 2 s
  ReadOptions o;
  o.take = "walk";
  const motion::RawMotion m = read_motion(path, o);
  EXPECT_EQ(fact(m, "take"), "walk");
  expect_walk(m);
  // One channel per animated node (assimp joins a node's translation and rotation samplers).
  EXPECT_THAT(fact(m, "takes"), HasSubstr("stand: 2 s, 1 channel; walk: 1 s, 1 channel"));
  const auto takes = list_takes(path);
  ASSERT_EQ(takes.size(), 2u);
  EXPECT_EQ(takes[1].name, "walk");
  EXPECT_DOUBLE_EQ(takes[1].duration_s, 1.0);
  EXPECT_EQ(takes[1].channels, 1u);
  EXPECT_GE(takes[1].keys, 5u);  // 3 translation and 2 rotation keys (and assimp's scale key)

  o.take = "run";
  const std::string err = test::input_error([&] { read_motion(path, o); });
  EXPECT_THAT(err, HasSubstr(path));
  EXPECT_THAT(err, HasSubstr("no animation named \"run\""));
  EXPECT_THAT(err, HasSubstr("\"stand\", \"walk\""));
  // A take is an animation file's option.
  ReadOptions bvh;
  bvh.take = "walk";
  const fs::path other = tmp / "a.bvh";
  test::write_text(other, "HIERARCHY\n");
  EXPECT_THROW(read_motion(other.string(), bvh), OptionError);
}

TEST(AnimationGltf, NoSkeletalAnimationIsRefusedSayingWhatTheFileHolds) {
  TempDir tmp;
  // A camera track.
  {
    std::vector<GltfNode> nodes = {{"Cam", {0, 1, 5}, {}, true, false}};
    GltfAnimation a{"fly", {{0, "translation", {0, 1}, {0, 1, 5, 1, 1, 5}}}};
    const std::string path = write_gltf(tmp.path(), "camera", nodes, {a});
    const std::string err = test::input_error([&] { read_motion(path); });
    EXPECT_THAT(err, HasSubstr(path));
    EXPECT_THAT(err, HasSubstr("no skeletal animation"));
    EXPECT_THAT(err, HasSubstr("camera or light nodes (\"Cam\")"));
    EXPECT_THAT(err, HasSubstr("1 camera"));
  }
  // A rigid object moved.
  {
    std::vector<GltfNode> nodes = {{"Box", {0, 0, 0}, {}, false, true}};
    GltfAnimation a{"slide", {{0, "translation", {0, 1}, {0, 0, 0, 1, 0, 0}}}};
    const std::string path = write_gltf(tmp.path(), "rigid", nodes, {a});
    const std::string err = test::input_error([&] { read_motion(path); });
    EXPECT_THAT(err, HasSubstr("rigid objects (\"Box\")"));
    EXPECT_THAT(err, HasSubstr("1 mesh"));
  }
  // A static model.
  {
    const std::string path = write_gltf(tmp.path(), "static", {{"Box", {0, 0, 0}, {}, false, true}}, {});
    const std::string err = test::input_error([&] { read_motion(path); });
    EXPECT_THAT(err, HasSubstr("no skeletal animation: the file holds 1 mesh, 0 cameras, 0 lights and 0 animations"));
  }
}

TEST(AnimationGltf, ARotationKeyThatIsNoRotationMakesGapsAndOneKeyTimeIsOneFrame) {
  TempDir tmp;
  // Hips turns from the identity to a zero "quaternion": Spine, which the turn moves, has no
  // position from then on; Hips itself stays where its translation puts it.
  GltfAnimation bad = walk();
  bad.channels[1].values = {0, 0, 0, 1, 0, 0, 0, 0};
  const motion::RawMotion m = read_motion(write_gltf(tmp.path(), "zero", two_joints(), {bad}));
  ASSERT_EQ(m.frames, 3u);
  EXPECT_TRUE(std::isfinite(point(m, 2, 0)[0]));
  EXPECT_TRUE(std::isfinite(point(m, 0, 1)[0]));
  EXPECT_TRUE(std::isnan(point(m, 1, 1)[0]));
  EXPECT_TRUE(std::isnan(point(m, 2, 1)[0]));

  // (assimp gives a channel without rotation or scale keys one at time 0: a pose at 0.)
  GltfAnimation one{"pose", {{0, "translation", {0}, {0, 1, 0}}}};
  const motion::RawMotion p = read_motion(write_gltf(tmp.path(), "one", two_joints(), {one}));
  EXPECT_EQ(p.frames, 1u);
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_THAT(p.warnings.front(), HasSubstr("keys at one time only: one frame"));
}

TEST(AnimationFiles, WhatAssimpCannotReadIsAnInputErrorNamingTheFile) {
  TempDir tmp;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty.fbx", ""},
      {"text.fbx", "this is not an FBX file\n"},
      {"binary.fbx", std::string("Kaydara FBX Binary  \0\x1a\0\xe8\x1c\0\0", 27)},
      {"half.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": ["},
      {"wrong.glb", "glTF\x02\0\0\0"},
      {"bad.dae", "<?xml version=\"1.0\"?><COLLADA><library_nodes>"},
      {"bom.gltf", "\xEF\xBB\xBF{\"asset\": {\"version\": \"2.0\"}}"},
  };
  for (const auto& [name, bytes] : cases) {
    const fs::path p = tmp / name;
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    const std::string err = test::input_error([&] { read_motion(p.string()); });
    EXPECT_THAT(err, HasSubstr(p.string())) << name;
  }
  EXPECT_THAT(test::input_error([&] { read_motion((tmp / "none.fbx").string()); }), HasSubstr("no such file"));
  ReadOptions o;
  o.rate_hz = -1;
  EXPECT_THROW(read_motion((tmp / "text.fbx").string(), o), OptionError);
}

// ---- assimp-testmodels ---------------------------------------------------------------------------

TEST(AnimationModels, AnimatedFbxGltfAndColladaTestModelsRead) {
  KEYPOSE_REQUIRE_MODELS();
  {
    // Blender 2.90's FBX: an armature of two 7-bone chains with leaf "_end" nodes, 24 Hz.
    const motion::RawMotion m = read_motion((kModels / "FBX/animation_with_skeleton.fbx").string());
    EXPECT_EQ(m.format, "fbx");
    EXPECT_EQ(m.frames, 21u);
    EXPECT_DOUBLE_EQ(m.rate_hz, 24.0);
    EXPECT_EQ(m.names.size(), 17u);  // Armature, Bone … Bone.013, Bone.006_end, Bone.013_end
    EXPECT_NO_THROW((void)index_of(m, "Bone.006_end"));
    EXPECT_EQ(m.bones.size(), 16u);
    EXPECT_EQ(fact(m, "unit_scale_factor"), "1");
    EXPECT_EQ(fact(m, "metres_per_unit"), "0.01");
    EXPECT_TRUE(m.unit_stated);
    // Bone.001 hangs 4.47 file units (× the armature's scale of 100: 447 cm) above Bone.
    const std::size_t a = index_of(m, "Bone");
    const std::size_t b = index_of(m, "Bone.001");
    EXPECT_NEAR(test::distance(m, 0, a, b), 4.47, 0.01);
  }
  {
    const motion::RawMotion m = read_motion((kModels / "FBX/huesitos.fbx").string());
    EXPECT_EQ(m.frames, 40u);
    EXPECT_DOUBLE_EQ(m.rate_hz, 25.0);
    EXPECT_EQ(fact(m, "dropped_containers"), "\"Armature\"");
    EXPECT_EQ(m.names.front(), "Bone");
  }
  {
    // glTF: a skin of two joints, the second turned by 12 rotation keys every 0.5 s.
    const motion::RawMotion m = read_motion((kModels / "glTF2/simple_skin/simple_skin.gltf").string());
    EXPECT_EQ(m.format, "gltf");
    EXPECT_EQ(m.frames, 12u);
    EXPECT_DOUBLE_EQ(m.rate_hz, 2.0);
    EXPECT_EQ(m.names.size(), 2u);
    const auto p = point(m, 5, 1);
    EXPECT_NEAR(p[1], 1.0, 1e-6);  // the turning joint sits at the end of the first
  }
  {
    const motion::RawMotion m = read_motion((kModels / "Collada/box_nested_animation.dae").string());
    EXPECT_EQ(m.format, "collada");
    EXPECT_EQ(m.names, (std::vector<std::string>{"Bone"}));  // Collada names, not ids
    EXPECT_DOUBLE_EQ(m.rate_hz, 24.0);
    EXPECT_EQ(m.frames, 40u);
  }
}

TEST(AnimationModels, StaticMeshesAndMorphTargetsAreNoSkeletalAnimation) {
  KEYPOSE_REQUIRE_MODELS();
  for (const char* f : {"FBX/box.fbx", "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb", "FBX/spider.fbx"}) {
    const std::string err = test::input_error([&] { read_motion((kModels / f).string()); });
    EXPECT_THAT(err, HasSubstr("no skeletal animation")) << f;
    EXPECT_THAT(err, HasSubstr("0 animations")) << f;
  }
  const std::string morph = (kModels / "glTF2/glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf").string();
  EXPECT_THAT(test::input_error([&] { read_motion(morph); }), HasSubstr("morph targets"));
}

TEST(AnimationModels, ColladaArraysAssimpWouldHangOrAbortOnAreRefusedFirst) {
  KEYPOSE_REQUIRE_MODELS();
  TempDir tmp;
  std::string text = test::read_text(kModels / "Collada/box_nested_animation.dae");
  const std::size_t p = text.find("<p>");
  ASSERT_NE(p, std::string::npos);
  const std::size_t space = text.find(' ', p);
  text[space] = '`';  // "0`1": assimp 5.2 loops for ever on it (fuzz/animation_fuzz.cpp)
  std::string lower = text;  // assimp takes "<collada" in any case for Collada
  for (std::size_t at = lower.find("COLLADA"); at != std::string::npos; at = lower.find("COLLADA", at)) {
    lower.replace(at, 7, "collada");
  }
  for (const char* name : {"stray.dae", "stray.fbx", "lower.fbx"}) {  // assimp goes by content too
    test::write_text(tmp / name, std::string(name) == "lower.fbx" ? lower : text);
    const std::string err = test::input_error([&] { read_motion((tmp / name).string()); });
    EXPECT_THAT(err, HasSubstr("byte " + std::to_string(space - 1) + ": <p> holds"));
    EXPECT_THAT(err, HasSubstr("not a number"));
  }
  // An array shorter than its count says (assimp 5.2 asserts, an abort, when an accessor then
  // reaches past it), and an accessor that reaches past its array.
  const std::string original = test::read_text(kModels / "Collada/box_nested_animation.dae");
  std::string fewer = original;
  const std::string counted = "id=\"Cube-mesh-positions-array\" count=\"24\"";
  ASSERT_NE(fewer.find(counted), std::string::npos);
  fewer.replace(fewer.find(counted), counted.size(), "id=\"Cube-mesh-positions-array\" count=\"23\"");
  test::write_text(tmp / "fewer.dae", fewer);
  EXPECT_THAT(test::input_error([&] { read_motion((tmp / "fewer.dae").string()); }),
              HasSubstr("<float_array count=\"23\"> holds 24 values"));
  std::string reach = original;
  const std::string accessor = "source=\"#Cube-mesh-positions-array\" count=\"8\" stride=\"3\"";
  ASSERT_NE(reach.find(accessor), std::string::npos);
  reach.replace(reach.find(accessor), accessor.size(), "source=\"#Cube-mesh-positions-array\" count=\"9\" stride=\"3\"");
  test::write_text(tmp / "reach.dae", reach);
  EXPECT_THAT(test::input_error([&] { read_motion((tmp / "reach.dae").string()); }),
              HasSubstr("an <accessor> of 9 × 3 values from offset 0 reaches past the 24 of \"Cube-mesh-positions-array\""));
  // Decimal commas are numbers to assimp: not refused by the check.
  const std::string commas = test::input_error([&] { read_motion((kModels / "Collada/earthCylindrical.DAE").string()); });
  EXPECT_THAT(commas, Not(HasSubstr("not a number")));
  EXPECT_THAT(commas, HasSubstr("no skeletal animation"));
}

// ---- Blender's conversions of the shared takes (scripts/blender-fixtures) -------------------------

struct Agreement {
  std::size_t compared = 0;
  double max_m = 0.0;
  std::vector<std::string> unmatched;  // points of `a` that `b` does not have
};

/// Per-joint distance between two readings of the same frames, matched by name.
Agreement agree(const motion::RawMotion& a, const motion::RawMotion& b, std::size_t frames) {
  Agreement out;
  for (std::size_t i = 0; i < a.names.size(); ++i) {
    const auto it = std::find(b.names.begin(), b.names.end(), a.names[i]);
    if (it == b.names.end()) {
      out.unmatched.push_back(a.names[i]);
      continue;
    }
    const auto j = static_cast<std::size_t>(it - b.names.begin());
    ++out.compared;
    for (std::size_t f = 0; f < frames; ++f) {
      const auto p = point(a, f, i);
      const auto r = point(b, f, j);
      out.max_m = std::max(out.max_m, std::hypot(p[0] - r[0], p[1] - r[1], p[2] - r[2]));
    }
  }
  return out;
}

/// A reading in metres (the BVH reader keeps cm and mm as such).
motion::RawMotion in_metres(motion::RawMotion m) {
  const double k = motion::metres_per(m.unit);
  for (double& v : m.positions) v *= k;
  m.unit = motion::LengthUnit::metre;
  return m;
}

TEST(AnimationBlender, FbxAndGltfOfEachSharedTakeAgreeWithKeyposesBvhWithin1mm) {
  KEYPOSE_REQUIRE_SHARED(data, "motion");
  struct Case {
    const char* take;
    const char* source;
    std::size_t joints;
  } cases[] = {{"bandai_dance", "bvh/bandai1_dance-short_normal_001.bvh", 22},
               {"cmu_01_01", "bvh/assimp_cmu_01_01_cgspeed-mb.bvh", 31},
               {"cmu_05_02", "amc/cmu_05_02.amc", 31}};
  for (const auto& c : cases) {
    // The AMC take went to Blender as keypose's BVH of it (amc_to_bvh): AMC's points are the ends
    // of its bones, the BVH's the joints, so the reference is that BVH's reading.
    const std::string source = (data / c.source).string();
    ReadOptions at120;
    at120.rate_hz = 120;
    const motion::RawMotion ref = in_metres(fs::path(source).extension() == ".amc"
                                                ? bvh_motion(read_as_bvh(source, at120))
                                                : read_motion(source));
    for (const char* ext : {".fbx", ".glb", ".gltf"}) {
      const fs::path file = fixtures() / (std::string(c.take) + ext);
      if (!fs::exists(file)) continue;
      const motion::RawMotion m = read_motion(file.string());
      ASSERT_EQ(m.frames, 120u) << file;
      EXPECT_DOUBLE_EQ(m.rate_hz, ref.rate_hz) << file;
      const Agreement a = agree(m, ref, 120);
      // Every point read from the file is a joint of the BVH; the BVH's End Sites (not exported)
      // and a static root (dropped as a container) are the only ones missing.
      EXPECT_TRUE(a.unmatched.empty()) << file << ": " << a.unmatched.front();
      EXPECT_GE(a.compared + 1, c.joints) << file;
      EXPECT_LT(a.max_m, 1e-3) << file;
      EXPECT_LT(a.max_m, 2e-5) << file;  // measured: ≤ 5 µm (float keys)
      std::cout << "[ measured ] " << file.filename().string() << ": " << a.compared << " joints, max "
                << a.max_m * 1e6 << " µm from " << c.source << "\n";
    }
  }
}

TEST(AnimationBlender, FbxAndGltfOfOneTakeAgreeWithoutTheSharedData) {
  for (const auto& [fbx, gltf] : std::vector<std::pair<const char*, const char*>>{
           {"cmu_01_01.fbx", "cmu_01_01.gltf"}, {"cmu_05_02.fbx", "cmu_05_02.glb"}, {"bandai_dance.fbx", "bandai_dance.glb"}}) {
    const motion::RawMotion a = read_motion((fixtures() / fbx).string());
    const motion::RawMotion b = read_motion((fixtures() / gltf).string());
    EXPECT_EQ(a.names, b.names) << fbx;
    const Agreement g = agree(a, b, a.frames);
    EXPECT_LT(g.max_m, 2e-5) << fbx;
    EXPECT_EQ(a.centre_points, b.centre_points);
    EXPECT_EQ(a.heading_pair, b.heading_pair);
  }
  // cmu_05_02.fbx states UnitScaleFactor 100 (metres), cmu_01_01.fbx 1 (centimetres).
  EXPECT_EQ(fact(read_motion((fixtures() / "cmu_05_02.fbx").string()), "unit_scale_factor"), "100");
  EXPECT_EQ(fact(read_motion((fixtures() / "cmu_01_01.fbx").string()), "unit_scale_factor"), "1");
}

/// A BVH written by animation_to_bvh (centimetres) in metres, whatever unit the BVH reader guessed
/// from the skeleton's height (a 0.5-m skeleton reads as inches).
motion::RawMotion bvh_in_metres(motion::RawMotion m) {
  const double guessed = std::stod(fact(m, "metres_per_unit"));
  // The reader keeps m, cm and mm as they are and converts the others to metres.
  const double to_file_units = m.unit == motion::LengthUnit::metre && guessed != 1.0 ? 1.0 / guessed : 1.0;
  for (double& v : m.positions) v *= to_file_units * 0.01;
  m.unit = motion::LengthUnit::metre;
  return m;
}

TEST(AnimationBvh, TheBvhWrittenFromAnAnimationReadsBackToItsPoints) {
  TempDir tmp;
  const std::string gltf = write_gltf(tmp.path(), "walk", two_joints(), {walk()});
  for (const std::string& in : {(fixtures() / "cmu_01_01.fbx").string(), (fixtures() / "bandai_dance.glb").string(), gltf}) {
    const motion::RawMotion m = read_motion(in);
    const BvhDocument doc = read_as_bvh(in);
    const fs::path out = tmp / "back.bvh";
    write_bvh(out.string(), doc);
    const motion::RawMotion back = bvh_in_metres(read_bvh(out.string()));
    ASSERT_EQ(back.frames, m.frames) << in;
    EXPECT_DOUBLE_EQ(back.rate_hz, m.rate_hz) << in;
    EXPECT_EQ(back.names, m.names) << in;
    const Agreement a = agree(m, back, m.frames);
    EXPECT_EQ(a.compared, m.names.size()) << in;
    EXPECT_LT(a.max_m, 2e-6) << in;  // a micrometre: translations that change less are OFFSETs
  }
}

// ---- The CLI ---------------------------------------------------------------------------------------

TEST(AnimationCli, InfoConvertAndAnalyzeTakeAnimationFiles) {
  TempDir tmp;
  const fs::path fbx = fixtures() / "bandai_dance.fbx";
  const test::CliRun info = run_cli("info " + q(fbx));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_EQ(j["format"], "fbx");
  EXPECT_EQ(j["frames"], 120);
  EXPECT_EQ(j["rate_hz"], 30.0);
  EXPECT_EQ(j["facts"]["takes"], "bandai_dance: 3.96667 s, 23 channels");
  EXPECT_EQ(j["facts"]["assimp"], assimp_version());

  const test::CliRun bad_take = run_cli("info " + q(fbx) + " --take nope");
  EXPECT_NE(bad_take.exit_code, 0);
  EXPECT_THAT(bad_take.err, HasSubstr("no animation named \"nope\"; the file's are \"bandai_dance\""));

  for (const char* ext : {".bvh", ".trc", ".csv", ".c3d"}) {
    const fs::path out = tmp / (std::string("d") + ext);
    const test::CliRun c = run_cli("convert " + q(fbx) + " " + q(out));
    EXPECT_EQ(c.exit_code, 0) << ext << c.err;
    EXPECT_TRUE(fs::exists(out)) << ext;
  }
  // analyze on the FBX and on the glTF of one take: the same keyposes.
  KEYPOSE_REQUIRE_SHARED(beats, "beats");
  const fs::path song = beats / "gtzan_disco_00000.wav";
  std::string keys[2];
  int i = 0;
  for (const char* f : {"bandai_dance.fbx", "bandai_dance.glb"}) {
    const fs::path out = tmp / f;
    const test::CliRun a = run_cli("analyze " + q(fixtures() / f) + " --audio " + q(song) + " --out " + q(out) +
                                   " --report none");
    ASSERT_EQ(a.exit_code, 0) << f << a.err;
    keys[i++] = test::read_text(out / "keyposes.csv");
  }
  EXPECT_FALSE(keys[0].empty());
  EXPECT_EQ(keys[0], keys[1]);

  // batch discovers animation files as motion items, paired with a song by stem.
  const fs::path in = tmp / "in";
  fs::create_directories(in);
  fs::copy_file(fixtures() / "bandai_dance.glb", in / "bandai_dance.glb");
  fs::copy_file(song, in / "bandai_dance.wav");
  const test::CliRun b = run_cli("batch " + q(in) + " --out " + q(tmp / "runs") + " --quiet");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_THAT(test::read_text(tmp / "runs" / "summary.csv"), HasSubstr("\nbandai_dance,ok,"));
}

}  // namespace
}  // namespace keypose::io
