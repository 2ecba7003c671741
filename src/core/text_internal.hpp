// Numbers as text, the two ways the library needs.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>

namespace keypose::detail {

/// For messages: six significant digits, as a stream prints (e.g. "0.0464399", "nan").
inline std::string to_text(double value) {
  std::ostringstream ss;
  ss << value;
  return ss.str();
}

/// "1 point", "2 points": a count and its noun, singular or plural (`many` = `one` + "s" when
/// not given).
inline std::string count_of(std::size_t n, const std::string& one, const std::string& many = "") {
  return std::to_string(n) + " " + (n == 1 ? one : (many.empty() ? one + "s" : many));
}

/// The text without a UTF-8 byte-order mark at its start (Excel's "CSV UTF-8" and Windows
/// editors write one; it would be part of the first field).
inline std::string without_bom(std::string text) {
  if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  return text;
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
