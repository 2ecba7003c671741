#include "keypose/keypose/select.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "keypose/error.hpp"

namespace keypose::keypose {

void Options::validate() const {
  if (!(std::isfinite(window_s) && window_s > 0.0 && window_s <= 1.0)) {
    std::ostringstream ss;
    ss << "window_s: must be in (0, 1] s, got " << window_s;
    throw OptionError(ss.str());
  }
  if (!(std::isfinite(centre_s) && std::abs(centre_s) <= 0.5)) {
    std::ostringstream ss;
    ss << "window centre: must be within ±0.5 s of the beat, got " << centre_s;
    throw OptionError(ss.str());
  }
}

Result select_keyposes(const motion::Clip& clip, const std::vector<double>& beats_s,
                       const std::vector<pause::Candidate>& candidates, const Options& options) {
  options.validate();
  Result r;
  r.window_s = options.window_s;
  if (clip.frames() == 0) return r;
  const double end_s = clip.last_frame_s();
  // Beats and candidates in time order, whatever order they come in (copies; a candidate keeps
  // its index into `candidates`). Candidates without a finite time match no beat.
  std::vector<double> beats;
  beats.reserve(beats_s.size());
  for (double b : beats_s) {
    if (std::isfinite(b)) beats.push_back(b);
  }
  std::sort(beats.begin(), beats.end());
  std::vector<std::size_t> order;
  order.reserve(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (std::isfinite(candidates[c].time_s)) order.push_back(c);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return candidates[a].time_s < candidates[b].time_s;
  });
  // A two-pointer sweep finds each beat's window.
  std::size_t first = 0;
  std::size_t last_frame = static_cast<std::size_t>(-1);
  for (double b : beats) {
    if (b < 0.0 || b > end_s) continue;
    ++r.beats_in_motion;
    const double centre = b + options.centre_s;
    while (first < order.size() && candidates[order[first]].time_s < centre - options.window_s) {
      ++first;
    }
    std::vector<std::size_t> justified;
    for (std::size_t i = first;
         i < order.size() && candidates[order[i]].time_s <= centre + options.window_s; ++i) {
      justified.push_back(order[i]);
    }
    if (justified.empty()) {
      ++r.beats_without_candidate;
      continue;
    }
    const auto frame = std::min(clip.frames() - 1,
                                static_cast<std::size_t>(std::lround(b * clip.rate_hz())));
    if (!clip.valid(frame)) {
      ++r.beats_on_invalid_frames;
      continue;
    }
    if (frame == last_frame) {
      // The keypose keeps its first beat and the candidates within that beat's window (this
      // beat's others lie outside it).
      ++r.beats_sharing_a_frame;
      continue;
    }
    last_frame = frame;
    r.keyposes.push_back(Keypose{frame, clip.time_s(frame), b, std::move(justified)});
  }
  for (Keypose& k : r.keyposes) {
    std::sort(k.candidates.begin(), k.candidates.end());
    k.candidates.erase(std::unique(k.candidates.begin(), k.candidates.end()), k.candidates.end());
  }
  return r;
}

}  // namespace keypose::keypose
