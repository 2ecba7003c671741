// FBX, glTF 2.0 and Collada animations through assimp: the scene's node tree is read into a
// table of our own, the skeleton picked from it, the take sampled and the joints placed by forward
// kinematics (docs/formats.md, "Animation files").
#include "keypose/io/animation.hpp"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/version.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <array>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "core/text_internal.hpp"
#include "io/animation_internal.hpp"
#include "io/kinematics_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/io/bvh.hpp"

namespace keypose::io {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using keypose::detail::shortest;
using keypose::detail::to_text;

namespace {

// Limits checked before the file is handed to assimp (its size) and before the scene is walked.
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{512} << 20;
constexpr std::size_t kMaxNodes = 100000;
constexpr std::size_t kMaxAnimations = 10000;
constexpr std::size_t kMaxChannels = 100000;
constexpr std::size_t kMaxKeys = 50000000;
constexpr std::size_t kMaxCoordinates = std::size_t{1} << 28;
constexpr double kMaxRateHz = 10000.0;
constexpr double kFallbackRateHz = 30.0;
// A key lies on a grid when it is within this fraction of a step of a grid time.
constexpr double kGridTolerance = 1e-3;
// animation_to_bvh: a joint whose translation in its parent's frame changes by less than this
// (centimetres: a micrometre) keeps it as an OFFSET, without position channels.
constexpr double kStillCm = 1e-4;

enum class Kind { fbx, gltf, collada };

Kind kind_of(const std::string& hint) {
  if (hint == "fbx") return Kind::fbx;
  if (hint == "dae") return Kind::collada;
  return Kind::gltf;
}

const char* format_name(Kind k) {
  switch (k) {
    case Kind::fbx: return "fbx";
    case Kind::gltf: return "gltf";
    case Kind::collada: return "collada";
  }
  return "?";
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext.empty() ? ext : ext.substr(1);
}

Matrix4d to_eigen(const aiMatrix4x4& m) {
  Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return out;
}

std::string in_quotes(const std::string& s) { return "\"" + s + "\""; }

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string list_names(const std::vector<std::string>& names, std::size_t max = 5) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < max; ++i) out += (i ? ", " : "") + in_quotes(names[i]);
  if (names.size() > max) out += ", … (" + std::to_string(names.size()) + " in all)";
  return out;
}

// ---- The scene, as a table ---------------------------------------------------------------------

struct Node {
  std::string name;
  std::ptrdiff_t parent = -1;
  Matrix4d rest = Matrix4d::Identity();  // local transform, file units
  bool mesh = false;
  bool camera = false;
  bool light = false;
  bool bone = false;                   // a mesh's bone
  const aiNodeAnim* channel = nullptr;  // in the chosen take
  std::vector<std::size_t> children;
};

struct Scene {
  std::string name;  // the file, for messages
  Kind kind = Kind::gltf;
  std::vector<Node> nodes;  // depth-first, parents first
  std::vector<AnimationTake> takes;
  std::vector<const aiAnimation*> animations;
  std::size_t meshes = 0, cameras = 0, lights = 0, morph_animations = 0;
  double metres_per_unit = 1.0;
  bool unit_stated = true;
  motion::UpAxis up = motion::UpAxis::y;
  std::vector<std::pair<std::string, std::string>> facts;
  std::vector<std::string> warnings;
};

template <typename T>
std::optional<T> meta(const aiScene* s, const char* key) {
  if (s->mMetaData == nullptr) return std::nullopt;
  T v{};
  if (!s->mMetaData->Get(key, v)) return std::nullopt;
  return v;
}

std::optional<double> meta_number(const aiScene* s, const char* key) {
  const aiMetadata* m = s->mMetaData;
  if (m == nullptr || m->mKeys == nullptr || m->mValues == nullptr) return std::nullopt;
  for (unsigned i = 0; i < m->mNumProperties; ++i) {
    if (std::string_view(m->mKeys[i].C_Str()) != key) continue;
    const aiMetadataEntry& e = m->mValues[i];
    if (e.mData == nullptr) return std::nullopt;
    switch (e.mType) {
      case AI_INT32: return static_cast<double>(*static_cast<const std::int32_t*>(e.mData));
      case AI_UINT64: return static_cast<double>(*static_cast<const std::uint64_t*>(e.mData));
      case AI_FLOAT: return static_cast<double>(*static_cast<const float*>(e.mData));
      case AI_DOUBLE: return *static_cast<const double*>(e.mData);
      default: return std::nullopt;
    }
  }
  return std::nullopt;
}

std::size_t channel_keys(const aiNodeAnim* c) {
  return std::size_t{c->mNumPositionKeys} + c->mNumRotationKeys + c->mNumScalingKeys;
}

// First and last key time of a channel, ticks; nullopt without keys.
std::optional<std::pair<double, double>> key_span(const aiNodeAnim* c) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  auto take = [&](const auto* keys, unsigned n) {
    for (unsigned k = 0; k < n; ++k) {
      lo = std::min(lo, keys[k].mTime);
      hi = std::max(hi, keys[k].mTime);
    }
  };
  take(c->mPositionKeys, c->mNumPositionKeys);
  take(c->mRotationKeys, c->mNumRotationKeys);
  take(c->mScalingKeys, c->mNumScalingKeys);
  if (!(lo <= hi)) return std::nullopt;
  return std::make_pair(lo, hi);
}

// assimp's ticks per second, 25 when the file states none (assimp's own default for playback).
double ticks_per_second(const aiAnimation* a) { return a->mTicksPerSecond > 0.0 ? a->mTicksPerSecond : 25.0; }

