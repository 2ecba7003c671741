#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "report/track_internal.hpp"

namespace keypose::report::detail {

EncodedTrack encode_track(std::size_t frames, std::size_t step, std::size_t drawn,
                          const std::function<void(std::size_t, std::vector<double>&)>& drawn_points) {
  const std::size_t shown = (frames + step - 1) / step;
  EncodedTrack t;
  t.origin.resize(shown * 3);
  t.offsets_mm.resize(shown * drawn * 3);
  std::vector<double> frame;
  for (std::size_t s = 0; s < shown; ++s) {
    drawn_points(s * step, frame);
    std::array<double, 3> o{0, 0, 0};
    std::size_t seen = 0;
    for (std::size_t j = 0; j < drawn; ++j) {
      const double* q = frame.data() + j * 3;
      if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) continue;
      for (std::size_t k = 0; k < 3; ++k) o[k] += q[k];
      ++seen;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      t.origin[s * 3 + k] = static_cast<float>(seen > 0 ? o[k] / static_cast<double>(seen) : 0.0);
    }
    for (std::size_t j = 0; j < drawn; ++j) {
      const double* q = frame.data() + j * 3;
      const bool ok = std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]);
      for (std::size_t k = 0; k < 3; ++k) {
        std::int16_t v = std::numeric_limits<std::int16_t>::min();
        if (ok) {
          const double mm = std::round((q[k] - static_cast<double>(t.origin[s * 3 + k])) * 1000.0);
          v = static_cast<std::int16_t>(std::clamp(mm, -32767.0, 32767.0));
        }
        t.offsets_mm[(s * drawn + j) * 3 + k] = v;
      }
    }
  }
  return t;
}

}  // namespace keypose::report::detail
