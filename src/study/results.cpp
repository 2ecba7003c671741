// The study's results: summarise (counts, intervals, tests), the terminal table, JSON, and the
// raw votes as CSV (docs/study.md, "Results").
#include "keypose/study/results.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "keypose/error.hpp"

namespace keypose::study {

namespace {

/// The intervals' confidence level (docs/study.md: 95 %).
constexpr double kConfidence = 0.95;
/// The null hypothesis of both tests: no preference, no side bias.
constexpr double kNull = 0.5;

Proportion proportion_of(std::int64_t k, std::int64_t n) {
  Proportion p;
  p.k = k;
  p.n = n;
  if (n > 0) {
    p.proportion = static_cast<double>(k) / static_cast<double>(n);
    p.interval = clopper_pearson(k, n, kConfidence);
    p.p_value = binomial_two_sided_p(k, n, kNull);
  }
  return p;
}

/// Running counts of one row.
struct Tally {
  std::int64_t n = 0;
  std::int64_t preferred = 0;
  std::int64_t side_a = 0;
  std::set<std::string> tokens;

  void add(const Vote& v, const std::string& condition) {
    ++n;
    if (v.chosen_condition == condition) ++preferred;
    if (v.choice == "A") ++side_a;
    tokens.insert(v.token);
  }
  SummaryRow row(std::string dance_id, std::string name) const {
    SummaryRow r;
    r.dance_id = std::move(dance_id);
    r.name = std::move(name);
    r.participants = static_cast<std::int64_t>(tokens.size());
    r.preferred = proportion_of(preferred, n);
    r.side_a = proportion_of(side_a, n);
    return r;
  }
};

std::string vote_label(const Vote& v) {
  return "vote of participant " + std::to_string(v.participant_number) + " on trial " +
         std::to_string(v.trial) + " (dance '" + v.dance_id + "')";
}

std::string printf_text(const char* format, double value) {
  std::array<char, 64> buf{};
  const int n = std::snprintf(buf.data(), buf.size(), format, value);
  return {buf.data(), static_cast<std::size_t>(std::max(0, n))};
}

/// "32/34 = 94.1 % [80.3, 99.3] p = 6.9e-08", or "no votes".
std::string proportion_text(const Proportion& p) {
  if (p.n == 0) return "no votes";
  return std::to_string(p.k) + "/" + std::to_string(p.n) + " = " +
         printf_text("%.1f", 100.0 * p.proportion) + " % [" +
         printf_text("%.1f", 100.0 * p.interval.lo) + ", " +
         printf_text("%.1f", 100.0 * p.interval.hi) + "] p = " + printf_text("%.2g", p.p_value);
}

/// Display width of UTF-8 text: its code points (no East Asian wide characters assumed).
std::size_t width(const std::string& s) {
  return static_cast<std::size_t>(
      std::count_if(s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U; }));
}

std::string pad_right(const std::string& s, std::size_t w) {
  const std::size_t have = width(s);
  return have >= w ? s : s + std::string(w - have, ' ');
}
std::string pad_left(const std::string& s, std::size_t w) {
  const std::size_t have = width(s);
  return have >= w ? s : std::string(w - have, ' ') + s;
}

nlohmann::ordered_json number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

nlohmann::ordered_json proportion_json(const Proportion& p) {
  return {{"k", p.k},
          {"n", p.n},
          {"proportion", number(p.proportion)},
          {"interval", {number(p.interval.lo), number(p.interval.hi)}},
          {"p_value", number(p.p_value)}};
}

nlohmann::ordered_json row_json(const SummaryRow& r, bool with_dance) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  if (with_dance) {
    j["dance_id"] = r.dance_id;
    j["name"] = r.name;
  }
  j["participants"] = r.participants;
  j["preferred"] = proportion_json(r.preferred);
  j["side_a"] = proportion_json(r.side_a);
  return j;
}

