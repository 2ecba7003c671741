// Outputs are written to a temporary name beside the target and renamed when complete, so that
// a failed or killed run leaves either the old file or the new one, never half of one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace keypose::detail {

/// A temporary name in the same directory as `target` (same filesystem, so rename is atomic):
/// `NAME.keypose-tmp@HOST@PID-N`. Temporaries of `target` left by a process of this host that is
/// gone (killed while writing) are removed first: a killed run leaves litter only until the
/// next write of the same output.
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

/// A staging folder's name for `target` (a folder written whole, then renamed):
/// `NAME.keypose-tmp@HOST@PID`, after removing those of gone processes of this host, as above.
std::filesystem::path staging_sibling(const std::filesystem::path& target);

/// Writes `content` to `target` atomically. Throws InputError naming the path on failure.
void write_file_atomically(const std::filesystem::path& target, std::string_view content);

/// The largest file of one kind that read_file takes (docs/formats.md, "Limits"): a reader holds
/// its input whole, and what it builds from it is a few times larger, so a file past these is
/// refused with a clear error rather than left to exhaust the memory.
struct ReadLimit {
  std::uint64_t bytes;
  const char* what;  ///< "a motion file", … (for the message)
};
inline constexpr std::uint64_t kGiB = std::uint64_t{1} << 30;
inline constexpr ReadLimit kMotionFileLimit{4 * kGiB, "a motion file"};            // C3D TRC CSV BVH AMC
inline constexpr ReadLimit kDanceJsonLimit{1 * kGiB, "a dance folder's JSON file"};  // parsed whole
inline constexpr ReadLimit kSmallFileLimit{kGiB / 4, "a settings, skeleton, annotation or list file"};
inline constexpr ReadLimit kPageLimit{4 * kGiB, "a report page"};
inline constexpr ReadLimit kPlayerFileLimit{1 * kGiB, "a player file"};
inline constexpr ReadLimit kSongFileLimit{4 * kGiB, "a song file"};

/// Reads a whole file of at most limit.bytes. Throws InputError naming the path when it is
/// missing, unreadable, or larger than the limit (the message names the limit).
std::string read_file(const std::filesystem::path& path, const ReadLimit& limit);

}  // namespace keypose::detail
