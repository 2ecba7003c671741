// Outputs are written to a temporary name beside the target and renamed when complete, so that
// a failed or killed run leaves either the old file or the new one, never half of one.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace keypose::detail {

/// A temporary name in the same directory as `target` (same filesystem, so rename is atomic).
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

/// Writes `content` to `target` atomically. Throws InputError naming the path on failure.
void write_file_atomically(const std::filesystem::path& target, std::string_view content);

/// Reads a whole file. Throws InputError naming the path when it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

}  // namespace keypose::detail
