// An independent base64 decoder (RFC 4648) for checking what a page or a study file holds: not
// the library's (src/core/base64.cpp), so that a bug there is not mirrored here.
#pragma once

#include <string>

namespace keypose::test {

/// The bytes of base64 `text` (stops at '='); a test failure for any other character.
std::string unbase64(const std::string& text);

}  // namespace keypose::test