Scene load_scene(const aiScene* s, const std::string& name, Kind kind) {
  Scene sc;
  sc.name = name;
  sc.kind = kind;
  if (s == nullptr || s->mRootNode == nullptr) throw InputError(name + ": the file holds no scene");
  if (s->mNumAnimations > kMaxAnimations) {
    throw InputError(name + ": " + std::to_string(s->mNumAnimations) + " animations exceed the reader's limit of " +
                     std::to_string(kMaxAnimations));
  }
  sc.meshes = s->mNumMeshes;
  sc.cameras = s->mNumCameras;
  sc.lights = s->mNumLights;

  // Nodes, depth-first without recursion (a deep file must not exhaust the stack).
  std::vector<std::pair<const aiNode*, std::ptrdiff_t>> stack{{s->mRootNode, -1}};
  std::unordered_set<const aiNode*> seen;
  while (!stack.empty()) {
    const auto [n, parent] = stack.back();
    stack.pop_back();
    if (n == nullptr || !seen.insert(n).second) continue;  // a node listed twice is walked once
    if (sc.nodes.size() >= kMaxNodes) {
      throw InputError(name + ": more than " + std::to_string(kMaxNodes) + " nodes, the reader's limit");
    }
    Node node;
    node.name = n->mName.C_Str();
    node.parent = parent;
    node.rest = to_eigen(n->mTransformation);
    node.mesh = n->mNumMeshes > 0;
    const std::size_t index = sc.nodes.size();
    if (parent >= 0) sc.nodes[static_cast<std::size_t>(parent)].children.push_back(index);
    sc.nodes.push_back(std::move(node));
    for (unsigned c = n->mNumChildren; c-- > 0;) {
      if (n->mChildren != nullptr) stack.emplace_back(n->mChildren[c], static_cast<std::ptrdiff_t>(index));
    }
  }
  // Children in file order (the stack reversed them once, and a parent's children are pushed
  // together, so each list is already in order); names → the first node of that name.
  std::unordered_map<std::string, std::size_t> by_name;
  std::size_t repeated = 0;
  for (std::size_t i = 0; i < sc.nodes.size(); ++i) {
    if (!by_name.try_emplace(sc.nodes[i].name, i).second) ++repeated;
  }
  auto mark = [&](const aiString& n, bool Node::*flag) {
    const auto it = by_name.find(n.C_Str());
    if (it != by_name.end()) sc.nodes[it->second].*flag = true;
  };
  for (unsigned i = 0; i < s->mNumCameras; ++i) {
    if (s->mCameras != nullptr && s->mCameras[i] != nullptr) mark(s->mCameras[i]->mName, &Node::camera);
  }
  for (unsigned i = 0; i < s->mNumLights; ++i) {
    if (s->mLights != nullptr && s->mLights[i] != nullptr) mark(s->mLights[i]->mName, &Node::light);
  }
  for (unsigned m = 0; m < s->mNumMeshes; ++m) {
    const aiMesh* mesh = s->mMeshes != nullptr ? s->mMeshes[m] : nullptr;
    if (mesh == nullptr || mesh->mBones == nullptr) continue;
    for (unsigned b = 0; b < mesh->mNumBones; ++b) {
      if (mesh->mBones[b] != nullptr) mark(mesh->mBones[b]->mName, &Node::bone);
    }
  }
  if (repeated > 0) {
    sc.warnings.push_back(plural(repeated, "node has", "nodes have") +
                          " the name of an earlier node: an animation channel or bone of that name "
                          "is taken to be the first");
  }

  // Takes.
  for (unsigned a = 0; a < s->mNumAnimations; ++a) {
    const aiAnimation* anim = s->mAnimations != nullptr ? s->mAnimations[a] : nullptr;
    if (anim == nullptr) continue;
    if (anim->mNumChannels > kMaxChannels) {
      throw InputError(name + ": animation " + std::to_string(a + 1) + " has " + std::to_string(anim->mNumChannels) +
                       " channels, over the reader's limit of " + std::to_string(kMaxChannels));
    }
    AnimationTake t;
    t.name = anim->mName.length > 0 ? std::string(anim->mName.C_Str()) : "take " + std::to_string(a + 1);
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (unsigned c = 0; c < anim->mNumChannels; ++c) {
      const aiNodeAnim* ch = anim->mChannels != nullptr ? anim->mChannels[c] : nullptr;
      if (ch == nullptr) continue;
      ++t.channels;
      t.keys += channel_keys(ch);
      if (const auto span = key_span(ch)) {
        lo = std::min(lo, span->first);
        hi = std::max(hi, span->second);
      }
    }
    if (t.keys > kMaxKeys) {
      throw InputError(name + ": animation " + in_quotes(t.name) + " has " + std::to_string(t.keys) +
                       " keys, over the reader's limit of " + std::to_string(kMaxKeys));
    }
    if (anim->mNumMorphMeshChannels > 0 || anim->mNumMeshChannels > 0) ++sc.morph_animations;
    t.duration_s = lo <= hi ? (hi - lo) / ticks_per_second(anim) : 0.0;
    sc.takes.push_back(std::move(t));
    sc.animations.push_back(anim);
  }
  // Takes named alike: the later ones get " (2)" …, so that --take can name each.
  std::unordered_map<std::string, std::size_t> take_names;
  for (auto& t : sc.takes) {
    const std::size_t k = ++take_names[t.name];
    if (k > 1) t.name += " (" + std::to_string(k) + ")";
  }

  // Units and axes.
  sc.facts.emplace_back("assimp", assimp_version());
  if (const auto f = meta<aiString>(s, "SourceAsset_Format")) sc.facts.emplace_back("importer", f->C_Str());
  if (const auto g = meta<aiString>(s, "SourceAsset_Generator")) sc.facts.emplace_back("generator", g->C_Str());
  if (kind == Kind::fbx) {
    const auto usf = meta_number(s, "UnitScaleFactor");
    if (usf && std::isfinite(*usf) && *usf > 0.0) {
      sc.metres_per_unit = *usf * 0.01;
      sc.facts.emplace_back("unit_scale_factor", shortest(*usf));
    } else {
      sc.metres_per_unit = 0.01;
      sc.unit_stated = false;
      sc.warnings.emplace_back(usf ? "FBX UnitScaleFactor " + to_text(*usf) +
                                         " is not a length: taking FBX's default, centimetres"
                                   : "FBX states no UnitScaleFactor: taking FBX's default, centimetres");
    }
    const auto up = meta_number(s, "UpAxis");
    const auto sign = meta_number(s, "UpAxisSign");
    if (up && (*up == 0.0 || *up == 1.0 || *up == 2.0)) {
      const bool minus = sign && *sign < 0.0;
      static constexpr motion::UpAxis kPlus[] = {motion::UpAxis::x, motion::UpAxis::y, motion::UpAxis::z};
      static constexpr motion::UpAxis kMinus[] = {motion::UpAxis::minus_x, motion::UpAxis::minus_y,
                                                  motion::UpAxis::minus_z};
      const auto i = static_cast<std::size_t>(*up);
      sc.up = minus ? kMinus[i] : kPlus[i];
      sc.facts.emplace_back("fbx_up_axis", std::string(motion::to_string(sc.up)));
    } else {
      sc.facts.emplace_back("fbx_up_axis", "not stated (y assumed)");
    }
    if (const auto fr = meta_number(s, "CustomFrameRate"); fr && std::isfinite(*fr) && *fr > 0.0) {
      sc.facts.emplace_back("fbx_frame_rate_hz", shortest(*fr));
    }
  }
  sc.facts.emplace_back("metres_per_unit", shortest(sc.metres_per_unit));
  return sc;
}

// What the file holds, for the "no skeletal animation" message.
std::string holdings(const Scene& sc) {
  return plural(sc.meshes, "mesh", "meshes") + ", " + plural(sc.cameras, "camera", "cameras") + ", " +
         plural(sc.lights, "light", "lights") + " and " + plural(sc.takes.size(), "animation", "animations");
}

// ---- Sampling -----------------------------------------------------------------------------------

template <typename Key>
std::size_t key_before(const Key* keys, unsigned n, double t) {
  // The last key at or before t (0 when t is before the first).
  std::size_t lo = 0;
  std::size_t hi = n;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (keys[mid].mTime <= t) lo = mid; else hi = mid;
  }
  return lo;
}

