#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <string_view>
#include <system_error>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::detail {

namespace fs = std::filesystem;

namespace {
constexpr std::string_view kTemporaryTag = ".keypose-tmp@";

const std::string& host_name() {
  static const std::string host = [] {
    char buf[256] = {};
    if (::gethostname(buf, sizeof buf - 1) != 0) return std::string("unknown-host");
    return std::string(buf);
  }();
  return host;
}

// "NAME.keypose-tmp@" + host + "@" + pid: this process's temporaries of NAME begin so.
std::string temporary_prefix(const fs::path& target) {
  return target.filename().string() + std::string(kTemporaryTag) + host_name() + "@" +
         std::to_string(::getpid());
}

// Removes the temporaries of `target` (files or folders beside it) made on this host by
// processes that no longer run. Another host's (a shared filesystem) are never touched.
void remove_stale_temporaries(const fs::path& target) {
  const std::string lead = target.filename().string() + std::string(kTemporaryTag) + host_name() + "@";
  std::error_code ec;
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, lead.size(), lead) != 0) continue;
    const std::string rest = name.substr(lead.size());        // PID, or PID-N
    const std::string pid = rest.substr(0, rest.find('-'));
    if (pid.empty() || pid.size() > 9 || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const long p = std::stol(pid);
    if (p == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(p), 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}
}  // namespace

fs::path temporary_sibling(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  remove_stale_temporaries(target);
  return target.parent_path() / (temporary_prefix(target) + "-" + std::to_string(counter++));
}

fs::path staging_sibling(const fs::path& target) {
  remove_stale_temporaries(target);
  return target.parent_path() / temporary_prefix(target);
}

void write_file_atomically(const fs::path& target, std::string_view content) {
  const fs::path tmp = temporary_sibling(target);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError(target.string() + ": cannot write: " + std::strerror(errno));
    }
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw InputError(target.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw InputError(target.string() + ": cannot rename the finished file into place: " +
                     ec.message());
  }
}

namespace {
// `size`: the file's, when known (a pipe or a growing file has none up front).
[[noreturn]] void too_large(const fs::path& path, std::optional<std::uint64_t> size, const ReadLimit& limit) {
  throw InputError(path.string() + ": " + (size ? std::to_string(*size) + " bytes, more than " : std::string("more than ")) +
                   "keypose reads in " + limit.what + " (" + std::to_string(limit.bytes >> 20) +
                   " MiB; docs/formats.md, \"Limits\")");
}
}  // namespace

std::string read_file(const fs::path& path, const ReadLimit& limit) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string() + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path.string() + ": is a directory, not a file");
  // The size first (nothing is allocated for a file past the limit); then at most limit + 1
  // bytes are read, for what has no size up front (a pipe) or grew since.
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > limit.bytes) too_large(path, size, limit);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open: " + std::strerror(errno));
  std::string out;
  if (!ec) out.reserve(static_cast<std::size_t>(size));
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    const auto got = static_cast<std::size_t>(in.gcount());
    if (out.size() + got > limit.bytes) too_large(path, std::nullopt, limit);
    out.append(buf, got);
  }
  if (in.bad()) throw InputError(path.string() + ": read error");
  return out;
}

}  // namespace keypose::detail
