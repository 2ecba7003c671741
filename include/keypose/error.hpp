// Errors of the keypose library: two tiers (STYLE.md, Errors).
//
//  * InputError  — the data a user gave us is wrong (a file, a song, a field). The message names
//                  the file, where in it (line, byte offset, JSON path), what was expected and
//                  what was found.
//  * OptionError — an option is outside its allowed range. The message names the option and the
//                  range.
//
// Programmer errors (broken invariants) are assertions, which stay on in every build.
#pragma once

#include <stdexcept>
#include <string>

namespace keypose {

/// Bad input data: an unreadable, malformed or inconsistent file. The CLI maps it to exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An option outside its allowed range. The CLI maps it to exit code 1 (usage).
class OptionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The library version, e.g. "0.1.0".
const char* version() noexcept;

}  // namespace keypose
