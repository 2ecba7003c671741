// report.html: one self-contained page that shows an analysis and plays it (docs/report.md).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "keypose/pipeline/analyze.hpp"

namespace keypose::report {

/// Where the report's player finds the song.
enum class ReportAudio {
  embed,  ///< inside the page (base64): one file to send around
  link,   ///< a copy beside the page, `song.<ext>`, referenced by name
  none,   ///< no sound
};
const char* to_string(ReportAudio audio) noexcept;
/// Parses "embed", "link" or "none". Throws OptionError.
ReportAudio parse_report_audio(std::string_view text);

struct HtmlOptions {
  ReportAudio audio = ReportAudio::embed;
  /// The player shows at most this many point-frames per track (decimating frames when the
  /// capture is longer); the numbers of the analysis are never decimated.
  std::size_t max_player_point_frames = 1'200'000;
  /// The latent plots draw at most this many rows per trajectory.
  std::size_t max_latent_rows = 20'000;
};

/// The name of the song's copy beside the page (`song` + the song file's extension, lower case);
/// "" when the analysis has no song.
std::string linked_song_name(const pipeline::AnalyzeResult& result);

/// The page. Needs the world reconstructions of the keypose and uniform bases
/// (`reduce::Options::keep_reconstructions`) for the player's side views; without them the
/// player shows the original alone and says why. With `ReportAudio::embed` the song's bytes are
/// read from `result.audio.path` (InputError naming it when unreadable).
std::string report_html(const pipeline::AnalyzeResult& result, const HtmlOptions& options = {});

}  // namespace keypose::report
