// Text forms of a tracked song's beats (the outputs of `keypose beats`): plain lines, a file that
// Sonic Visualiser imports as a time-instants layer, and JSON. Times are written in the shortest
// decimal form that reads back as the same double.
#pragma once

#include <string>
#include <vector>

#include "keypose/beat/tracker.hpp"

namespace keypose::beat {

/// One beat time (s) per line, e.g. "0.5\n1\n1.5\n".
std::string to_lines(const BeatResult& result);

/// The label of each beat: its number in the bar (1 = downbeat) when downbeats are known, else
/// its index counted from 1. Each downbeat is put on its nearest beat. Beats before the first
/// downbeat (a pick-up) count backwards from the bar length: `beats_per_bar`, else the first
/// bar's length, else they are numbered from 1.
std::vector<int> beat_labels(const BeatResult& result);

/// "TIME\tLABEL\n" per beat (labels of beat_labels): Sonic Visualiser's File ▸ Import Annotation
/// Layer reads it as a time-instants layer (seconds in column 1, label in column 2). Save it as
/// .txt or .csv (or .beats) to import.
std::string to_sonic_visualiser_tsv(const BeatResult& result);

/// A JSON object: {"tempo_bpm", "confidence", "beats_s", "tempo_curve": [{"time_s", "bpm"}],
/// "downbeats_s", "beats_per_bar", "duration_s", "mode", "warnings"}; `mode` is the tempo mode
/// the result was tracked with (to_string(mode)). Non-finite numbers become null.
std::string to_json(const BeatResult& result, TempoMode mode);

}  // namespace keypose::beat
