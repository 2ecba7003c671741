// The study's secrets: participant tokens and the admin page's default token.
#pragma once

#include <string>

namespace keypose::study::detail {

/// 128 bits from the kernel's generator (getrandom: blocks only before the pool is initialised
/// at boot), as 32 lowercase hex digits. Throws std::system_error when the kernel refuses.
std::string random_token();

}  // namespace keypose::study::detail
