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
}

Result select_keyposes(const motion::Clip& clip, const std::vector<double>& beats_s,
                       const std::vector<pause::Candidate>& candidates, const Options& options) {
  options.validate();
  Result r;
  r.window_s = options.window_s;
  if (clip.frames() == 0) return r;
  const double end_s = clip.last_frame_s();
  // Candidates are sorted by frame; a two-pointer sweep finds each beat's window.
  std::size_t first = 0;
  std::size_t last_frame = static_cast<std::size_t>(-1);
  for (double b : beats_s) {
    if (!std::isfinite(b) || b < 0.0 || b > end_s) continue;
    ++r.beats_in_motion;
    while (first < candidates.size() && candidates[first].time_s < b - options.window_s) ++first;
    std::vector<std::size_t> justified;
    for (std::size_t c = first; c < candidates.size() && candidates[c].time_s <= b + options.window_s;
         ++c) {
      justified.push_back(c);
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
      ++r.beats_sharing_a_frame;
      r.keyposes.back().candidates.insert(r.keyposes.back().candidates.end(), justified.begin(),
                                          justified.end());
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
