// The built-in example: a synthetic dance whose ground truth is known, and music to match.
//
// A 23-point figure (the dance-folder layout) dances a repeating choreography of 8 poses, each
// held on a beat, with "through" beats on which the figure keeps moving; it travels along a
// curved path and turns. Marker noise and a slow sway make it realistic. The song is rendered
// with drums (kick, snare, hi-hat) and a pitched part (bass + chords) at a known tempo, with an
// intro before the dance starts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace keypose::demo {

struct DemoOptions {
  double tempo_bpm = 116.0;        ///< tempo of the song; [60, 200]
  double duration_s = 64.0;        ///< length of the motion; [10, 600]
  double intro_s = 2.0;            ///< song time before the motion starts; [0, 30]
  double motion_rate_hz = 25.0;    ///< frame rate (the dance-folder format is 25 Hz); fixed
  double audio_rate_hz = 44100.0;  ///< [8000, 192000]
  double marker_noise_m = 0.004;   ///< standard deviation of per-marker noise; [0, 0.05]
  std::uint64_t seed = 20101;      ///< random seed (noise, sway)
  /// Beats per bar of the song: 4 (default) or 3 (a waltz: kick on 1, snare on 2 and 3). The
  /// choreography's 12-beat cycle fits both.
  int beats_per_bar = 4;
  /// Every eighth note of the song accented alike (kick, snare and hat on each): the music alone
  /// then suggests double time (as in some slow-waltz recordings); the dance keeps the beat.
  bool eighth_accents = false;
  /// The song is written this much late against the dance (s; negative: early) — a sync error
  /// to recover (`--sync auto`). Range [−5, 5].
  double song_offset_error_s = 0.0;
  /// The song's clock runs this much slow against the dance's (its beat period is (1 + drift) ×
  /// the dance's; negative: fast). Range [−0.05, 0.05].
  double song_drift = 0.0;
  void validate() const;
};

/// A pose deviation the student dances on purpose: one arm raised or lowered about its shoulder.
struct StudentDeviation {
  std::size_t keypose = 0;  ///< index into Truth::keypose_frames
  std::string part;         ///< "arms"
  std::string side;         ///< "left" or "right"
  double angle_deg = 0.0;   ///< the whole arm turned this much about the shoulder
};

/// The second performance of the demo's choreography (DIR/student/, docs/compare.md): another
/// body, placed and facing elsewhere on the floor, holding each keypose a known time early or
/// late, two keyposes danced through, three arms off. Everything follows from the options' seed.
struct StudentTruth {
  double body_scale = 1.0;  ///< the student's lengths / the reference's
  double turn_deg = 0.0;    ///< the student's floor turned about the vertical, degrees
  double shift_x_m = 0.0;   ///< … and moved, world x and z, metres
  double shift_z_m = 0.0;
  /// Per true keypose: the student's hold is the reference's moved by this much as a whole, s
  /// (negative: early); unset where skipped.
  std::vector<std::optional<double>> offsets_s;
  std::vector<std::size_t> skipped;  ///< indices of true keyposes danced through
  std::vector<StudentDeviation> deviations;
};

/// The student's body relative to the reference's (0.92: a dancer 8 % smaller).
inline constexpr double kStudentBodyScale = 0.92;
/// The largest timing offset of a student's hold, s. Offsets of neighbouring holds differ by at
/// most 0.9 × this, a third of the shortest transition at the demo's fastest tempo or less, so
/// that the student's clock never runs backwards.
inline constexpr double kStudentMaxOffsetS = 0.12;

/// What the example is known to contain.
struct Truth {
  double tempo_bpm = 0.0;
  std::vector<double> beats_s;            ///< motion time of every beat inside the motion
  std::vector<std::size_t> keypose_frames;  ///< frames where a pose is held on a beat
  std::vector<std::size_t> keypose_poses;   ///< per keypose frame: which of the 8 poses it holds (0 … 7)
  std::vector<std::size_t> through_frames;  ///< beat frames the figure moves through
  double audio_offset_s = 0.0;            ///< song time of motion frame 0, as config.json says
  int beats_per_bar = 4;
  double song_offset_error_s = 0.0;       ///< the sync error written into the song
  double song_drift = 0.0;
  /// The alignment that undoes them: the song time of motion frame 0 and the clock ratio (motion
  /// clock / song clock) a sync estimate should find (sync::Alignment). Without an error, they
  /// are audio_offset_s and 1.
  double true_offset_s = 0.0;
  double true_rate_ratio = 1.0;
  /// The student, when written (write_demo_student).
  std::optional<StudentTruth> student;
};

/// Writes a dance folder (skeletons.json, config.json, audio.wav) into `dir` and returns the
/// truth. `dir` is created if needed.
Truth write_demo_dance(const std::string& dir, const DemoOptions& options = {});

/// Writes the student's dance folder (the same song, the same take interval) into `dir`: a body
/// kStudentBodyScale of the reference's, on a floor turned and moved, each hold shifted as a
/// whole by its offset (only the transitions between holds absorb the differences), two holds
/// danced through and three arms 16°, 23° and 30° off. `truth` is the reference's, from
/// write_demo_dance with the same options. Returns what the student does.
StudentTruth write_demo_student(const std::string& dir, const DemoOptions& options,
                                const Truth& truth);

/// The truth as JSON: {"tempo_bpm", "beats_s", "keyposes": {"frames": [...], "time_s": [...]},
/// "through_frames", "audio_offset_s", "rate_hz", "beats_per_bar", "sync": {"offset_error_s",
/// "drift", "offset_s", "rate_ratio"}, "vocabulary": [the pose 0 … 7 of each true keypose]}, and
/// when the student was written "student": {"offsets_s" (null where skipped), "skipped",
/// "deviations": [{"keypose", "part", "side", "angle_deg"}], "body_scale", "turn_deg", "shift_m"}.
std::string truth_to_json(const Truth& truth, double rate_hz);

}  // namespace keypose::demo
