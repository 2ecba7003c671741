// Helpers shared by the study's sources.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include "core/json_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::study::detail {

using Json = nlohmann::ordered_json;

/// Longest track or dance id.
inline constexpr std::size_t kMaxIdLength = 64;

/// A track or dance id: 1 … kMaxIdLength letters, digits, '_' or '-'.
bool is_track_id(std::string_view id) noexcept;

/// A relative path that stays inside its folder: not absolute, no "." or ".." part, no '\'.
bool is_inside_relative(const std::string& path);

/// "YYYY-MM-DDTHH:MM:SSZ".
bool is_utc_timestamp(std::string_view text) noexcept;

/// A JSON value for a message, cut to about 60 characters.
std::string json_excerpt(const Json& value);

/// Reads one JSON document, naming the file and the JSON path in every error.
class Checker {
 public:
  explicit Checker(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(file_ + ": " + (where.empty() ? std::string("the document") : where) + ": " +
                     what);
  }

  [[noreturn]] void expected(const std::string& where, const std::string& what,
                             const Json& found) const {
    fail(where, "expected " + what + ", found " + std::string(found.type_name()) + " " +
                    json_excerpt(found));
  }

  const Json& member(const Json& object, const std::string& where, const char* key) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(at(where, key), "missing (required)");
    return *it;
  }

  /// The JSON path of `key` inside `where` ("" = the document): "dances[1].player".
  static std::string at(const std::string& where, const char* key) {
    return where.empty() ? std::string(key) : where + "." + key;
  }

  const Json& object(const Json& parent, const std::string& where, const char* key) const {
    const Json& j = member(parent, where, key);
    if (!j.is_object()) expected(at(where, key), "an object", j);
    return j;
  }

  std::string string(const Json& parent, const std::string& where, const char* key,
                     bool non_empty = false) const {
    const Json& j = member(parent, where, key);
    if (!j.is_string()) expected(at(where, key), "a string", j);
    std::string s = j.get<std::string>();
    if (non_empty && s.empty()) fail(at(where, key), "expected a non-empty string, found \"\"");
    return s;
  }

  std::uint64_t unsigned_integer(const Json& parent, const std::string& where,
                                 const char* key) const {
    const Json& j = member(parent, where, key);
    if (j.is_number_unsigned()) return j.get<std::uint64_t>();
    if (j.is_number_integer() && j.get<std::int64_t>() >= 0)
      return static_cast<std::uint64_t>(j.get<std::int64_t>());
    expected(at(where, key), "an integer in [0, 2^64)", j);
  }

  const std::string& file() const noexcept { return file_; }

 private:
  std::string file_;
};

/// Parses a JSON document; InputError naming the file and the byte offset when malformed.
inline Json parse_document(const std::string& file, const std::string& text) {
  if (text.empty()) throw InputError(file + ": file is empty, expected a JSON object");
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    std::ostringstream ss;
    ss << file << ": byte " << e.byte << ": malformed JSON (" << e.what() << ")";
    throw InputError(ss.str());
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond a double's range ("1e999"): nlohmann names no byte, so find it.
    throw InputError(file + ": byte " + std::to_string(::keypose::detail::json_error_byte(text)) +
                     ": malformed JSON (" + e.what() + ")");
  }
}

}  // namespace keypose::study::detail
