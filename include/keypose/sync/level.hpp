// The beat level from the dance (beyond the paper): when the music allows several metrical
// levels — ×½, ×2, ×⅔, ×3/2 of the tempo the music alone gives — the level the motion supports
// (docs/method.md, "Beat level").
//
// A level's beats are read off the music's beats at fractional beat indices (×2: every half
// beat; ×½: every other beat, from beat 0 or 1; ×3/2: every ⅔ beat; ×⅔: every 1½ beats, from 0,
// ½ or 1). The music allows it when its tempo is inside the tempo range and the onset function's
// periodicity there (the tracker's comb, a(L) + a(2L) + a(3L) + a(4L)) is at least
// kMinMusicSalience of the music level's. Then, in order:
//   1. the pauses: the level (and phase) whose keypose evidence is strongest, if it is strong
//      (p < sync::kStrongP) and kLevelFactor times stronger than the music level's;
//   2. the energy, when the motion's energy locks to no cycle of 1–4 of the music's beats (p ≥
//      kWeakLockP): the first level (simpler ratios first) whose 1–4-beat cycles it locks to
//      (p < sync::kStrongP; its phase: the one whose beats carry the most onset);
//   3. else the music's own level.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/keypose/evidence.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/sync/sync.hpp"

namespace keypose::sync {

enum class LevelMode {
  automatic,  ///< the level the motion supports among those the music allows (default)
  music,      ///< the music's own level (the tracker's)
};
const char* to_string(LevelMode mode) noexcept;
/// Parses "auto" or "music". Throws OptionError.
LevelMode parse_level_mode(std::string_view text);

inline constexpr double kMinMusicSalience = 0.5;
inline constexpr double kLevelFactor = 1000.0;
inline constexpr double kWeakLockP = 0.01;

struct LevelOptions {
  LevelMode mode = LevelMode::automatic;
  double min_bpm = 40.0;   ///< the tempo range a level must lie in (the tracker's)
  double max_bpm = 250.0;
  double keypose_window_s = 0.1;
  void validate() const;
};

/// One metrical level considered.
struct Level {
  std::string name;          ///< "×1", "×2", "×½", "×3/2", "×2/3"
  double factor = 1.0;       ///< its tempo over the music's
  double phase = 0.0;        ///< the music beat index its first beat sits on (0, ½, ⅓, 1 …)
  double tempo_bpm = 0.0;
  double music_salience = 0.0;  ///< comb at its period / comb at the music's period
  double onset_at_beats = 0.0;  ///< mean onset strength at its beats / at the music's beats
  bool allowed = false;
  keypose::Evidence evidence;
  Lock lock;                 ///< the motion energy's strongest lock, at 1–4 of its beats
  std::vector<double> beats_s;  ///< song time
};

struct LevelChoice {
  LevelMode mode = LevelMode::automatic;
  double tempo_music_bpm = 0.0;  ///< the music alone
  double tempo_bpm = 0.0;        ///< chosen
  std::string level = "×1";      ///< the chosen level's name
  std::string basis = "music";   ///< "music", "pauses" or "energy": what decided
  std::string reason;            ///< why, in words
  std::size_t chosen = 0;        ///< index into `levels`
  std::vector<Level> levels;     ///< every level considered, ×1 first
};

/// The levels the music offers: ×1 (the music's beats) first, then every other level and phase
/// with its beats (song time), tempo and music salience, `allowed` set as the header says; not
/// yet assessed against the motion. With LevelMode::music, ×1 only.
std::vector<Level> metrical_levels(const beat::BeatResult& music, const LevelOptions& options);

/// Chooses the beat level among `levels` (metrical_levels of `music`, whose onset function it
/// reads): assesses each allowed one against the motion and decides. `clip` and `pauses` are on
/// the clock that `alignment` maps to song time.
LevelChoice choose_level(const motion::Clip& clip, const pause::Result& pauses,
                         const beat::BeatResult& music, std::vector<Level> levels,
                         const Alignment& alignment, const LevelOptions& options);

}  // namespace keypose::sync
