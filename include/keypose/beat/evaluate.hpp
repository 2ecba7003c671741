// Scoring a beat tracker against human annotations with the standard measures (as defined by
// Davies, Degara & Plumbley 2009 and implemented in mir_eval): F-measure, Cemgil, the continuity
// measures CMLc/CMLt/AMLc/AMLt, and McKinney's P-score.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace keypose::beat {

struct EvalOptions {
  double skip_s = 5.0;                 ///< beats before this time are ignored (both lists); ≥ 0
  double f_measure_window_s = 0.07;    ///< ± tolerance of the F-measure; (0, 1]
  double cemgil_sigma_s = 0.04;        ///< σ of Cemgil's Gaussian; (0, 1]
  double continuity_phase_tolerance = 0.175;   ///< fraction of the beat interval; (0, 1)
  double continuity_period_tolerance = 0.175;  ///< fraction of the beat interval; (0, 1)
  double p_score_threshold = 0.2;      ///< fraction of the median annotated interval; (0, 1)
  void validate() const;
};

/// The standard measures, each in [0, 1].
struct Scores {
  double f_measure = 0.0;
  double cemgil = 0.0;
  double cmlc = 0.0;   ///< correct metrical level, longest continuous correct stretch
  double cmlt = 0.0;   ///< correct metrical level, total correct
  double amlc = 0.0;   ///< any metrical level (double, half, off-beat), continuous
  double amlt = 0.0;   ///< any metrical level, total
  double p_score = 0.0;
  std::size_t reference_beats = 0;  ///< after skipping the first skip_s
  std::size_t estimated_beats = 0;
};

/// Scores `estimated` against `reference` (seconds, ascending).
Scores evaluate_beats(const std::vector<double>& reference, const std::vector<double>& estimated,
                      const EvalOptions& options = {});

/// Reads an annotation file: one beat per line, the time in seconds as the first field (further
/// fields, separated by spaces, tabs or commas, e.g. a beat number, are ignored); '#' comments
/// and blank lines are skipped. Throws InputError naming the file and line.
std::vector<double> read_beat_annotations(const std::string& path);

}  // namespace keypose::beat
