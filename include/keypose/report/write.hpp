// Results on disk: result.json, energy.csv, keyposes.csv, latent_*.csv, beats.txt.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "keypose/pipeline/analyze.hpp"
#include "keypose/report/html.hpp"

namespace keypose::report {

/// The text of result.json (schema in docs/output.md).
std::string result_json(const pipeline::AnalyzeResult& result);
/// `keypose score --format json`: the motion, the song and its offset, then the fields of
/// result.json's `alignment` (docs/output.md), then every warning of the analysis.
std::string score_json(const pipeline::AnalyzeResult& result);
/// energy.csv: time_s, E_G, E_L, both thresholds, valid — one row per frame.
std::string energy_csv(const pipeline::AnalyzeResult& result);
/// keyposes.csv: one row per keypose.
std::string keyposes_csv(const pipeline::AnalyzeResult& result);
/// latent_<basis>.csv: time_s, then the d latent coordinates, then valid — one row per frame.
/// Empty when the basis does not exist.
std::string latent_csv(const pipeline::AnalyzeResult& result, const reduce::BasisResult* basis);
/// beats.txt: one beat time (motion time, s) per line.
std::string beats_txt(const std::vector<double>& beats_s);

/// A named file to write beside the results (e.g. the demo's truth.json).
using ExtraFile = std::pair<std::string, std::string>;

/// What write_analysis writes beside the data files.
struct OutputOptions {
  bool html = true;          ///< report.html (docs/report.md)
  HtmlOptions html_options;  ///< its song and display limits
  bool svg_figures = false;  ///< figures/*.svg (report::figures_svg)
};

/// Writes every output of an analysis into `out_dir`, all or nothing: files are first written to
/// a staging folder beside `out_dir`, then moved into place. Returns the list of files written.
/// Our own outputs of an earlier run that this run does not write (a latent file of a basis it
/// lacks, report.html, figures/*.svg) are removed. Throws InputError when `out_dir` exists and is
/// not a folder or cannot be written.
std::vector<std::string> write_analysis(const pipeline::AnalyzeResult& result,
                                        const std::string& out_dir,
                                        const std::vector<ExtraFile>& extra = {},
                                        const OutputOptions& options = {});

/// Writes named files into `out_dir` all or nothing (the mechanism of write_analysis).
std::vector<std::string> write_files(const std::string& out_dir, const std::vector<ExtraFile>& files);

/// Writes one file atomically: to a temporary name beside `path`, then renamed, so a failed run
/// leaves the old file or the new one, never half of one. Throws InputError naming the path.
void write_file(const std::string& path, std::string_view content);

/// Formats a number in the shortest form that reads back exactly; "" for NaN/∞ (CSV: missing).
std::string number(double value);

}  // namespace keypose::report
