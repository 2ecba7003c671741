// The outputs of a batch about all its items: summary.csv, summary.json and corpus.html, with the
// paper's Table 1 aggregated over the corpus (docs/batch.md).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "keypose/batch/run.hpp"

namespace keypose::batch {

/// Spread of a sample. Quantiles interpolate linearly between order statistics (Hyndman and Fan's
/// type 7, NumPy's default); std divides by n − 1. All NaN when n = 0; std NaN when n = 1.
struct Stats {
  std::size_t n = 0;
  double mean = 0.0, std = 0.0, min = 0.0, q1 = 0.0, median = 0.0, q3 = 0.0, max = 0.0;
};
/// Stats of the finite values of `values` (NaN and ±∞ are left out).
Stats stats(std::vector<double> values);

/// One bin [lo, hi) of a histogram (the last bin also holds hi).
struct Bin {
  double lo = 0.0, hi = 0.0;
  std::size_t count = 0;
};
/// Bins of `width` aligned on multiples of it, covering the finite values; empty when none.
std::vector<Bin> histogram(const std::vector<double>& values, double width);

/// Width of the tempo histogram's bins, BPM.
inline constexpr double kTempoBinBpm = 5.0;

/// The corpus: Table 1 over every successful item that has both bases.
struct Corpus {
  std::size_t items = 0, ok = 0, failed = 0, resumed = 0;
  std::size_t with_bases = 0;              ///< ok items with a keypose and a uniform basis
  std::array<Stats, 5> rho_keypose{};      ///< ρ(d), d = 1..5, keypose basis
  std::array<Stats, 5> rho_uniform{};      ///< ρ(d), uniform basis
  Stats error_keypose_m, error_uniform_m;  ///< d′ and d″
  Stats error_ratio;                       ///< (d″ − d′) / d′
  std::size_t keypose_better = 0;          ///< items where d′ < d″
  Stats tempo_bpm;                         ///< every ok item
  std::vector<Bin> tempo_histogram;        ///< kTempoBinBpm wide
};
Corpus aggregate(const std::vector<ItemRecord>& records);

/// summary.csv: one row per record (columns in docs/batch.md); NaN is an empty field.
std::string summary_csv(const std::vector<ItemRecord>& records);
/// summary.json: {keypose_version, counts, items: [...], corpus: {...}, failures: [...]}.
std::string summary_json(const std::vector<ItemRecord>& records);
/// corpus.html: one self-contained page (no network): counts, Table 1 aggregated, the error
/// ratio's distribution, the tempo histogram (SVG), every item, the failures.
std::string corpus_html(const std::vector<ItemRecord>& records, const std::string& title);

/// Writes the three files into `out_dir`, each atomically. Returns their paths.
std::vector<std::string> write_summary(const std::vector<ItemRecord>& records, const std::string& out_dir);

}  // namespace keypose::batch