/// RFC 4180: quoted when it holds a comma, a quote, CR or LF; quotes doubled.
std::string csv_field(std::string_view s) {
  if (s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

}  // namespace

Summary summarise(std::span<const Vote> votes, std::span<const std::string> conditions,
                  std::span<const DanceLabel> dances) {
  if (conditions.size() != 2 || conditions[0].empty() || conditions[1].empty() ||
      conditions[0] == conditions[1]) {
    throw OptionError("study results: the conditions must be two different names, got " +
                      std::to_string(conditions.size()) + " (" +
                      (conditions.empty() ? std::string() : conditions[0]) +
                      (conditions.size() > 1 ? ", " + conditions[1] : std::string()) + ")");
  }
  const std::string& first = conditions[0];
  const std::string& second = conditions[1];

  std::map<std::string, Tally> per_dance;
  std::map<std::string, std::string> names;
  for (const DanceLabel& d : dances) {
    if (!per_dance.emplace(d.id, Tally{}).second) {
      throw OptionError("study results: dance '" + d.id + "' is listed twice");
    }
    names[d.id] = d.name.empty() ? d.id : d.name;
  }
  Tally total;
  std::set<std::pair<std::string, std::int64_t>> answered;
  for (const Vote& v : votes) {
    const bool pair_ok = (v.condition_a == first && v.condition_b == second) ||
                         (v.condition_a == second && v.condition_b == first);
    if (!pair_ok) {
      throw InputError(vote_label(v) + ": it compares '" + v.condition_a + "' with '" +
                       v.condition_b + "', the study compares '" + first + "' with '" + second +
                       "'");
    }
    if (v.choice != "A" && v.choice != "B") {
      throw InputError(vote_label(v) + ": the choice must be \"A\" or \"B\", got \"" + v.choice + "\"");
    }
    const std::string& side = v.choice == "A" ? v.condition_a : v.condition_b;
    if (v.chosen_condition != side) {
      throw InputError(vote_label(v) + ": chosen_condition '" + v.chosen_condition +
                       "' is not the condition of side " + v.choice + " ('" + side + "')");
    }
    if (!answered.emplace(v.token, v.trial).second) {
      throw InputError(vote_label(v) + ": the trial is answered twice");
    }
    auto it = per_dance.find(v.dance_id);
    if (it == per_dance.end()) {
      if (!dances.empty()) {
        throw InputError(vote_label(v) + ": dance '" + v.dance_id + "' is not in the study");
      }
      it = per_dance.emplace(v.dance_id, Tally{}).first;
      names[v.dance_id] = v.dance_id;
    }
    it->second.add(v, first);
    total.add(v, first);
  }

  Summary s;
  s.condition = first;
  s.other_condition = second;
  s.confidence = kConfidence;
  if (dances.empty()) {
    for (const auto& [id, tally] : per_dance) s.dances.push_back(tally.row(id, names[id]));
  } else {
    for (const DanceLabel& d : dances) s.dances.push_back(per_dance[d.id].row(d.id, names[d.id]));
  }
  s.total = total.row("", "total");
  return s;
}

std::string results_text(const Summary& summary) {
  const std::string conf = printf_text("%g", 100.0 * summary.confidence);
  std::string out;
  out += "Preference for " + summary.condition + " over " + summary.other_condition +
         ": votes for " + summary.condition + " / votes, " + conf +
         " % Clopper-Pearson interval, exact two-sided binomial test against 50 %.\n";
  out += "Side bias: votes for side A / votes, whatever its condition; same interval and test.\n";
  out += "The total's test treats every vote as independent (each participant gives several).\n\n";

  struct Line {
    std::string dance, voters, votes, preferred, side_a;
  };
  std::vector<Line> lines;
  lines.push_back({"dance", "voters", "votes", summary.condition, "side A"});
  const auto add = [&](const SummaryRow& r, bool is_total) {
    std::string label = is_total ? "total" : r.dance_id;
    if (!is_total && !r.name.empty() && r.name != r.dance_id) label += " " + r.name;
    lines.push_back({label, std::to_string(r.participants), std::to_string(r.preferred.n),
                     proportion_text(r.preferred), proportion_text(r.side_a)});
  };
  for (const SummaryRow& r : summary.dances) add(r, false);
  add(summary.total, true);

  std::array<std::size_t, 5> w{};
  for (const Line& l : lines) {
    w[0] = std::max(w[0], width(l.dance));
    w[1] = std::max(w[1], width(l.voters));
    w[2] = std::max(w[2], width(l.votes));
    w[3] = std::max(w[3], width(l.preferred));
  }
  for (const Line& l : lines) {
    out += pad_right(l.dance, w[0]) + "  " + pad_left(l.voters, w[1]) + "  " +
           pad_left(l.votes, w[2]) + "  " + pad_right(l.preferred, w[3]) + "  " + l.side_a + "\n";
  }
  return out;
}

std::string results_json(const Summary& summary) {
  nlohmann::ordered_json j;
  j["schema"] = "keypose-study-results/1";
  j["conditions"] = {summary.condition, summary.other_condition};
  j["confidence"] = summary.confidence;
  j["method"] =
      "preferred: votes for conditions[0]; side_a: votes for side A; intervals: Clopper-Pearson; "
      "p_value: exact two-sided binomial test against 0.5 (outcomes no more likely than k, "
      "relative tolerance 1e-7)";
  j["total"] = row_json(summary.total, false);
  j["dances"] = nlohmann::ordered_json::array();
  for (const SummaryRow& r : summary.dances) j["dances"].push_back(row_json(r, true));
  return j.dump(2) + "\n";
}

std::string votes_csv(std::span<const Vote> votes) {
  std::string out =
      "participant,token,trial,dance_id,condition_a,condition_b,choice,chosen_condition,"
      "confidence,comment,answered_utc\r\n";
  for (const Vote& v : votes) {
    out += std::to_string(v.participant_number) + "," + csv_field(v.token) + "," +
           std::to_string(v.trial) + "," + csv_field(v.dance_id) + "," +
           csv_field(v.condition_a) + "," + csv_field(v.condition_b) + "," +
           csv_field(v.choice) + "," + csv_field(v.chosen_condition) + "," +
           (v.confidence ? std::to_string(*v.confidence) : std::string()) + "," +
           (v.comment ? csv_field(*v.comment) : std::string()) + "," +
           csv_field(v.answered_utc) + "\r\n";
  }
  return out;
}

}  // namespace keypose::study