Vector3d vector_at(const aiVectorKey* keys, unsigned n, double t) {
  const std::size_t i = key_before(keys, n, t);
  const aiVector3D& a = keys[i].mValue;
  if (i + 1 >= n || t <= keys[i].mTime) return Vector3d(a.x, a.y, a.z);
  const aiVector3D& b = keys[i + 1].mValue;
  const double span = keys[i + 1].mTime - keys[i].mTime;
  const double u = span > 0.0 ? std::clamp((t - keys[i].mTime) / span, 0.0, 1.0) : 0.0;
  return Vector3d(a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.z + u * (b.z - a.z));
}

// A key's rotation, normalised. One that is no rotation (not finite, or zero) is NaN: the points
// it moves become gaps rather than take a rotation the file does not state.
Quaterniond quat(const aiQuaternion& q) {
  Quaterniond out(q.w, q.x, q.y, q.z);
  const double n = out.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return Quaterniond(nan, nan, nan, nan);
  }
  out.coeffs() /= n;
  return out;
}

Quaterniond rotation_at(const aiQuatKey* keys, unsigned n, double t) {
  const std::size_t i = key_before(keys, n, t);
  const Quaterniond a = quat(keys[i].mValue);
  if (i + 1 >= n || t <= keys[i].mTime) return a;
  const double span = keys[i + 1].mTime - keys[i].mTime;
  const double u = span > 0.0 ? std::clamp((t - keys[i].mTime) / span, 0.0, 1.0) : 0.0;
  return a.slerp(u, quat(keys[i + 1].mValue));  // Eigen's slerp takes the shorter way
}

struct Trs {
  Vector3d t = Vector3d::Zero();
  Quaterniond r = Quaterniond::Identity();
  Vector3d s = Vector3d::Ones();
};

Trs decompose(const Matrix4d& m) {
  Trs out;
  out.t = m.block<3, 1>(0, 3);
  Matrix3d l = m.block<3, 3>(0, 0);
  for (int c = 0; c < 3; ++c) out.s[c] = l.col(c).norm();
  if (l.determinant() < 0.0) out.s[0] = -out.s[0];
  for (int c = 0; c < 3; ++c) {
    if (out.s[c] != 0.0) l.col(c) /= out.s[c];
  }
  out.r = Quaterniond(l);
  out.r.normalize();
  return out;
}

Matrix4d compose(const Trs& p) {
  Matrix4d m = Matrix4d::Identity();
  m.block<3, 3>(0, 0) = p.r.toRotationMatrix() * p.s.asDiagonal();
  m.block<3, 1>(0, 3) = p.t;
  return m;
}

Matrix4d local_at(const Node& n, const Trs& rest, double t) {
  if (n.channel == nullptr) return n.rest;
  const aiNodeAnim* c = n.channel;
  Trs p = rest;
  if (c->mNumPositionKeys > 0 && c->mPositionKeys != nullptr) p.t = vector_at(c->mPositionKeys, c->mNumPositionKeys, t);
  if (c->mNumRotationKeys > 0 && c->mRotationKeys != nullptr) p.r = rotation_at(c->mRotationKeys, c->mNumRotationKeys, t);
  if (c->mNumScalingKeys > 0 && c->mScalingKeys != nullptr) p.s = vector_at(c->mScalingKeys, c->mNumScalingKeys, t);
  return compose(p);
}

// The skeleton of a take, sampled: world transforms of the points, file units.
struct Sampled {
  std::vector<std::size_t> points;         // node indices, depth-first
  std::vector<std::ptrdiff_t> parent;      // index into points, -1 for a top
  std::vector<std::uint8_t> end_site;      // a leaf without channel or bone
  std::vector<std::string> names;
  std::size_t frames = 0;
  double rate_hz = 0.0;
  double first_time_s = 0.0;
  std::string rule = "file";
  std::vector<Matrix4d> world;  // frames × points
  std::vector<std::string> dropped;  // containers dropped from the top
};

// The grid step (ticks) every key lies on, or nullopt.
std::optional<double> key_grid(const std::vector<double>& times, std::optional<double> candidate) {
  if (times.size() < 2) return candidate;
  auto on_grid = [&](double step) {
    if (!(step > 0.0) || !std::isfinite(step)) return false;
    for (double t : times) {
      const double k = (t - times.front()) / step;
      if (std::abs(k - std::round(k)) > kGridTolerance) return false;
    }
    return true;
  };
  if (candidate && on_grid(*candidate)) return candidate;
  double step = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < times.size(); ++i) step = std::min(step, times[i] - times[i - 1]);
  if (on_grid(step)) return step;
  return std::nullopt;
}

// A rate within 1e-4 (relative) of a whole number of Hz is that number (glTF's float seconds).
double snapped(double rate) {
  const double n = std::round(rate);
  return n >= 1.0 && std::abs(rate - n) <= 1e-4 * n ? n : rate;
}

std::size_t choose_take(const Scene& sc, const AnimationOptions& options, std::vector<std::string>& warnings) {
  auto names = [&] {
    std::vector<std::string> all;
    for (const auto& t : sc.takes) all.push_back(t.name);
    return all;
  };
  if (!options.take.empty()) {
    for (std::size_t i = 0; i < sc.takes.size(); ++i) {
      if (sc.takes[i].name == options.take) return i;
    }
    throw InputError(sc.name + ": no animation named " + in_quotes(options.take) + "; the file's " +
                     (sc.takes.empty() ? std::string("are none") : "are " + list_names(names(), 20)));
  }
  for (std::size_t i = 0; i < sc.takes.size(); ++i) {
    if (sc.takes[i].channels > 0) {
      if (i > 0) {
        warnings.push_back("animation " + in_quotes(sc.takes[0].name) +
                           " moves no node (mesh or morph channels only): reading " + in_quotes(sc.takes[i].name));
      }
      return i;
    }
  }
  std::string what = sc.takes.empty() ? std::string("no animation")
                                      : (sc.morph_animations > 0 ? "animations of mesh morph targets only, no node"
                                                                 : "animations that move no node");
  throw InputError(sc.name + ": no skeletal animation: the file holds " + holdings(sc) + " (" + what + ")" +
                   (sc.meshes > 0 && sc.takes.empty() ? "; a static model" : ""));
}

