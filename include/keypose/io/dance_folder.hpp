// Reader (and writer) of the "Dance with Melody" folder format (Tang, Jia, Mao, ACM MM 2018):
//
//   DIR/skeletons.json  {"length":N, "center":[[x,y,z]×N], "skeletons":[[[x,y,z]×23]×N]}
//                       centimetres, nominally 25 frames per second, y up; skeletons relative to center
//   DIR/config.json     {"start_position":S, "end_position":E}: the take covers the song from
//                       S/25 s to E/25 s; its N frames spread over that span (DanceClock::span:
//                       frame i plays at S/25 + i·(E−S)/(25·N) s), measured to line up the
//                       dancers' bar with the music's (docs/formats.md, "Time base")
//   DIR/audio.*         the song (mp3 in the dataset; wav, flac and ogg are also looked for)
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/motion/clip.hpp"

namespace keypose::io {

/// Frame rate of the format (not stored in its files): its nominal rate.
inline constexpr double kDanceFolderRateHz = 25.0;

/// How a dance folder's frames are timed against its song.
enum class DanceClock {
  /// The N frames spread over the song interval [S/25, E/25) that config.json names: rate
  /// 25 · N / (E − S) (default). The dataset's takes hold 0.1–2.2 % fewer frames than E − S,
  /// and read at 25 Hz their dancers' bar runs ≈ 1 % fast against the music's.
  span,
  /// Frame i at (S + i) / 25 s, exactly 25 Hz (the format's nominal rate, for comparison).
  nominal,
};
const char* to_string(DanceClock clock) noexcept;
/// Parses "span" or "nominal". Throws OptionError.
DanceClock parse_dance_clock(std::string_view text);

/// A span whose rate 25 · N / (E − S) is further than this from 25 Hz (relative) is not taken
/// for the take's clock: config.json and skeletons.json disagree (the nominal rate is used, with
/// a warning). The dataset's takes lie within 2.2 %.
inline constexpr double kDanceSpanMaxDeviation = 0.1;
/// Points per frame in the format.
inline constexpr std::size_t kDanceFolderPoints = 23;

/// Names of the 23 points (layout inferred from the dataset's drawing code, see docs/formats.md).
const std::array<const char*, kDanceFolderPoints>& dance_folder_point_names();
/// The bones the dataset draws (some ends are midpoints of two points).
std::vector<motion::Bone> dance_folder_bones();
/// Left and right waist points: the body centre is their midpoint, the heading their direction.
inline constexpr std::size_t kDanceLeftWaist = 7;
inline constexpr std::size_t kDanceRightWaist = 16;

/// True when `dir` looks like a dance folder (holds skeletons.json).
bool is_dance_folder(const std::string& dir);

/// The song of a dance folder: DIR/audio.mp3, .wav, .flac or .ogg, the first that exists; "" when
/// `dir` holds none (or is not a folder).
std::string dance_folder_song(const std::string& dir);

/// Reads a dance folder. World position of point j at frame i = skeletons[i][j] + center[i].
/// Returns positions in centimetres (as stored); prepare() converts. Frames where the center
/// stream or the skeleton stream repeat bit for bit are flagged in `reader_frozen`.
/// Throws InputError naming the file and the JSON location of the first problem.
/// `clock` times the frames (the span rule by default); `time_base` records what was used.
motion::RawMotion read_dance_folder(const std::string& dir, DanceClock clock = DanceClock::span);

/// Writes a dance folder (skeletons.json + config.json) from world positions in centimetres,
/// frames × 23 × 3, with centre[i] = midpoint of the waist points. Used by the demo and tests.
void write_dance_folder(const std::string& dir, const std::vector<double>& world_cm,
                        std::size_t frames, long start_position, long end_position);

}  // namespace keypose::io
