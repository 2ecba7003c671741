// The demo's song: a 4/4 groove rendered sample by sample, so that every beat sits exactly where
// the truth says (beat k at song time k · 60 / tempo, to the nearest sample).
//
//   bar 0 (count-in): kick on beats 1 and 3, a click on every beat (accented on beat 1)
//   bars ≥ 1:         kick on beats 1 and 3, snare on 2 and 4, closed hi-hat on every eighth note
//                     (on-beats louder, with a seeded ±12 % velocity variation); a bass line on
//                     every beat and a sustained chord per bar (Am – F – C – G), both built from
//                     harmonics with soft attacks
//   the end:          a 0.6 s fade-out
//
// The first kick starts at song time 0. The mix is peak-normalised to kSongPeakDbfs.
#pragma once

#include <cstdint>
#include <vector>

namespace keypose::demo::detail {

inline constexpr int kSongChannels = 2;
inline constexpr int kBeatsPerBar = 4;
inline constexpr int kCountInBars = 1;
/// Peak level of the rendered song, dB relative to full scale.
inline constexpr double kSongPeakDbfs = -1.0;

/// Interleaved stereo samples in [−1, 1], ceil(duration_s · rate_hz) frames.
/// How the song is played and on which clock.
struct SongStyle {
  int beats_per_bar = kBeatsPerBar;  ///< 3 (a waltz: kick on 1, snare on 2 and 3) or 4
  /// Every eighth note accented alike (kick, snare and hat on each): the music alone then
  /// suggests double time, as some waltz recordings do.
  bool eighth_accents = false;
  /// Song time of every event = time_shift_s + time_scale · (its time on the dance's clock): a
  /// song that is late by time_shift_s and whose clock runs time_scale times slower.
  double time_shift_s = 0.0;
  double time_scale = 1.0;
};

/// Renders `duration_s` seconds (on the dance's clock; the song lasts time_shift_s + time_scale ·
/// duration_s) of stereo music at `tempo_bpm`.
std::vector<float> render_song(double tempo_bpm, double duration_s, double rate_hz,
                               std::uint64_t seed, const SongStyle& style = {});

}  // namespace keypose::demo::detail