Sampled sample(Scene& sc, const AnimationOptions& options) {
  if (!(options.rate_hz >= 0.0 && options.rate_hz <= kMaxRateHz)) {
    throw OptionError("rate_hz: must be 0 (the keys' own) or in (0, " + shortest(kMaxRateHz) + "] Hz, got " +
                      to_text(options.rate_hz));
  }
  Sampled out;
  const std::size_t take = choose_take(sc, options, sc.warnings);
  const aiAnimation* anim = sc.animations[take];
  if (sc.takes[take].channels == 0) {
    throw InputError(sc.name + ": animation " + in_quotes(sc.takes[take].name) +
                     " moves no node (mesh or morph-target channels only): no skeletal animation");
  }
  std::unordered_map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < sc.nodes.size(); ++i) by_name.try_emplace(sc.nodes[i].name, i);
  std::vector<std::string> unknown;
  for (unsigned c = 0; c < anim->mNumChannels; ++c) {
    const aiNodeAnim* ch = anim->mChannels[c];
    if (ch == nullptr) continue;
    const auto it = by_name.find(ch->mNodeName.C_Str());
    if (it == by_name.end()) {
      unknown.emplace_back(ch->mNodeName.C_Str());
      continue;
    }
    if (sc.nodes[it->second].channel == nullptr) sc.nodes[it->second].channel = ch;
  }
  if (!unknown.empty()) {
    sc.warnings.push_back(plural(unknown.size(), "channel names", "channels name") + " no node, ignored: " +
                          list_names(unknown));
  }

  // The joints: animated or bone nodes that hold no mesh, camera or light.
  const std::size_t n = sc.nodes.size();
  std::vector<std::uint8_t> in(n, 0);
  std::vector<std::string> rigid, gear;
  for (std::size_t i = 0; i < n; ++i) {
    const Node& node = sc.nodes[i];
    if (node.camera || node.light) {
      if (node.channel != nullptr) gear.push_back(node.name);
      continue;
    }
    if (node.mesh && !node.bone) {
      if (node.channel != nullptr) rigid.push_back(node.name);
      continue;
    }
    // The scene's root is a joint only when the take moves it (assimp's Collada reader lists it
    // among a mesh's bones).
    if (node.channel != nullptr || (node.bone && node.parent >= 0)) in[i] = 1;
  }
  std::size_t joints = 0;
  for (auto v : in) joints += v;
  if (joints == 0) {
    std::string what;
    if (!gear.empty()) what = "it moves only camera or light nodes (" + list_names(gear) + ")";
    if (!rigid.empty()) {
      what += (what.empty() ? "it moves " : ", and ") + std::string("only mesh nodes, rigid objects (") +
              list_names(rigid) + ")";
    }
    throw InputError(sc.name + ": no skeletal animation in " + in_quotes(sc.takes[take].name) + ": " +
                     (what.empty() ? "no joint" : what) + "; the file holds " + holdings(sc));
  }
  // The nodes between joints: up to their lowest common ancestor (excluded unless a joint).
  std::vector<std::size_t> depth(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (sc.nodes[i].parent >= 0) depth[i] = depth[static_cast<std::size_t>(sc.nodes[i].parent)] + 1;
  }
  std::optional<std::size_t> lca;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) continue;
    if (!lca) {
      lca = i;
      continue;
    }
    std::size_t a = *lca;
    std::size_t b = i;
    while (depth[a] > depth[b]) a = static_cast<std::size_t>(sc.nodes[a].parent);
    while (depth[b] > depth[a]) b = static_cast<std::size_t>(sc.nodes[b].parent);
    while (a != b) {
      a = static_cast<std::size_t>(sc.nodes[a].parent);
      b = static_cast<std::size_t>(sc.nodes[b].parent);
    }
    lca = a;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0 || i == *lca) continue;
    for (std::ptrdiff_t p = sc.nodes[i].parent; p >= 0 && static_cast<std::size_t>(p) != *lca;
         p = sc.nodes[static_cast<std::size_t>(p)].parent) {
      const Node& node = sc.nodes[static_cast<std::size_t>(p)];
      if (!node.mesh && !node.camera && !node.light) in[static_cast<std::size_t>(p)] = 1;
    }
  }
  // Below the joints, the nodes that hold nothing (end sites, helper nodes).
  for (std::size_t i = 0; i < n; ++i) {  // parents come first
    const Node& node = sc.nodes[i];
    if (in[i] != 0 || node.parent < 0 || in[static_cast<std::size_t>(node.parent)] == 0) continue;
    if (!node.mesh && !node.camera && !node.light) in[i] = 1;
  }

  // Sampling times.
  std::vector<double> times;
  for (std::size_t i = 0; i < n; ++i) {
    const aiNodeAnim* c = sc.nodes[i].channel;
    if (in[i] == 0 || c == nullptr) continue;
    for (unsigned k = 0; c->mPositionKeys != nullptr && k < c->mNumPositionKeys; ++k) times.push_back(c->mPositionKeys[k].mTime);
    for (unsigned k = 0; c->mRotationKeys != nullptr && k < c->mNumRotationKeys; ++k) times.push_back(c->mRotationKeys[k].mTime);
    for (unsigned k = 0; c->mScalingKeys != nullptr && k < c->mNumScalingKeys; ++k) times.push_back(c->mScalingKeys[k].mTime);
  }
  std::erase_if(times, [](double t) { return !std::isfinite(t); });
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  const double tps = ticks_per_second(anim);
  if (!(anim->mTicksPerSecond > 0.0)) {
    sc.warnings.emplace_back("the animation states no tick rate: taking 25 ticks per second");
  }
  const double t0 = times.empty() ? 0.0 : times.front();
  const double t1 = times.empty() ? 0.0 : times.back();
  const std::optional<double> grid = key_grid(times, sc.kind == Kind::fbx ? std::optional<double>(1.0) : std::nullopt);
  double key_rate = grid ? snapped(tps / *grid) : 0.0;
  if (key_rate > kMaxRateHz) key_rate = 0.0;
  if (options.rate_hz > 0.0) {
    out.rate_hz = options.rate_hz;
    out.rule = "given";
    if (key_rate > 0.0 && key_rate != options.rate_hz) {
      sc.warnings.push_back("keys every 1/" + shortest(key_rate) + " s, sampled at the given " +
                            shortest(options.rate_hz) + " Hz");
    }
  } else if (key_rate > 0.0) {
    out.rate_hz = key_rate;
  } else if (times.size() < 2) {
    out.rate_hz = kFallbackRateHz;
    out.rule = "assumed";
    sc.warnings.push_back("the take " + in_quotes(sc.takes[take].name) + " has keys at one time only: one frame (" +
                          shortest(kFallbackRateHz) + " Hz assumed)");
  } else {
    out.rate_hz = kFallbackRateHz;
    out.rule = "assumed";
    sc.warnings.push_back("the keys of " + in_quotes(sc.takes[take].name) +
                          " lie on no uniform grid: sampled at " + shortest(kFallbackRateHz) +
                          " Hz (give the rate with --rate-hz)");
  }
  const double span_s = (t1 - t0) / tps;
  const double steps = span_s * out.rate_hz;
  if (!(steps < 1e9)) {
    throw InputError(sc.name + ": the animation spans " + to_text(span_s) + " s, too long to sample at " +
                     shortest(out.rate_hz) + " Hz");
  }
  out.frames = static_cast<std::size_t>(std::floor(steps + 1e-6)) + 1;
  out.first_time_s = t0 / tps;
  sc.facts.emplace_back("take", sc.takes[take].name);
  std::string listed;
  for (const auto& t : sc.takes) {
    listed += (listed.empty() ? "" : "; ") + t.name + ": " + to_text(t.duration_s) + " s, " +
              plural(t.channels, "channel", "channels");
  }
  sc.facts.emplace_back("takes", listed);
  sc.facts.emplace_back("ticks_per_second", shortest(tps));
  sc.facts.emplace_back("key_rate_hz", key_rate > 0.0 ? shortest(key_rate) : "not uniform");

  // Points, and how many world transforms to evaluate.
  std::vector<std::ptrdiff_t> point_of(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) continue;
    point_of[i] = static_cast<std::ptrdiff_t>(out.points.size());
    out.points.push_back(i);
  }
  const std::size_t points = out.points.size();
  if (points > kMaxCoordinates / 3 / out.frames) {
    throw InputError(sc.name + ": " + std::to_string(out.frames) + " frames × " + std::to_string(points) +
                     " points exceed the reader's limit of " + std::to_string(kMaxCoordinates) + " coordinates");
  }
  // Every node on a point's path to the scene root, evaluated parents first.
  std::vector<std::uint8_t> needed(n, 0);
  for (std::size_t i : out.points) {
    for (std::ptrdiff_t p = static_cast<std::ptrdiff_t>(i); p >= 0 && needed[static_cast<std::size_t>(p)] == 0;
         p = sc.nodes[static_cast<std::size_t>(p)].parent) {
      needed[static_cast<std::size_t>(p)] = 1;
    }
  }
  std::vector<Trs> rest(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (needed[i] != 0) rest[i] = decompose(sc.nodes[i].rest);
  }
  std::vector<Matrix4d> world(n, Matrix4d::Identity());
  out.world.resize(out.frames * points);
  for (std::size_t f = 0; f < out.frames; ++f) {
    const double t = t0 + static_cast<double>(f) / out.rate_hz * tps;
    for (std::size_t i = 0; i < n; ++i) {
      if (needed[i] == 0) continue;
      const Matrix4d local = local_at(sc.nodes[i], rest[i], t);
      const std::ptrdiff_t p = sc.nodes[i].parent;
      world[i] = p < 0 ? local : world[static_cast<std::size_t>(p)] * local;
      if (point_of[i] >= 0) out.world[f * points + static_cast<std::size_t>(point_of[i])] = world[i];
    }
  }

  // Drop containers from the top: no bone, never moves, one child point.
  std::vector<std::uint8_t> keep(points, 1);
  auto parent_point = [&](std::size_t k) -> std::ptrdiff_t {
    const std::ptrdiff_t p = sc.nodes[out.points[k]].parent;
    return p < 0 ? -1 : point_of[static_cast<std::size_t>(p)];
  };
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<std::size_t> tops;
    for (std::size_t k = 0; k < points; ++k) {
      if (keep[k] == 0) continue;
      std::ptrdiff_t p = parent_point(k);
      while (p >= 0 && keep[static_cast<std::size_t>(p)] == 0) p = parent_point(static_cast<std::size_t>(p));
      if (p < 0) tops.push_back(k);
    }
    if (tops.size() != 1) break;
    const std::size_t top = tops.front();
    const Node& node = sc.nodes[out.points[top]];
    std::size_t child_points = 0;
    for (std::size_t c : node.children) child_points += point_of[c] >= 0 ? 1 : 0;
    if (node.bone || child_points != 1) break;
    bool still = true;
    const Vector3d first = out.world[top].block<3, 1>(0, 3);
    for (std::size_t f = 1; f < out.frames && still; ++f) {
      still = (out.world[f * points + top].block<3, 1>(0, 3) - first).cwiseAbs().maxCoeff() == 0.0;
    }
    if (!still) break;
    keep[top] = 0;
    out.dropped.push_back(node.name);
    changed = true;
  }
  if (!out.dropped.empty()) {
    std::vector<std::size_t> kept_points;
    std::vector<Matrix4d> kept_world;
    for (std::size_t k = 0; k < points; ++k) {
      if (keep[k] != 0) kept_points.push_back(out.points[k]);
    }
    kept_world.reserve(out.frames * kept_points.size());
    for (std::size_t f = 0; f < out.frames; ++f) {
      for (std::size_t k = 0; k < points; ++k) {
        if (keep[k] != 0) kept_world.push_back(out.world[f * points + k]);
      }
    }
    for (std::size_t k = 0; k < points; ++k) {
      if (keep[k] == 0) point_of[out.points[k]] = -1;
    }
    std::size_t next = 0;
    for (std::size_t i : kept_points) point_of[i] = static_cast<std::ptrdiff_t>(next++);
    out.points = std::move(kept_points);
    out.world = std::move(kept_world);
  }

  // Parents, leaves, names.
  std::unordered_set<std::string> used;
  std::unordered_map<std::string, std::size_t> next_suffix;
  for (std::size_t k = 0; k < out.points.size(); ++k) {
    const Node& node = sc.nodes[out.points[k]];
    std::ptrdiff_t p = node.parent;
    while (p >= 0 && point_of[static_cast<std::size_t>(p)] < 0) p = sc.nodes[static_cast<std::size_t>(p)].parent;
    out.parent.push_back(p < 0 ? -1 : point_of[static_cast<std::size_t>(p)]);
    bool leaf = true;
    for (std::size_t c : node.children) leaf = leaf && point_of[c] < 0;
    out.end_site.push_back(leaf && node.channel == nullptr && !node.bone ? 1 : 0);
    std::string name = node.name.empty() ? "node " + std::to_string(out.points[k] + 1) : node.name;
    if (used.contains(name)) {
      std::size_t& s = next_suffix.try_emplace(name, 2).first->second;
      std::string candidate;
      do {
        candidate = name + "_" + std::to_string(s++);
      } while (used.contains(candidate));
      name = candidate;
    }
    used.insert(name);
    out.names.push_back(std::move(name));
  }
  return out;
}

