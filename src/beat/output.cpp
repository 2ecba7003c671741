#include "core/text_internal.hpp"
#include "keypose/beat/output.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <nlohmann/json.hpp>

namespace keypose::beat {

namespace {

using nlohmann::ordered_json;

/// The shortest text that reads back as `v` ("" for NaN and infinities).

ordered_json json_number(double v) {
  return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
}

/// Index of the beat nearest to `t` (beats not empty, ascending).
std::size_t nearest_beat(const std::vector<double>& beats, double t) {
  const auto hi =
      static_cast<std::size_t>(std::lower_bound(beats.begin(), beats.end(), t) - beats.begin());
  if (hi == 0) return 0;
  if (hi == beats.size()) return hi - 1;
  return t - beats[hi - 1] <= beats[hi] - t ? hi - 1 : hi;
}

}  // namespace

std::string to_lines(const BeatResult& result) {
  std::string out;
  for (const double t : result.beats_s) out += keypose::detail::shortest(t) + '\n';
  return out;
}

std::vector<int> beat_labels(const BeatResult& result) {
  const std::vector<double>& beats = result.beats_s;
  std::vector<int> labels(beats.size());
  std::vector<std::size_t> bars;  // beat index of each downbeat, ascending, unique
  if (!beats.empty()) {
    for (const double d : result.downbeats_s) bars.push_back(nearest_beat(beats, d));
  }
  std::sort(bars.begin(), bars.end());
  bars.erase(std::unique(bars.begin(), bars.end()), bars.end());
  if (bars.empty()) {
    for (std::size_t i = 0; i < beats.size(); ++i) labels[i] = static_cast<int>(i + 1);
    return labels;
  }
  std::size_t bar_length = 0;
  if (result.beats_per_bar > 0) {
    bar_length = static_cast<std::size_t>(result.beats_per_bar);
  } else if (bars.size() >= 2) {
    bar_length = bars[1] - bars[0];
  }
  std::size_t bar = 0;  // the latest downbeat at or before beat i, once there is one
  for (std::size_t i = 0; i < beats.size(); ++i) {
    if (i < bars.front()) {
      const std::size_t before = bars.front() - i;  // 1 for the beat just before the downbeat
      labels[i] = bar_length > 0 ? static_cast<int>(bar_length - (before - 1) % bar_length)
                                 : static_cast<int>(i + 1);
      continue;
    }
    while (bar + 1 < bars.size() && bars[bar + 1] <= i) ++bar;
    labels[i] = static_cast<int>(i - bars[bar] + 1);
  }
  return labels;
}

std::string to_sonic_visualiser_tsv(const BeatResult& result) {
  const std::vector<int> labels = beat_labels(result);
  std::string out;
  for (std::size_t i = 0; i < result.beats_s.size(); ++i) {
    out += keypose::detail::shortest(result.beats_s[i]) + '\t' + std::to_string(labels[i]) + '\n';
  }
  return out;
}

std::string to_json(const BeatResult& result, TempoMode mode) {
  ordered_json beats = ordered_json::array();
  for (const double t : result.beats_s) beats.push_back(json_number(t));
  ordered_json curve = ordered_json::array();
  for (const TempoPoint& p : result.tempo_curve) {
    curve.push_back(ordered_json{{"time_s", json_number(p.time_s)}, {"bpm", json_number(p.bpm)}});
  }
  ordered_json downbeats = ordered_json::array();
  for (const double t : result.downbeats_s) downbeats.push_back(json_number(t));
  const ordered_json doc{
      {"tempo_bpm", json_number(result.tempo_bpm)},
      {"confidence", json_number(result.confidence)},
      {"beats_s", beats},
      {"tempo_curve", curve},
      {"downbeats_s", downbeats},
      {"beats_per_bar", result.beats_per_bar},
      {"duration_s", json_number(result.duration_s)},
      {"mode", to_string(mode)},
      {"warnings", result.warnings},
  };
  return doc.dump(2) + '\n';
}

}  // namespace keypose::beat
