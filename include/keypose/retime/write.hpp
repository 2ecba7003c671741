// Writing a retimed dance: the motion in the input's kind, its analysis and report, retime.json.
#pragma once

#include <string>
#include <vector>

#include "keypose/pipeline/analyze.hpp"
#include "keypose/pipeline/settings.hpp"
#include "keypose/report/write.hpp"
#include "keypose/retime/retime.hpp"

namespace keypose::retime {

/// What write_retime wrote.
struct Written {
  std::string motion;    ///< DIR/motion (a dance folder) or DIR/motion.EXT
  std::string song;      ///< the new song as the analysis used it (DIR/song.wav for a tempo)
  std::string analysis;  ///< DIR/analysis
  std::string retime_json;
  pipeline::AnalyzeResult result;  ///< the analysis of the retimed dance on the new song
};

/// Writes into `out_dir`: the motion (DIR/motion/ for a dance folder, with the new song as its
/// audio.*; else DIR/motion.<ext> in the input's format), DIR/song.wav when the new song is a
/// tempo (the demo's groove at that tempo), DIR/analysis/ (`keypose analyze` of the written motion
/// on the new song, with `settings`' options and the retime's audio offset) and DIR/retime.json.
/// All or nothing: a failure leaves `out_dir` as it was. `out_dir` may exist empty or hold an
/// earlier retime (its retime.json), which is replaced; a folder holding anything else is refused
/// (InputError).
Written write_retime(const Result& retimed, const std::string& out_dir,
                     const pipeline::AnalyzeSettings& settings, const report::OutputOptions& outputs);

/// The text of retime.json (docs/retime.md): the motion and the song as written.
std::string retime_json(const Result& retimed, const std::string& motion_written, const std::string& song_written);

}  // namespace keypose::retime