// The rotation that turns the file's up axis onto +y (identity for y).
Matrix3d up_to_y(motion::UpAxis up) {
  Matrix3d r = Matrix3d::Identity();
  switch (up) {
    case motion::UpAxis::y: break;
    case motion::UpAxis::z: r << 1, 0, 0, 0, 0, 1, 0, -1, 0; break;        // z → y, y → −z
    case motion::UpAxis::x: r << 0, 1, 0, -1, 0, 0, 0, 0, 1; break;        // x → y
    case motion::UpAxis::minus_y: r << 1, 0, 0, 0, -1, 0, 0, 0, -1; break;
    case motion::UpAxis::minus_z: r << 1, 0, 0, 0, 0, -1, 0, 1, 0; break;
    case motion::UpAxis::minus_x: r << 0, -1, 0, 1, 0, 0, 0, 0, 1; break;
  }
  return r;
}

struct Imported {
  std::unique_ptr<Assimp::Importer> importer;
  Scene scene;
};

void configure(Assimp::Importer& imp) {
  // One node per FBX model (no "$AssimpFbx$" pivot helpers); nothing the reader does not use.
  imp.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  imp.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_MATERIALS, false);
  imp.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  imp.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_ALL_MATERIALS, false);
  // Collada nodes by their names (Blender's bone names), not their ids ("Armature_Hips").
  imp.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);
}

