// Numbers as text, the two ways the library needs.
#pragma once

#include <charconv>
#include <cmath>
#include <sstream>
#include <string>

namespace keypose::detail {

/// For messages: six significant digits, as a stream prints (e.g. "0.0464399", "nan").
inline std::string to_text(double value) {
  std::ostringstream ss;
  ss << value;
  return ss.str();
}

/// For data files: the shortest form that reads back exactly; "" for NaN and infinities
/// (CSV: missing).
inline std::string shortest(double value) {
  if (!std::isfinite(value)) return "";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, res.ptr);
}

}  // namespace keypose::detail
