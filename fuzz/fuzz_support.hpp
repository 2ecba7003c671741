// Shared by the libFuzzer targets (docs/fuzzing.md): a scratch folder of the process's own where
// each input becomes the file(s) a reader takes by path, splitting one input into several files,
// and the rule every target follows.
//
// The rule: an input the library refuses with keypose::InputError (a StoreError is one) is fine;
// anything else — a crash, another exception (it reaches std::terminate: libFuzzer reports a
// deadly signal), a sanitizer report, a hang past -timeout, an allocation past -malloc_limit_mb —
// is a bug.
#pragma once

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace keypose::fuzz {

/// The bytes of one fuzz input.
inline std::string_view bytes(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A folder of this process's own in the temporary folder ($TMPDIR, else /tmp; TMPDIR=/dev/shm
/// makes the file write per input cost microseconds), created on first use and removed at exit.
/// Fixed per process, so that each input overwrites the previous one's files. A fuzzer that
/// crashed leaves its folder behind: the next one removes the folders of processes that are gone.
inline const std::filesystem::path& scratch_dir() {
  // Never destroyed: the exit handler below runs after the destructors of statics made later.
  static const std::filesystem::path* const dir = [] {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path base = fs::temp_directory_path();
    constexpr std::string_view kPrefix = "keypose-fuzz-";
    for (const auto& entry : fs::directory_iterator(base, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.compare(0, kPrefix.size(), kPrefix) != 0) continue;
      const std::string pid = name.substr(kPrefix.size());
      if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos)
        continue;
      if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0 && errno == ESRCH) {
        fs::remove_all(entry.path(), ec);
      }
    }
    fs::path d = base / (std::string(kPrefix) + std::to_string(::getpid()));
    fs::remove_all(d, ec);
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(scratch_dir(), ignored);
    });
    return new fs::path(std::move(d));
  }();
  return *dir;
}

/// Writes `content` to `name` in the scratch folder (sub-folders created); returns its path.
/// A failure to write is the harness's, not the library's: it aborts.
inline std::string write_scratch(const std::string& name, std::string_view content) {
  const std::filesystem::path p = scratch_dir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", p.c_str());
    std::abort();
  }
  return p.string();
}

/// Removes `name` from the scratch folder if it is there.
inline void remove_scratch(const std::string& name) {
  std::error_code ignored;
  std::filesystem::remove(scratch_dir() / name, ignored);
}

/// The separator line between the files of one input (e.g. ASF then AMC): seeds hold it, and the
/// fuzzer keeps it or mutates it like any other bytes.
inline constexpr std::string_view kFileSeparator = "\n==> keypose-fuzz next file <==\n";

/// `input` cut at each kFileSeparator: at most `max_parts` parts (the last keeps any further
/// separators); always at least one part.
inline std::vector<std::string_view> split_files(std::string_view input, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = input.find(kFileSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(input.substr(0, at));
    input.remove_prefix(at + kFileSeparator.size());
  }
  parts.push_back(input);
  return parts;
}

}  // namespace keypose::fuzz