Scene checked_scene(const aiScene* s, const Assimp::Importer& imp, const std::string& name, Kind kind) {
  if (s == nullptr) {
    const std::string why = imp.GetErrorString();
    throw InputError(name + ": not a readable " + std::string(format_name(kind)) + " file (assimp " +
                     assimp_version() + ": " + (why.empty() ? std::string("no reason given") : why) + ")");
  }
  return load_scene(s, name, kind);
}

// Whether assimp would take a file for Collada by its content: "<collada" in any case near the
// start (assimp looks at the first 200 bytes; 4 KiB here). `head` is the file's first bytes.
constexpr std::size_t kHeadBytes = 4096;
bool looks_like_collada(std::string_view head) {
  std::string lower(head.substr(0, kHeadBytes));
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower.find("<collada") != std::string::npos;
}

// The value of attribute `key` in an opening tag's text ("" when absent).
std::string_view attribute(std::string_view tag, std::string_view key) {
  for (std::size_t at = tag.find(key); at != std::string_view::npos; at = tag.find(key, at + 1)) {
    const bool starts = at > 0 && std::isspace(static_cast<unsigned char>(tag[at - 1])) != 0;
    std::size_t i = at + key.size();
    if (!starts || i >= tag.size() || tag[i] != '=' || i + 1 >= tag.size()) continue;
    const char quote = tag[i + 1];
    if (quote != '"' && quote != '\'') continue;
    const std::size_t close = tag.find(quote, i + 2);
    if (close == std::string_view::npos) return {};
    return tag.substr(i + 2, close - i - 2);
  }
  return {};
}

// A whole number of at most 15 digits in an attribute; nullopt otherwise.
std::optional<std::size_t> count_of(std::string_view text) {
  if (text.empty() || text.size() > 15 || text.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  std::size_t n = 0;
  for (char c : text) n = n * 10 + static_cast<std::size_t>(c - '0');
  return n;
}

// assimp 5.2's Collada reader trusts a document's numeric arrays: it does not return from an array
// holding a character that is no part of a number (fuzz/animation_fuzz.cpp found "147`128" in a
// <p>: the parser stops advancing), and it asserts (an abort) when an accessor reaches past the
// values its array holds (a <float_array count="2"> of three values under an accessor of three).
// Before a Collada document reaches it, keypose checks: the tokens of <p>, <vcount>, <v>, <h>,
// <int_array> (whole numbers) and <float_array> (decimals with a point or a comma, nan, inf); that
// an array's count attribute is the number of its values; and that each <accessor>'s
// offset + count × stride stays within the array it names. The error names the byte.
void guard_collada(std::string_view text, const std::string& name) {
  static constexpr std::array<std::pair<std::string_view, bool>, 6> kArrays = {{
      {"p", false}, {"vcount", false}, {"v", false}, {"h", false}, {"int_array", false}, {"float_array", true}}};
  auto fail = [&](std::size_t at, const std::string& what) {
    throw InputError(name + ": byte " + std::to_string(at) + ": " + what +
                     " (assimp's Collada reader cannot be trusted with it)");
  };
  std::unordered_map<std::string, std::size_t> values_of;  // array id → its values
  struct Accessor {
    std::size_t at, count, stride, offset;
    std::string source;
  };
  std::vector<Accessor> accessors;
  for (std::size_t at = text.find('<'); at != std::string_view::npos; at = text.find('<', at + 1)) {
    std::size_t end = at + 1;
    while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) != 0 || text[end] == '_')) ++end;
    const std::string_view tag = text.substr(at + 1, end - at - 1);
    if (end >= text.size()) break;
    const char after = text[end];
    if (after != '>' && after != '/' && std::isspace(static_cast<unsigned char>(after)) == 0) continue;
    const std::size_t open_end = text.find('>', end);
    if (open_end == std::string_view::npos) return;  // assimp's XML parser refuses the rest
    const std::string_view opening = text.substr(end, open_end - end);
    if (tag == "accessor") {
      Accessor acc{at, 0, 1, 0, std::string(attribute(opening, "source"))};
      const auto count = count_of(attribute(opening, "count"));
      const std::string_view stride = attribute(opening, "stride");
      const std::string_view offset = attribute(opening, "offset");
      const auto s_stride = stride.empty() ? std::optional<std::size_t>(1) : count_of(stride);
      const auto s_offset = offset.empty() ? std::optional<std::size_t>(0) : count_of(offset);
      if (!count || !s_stride || !s_offset) fail(at, "an <accessor> whose count, stride or offset is no whole number");
      acc.count = *count;
      acc.stride = *s_stride;
      acc.offset = *s_offset;
      accessors.push_back(std::move(acc));
      continue;
    }
    const auto it = std::find_if(kArrays.begin(), kArrays.end(), [&](const auto& a) { return a.first == tag; });
    if (it == kArrays.end()) continue;
    const bool empty = text[open_end - 1] == '/';  // <p/>
    const std::size_t close = empty ? open_end : text.find('<', open_end + 1);
    const std::size_t stop = close == std::string_view::npos ? text.size() : close;
    std::size_t tokens = 0;
    for (std::size_t i = open_end + 1; i < stop;) {
      while (i < stop && std::isspace(static_cast<unsigned char>(text[i])) != 0) ++i;
      std::size_t j = i;
      while (j < stop && std::isspace(static_cast<unsigned char>(text[j])) == 0) ++j;
      if (j == i) break;
      std::string token(text.substr(i, j - i));
      for (char& c : token) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      bool ok = true;
      if (it->second) {
        const std::string_view bare = token.front() == '-' || token.front() == '+' ? std::string_view(token).substr(1)
                                                                                     : std::string_view(token);
        ok = bare == "nan" || bare == "inf" || bare == "infinity" ||
             (!bare.empty() && bare.find_first_not_of("0123456789.,e+-") == std::string_view::npos &&
              bare.find_first_of("0123456789") != std::string_view::npos);
      } else {
        ok = token.find_first_not_of("0123456789+-") == std::string::npos &&
             token.find_first_of("0123456789") != std::string::npos;
      }
      if (!ok) {
        fail(i, "<" + std::string(tag) + "> holds \"" + std::string(text.substr(i, std::min<std::size_t>(j - i, 20))) +
                    "\", not a number");
      }
      ++tokens;
      i = j;
    }
    if (tag == "int_array" || tag == "float_array") {
      const std::string_view stated = attribute(opening, "count");
      if (!stated.empty()) {
        const auto n = count_of(stated);
        if (!n || *n != tokens) {
          fail(at, "<" + std::string(tag) + " count=\"" + std::string(stated.substr(0, 20)) + "\"> holds " +
                       std::to_string(tokens) + " values");
        }
      }
      const std::string_view id = attribute(opening, "id");
      if (!id.empty()) values_of[std::string(id)] = tokens;
    }
    at = stop - 1;  // the search goes on from the array's end
  }
  for (const Accessor& acc : accessors) {
    if (acc.source.size() < 2 || acc.source.front() != '#') continue;
    const auto found = values_of.find(acc.source.substr(1));
    if (found == values_of.end()) continue;
    const std::size_t values = found->second;
    const bool fits = acc.stride > 0 && acc.count <= values / acc.stride && acc.offset <= values - acc.count * acc.stride;
    if (!fits && acc.count > 0) {
      fail(acc.at, "an <accessor> of " + std::to_string(acc.count) + " × " + std::to_string(acc.stride) +
                       " values from offset " + std::to_string(acc.offset) + " reaches past the " +
                       std::to_string(values) + " of \"" + acc.source.substr(1) + "\"");
    }
  }
}

