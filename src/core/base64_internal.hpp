// RFC 4648 base64 (standard alphabet, '=' padding): the songs a report or a study embeds as
// data: URIs, the typed arrays of the player data.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace keypose::detail {

/// base64 of raw bytes.
std::string base64_encode(std::string_view bytes);

/// The bytes of base64 text (padding optional; no whitespace). nullopt when the text is not
/// base64: `bad_at` is then the offset of the first character that is not.
std::optional<std::string> base64_decode(std::string_view text, std::size_t& bad_at);

/// The length of the base64 text of `bytes` bytes, padded.
constexpr std::size_t base64_length(std::size_t bytes) noexcept { return (bytes + 2) / 3 * 4; }

}  // namespace keypose::detail
