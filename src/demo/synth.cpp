#include "keypose/demo/synth.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <system_error>

#include "demo/body_internal.hpp"
#include "demo/choreography_internal.hpp"
#include "demo/music_internal.hpp"
#include "demo/random_internal.hpp"
#include "keypose/audio/decode.hpp"
#include "keypose/error.hpp"
#include "keypose/io/dance_folder.hpp"

namespace keypose::demo {

namespace {

namespace fs = std::filesystem;
using detail::BodyPoints;
using detail::Random;

/// Song time after the last motion frame, so that the music outlasts the dance.
constexpr double kSongTailS = 1.0;
/// The audio stream draws its random numbers from its own generator, seeded apart from the
/// motion's (any odd constant does; this one is 2^64 / φ).
constexpr std::uint64_t kAudioSeedSalt = 0x9E3779B97F4A7C15ULL;

// ---- Sway: slow, small, seeded (what a person standing "still" does) ----------------------------
constexpr double kBreathBendRad = 0.5 * std::numbers::pi / 180.0;  // ±0.5° of spine
constexpr double kSwaySideM = 0.004;                               // ±4 mm side to side
constexpr double kSwayForwardM = 0.003;                            // ±3 mm fore and aft
constexpr double kSwayBobM = 0.002;                                // ±2 mm up and down

struct Sway {
  double breath_hz, breath_phase;
  double side_hz, side_phase;
  double forward_hz, forward_phase;

  explicit Sway(Random& rng)
      : breath_hz(rng.uniform(0.22, 0.30)),
        breath_phase(rng.uniform(0.0, 2.0 * std::numbers::pi)),
        side_hz(rng.uniform(0.30, 0.45)),
        side_phase(rng.uniform(0.0, 2.0 * std::numbers::pi)),
        forward_hz(rng.uniform(0.18, 0.30)),
        forward_phase(rng.uniform(0.0, 2.0 * std::numbers::pi)) {}

  static double wave(double hz, double phase, double t) {
    return std::sin(2.0 * std::numbers::pi * hz * t + phase);
  }
  double breath(double t) const { return wave(breath_hz, breath_phase, t); }
  double side(double t) const { return wave(side_hz, side_phase, t); }
  double forward(double t) const { return wave(forward_hz, forward_phase, t); }
};

void check_range(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream ss;
    ss << name << ": must be in [" << lo << ", " << hi << "], got " << value;
    throw OptionError(ss.str());
  }
}

// Where and how big the figure is: its body scaled about the body centre, its floor turned about
// the vertical and moved.
struct Placement {
  double body_scale = 1.0;
  double turn_rad = 0.0;
  double shift_x_m = 0.0;
  double shift_z_m = 0.0;
};

// The motion, centimetres, frames × points × 3: frame i at song time offset_s + i / rate shows the
// choreography at song time clock(offset_s + i / rate). Sway and noise run on the frame's own time.
template <typename Clock>
std::vector<double> render_motion(const detail::Choreography& choreo, const DemoOptions& options,
                                  std::size_t frames, double offset_s, const Placement& place,
                                  std::uint64_t seed, Clock clock) {
  const double rate = options.motion_rate_hz;
  Random rng(seed);
  const Sway sway(rng);
  constexpr std::size_t kPoints = detail::kBodyPoints;
  const double ct = std::cos(place.turn_rad);
  const double st = std::sin(place.turn_rad);
  std::vector<double> world_cm(frames * kPoints * 3);
  for (std::size_t i = 0; i < frames; ++i) {
    const double t = offset_s + static_cast<double>(i) / rate;  // song time
    detail::BodyState state = choreo.at(clock(t));
    state.pose.torso_bend_rad += kBreathBendRad * sway.breath(t);
    BodyPoints body = detail::body_points(state.pose);
    for (auto& point : body) {
      for (double& x : point) x *= place.body_scale;
    }
    const double height = detail::standing_height_m(body) + kSwayBobM * sway.breath(t);
    const double side = kSwaySideM * sway.side(t);
    const double forward = kSwayForwardM * sway.forward(t);
    const double c = std::cos(state.heading_rad);
    const double s = std::sin(state.heading_rad);
    for (std::size_t j = 0; j < kPoints; ++j) {
      // Body frame (x left, y up, z forward) → world: rotate by the heading about y, then place.
      const double bx = body[j][0] + side;
      const double bz = body[j][2] + forward;
      const double x = c * bx + s * bz + state.x_m;
      const double z = -s * bx + c * bz + state.z_m;
      const std::array<double, 3> w = {ct * x + st * z + place.shift_x_m, body[j][1] + height,
                                       -st * x + ct * z + place.shift_z_m};
      for (std::size_t k = 0; k < 3; ++k) {
        const double noisy_m = w[k] + options.marker_noise_m * rng.gaussian();
        world_cm[(i * kPoints + j) * 3 + k] = 100.0 * noisy_m;
      }
    }
  }
  return world_cm;
}

// The song: the intro, the dance, a tail.
void write_song(const std::string& path, const DemoOptions& options, double offset_s,
                std::size_t frames) {
  const double song_s =
      offset_s + static_cast<double>(frames) / options.motion_rate_hz + kSongTailS;
  detail::SongStyle style;
  style.beats_per_bar = options.beats_per_bar;
  style.eighth_accents = options.eighth_accents;
  style.time_shift_s = options.song_offset_error_s;
  style.time_scale = 1.0 + options.song_drift;
  const std::vector<float> song = detail::render_song(
      options.tempo_bpm, song_s, options.audio_rate_hz, options.seed ^ kAudioSeedSalt, style);
  audio::write_wav(path, song, detail::kSongChannels, options.audio_rate_hz);
}

}  // namespace