Imported import_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": no such file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path + ": cannot read its size (" + ec.message() + ")");
  if (size > kMaxFileBytes) {
    throw InputError(path + ": " + std::to_string(size) + " bytes, over the reader's limit of " +
                     std::to_string(kMaxFileBytes) + " bytes");
  }
  if (size == 0) throw InputError(path + ": the file is empty");
  const std::string ext = lower_extension(path);
  const Kind kind = kind_of(ext == "glb" || ext == "gltf" ? "gltf" : ext);
  {
    // What assimp must not see (guard_collada): a Collada document by its extension or, whatever
    // the extension, by its content, as assimp goes by content too. Other files are read once, by
    // assimp.
    std::ifstream in(path, std::ios::binary);
    std::string head(static_cast<std::size_t>(std::min<std::uintmax_t>(size, kHeadBytes)), '\0');
    if (!in.read(head.data(), static_cast<std::streamsize>(head.size()))) throw InputError(path + ": cannot be read");
    if (ext == "dae" || looks_like_collada(head)) {
      std::string bytes(static_cast<std::size_t>(size), '\0');
      in.seekg(0);
      if (!in.read(bytes.data(), static_cast<std::streamsize>(size))) throw InputError(path + ": cannot be read");
      guard_collada(bytes, path);
    }
  }
  Imported out;
  out.importer = std::make_unique<Assimp::Importer>();
  configure(*out.importer);
  const aiScene* s = nullptr;
  try {
    s = out.importer->ReadFile(path, aiProcess_ValidateDataStructure);
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable " + std::string(format_name(kind)) + " file (assimp: " + e.what() + ")");
  }
  out.scene = checked_scene(s, *out.importer, path, kind);
  return out;
}

motion::RawMotion to_raw(Scene& sc, const Sampled& smp, const std::string& source) {
  motion::RawMotion raw;
  raw.source = source;
  raw.format = format_name(sc.kind);
  raw.rate_hz = smp.rate_hz;
  raw.time_base.rule = smp.rule;
  raw.time_base.nominal_rate_hz = smp.rate_hz;
  raw.frames = smp.frames;
  raw.first_time_s = smp.first_time_s;
  raw.names = smp.names;
  const std::size_t points = smp.points.size();
  raw.positions.resize(smp.frames * points * 3);
  for (std::size_t i = 0; i < smp.frames * points; ++i) {
    for (int k = 0; k < 3; ++k) raw.positions[i * 3 + static_cast<std::size_t>(k)] = smp.world[i](k, 3) * sc.metres_per_unit;
  }
  raw.unit = motion::LengthUnit::metre;
  raw.unit_stated = sc.unit_stated;
  raw.up_axis = sc.up;
  raw.up_axis_stated = true;
  for (std::size_t k = 0; k < points; ++k) {
    if (smp.parent[k] >= 0) {
      const auto p = static_cast<std::size_t>(smp.parent[k]);
      raw.bones.push_back(motion::Bone{motion::BoneEnd{p, p}, motion::BoneEnd{k, k}});
    }
  }
  const detail::Landmarks marks = detail::skeleton_landmarks(raw.names, smp.end_site, raw.positions, smp.frames);
  raw.centre_points = {marks.centre};
  raw.heading_pair = marks.heading_pair;
  raw.facts = std::move(sc.facts);
  std::size_t ends = 0;
  for (auto e : smp.end_site) ends += e;
  std::size_t tops = 0;
  for (auto p : smp.parent) tops += p < 0 ? 1 : 0;
  raw.facts.emplace_back("joints", std::to_string(points - ends));
  raw.facts.emplace_back("end_sites", std::to_string(ends));
  raw.facts.emplace_back("top_joints", std::to_string(tops));
  raw.facts.emplace_back("nodes", std::to_string(sc.nodes.size()));
  if (!smp.dropped.empty()) raw.facts.emplace_back("dropped_containers", list_names(smp.dropped, 10));
  raw.facts.emplace_back("centre", raw.names[marks.centre]);
  if (marks.heading_pair) {
    raw.facts.emplace_back("heading_pair", raw.names[(*marks.heading_pair)[0]] + ", " + raw.names[(*marks.heading_pair)[1]]);
  }
  if (tops > 1) {
    raw.warnings.push_back(std::to_string(tops) + " separate skeletons (top joints not joined by a common joint): "
                           "read as one body");
  }
  for (auto& w : sc.warnings) raw.warnings.push_back(std::move(w));
  return raw;
}

// ---- BVH ----------------------------------------------------------------------------------------

// Z·X·Y Euler angles (degrees) of a rotation R = Rz(z) · Rx(x) · Ry(y), each the 360°-equivalent
// nearest `previous`.
std::array<double, 3> zxy_degrees(const Matrix3d& r, const std::array<double, 3>& previous) {
  const double sx = std::clamp(r(2, 1), -1.0, 1.0);
  double x = std::asin(sx);
  double z = 0.0;
  double y = 0.0;
  if (std::abs(std::cos(x)) > 1e-10) {
    z = std::atan2(-r(0, 1), r(1, 1));
    y = std::atan2(-r(2, 0), r(2, 2));
  } else {
    z = previous[0] * detail::kRadiansPerDegree;
    // R = Rz(z) Rx(±90°) Ry(y): the (0,0) and (1,0) entries give z ± y.
    const double zy = std::atan2(r(1, 0), r(0, 0));
    y = sx > 0 ? zy - z : z - zy;
  }
  std::array<double, 3> out{z / detail::kRadiansPerDegree, x / detail::kRadiansPerDegree,
                            y / detail::kRadiansPerDegree};
  for (int k = 0; k < 3; ++k) {
    const auto i = static_cast<std::size_t>(k);
    out[i] += 360.0 * std::round((previous[i] - out[i]) / 360.0);
  }
  return out;
}

