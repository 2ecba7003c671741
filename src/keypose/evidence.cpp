#include "keypose/keypose/evidence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <sstream>

#include "keypose/error.hpp"
#include "keypose/study/stats.hpp"

namespace keypose::keypose {

namespace {

void check_window(double window_s, double centre_s) {
  if (!(std::isfinite(window_s) && window_s > 0.0 && window_s <= 1.0)) {
    std::ostringstream ss;
    ss << "keypose evidence: the window must be in (0, 1] s, got " << window_s;
    throw OptionError(ss.str());
  }
  if (!std::isfinite(centre_s)) {
    throw OptionError("keypose evidence: the window centre must be a finite number of seconds");
  }
}

}  // namespace

Evidence keypose_evidence(const motion::Clip& clip, std::span<const double> beats_s,
                          std::span<const pause::Candidate> candidates, double window_s,
                          double centre_s) {
  check_window(window_s, centre_s);
  Evidence e;
  e.window_s = window_s;
  e.centre_s = centre_s;
  if (clip.frames() == 0) return e;
  std::vector<double> times;
  times.reserve(candidates.size());
  for (const pause::Candidate& c : candidates) {
    if (std::isfinite(c.time_s)) times.push_back(c.time_s);
  }
  std::sort(times.begin(), times.end());
  // Is there a candidate within ±window of t?
  const auto covered = [&](double t) {
    const auto it = std::lower_bound(times.begin(), times.end(), t - window_s);
    return it != times.end() && *it <= t + window_s;
  };

  // Chance: a beat on a random valid frame (its window centred as the beats' are).
  std::size_t valid = 0;
  std::size_t valid_covered = 0;
  for (std::size_t f = 0; f < clip.frames(); ++f) {
    if (!clip.valid(f)) continue;
    ++valid;
    if (covered(clip.time_s(f) + centre_s)) ++valid_covered;
  }
  e.chance_share = valid > 0 ? static_cast<double>(valid_covered) / static_cast<double>(valid) : 0.0;

  const double end_s = clip.last_frame_s();  // the selection's span (beats after it fall on no frame)
  for (double b : beats_s) {
    if (!std::isfinite(b) || b < 0.0 || b > end_s) continue;
    const auto frame =
        std::min(clip.frames() - 1, static_cast<std::size_t>(std::lround(b * clip.rate_hz())));
    if (!clip.valid(frame)) continue;
    ++e.beats;
    if (covered(b + centre_s)) ++e.hits;
  }
  if (e.beats > 0) {
    e.observed_share = static_cast<double>(e.hits) / static_cast<double>(e.beats);
    e.p_value = study::binomial_upper_p(static_cast<std::int64_t>(e.hits),
                                        static_cast<std::int64_t>(e.beats), e.chance_share);
  }
  e.locked = e.p_value < kLockedP && e.observed_share > e.chance_share;
  return e;
}

std::vector<Strength> keypose_strengths(const Result& keyposes, const pause::Result& pauses,
                                        double centre_s) {
  std::vector<Strength> out;
  out.reserve(keyposes.keyposes.size());
  const double window = keyposes.window_s > 0.0 ? keyposes.window_s : 1.0;
  const auto ratio = [](double e, double threshold) {
    return threshold > 0.0 && std::isfinite(e) ? e / threshold : 1.0;
  };
  for (const Keypose& k : keyposes.keyposes) {
    Strength s;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t i : k.candidates) {
      if (i >= pauses.candidates.size()) continue;
      const pause::Candidate& c = pauses.candidates[i];
      double r = 1.0;
      if (static_cast<unsigned>(c.source) & static_cast<unsigned>(pause::Source::global)) {
        r = std::min(r, ratio(c.energy_global_m_s, pauses.threshold_global_m_s));
      }
      if (static_cast<unsigned>(c.source) & static_cast<unsigned>(pause::Source::local)) {
        r = std::min(r, ratio(c.energy_local_m_s, pauses.threshold_local_m_s));
      }
      s.depth = std::max(s.depth, std::clamp(1.0 - r, 0.0, 1.0));
      const double offset = c.time_s - k.beat_s;
      if (std::abs(offset - centre_s) < best_distance) {
        best_distance = std::abs(offset - centre_s);
        s.offset_s = offset;
      }
    }
    if (std::isfinite(best_distance)) s.closeness = std::clamp(1.0 - best_distance / window, 0.0, 1.0);
    s.strength = s.depth * s.closeness;
    out.push_back(s);
  }
  return out;
}

}  // namespace keypose::keypose