void DemoOptions::validate() const {
  check_range("tempo_bpm", tempo_bpm, 60.0, 200.0);
  check_range("duration_s", duration_s, 10.0, 600.0);
  check_range("intro_s", intro_s, 0.0, 30.0);
  if (motion_rate_hz != io::kDanceFolderRateHz) {
    std::ostringstream ss;
    ss << "motion_rate_hz: must be " << io::kDanceFolderRateHz
       << " (the dance-folder format's fixed rate), got " << motion_rate_hz;
    throw OptionError(ss.str());
  }
  check_range("audio_rate_hz", audio_rate_hz, 8000.0, 192000.0);
  if (audio_rate_hz != std::round(audio_rate_hz)) {
    std::ostringstream ss;
    ss << "audio_rate_hz: must be a whole number of hertz in [8000, 192000], got " << audio_rate_hz;
    throw OptionError(ss.str());
  }
  check_range("marker_noise_m", marker_noise_m, 0.0, 0.05);
  if (beats_per_bar != 3 && beats_per_bar != 4) {
    throw OptionError("beats_per_bar: must be 3 or 4, got " + std::to_string(beats_per_bar));
  }
  check_range("song_offset_error_s", song_offset_error_s, -5.0, 5.0);
  check_range("song_drift", song_drift, -0.05, 0.05);
}

Truth write_demo_dance(const std::string& dir, const DemoOptions& options) {
  options.validate();
  const double rate = options.motion_rate_hz;
  const auto frames = static_cast<std::size_t>(std::llround(options.duration_s * rate));
  const long start_position = std::lround(options.intro_s * rate);
  const double offset_s = static_cast<double>(start_position) / rate;  // intro, whole frames
  const double last_frame_s = static_cast<double>(frames - 1) / rate;  // motion time

  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create folder: " + ec.message());

  // ---- Motion -----------------------------------------------------------------------------------
  const detail::Choreography choreo(options.tempo_bpm, offset_s, offset_s + last_frame_s);
  const std::vector<double> world_cm = render_motion(choreo, options, frames, offset_s, Placement{},
                                                     options.seed, [](double t) { return t; });
  io::write_dance_folder(dir, world_cm, frames, start_position,
                         start_position + static_cast<long>(frames));

  write_song((fs::path(dir) / "audio.wav").string(), options, offset_s, frames);

  // ---- Truth ------------------------------------------------------------------------------------
  Truth truth;
  truth.tempo_bpm = options.tempo_bpm;
  truth.audio_offset_s = offset_s;
  truth.beats_per_bar = options.beats_per_bar;
  truth.song_offset_error_s = options.song_offset_error_s;
  truth.song_drift = options.song_drift;
  // Song time of dance time d is shift + scale · d; motion frame 0 is at dance time offset_s, and
  // one second of motion spans `scale` seconds of song.
  truth.true_offset_s = options.song_offset_error_s + (1.0 + options.song_drift) * offset_s;
  truth.true_rate_ratio = 1.0 / (1.0 + options.song_drift);
  const double half = choreo.hold_half_s();
  const auto first = static_cast<long>(std::ceil(offset_s / choreo.beat_period_s()));
  for (long k = first;; ++k) {
    const double m = choreo.beat_time_s(k) - offset_s;  // motion time
    if (m > last_frame_s) break;
    if (m < 0.0) continue;
    truth.beats_s.push_back(m);
    const auto frame = static_cast<std::size_t>(std::llround(m * rate));
    if (choreo.role(k) == detail::BeatRole::hold) {
      // Only holds that lie wholly inside the motion count: a hold cut by either end of the
      // recording cannot be told from the start or end of the take.
      // (The tolerance matches the one that placed the cycle's first hold.)
      constexpr double kEpsilonS = 1e-9;
      if (m - half >= -kEpsilonS && m + half <= last_frame_s + kEpsilonS) {
        truth.keypose_frames.push_back(frame);
        truth.keypose_poses.push_back(choreo.pose_of(k));
      }
    } else if (frame < frames) {
      truth.through_frames.push_back(frame);
    }
  }
  return truth;
}

