// Scores of several songs side by side (`keypose beats --eval`): one row per file, the mean, and
// optionally the mean of each group of files, as a text table or JSON.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/beat/evaluate.hpp"

namespace keypose::beat {

/// The scores of one file.
struct FileScore {
  std::string name;        ///< the input's stem, e.g. "gtzan_blues_00000"
  std::string input;       ///< path of the audio tracked (or of the estimated-beats file read)
  std::string annotation;  ///< path of the annotation file
  Scores scores;
  /// Set when the beats come from tracking audio; NaN when they were read from a file.
  double tempo_bpm = std::numeric_limits<double>::quiet_NaN();
  double audio_s = std::numeric_limits<double>::quiet_NaN();     ///< length of the audio
  double tracking_s = std::numeric_limits<double>::quiet_NaN();  ///< wall time of tracking
};

/// The mean over a set of files.
struct MeanScore {
  std::string name;  ///< "mean", or the group's name
  std::size_t files = 0;
  /// Each measure averaged over the files (each file weighs the same, as in the literature);
  /// reference_beats and estimated_beats are summed.
  Scores scores;
  double audio_s = 0.0;     ///< total; NaN when a file has none
  double tracking_s = 0.0;  ///< total; NaN when a file has none
};

struct EvalReport {
  std::vector<FileScore> files;   ///< in the order given
  MeanScore mean;                 ///< over all files
  std::vector<MeanScore> groups;  ///< one per group_of(name), sorted by name; empty unless asked
};

/// The group of a file stem: the stem up to its last '_' ("gtzan_blues_00000" → "gtzan_blues");
/// the whole stem when it has no '_'.
std::string group_of(std::string_view stem);

/// Means of `files` (and per group when `group_by_prefix`). Throws std::invalid_argument when
/// `files` is empty.
EvalReport summarize(std::vector<FileScore> files, bool group_by_prefix);

/// A fixed-width text table: a header, one row per file (F, Cemgil, CMLc, CMLt, AMLc, AMLt,
/// P-score, tempo, seconds of audio, seconds of tracking), the group rows, then the mean row.
/// Unknown values print as "-".
std::string to_table(const EvalReport& report);

/// {"files": [{"name", "input", "annotation", "f_measure", "cemgil", "cmlc", "cmlt", "amlc",
/// "amlt", "p_score", "reference_beats", "estimated_beats", "tempo_bpm", "audio_s",
/// "tracking_s"}], "groups": [{"name", "files", <the measures>, "audio_s", "tracking_s"}],
/// "mean": {the same}}; unknown values are null; "groups" only when grouped. Numbers are written
/// so that they read back exactly.
std::string to_json(const EvalReport& report);

}  // namespace keypose::beat
