// report_load_data — writes the capture of bench/report_load: a synthetic dance the size of a
// long real session (default 10 minutes, 120 Hz, 60 markers, Vicon-like: C3D, millimetres, z up)
// and a song to match (MP3, else WAV), so that the report of a capture that large can be timed.
//
// Usage: report_load_data OUT_DIR [--minutes M] [--rate-hz R] [--tempo-bpm B] [--seed S]
// Writes OUT_DIR/capture.c3d and OUT_DIR/song.mp3 (or song.wav when libsndfile cannot encode
// MP3), and prints one line: `capture.c3d song.mp3 OFFSET_S` (the song time of motion frame 0,
// for `keypose analyze … --audio-offset-s`).
//
// The dance: a 60-marker figure (Plug-in Gait's markers and thigh, shank and arm clusters) moved by
// forward kinematics through 8 seeded poses, one held on every second beat (a keypose) and moved
// through on the others, travelling round a circle and facing along it; 1 mm marker noise. The
// song: a kick on every beat, a hi-hat on the off-beats and a bass note per bar, after a 2-s intro.
#include <sndfile.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "keypose/io/c3d.hpp"
#include "keypose/motion/clip.hpp"

namespace {

using Vec = std::array<double, 3>;
using Mat = std::array<Vec, 3>;  // rows

Vec add(const Vec& a, const Vec& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec mul(const Mat& m, const Vec& v) {
  return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
          m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
          m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}
Mat mul(const Mat& a, const Mat& b) {
  Mat r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i][j] += a[i][k] * b[k][j];
  return r;
}
Mat rot_x(double a) { return {{{1, 0, 0}, {0, std::cos(a), -std::sin(a)}, {0, std::sin(a), std::cos(a)}}}; }
Mat rot_y(double a) { return {{{std::cos(a), 0, std::sin(a)}, {0, 1, 0}, {-std::sin(a), 0, std::cos(a)}}}; }
Mat rot_z(double a) { return {{{std::cos(a), -std::sin(a), 0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1}}}; }

// Joint angles (radians) of one pose; body frame: y up, z forward, x to the dancer's left.
struct Pose {
  double spine_bend, spine_twist, head_nod;
  std::array<double, 2> shoulder_flex, shoulder_abduct, elbow_flex;  // [left, right]
  std::array<double, 2> hip_flex, hip_abduct, knee_flex;
};

Pose blend(const Pose& a, const Pose& b, double w) {
  auto l = [w](double x, double y) { return x + (y - x) * w; };
  auto l2 = [&](const std::array<double, 2>& x, const std::array<double, 2>& y) {
    return std::array<double, 2>{l(x[0], y[0]), l(x[1], y[1])};
  };
  return {l(a.spine_bend, b.spine_bend),   l(a.spine_twist, b.spine_twist),
          l(a.head_nod, b.head_nod),       l2(a.shoulder_flex, b.shoulder_flex),
          l2(a.shoulder_abduct, b.shoulder_abduct), l2(a.elbow_flex, b.elbow_flex),
          l2(a.hip_flex, b.hip_flex),      l2(a.hip_abduct, b.hip_abduct),
          l2(a.knee_flex, b.knee_flex)};
}

// The 60 markers, each on a segment at an offset (metres) in that segment's frame.
enum Segment { kPelvis, kTorso, kHead, kUpperArmL, kForearmL, kUpperArmR, kForearmR,
               kThighL, kShankL, kThighR, kShankR };
struct Marker { std::string name; Segment segment; Vec offset; };

// Left side markers have x > 0; the right side mirrors them.
const std::vector<Marker>& markers() {
  static const std::vector<Marker> m = [] {
    std::vector<Marker> v = {
        {"LFHD", kHead, {0.06, 0.12, 0.08}},  {"RFHD", kHead, {-0.06, 0.12, 0.08}},
        {"LBHD", kHead, {0.06, 0.12, -0.08}}, {"RBHD", kHead, {-0.06, 0.12, -0.08}},
        {"C7", kTorso, {0, 0.45, -0.07}},     {"T10", kTorso, {0, 0.22, -0.11}},
        {"CLAV", kTorso, {0, 0.42, 0.07}},    {"STRN", kTorso, {0, 0.28, 0.11}},
        {"RBAK", kTorso, {-0.09, 0.33, -0.1}},
        {"LASI", kPelvis, {0.12, 0.02, 0.09}}, {"RASI", kPelvis, {-0.12, 0.02, 0.09}},
        {"LPSI", kPelvis, {0.05, 0.04, -0.1}}, {"RPSI", kPelvis, {-0.05, 0.04, -0.1}},
        {"SACR", kPelvis, {0, 0.03, -0.11}},  {"T4", kTorso, {0, 0.36, -0.1}},
        {"HEAD", kHead, {0, 0.2, 0}}};
    struct Side { const char* name; Segment left, right; Vec offset; };
    const std::vector<Side> sides = {
        {"SHO", kUpperArmL, kUpperArmR, {0.02, 0.03, 0}},   {"UPA", kUpperArmL, kUpperArmR, {0.05, -0.15, 0}},
        {"ELB", kUpperArmL, kUpperArmR, {0.04, -0.3, -0.02}}, {"FRM", kForearmL, kForearmR, {0.04, -0.14, 0}},
        {"WRA", kForearmL, kForearmR, {0.03, -0.26, 0.02}},  {"WRB", kForearmL, kForearmR, {-0.03, -0.26, 0.02}},
        {"FIN", kForearmL, kForearmR, {0, -0.34, 0.02}},     {"THI", kThighL, kThighR, {0.07, -0.2, 0}},
        {"KNE", kThighL, kThighR, {0.06, -0.42, 0}},         {"TIB", kShankL, kShankR, {0.06, -0.2, 0}},
        {"ANK", kShankL, kShankR, {0.05, -0.42, 0}},         {"HEE", kShankL, kShankR, {0, -0.45, -0.06}},
        {"TOE", kShankL, kShankR, {0.02, -0.46, 0.14}},      {"UPA2", kUpperArmL, kUpperArmR, {-0.03, -0.2, 0.04}},
        {"FRM2", kForearmL, kForearmR, {-0.02, -0.1, 0.04}}, {"THI2", kThighL, kThighR, {0.03, -0.12, 0.07}},
        {"THI3", kThighL, kThighR, {0.02, -0.3, -0.07}},     {"TIB2", kShankL, kShankR, {0.02, -0.12, 0.06}},
        {"TIB3", kShankL, kShankR, {0.01, -0.3, -0.05}},     {"KNM", kThighL, kThighR, {-0.05, -0.42, 0}},
        {"MT5", kShankL, kShankR, {0.05, -0.46, 0.1}},       {"MED", kShankL, kShankR, {-0.04, -0.42, 0}},
    };
    for (const Side& s : sides) {
      v.push_back({std::string("L") + s.name, s.left, s.offset});
      v.push_back({std::string("R") + s.name, s.right, {-s.offset[0], s.offset[1], s.offset[2]}});
    }
    if (v.size() != 60) throw std::logic_error("report_load_data: the marker set is not 60 markers");
    return v;
  }();
  return m;
}

// Segment frames (rotation, origin) in the body frame for a pose.
std::array<std::pair<Mat, Vec>, 11> segments(const Pose& p) {
  std::array<std::pair<Mat, Vec>, 11> s{};
  const Mat eye = rot_x(0);
  s[kPelvis] = {eye, {0, 0, 0}};
  const Mat torso = mul(rot_y(p.spine_twist), rot_x(p.spine_bend));
  s[kTorso] = {torso, {0, 0.08, 0}};
  s[kHead] = {mul(torso, rot_x(p.head_nod)), add(s[kTorso].second, mul(torso, Vec{0, 0.52, 0}))};
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const Mat upper = mul(torso, mul(rot_z(sx * p.shoulder_abduct[side]), rot_x(-p.shoulder_flex[side])));
    const Vec shoulder = add(s[kTorso].second, mul(torso, Vec{sx * 0.19, 0.42, 0}));
    const Mat fore = mul(upper, rot_x(-p.elbow_flex[side]));
    s[side == 0 ? kUpperArmL : kUpperArmR] = {upper, shoulder};
    s[side == 0 ? kForearmL : kForearmR] = {fore, add(shoulder, mul(upper, Vec{0, -0.3, 0}))};
    const Mat thigh = mul(rot_z(sx * p.hip_abduct[side]), rot_x(-p.hip_flex[side]));
    const Vec hip{sx * 0.09, -0.06, 0};
    const Mat shank = mul(thigh, rot_x(p.knee_flex[side]));
    s[side == 0 ? kThighL : kThighR] = {thigh, hip};
    s[side == 0 ? kShankL : kShankR] = {shank, add(hip, mul(thigh, Vec{0, -0.42, 0}))};
  }
  return s;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

struct Args {
  std::string out;
  double minutes = 10.0, rate_hz = 120.0, tempo_bpm = 120.0;
  unsigned seed = 7;
};

constexpr double kIntroS = 2.0;        // song before the first motion frame, about (whole beats)
constexpr double kHoldS = 0.12;        // each keypose is held ± this around its beat
constexpr double kPathRadiusM = 1.5;   // the dancer travels round a circle
constexpr double kPathPeriodS = 40.0;  // of moving time per lap
constexpr double kNoiseM = 0.001;      // marker noise, standard deviation

// The song time of motion frame 0: a whole number of beats, so that the keyposes fall on beats.
double intro_s(const Args& a) {
  const double period = 60.0 / a.tempo_bpm;
  return period * std::max(1.0, std::round(kIntroS / period));
}

keypose::motion::RawMotion make_motion(const Args& a) {
  std::mt19937 rng(a.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Pose> poses(8);
  for (Pose& p : poses) {
    p.spine_bend = 0.25 * u(rng);
    p.spine_twist = 0.4 * u(rng);
    p.head_nod = 0.2 * u(rng);
    for (int s = 0; s < 2; ++s) {
      p.shoulder_flex[s] = 0.9 + 0.9 * u(rng);
      p.shoulder_abduct[s] = 0.8 + 0.7 * u(rng);
      p.elbow_flex[s] = 0.8 + 0.7 * u(rng);
      p.hip_flex[s] = 0.25 + 0.3 * u(rng);
      p.hip_abduct[s] = 0.12 + 0.1 * u(rng);
      p.knee_flex[s] = 0.35 + 0.3 * u(rng);
    }
  }
  const double period = 60.0 / a.tempo_bpm;  // beat period; keyposes on every second beat
  const double cycle = 2 * period;           // hold, move (through a beat), hold …
  const auto frames = static_cast<std::size_t>(std::llround(a.minutes * 60.0 * a.rate_hz));
  const auto& ms = markers();
  keypose::motion::RawMotion m;
  m.source = "capture.c3d";
  m.format = "c3d";
  m.rate_hz = a.rate_hz;
  m.frames = frames;
  for (const auto& mk : ms) m.names.emplace_back(mk.name);
  m.unit = keypose::motion::LengthUnit::millimetre;
  m.up_axis = keypose::motion::UpAxis::z;
  m.positions.resize(frames * ms.size() * 3);
  std::normal_distribution<double> noise(0.0, kNoiseM);
  // The first keypose is on the first beat of the motion: beats at song time kIntroS + k·period.
  for (std::size_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / a.rate_hz;
    const double c = t / cycle;
    const auto k = static_cast<std::size_t>(std::floor(c));
    const double in_cycle = (c - std::floor(c)) * cycle;  // 0 = on a keypose beat
    // Held for kHoldS after the beat and before the next keypose's beat; eased in between.
    const double w = smoothstep((in_cycle - kHoldS) / (cycle - 2 * kHoldS));
    const Pose pose = blend(poses[k % poses.size()], poses[(k + 1) % poses.size()], w);
    // The path advances only while moving: k whole moves done, plus w of this one.
    const double moved_s = (static_cast<double>(k) + w) * (cycle - 2 * kHoldS);
    const double phase = 2 * std::numbers::pi * moved_s / kPathPeriodS;
    const Vec root{kPathRadiusM * std::cos(phase), 0.95, kPathRadiusM * std::sin(phase)};
    const Mat heading = rot_y(-phase);  // facing along the circle
    const auto seg = segments(pose);
    for (std::size_t j = 0; j < ms.size(); ++j) {
      const auto& [r, o] = seg[ms[j].segment];
      const Vec body = add(o, mul(r, ms[j].offset));
      const Vec y_up = add(root, mul(heading, body));
      // y up → z up (a proper rotation about x): (x, y, z) → (x, −z, y); metres → mm.
      double* out = &m.positions[(f * ms.size() + j) * 3];
      out[0] = 1000.0 * (y_up[0] + noise(rng));
      out[1] = 1000.0 * -(y_up[2] + noise(rng));
      out[2] = 1000.0 * (y_up[1] + noise(rng));
    }
  }
  return m;
}

// The song, mono 44.1 kHz. Returns the file name written.
std::string write_song(const Args& a, const std::filesystem::path& dir) {
  constexpr int kRate = 44100;
  const double duration_s = intro_s(a) + a.minutes * 60.0 + 2.0;
  const auto n = static_cast<std::size_t>(duration_s * kRate);
  std::vector<float> x(n, 0.0f);
  const double period = 60.0 / a.tempo_bpm;
  auto hit = [&](double at_s, double len_s, auto&& shape) {
    const auto i0 = static_cast<std::size_t>(at_s * kRate);
    const auto len = static_cast<std::size_t>(len_s * kRate);
    for (std::size_t i = 0; i < len && i0 + i < n; ++i) x[i0 + i] += static_cast<float>(shape(static_cast<double>(i) / kRate));
  };
  std::mt19937 rng(a.seed + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int b = 0; b * period < duration_s; ++b) {
    const double t = b * period;  // song time; motion time t − intro_s
    hit(t, 0.25, [](double s) { return 0.6 * std::exp(-s * 18) * std::sin(2 * std::numbers::pi * (50 + 60 * std::exp(-s * 30)) * s); });
    hit(t + period / 2, 0.05, [&](double s) { return 0.15 * std::exp(-s * 80) * u(rng); });
    if (b % 4 == 0) {
      const double f0 = 55.0 * std::pow(2.0, ((b / 4) % 4) * 3 / 12.0);
      hit(t, 4 * period, [=](double s) { return 0.2 * std::exp(-s * 1.2) * std::sin(2 * std::numbers::pi * f0 * s); });
    }
  }
  for (float& v : x) v = std::clamp(v, -1.0f, 1.0f);
  for (const auto& [name, format] :
       {std::pair<const char*, int>{"song.mp3", SF_FORMAT_MPEG | SF_FORMAT_MPEG_LAYER_III},
        std::pair<const char*, int>{"song.wav", SF_FORMAT_WAV | SF_FORMAT_PCM_16}}) {
    SF_INFO info{};
    info.samplerate = kRate;
    info.channels = 1;
    info.format = format;
    const std::string path = (dir / name).string();
    SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
    if (f == nullptr) continue;
    const sf_count_t written = sf_writef_float(f, x.data(), static_cast<sf_count_t>(n));
    sf_close(f);
    if (written == static_cast<sf_count_t>(n)) return name;
    std::filesystem::remove(path);
  }
  throw std::runtime_error("cannot write the song into " + dir.string());
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> double {
      if (i + 1 >= argc) throw std::runtime_error(arg + " needs a value");
      return std::stod(argv[++i]);
    };
    try {
      if (arg == "--minutes") a.minutes = value();
      else if (arg == "--rate-hz") a.rate_hz = value();
      else if (arg == "--tempo-bpm") a.tempo_bpm = value();
      else if (arg == "--seed") a.seed = static_cast<unsigned>(value());
      else if (!arg.empty() && arg[0] != '-' && a.out.empty()) a.out = arg;
      else throw std::runtime_error("unknown argument " + arg);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "report_load_data: %s\n", e.what());
      return 1;
    }
  }
  if (a.out.empty() || a.minutes <= 0 || a.rate_hz <= 0 || a.tempo_bpm <= 0) {
    std::fprintf(stderr, "usage: report_load_data OUT_DIR [--minutes M] [--rate-hz R] [--tempo-bpm B] [--seed S]\n");
    return 1;
  }
  try {
    std::filesystem::create_directories(a.out);
    keypose::io::write_c3d((std::filesystem::path(a.out) / "capture.c3d").string(), make_motion(a));
    const std::string song = write_song(a, a.out);
    std::printf("capture.c3d %s %.6f\n", song.c_str(), intro_s(a));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "report_load_data: %s\n", e.what());
    return 2;
  }
  return 0;
}