// An orthonormal, right-handed frame of a transform's linear part (Gram–Schmidt on its columns).
Matrix3d frame_of(const Matrix4d& m) {
  Matrix3d l = m.block<3, 3>(0, 0);
  Eigen::JacobiSVD<Matrix3d> svd(l, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0.0) {
    Matrix3d u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
  }
  return r;
}

std::string bvh_name(const std::string& name) {
  std::string out;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    out += (u <= 0x20 || u == 0x7f || c == '{' || c == '}') ? '_' : c;
  }
  return out.empty() ? "joint" : out;
}

}  // namespace

std::string assimp_version() {
  return std::to_string(aiGetVersionMajor()) + "." + std::to_string(aiGetVersionMinor()) + "." +
         std::to_string(aiGetVersionPatch());
}

std::vector<AnimationTake> list_takes(const std::string& path) { return import_file(path).scene.takes; }

motion::RawMotion read_animation(const std::string& path, const AnimationOptions& options) {
  Imported imp = import_file(path);
  const Sampled smp = sample(imp.scene, options);
  return to_raw(imp.scene, smp, path);
}

BvhDocument animation_to_bvh(const std::string& path, const AnimationOptions& options) {
  Imported imp = import_file(path);
  Scene& sc = imp.scene;
  const Sampled smp = sample(sc, options);
  const std::size_t points = smp.points.size();
  std::size_t tops = 0;
  for (auto p : smp.parent) tops += p < 0 ? 1 : 0;
  if (tops != 1 || smp.parent.front() != -1) {
    throw InputError(path + ": " + std::to_string(tops) +
                     " separate skeletons: a BVH file holds one (convert to .trc, .c3d or .csv for all points)");
  }
  // World frames in metres with y up, then each joint in its parent's frame, centimetres.
  const Matrix3d up = up_to_y(sc.up);
  const double cm = sc.metres_per_unit * 100.0;
  std::vector<Vector3d> pos(smp.frames * points);
  std::vector<Matrix3d> rot(smp.frames * points);
  for (std::size_t i = 0; i < smp.frames * points; ++i) {
    pos[i] = up * smp.world[i].block<3, 1>(0, 3) * cm;
    rot[i] = up * frame_of(smp.world[i]);
  }
  BvhDocument doc;
  doc.source = path;
  doc.frames = smp.frames;
  doc.frame_time_s = 1.0 / smp.rate_hz;
  std::vector<std::uint8_t> moving(points, 0);
  std::vector<std::vector<Vector3d>> local_t(points, std::vector<Vector3d>(smp.frames));
  for (std::size_t k = 0; k < points; ++k) {
    for (std::size_t f = 0; f < smp.frames; ++f) {
      const std::size_t i = f * points + k;
      if (smp.parent[k] < 0) {
        local_t[k][f] = pos[i];
      } else {
        const std::size_t p = f * points + static_cast<std::size_t>(smp.parent[k]);
        local_t[k][f] = rot[p].transpose() * (pos[i] - pos[p]);
      }
      // A translation that changes by less than a micrometre (float keys' rounding) is an OFFSET.
      if ((local_t[k][f] - local_t[k][0]).cwiseAbs().maxCoeff() > kStillCm) {
        moving[k] = 1;
      }
    }
  }
  std::unordered_set<std::string> used;
  for (std::size_t k = 0; k < points; ++k) {
    BvhJoint j;
    j.name = bvh_name(smp.names[k]);
    for (std::size_t s = 2; used.contains(j.name); ++s) j.name = bvh_name(smp.names[k]) + "_" + std::to_string(s);
    used.insert(j.name);
    j.parent = smp.parent[k];
    j.end_site = smp.end_site[k] != 0 && !moving[k] && smp.parent[k] >= 0;
    for (int a = 0; a < 3; ++a) j.offset[static_cast<std::size_t>(a)] = local_t[k][0][a];
    if (!j.end_site) {
      if (smp.parent[k] < 0 || moving[k]) {
        j.channels = {BvhChannel::x_position, BvhChannel::y_position, BvhChannel::z_position};
      }
      j.channels.insert(j.channels.end(), {BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_rotation});
    }
    doc.joints.push_back(std::move(j));
  }
  // An End Site has no name in a BVH file: the reader calls it "<parent>_end". Keep ours when the
  // names agree, else the leaf stays a joint (with rotation channels) so that its name survives.
  for (std::size_t k = 0; k < points; ++k) {
    BvhJoint& j = doc.joints[k];
    if (j.end_site && j.name != doc.joints[static_cast<std::size_t>(j.parent)].name + "_end") {
      j.end_site = false;
      j.channels = {BvhChannel::z_rotation, BvhChannel::x_rotation, BvhChannel::y_rotation};
    }
  }
  std::size_t per_frame = 0;
  for (const auto& j : doc.joints) per_frame += j.channels.size();
  doc.values.reserve(per_frame * smp.frames);
  std::vector<std::array<double, 3>> previous(points, {0.0, 0.0, 0.0});
  for (std::size_t f = 0; f < smp.frames; ++f) {
    for (std::size_t k = 0; k < points; ++k) {
      const BvhJoint& j = doc.joints[k];
      if (j.channels.empty()) continue;
      if (j.channels.size() == 6) {
        for (int a = 0; a < 3; ++a) doc.values.push_back(local_t[k][f][a]);
      }
      const std::size_t i = f * points + k;
      const Matrix3d local = smp.parent[k] < 0 ? rot[i]
                                               : Matrix3d(rot[f * points + static_cast<std::size_t>(smp.parent[k])].transpose() * rot[i]);
      previous[k] = zxy_degrees(local, previous[k]);
      doc.values.insert(doc.values.end(), previous[k].begin(), previous[k].end());
    }
  }
  for (auto& w : sc.warnings) doc.warnings.push_back(std::move(w));
  return doc;
}

namespace detail {

motion::RawMotion read_animation_bytes(std::span<const std::uint8_t> bytes, const std::string& hint,
                                       const std::string& name, const AnimationOptions& options) {
  if (bytes.size() > kMaxFileBytes) throw InputError(name + ": over the reader's size limit");
  if (bytes.empty()) throw InputError(name + ": the file is empty");
  const Kind kind = kind_of(hint == "glb" ? "gltf" : hint);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  if (hint == "dae" || looks_like_collada(text)) guard_collada(text, name);
  Assimp::Importer imp;
  configure(imp);
  const aiScene* s = nullptr;
  try {
    s = imp.ReadFileFromMemory(bytes.data(), bytes.size(), aiProcess_ValidateDataStructure, hint.c_str());
  } catch (const std::exception& e) {
    throw InputError(name + ": not a readable file (assimp: " + e.what() + ")");
  }
  Scene sc = checked_scene(s, imp, name, kind);
  const Sampled smp = sample(sc, options);
  return to_raw(sc, smp, name);
}

}  // namespace detail

}  // namespace keypose::io
