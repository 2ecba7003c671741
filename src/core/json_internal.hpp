// Where a JSON text stops being valid, for the messages of the readers that parse JSON files.
#pragma once

#include <cstddef>
#include <string_view>

namespace keypose::detail {

/// The byte offset at which nlohmann's parser gives up on `text` (as parse_error::byte counts
/// it: the characters read, 1-based), or 0 when the text is valid JSON. For the errors nlohmann
/// reports without an offset: a number beyond a double's range ("1e999", out_of_range.406).
std::size_t json_error_byte(std::string_view text);

}  // namespace keypose::detail
