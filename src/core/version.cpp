#include "keypose/error.hpp"

namespace keypose {

const char* version() noexcept { return KEYPOSE_VERSION; }

}  // namespace keypose
