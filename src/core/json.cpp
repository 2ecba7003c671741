// json_error_byte: where nlohmann's parser gives up, found with a SAX pass that builds nothing.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/json_internal.hpp"

namespace keypose::detail {
namespace {

// A SAX handler that builds nothing and remembers where the parser failed.
struct ErrorPosition {
  std::size_t byte = 0;
  bool null() { return true; }
  bool boolean(bool) { return true; }
  bool number_integer(std::int64_t) { return true; }
  bool number_unsigned(std::uint64_t) { return true; }
  bool number_float(double, const std::string&) { return true; }
  bool string(std::string&) { return true; }
  bool binary(std::vector<std::uint8_t>&) { return true; }
  bool start_object(std::size_t) { return true; }
  bool key(std::string&) { return true; }
  bool end_object() { return true; }
  bool start_array(std::size_t) { return true; }
  bool end_array() { return true; }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::json::exception&) {
    byte = position;
    return false;
  }
};

}  // namespace

std::size_t json_error_byte(std::string_view text) {
  ErrorPosition handler;
  nlohmann::json::sax_parse(text, &handler);
  return handler.byte;
}

}  // namespace keypose::detail
