// Helpers shared by the tests: where the real data is, temporary folders, running the CLI.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "keypose/error.hpp"

namespace keypose::test {

/// The shared real data folder: $KEYPOSE_TEST_DATA, else ../shared/data beside the project root.
/// Empty when absent.
std::optional<std::filesystem::path> shared_data();

/// A sub-folder of the shared data, or nullopt when it is absent (the caller skips visibly).
std::optional<std::filesystem::path> shared_path(const std::string& relative);

/// A fresh temporary directory removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const noexcept { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Output and exit code of a CLI run.
struct CliRun {
  int exit_code = -1;
  std::string out;   ///< stdout
  std::string err;   ///< stderr
};

/// `p` in single quotes, for the command lines of run_cli (test paths hold no quote).
inline std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// Runs the built `keypose` binary with `args` (already shell-quoted as needed).
CliRun run_cli(const std::string& args);

/// The message of the InputError that `f()` throws; a test failure (and "") when it throws none.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

/// Writes `text` to `path`.
void write_text(const std::filesystem::path& path, const std::string& text);
/// Reads a whole file.
std::string read_text(const std::filesystem::path& path);

}  // namespace keypose::test

/// Skips the current test with a visible message when shared data `rel` is absent.
#define KEYPOSE_REQUIRE_SHARED(var, rel)                                                  \
  const auto var##_opt = ::keypose::test::shared_path(rel);                               \
  if (!var##_opt) GTEST_SKIP() << "shared test data '" << (rel)                           \
                               << "' not found (set KEYPOSE_TEST_DATA or lay out ../shared/data)"; \
  const std::filesystem::path var = *var##_opt