namespace {

/// The student's noise and sway draw from a generator of their own (another person's).
constexpr std::uint64_t kStudentSeedSalt = 0xD1B54A32D192ED03ULL;
/// The student's floor: turned this much and moved this far from the reference's.
constexpr double kStudentTurnDeg = 35.0;
constexpr double kStudentShiftXM = 1.2;
constexpr double kStudentShiftZM = -0.8;
/// The arms the student gets wrong, by their angle.
constexpr std::array<double, 3> kStudentDeviationDeg = {16.0, 23.0, 30.0};

// The student's clock: piecewise linear through the knots (student song time, choreography song
// time), ascending in both; beyond the ends the end knots' shift.
struct StudentClock {
  std::vector<double> student_s;
  std::vector<double> choreo_s;
  double operator()(double t) const {
    if (student_s.empty()) return t;
    if (t <= student_s.front()) return t - (student_s.front() - choreo_s.front());
    if (t >= student_s.back()) return t - (student_s.back() - choreo_s.back());
    const auto it = std::upper_bound(student_s.begin(), student_s.end(), t);
    const auto k = static_cast<std::size_t>(it - student_s.begin());
    const double w = (t - student_s[k - 1]) / (student_s[k] - student_s[k - 1]);
    return choreo_s[k - 1] + w * (choreo_s[k] - choreo_s[k - 1]);
  }
};

}  // namespace

