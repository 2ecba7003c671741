// The results of a perceptual study (docs/study.md, "Results"): per dance and in total, how often
// the first condition was preferred (the paper's 32/34) with its exact interval and test, and the
// side-bias check; as a terminal table, as JSON, and every raw vote as CSV.
#pragma once

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "keypose/study/stats.hpp"
#include "keypose/study/store.hpp"

namespace keypose::study {

/// k successes in n votes, with the proportion, its Clopper–Pearson interval and the exact
/// two-sided binomial test against 0.5. With n = 0: proportion, interval and p are NaN.
struct Proportion {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::int64_t k = 0;
  std::int64_t n = 0;
  double proportion = kNaN;      ///< k / n
  Interval interval{kNaN, kNaN};  ///< Summary::confidence (95 %) Clopper–Pearson
  double p_value = kNaN;         ///< exact two-sided, against p0 = 0.5
};

/// The statistics of one dance, or of all votes together.
struct SummaryRow {
  std::string dance_id;          ///< "" for the total
  std::string name;              ///< the dance's name (its id when not given); "total"
  std::int64_t participants = 0; ///< distinct participants who voted on it
  Proportion preferred;          ///< k = votes for conditions[0]
  Proportion side_a;             ///< k = votes for side A, whatever its condition (side bias)
};

struct Summary {
  std::string condition;        ///< conditions[0]: the one whose preference is counted
  std::string other_condition;  ///< conditions[1]
  double confidence = 0.95;     ///< of the intervals
  std::vector<SummaryRow> dances;
  SummaryRow total;             ///< every vote; its test treats votes as independent
};

/// A dance as the results should list it.
struct DanceLabel {
  std::string id;    ///< STUDY.json's dances[].id
  std::string name;  ///< shown in the table; the id when empty
};

/// The statistics of `votes` comparing conditions[0] with conditions[1] (exactly two different
/// conditions, else OptionError). Dances are listed in the order of `dances` (those without
/// votes with n = 0); when `dances` is empty, every dance voted on, by id. Throws InputError
/// naming the participant and trial for a vote that does not compare exactly these two
/// conditions, has a choice other than "A"/"B", a chosen_condition that disagrees with its
/// choice, or (with `dances` given) a dance not in `dances`.
Summary summarise(std::span<const Vote> votes, std::span<const std::string> conditions,
                  std::span<const DanceLabel> dances = {});

/// A table for the terminal, one line per dance and the total, e.g.
///   dance       votes  keypose over uniform              side A chosen
///   d1 DANCE_C     34  32/34 = 94.1 % [80.3, 99.3] p = 6.9e-08   17/34 = 50.0 % [32.4, 67.6] p = 1
/// (percentages to 0.1, p to two significant digits), with a header naming the test.
std::string results_text(const Summary& summary);

/// The summary as JSON ("schema": "keypose-study-results/1"); NaN (no votes) as null.
std::string results_json(const Summary& summary);

/// Every vote as CSV (RFC 4180: CRLF line ends, a field quoted when it holds a comma, a quote,
/// CR or LF, quotes doubled), a header row then one row per vote in the given order:
///   participant,token,trial,dance_id,condition_a,condition_b,choice,chosen_condition,
///   confidence,comment,answered_utc
/// (participant: the participant's number; a missing confidence or comment is an empty field).
std::string votes_csv(std::span<const Vote> votes);

}  // namespace keypose::study
