#include "keypose/sync/level.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "keypose/error.hpp"
#include "beat/comb_internal.hpp"
#include "sync/lock_internal.hpp"

namespace keypose::sync {

namespace {

using detail::p_text;

/// Onset strength at a beat: the largest value within ± this many onset values.
constexpr std::size_t kOnsetReach = 2;
/// Fewer music beats than this: no other level is offered.
constexpr std::size_t kMinBeats = 8;

struct Candidate {
  const char* name;
  double factor;   // tempo factor
  double step;     // music beats between its beats
  std::vector<double> phases;
};

// ×1 first; then in the order ties are settled (the simpler ratios first).
const std::vector<Candidate>& candidates() {
  static const std::vector<Candidate> list = {
      {"×1", 1.0, 1.0, {0.0}},
      {"×½", 0.5, 2.0, {0.0, 1.0}},
      {"×2", 2.0, 0.5, {0.0}},
      {"×2/3", 2.0 / 3.0, 1.5, {0.0, 0.5, 1.0}},
      {"×3/2", 1.5, 2.0 / 3.0, {0.0, 1.0}},
  };
  return list;
}

/// Mean over `beats` (song time) of the largest onset value within ±kOnsetReach values.
double onset_at(const beat::BeatResult& music, std::span<const double> beats) {
  const auto& d = music.onset;
  if (d.empty() || !(music.onset_rate_hz > 0.0) || beats.empty()) return 0.0;
  double s = 0.0;
  std::size_t n = 0;
  for (double b : beats) {
    const double x = (b - music.onset_start_s) * music.onset_rate_hz;
    if (!(x >= 0.0) || x > static_cast<double>(d.size() - 1)) continue;
    const auto c = static_cast<std::size_t>(std::lround(x));
    const std::size_t lo = c >= kOnsetReach ? c - kOnsetReach : 0;
    const std::size_t hi = std::min(d.size() - 1, c + kOnsetReach);
    float best = 0.0f;
    for (std::size_t i = lo; i <= hi; ++i) best = std::max(best, d[i]);
    s += static_cast<double>(best);
    ++n;
  }
  return n > 0 ? s / static_cast<double>(n) : 0.0;
}


std::string bpm_text(double bpm) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(1);
  ss << bpm << " BPM";
  return ss.str();
}

std::string percent(double x) {
  std::ostringstream ss;
  ss.setf(std::ios::fixed);
  ss.precision(0);
  ss << 100.0 * x << " %";
  return ss.str();
}

}  // namespace

const char* to_string(LevelMode mode) noexcept {
  switch (mode) {
    case LevelMode::automatic: return "auto";
    case LevelMode::music: return "music";
  }
  return "?";
}

LevelMode parse_level_mode(std::string_view text) {
  if (text == "auto") return LevelMode::automatic;
  if (text == "music") return LevelMode::music;
  throw OptionError("--beat-level: expected auto or music, got \"" + std::string(text) + "\"");
}

void LevelOptions::validate() const {
  if (!(min_bpm > 0.0 && max_bpm > min_bpm && std::isfinite(max_bpm))) {
    throw OptionError("beat level: the tempo range must satisfy 0 < min_bpm < max_bpm");
  }
  if (!(std::isfinite(keypose_window_s) && keypose_window_s > 0.0 && keypose_window_s <= 1.0)) {
    throw OptionError("beat level: keypose_window_s must be in (0, 1] s");
  }
}

std::vector<Level> metrical_levels(const beat::BeatResult& music, const LevelOptions& options) {
  options.validate();
  std::vector<Level> levels;
  const std::vector<double>& beats = music.beats_s;
  Level base;
  base.name = "×1";
  base.tempo_bpm = music.tempo_bpm;
  base.music_salience = 1.0;
  base.onset_at_beats = 1.0;
  base.allowed = true;
  base.beats_s = beats;
  levels.push_back(std::move(base));
  if (options.mode == LevelMode::music || beats.size() < kMinBeats || !(music.tempo_bpm > 0.0) ||
      !(music.onset_rate_hz > 0.0)) {
    return levels;
  }
  const detail::Grid grid(beats);
  const double period_values = 60.0 / music.tempo_bpm * music.onset_rate_hz;
  std::vector<double> lags = {period_values};
  for (const Candidate& c : candidates()) lags.push_back(period_values / c.factor);
  const std::vector<double> combs = beat::detail::comb_scores(music.onset, lags);
  const double music_comb = combs[0];
  std::size_t next_comb = 1;
  const double music_onset = onset_at(music, beats);
  const double last = static_cast<double>(beats.size() - 1);
  for (const Candidate& c : candidates()) {
    const double comb = combs[next_comb++];
    if (c.factor == 1.0) continue;
    const double tempo = music.tempo_bpm * c.factor;
    const double salience = music_comb > 0.0 ? comb / music_comb : 0.0;
    const bool in_range = tempo >= options.min_bpm && tempo <= options.max_bpm;
    for (double phase : c.phases) {
      Level l;
      l.name = c.name;
      l.factor = c.factor;
      l.phase = phase;
      l.music_salience = salience;
      for (double u = phase; u <= last + 1e-9; u += c.step) l.beats_s.push_back(grid.time_of(u));
      std::vector<double> ibi;
      for (std::size_t i = 1; i < l.beats_s.size(); ++i) ibi.push_back(l.beats_s[i] - l.beats_s[i - 1]);
      std::sort(ibi.begin(), ibi.end());
      l.tempo_bpm = ibi.empty() ? tempo : 60.0 / ibi[ibi.size() / 2];
      l.onset_at_beats = music_onset > 0.0 ? onset_at(music, l.beats_s) / music_onset : 0.0;
      l.allowed = in_range && salience >= kMinMusicSalience && l.beats_s.size() >= 4;
      levels.push_back(std::move(l));
    }
  }
  return levels;
}

