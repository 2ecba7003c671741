// The settings an analysis folder's result.json records, as the command line would give them:
// what retime and compare use to analyse again the motion an analysis folder names.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "keypose/pipeline/settings.hpp"

namespace keypose::pipeline::detail {

/// Reads `dir`/result.json: its input.motion.source (set in `motion`; InputError when it no longer
/// exists), its song and its options. Warnings (marker weights not kept) are appended.
AnalyzeSettings settings_of_analysis(const std::filesystem::path& dir, std::string& motion,
                                     std::vector<std::string>& warnings);

/// True when `path` is a folder holding result.json that is not itself a dance folder.
bool is_analysis_folder(const std::string& path);

}  // namespace keypose::pipeline::detail