StudentTruth write_demo_student(const std::string& dir, const DemoOptions& options,
                                const Truth& truth) {
  options.validate();
  const double rate = options.motion_rate_hz;
  const auto frames = static_cast<std::size_t>(std::llround(options.duration_s * rate));
  const long start_position = std::lround(options.intro_s * rate);
  const double offset_s = static_cast<double>(start_position) / rate;
  const double last_frame_s = static_cast<double>(frames - 1) / rate;
  const double period = 60.0 / options.tempo_bpm;

  // The true keyposes' beats (song beat numbers): frame = round((k · period − offset) · rate).
  std::vector<long> beats;
  for (std::size_t f : truth.keypose_frames) {
    beats.push_back(std::lround((static_cast<double>(f) / rate + offset_s) / period));
  }
  const std::size_t n = beats.size();

  StudentTruth st;
  st.body_scale = kStudentBodyScale;
  st.turn_deg = kStudentTurnDeg;
  st.shift_x_m = kStudentShiftXM;
  st.shift_z_m = kStudentShiftZM;
  detail::Variation variation;
  // Two keyposes danced through, three arms off, spread over the dance and never neighbours.
  constexpr std::size_t kMinKeyposes = 6;
  if (n >= kMinKeyposes) {
    st.skipped = {n / 3, (2 * n) / 3};
    const std::array<std::size_t, 3> at = {n / 6, n / 2, (5 * n) / 6};
    const detail::Choreography plain(options.tempo_bpm, offset_s, offset_s + last_frame_s);
    for (std::size_t d = 0; d < at.size(); ++d) {
      const long beat = beats[at[d]];
      detail::Pose p = plain.held_pose(beat);
      const bool left = d % 2 == 0;
      detail::ArmAngles& arm = left ? p.left_arm : p.right_arm;
      const double angle = kStudentDeviationDeg[d] * std::numbers::pi / 180.0;
      // Turned about the shoulder in the arm's own plane, towards the side with room.
      arm.raise_rad += arm.raise_rad > 0.5 * std::numbers::pi ? -angle : angle;
      variation.changed_poses.emplace_back(beat, p);
      st.deviations.push_back({at[d], "arms", left ? "left" : "right", kStudentDeviationDeg[d]});
    }
    for (std::size_t i : st.skipped) variation.skipped_beats.push_back(beats[i]);
  }

  // Each hold moved as a whole by its offset: knots at both ends of every held true keypose.
  const double half = 0.5 * detail::kHoldFraction * period;
  StudentClock clock;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::find(st.skipped.begin(), st.skipped.end(), i) != st.skipped.end()) {
      st.offsets_s.emplace_back(std::nullopt);
      continue;
    }
    // Early and late in turn, up to ±kStudentMaxOffsetS, to the millisecond; neighbours differ by
    // at most 0.9 × kStudentMaxOffsetS.
    const double o =
        std::round(1000.0 * kStudentMaxOffsetS * std::sin(0.9 * static_cast<double>(i) + 0.5)) /
        1000.0;
    st.offsets_s.emplace_back(o);
    const double b = static_cast<double>(beats[i]) * period;
    clock.student_s.insert(clock.student_s.end(), {b - half + o, b + half + o});
    clock.choreo_s.insert(clock.choreo_s.end(), {b - half, b + half});
  }
  for (std::size_t k = 1; k < clock.student_s.size(); ++k) {
    assert(clock.student_s[k] > clock.student_s[k - 1]);  // the clock never runs backwards
  }

  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create folder: " + ec.message());
  const detail::Choreography choreo(options.tempo_bpm, offset_s, offset_s + last_frame_s,
                                    std::move(variation));
  Placement place;
  place.body_scale = st.body_scale;
  place.turn_rad = st.turn_deg * std::numbers::pi / 180.0;
  place.shift_x_m = st.shift_x_m;
  place.shift_z_m = st.shift_z_m;
  const std::vector<double> world_cm = render_motion(choreo, options, frames, offset_s, place,
                                                     options.seed ^ kStudentSeedSalt, clock);
  io::write_dance_folder(dir, world_cm, frames, start_position,
                         start_position + static_cast<long>(frames));
  write_song((fs::path(dir) / "audio.wav").string(), options, offset_s, frames);
  return st;
}

std::string truth_to_json(const Truth& truth, double rate_hz) {
  nlohmann::json times = nlohmann::json::array();
  for (std::size_t f : truth.keypose_frames) times.push_back(static_cast<double>(f) / rate_hz);
  nlohmann::json doc = {
      {"tempo_bpm", truth.tempo_bpm},
      {"beats_s", truth.beats_s},
      {"keyposes", {{"frames", truth.keypose_frames}, {"time_s", std::move(times)}}},
      {"through_frames", truth.through_frames},
      {"audio_offset_s", truth.audio_offset_s},
      {"rate_hz", rate_hz},
      {"beats_per_bar", truth.beats_per_bar},
      {"sync",
       {{"offset_error_s", truth.song_offset_error_s},
        {"drift", truth.song_drift},
        {"offset_s", truth.true_offset_s},
        {"rate_ratio", truth.true_rate_ratio}}},
      {"vocabulary", truth.keypose_poses},
  };
  if (truth.student) {
    const StudentTruth& st = *truth.student;
    nlohmann::json offsets = nlohmann::json::array();
    for (const auto& o : st.offsets_s)
      offsets.push_back(o ? nlohmann::json(*o) : nlohmann::json(nullptr));
    nlohmann::json deviations = nlohmann::json::array();
    for (const auto& d : st.deviations) {
      deviations.push_back(
          {{"keypose", d.keypose}, {"part", d.part}, {"side", d.side}, {"angle_deg", d.angle_deg}});
    }
    doc["student"] = {{"offsets_s", std::move(offsets)},
                      {"skipped", st.skipped},
                      {"deviations", std::move(deviations)},
                      {"body_scale", st.body_scale},
                      {"turn_deg", st.turn_deg},
                      {"shift_m", {st.shift_x_m, 0.0, st.shift_z_m}}};
  }
  return doc.dump(2) + "\n";
}

}  // namespace keypose::demo
