// The player's arrays, shared by the report (src/report/html.cpp) and the study's extra tracks
// (src/study/create.cpp): one encoding, so that a study's track plays like the report's own.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/base64_internal.hpp"

namespace keypose::report::detail {

/// "b64:TYPE:" and the little-endian bytes of a typed array in base64 (the page's decoder).
template <typename T>
std::string typed_array(const char* type, const std::vector<T>& values) {
  static_assert(std::endian::native == std::endian::little, "the page's arrays are little-endian");
  const auto* p = reinterpret_cast<const char*>(values.data());
  return std::string("b64:") + type + ":" +
         ::keypose::detail::base64_encode(std::string_view(p, values.size() * sizeof(T)));
}

/// One track of the player: per display frame an origin (mean of the seen points) and each
/// point's offset from it in whole millimetres (−32768 = missing). A body is far smaller than the
/// ±32.767 m an int16 holds; a point further than that from the frame's mean is clamped.
struct EncodedTrack {
  std::vector<float> origin;             ///< shown frames × 3
  std::vector<std::int16_t> offsets_mm;  ///< shown frames × drawn points × 3
};

/// Every `step`-th of `frames` frames; `drawn_points(f, out)` puts frame f's drawn points
/// (drawn × 3 values, metres) into `out`.
EncodedTrack encode_track(std::size_t frames, std::size_t step, std::size_t drawn,
                          const std::function<void(std::size_t, std::vector<double>&)>& drawn_points);

}  // namespace keypose::report::detail