LevelChoice choose_level(const motion::Clip& clip, const pause::Result& pauses,
                         const beat::BeatResult& music, std::vector<Level> levels,
                         const Alignment& alignment, const LevelOptions& options) {
  options.validate();
  LevelChoice out;
  out.mode = options.mode;
  out.tempo_music_bpm = music.tempo_bpm;
  out.tempo_bpm = music.tempo_bpm;
  out.levels = std::move(levels);
  if (out.levels.empty()) throw OptionError("choose_level: no levels (metrical_levels gives ×1 at least)");
  const MotionSignal signal = motion_signal(clip, pauses);
  for (Level& l : out.levels) {
    if (!l.allowed) continue;
    std::vector<double> m;
    m.reserve(l.beats_s.size());
    for (double b : l.beats_s) m.push_back(alignment.motion_time_s(b));
    l.evidence = keypose::keypose_evidence(clip, m, pauses.candidates, options.keypose_window_s);
    const detail::Grid g(l.beats_s);
    const auto locks = detail::energy_locks(signal, g, alignment);
    for (std::size_t k = 0; k < locks.size(); ++k) {
      if (k == 0 || locks[k].p_value < l.lock.p_value) l.lock = locks[k];
    }
  }
  if (out.levels.size() == 1) {
    out.reason = options.mode == LevelMode::music ? "the music's level, as asked (--beat-level music)"
                                                  : "the music's level (the music offers no other)";
    return out;
  }

  const Level& base = out.levels[0];
  // 1. The pauses.
  std::size_t best = 0;
  for (std::size_t i = 1; i < out.levels.size(); ++i) {
    const Level& l = out.levels[i];
    if (l.allowed && l.evidence.locked && l.evidence.p_value < out.levels[best].evidence.p_value) best = i;
  }
  if (best != 0 && out.levels[best].evidence.p_value < kStrongP &&
      out.levels[best].evidence.p_value * kLevelFactor <= base.evidence.p_value) {
    const Level& l = out.levels[best];
    out.chosen = best;
    out.basis = "pauses";
    out.reason = "the pauses follow the " + bpm_text(l.tempo_bpm) + " beat (" + l.name + "): " +
                 percent(l.evidence.observed_share) + " of its beats have one (chance " +
                 percent(l.evidence.chance_share) + ", p " + p_text(l.evidence.p_value) +
                 ") against " + percent(base.evidence.observed_share) + " of the music's " +
                 bpm_text(base.tempo_bpm) + " beats (p " + p_text(base.evidence.p_value) + ")";
  } else {
    // 2. The energy, when no cycle of 1–4 of the music's beats explains the motion's periodicity
    // (a perfectly periodic motion locks to every divisor of its period, so a level is not
    // chosen over the music's for locking more often, only for locking where the music's does
    // not): the first level, simpler ratios first, whose 1–4-beat cycles the motion locks to (a
    // later level must be ten times stronger); among its phases, the one whose beats carry the
    // most onset (the lock does not see phase).
    best = 0;
    if (base.lock.p_value >= kWeakLockP) {
      for (std::size_t i = 1; i < out.levels.size(); ++i) {
        const Level& l = out.levels[i];
        if (!l.allowed || !(l.lock.p_value < kStrongP)) continue;
        const Level& b = out.levels[best];
        const bool better = best == 0 || (b.name == l.name ? l.onset_at_beats > b.onset_at_beats
                                                           : l.lock.p_value * 10.0 < b.lock.p_value);
        if (better) best = i;
      }
    }
    if (best != 0) {
      const Level& l = out.levels[best];
      out.chosen = best;
      out.basis = "energy";
      std::ostringstream ss;
      ss.precision(2);
      ss << "the motion repeats every " << l.lock.beats_per_cycle << " beat"
         << (l.lock.beats_per_cycle == 1 ? "" : "s") << " of " << bpm_text(l.tempo_bpm) << " ("
         << l.name << "; lock " << l.lock.lock << ", p " << p_text(l.lock.p_value)
         << "), and no cycle of 1–4 of the music's " << bpm_text(base.tempo_bpm)
         << " beats (best lock " << base.lock.lock << ", p " << p_text(base.lock.p_value) << ")";
      out.reason = ss.str();
    } else {
      out.reason = "the music's level: no other level the music allows fits the motion clearly better";
    }
  }
  out.level = out.levels[out.chosen].name;
  out.tempo_bpm = out.levels[out.chosen].tempo_bpm;
  return out;
}

}  // namespace keypose::sync
