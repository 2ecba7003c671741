#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "core/atomic_file_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::detail {

namespace fs = std::filesystem;

fs::path temporary_sibling(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  fs::path name = target.filename();
  name += ".keypose-tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return target.parent_path() / name;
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
[[noreturn]] void too_large(const fs::path& path, std::uint64_t size, const ReadLimit& limit) {
  throw InputError(path.string() + ": " + (size == 0 ? std::string("more than ") : std::to_string(size) + " bytes, more than ") +
                   "keypose reads in " + limit.what + " (" + std::to_string(limit.bytes / (1024 * 1024)) +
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
    if (out.size() + got > limit.bytes) too_large(path, 0, limit);
    out.append(buf, got);
  }
  if (in.bad()) throw InputError(path.string() + ": read error");
  return out;
}

}  // namespace keypose::detail
