#include "keypose/beat/eval_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace keypose::beat {

namespace {

using nlohmann::ordered_json;

ordered_json json_number(double v) {
  return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
}

MeanScore mean_of(const std::string& name, const std::vector<const FileScore*>& files) {
  MeanScore m;
  m.name = name;
  m.files = files.size();
  for (const FileScore* f : files) {
    const Scores& s = f->scores;
    m.scores.f_measure += s.f_measure;
    m.scores.cemgil += s.cemgil;
    m.scores.cmlc += s.cmlc;
    m.scores.cmlt += s.cmlt;
    m.scores.amlc += s.amlc;
    m.scores.amlt += s.amlt;
    m.scores.p_score += s.p_score;
    m.scores.reference_beats += s.reference_beats;
    m.scores.estimated_beats += s.estimated_beats;
    m.audio_s += f->audio_s;  // NaN stays NaN: the total is then unknown
    m.tracking_s += f->tracking_s;
  }
  const auto n = static_cast<double>(files.size());
  for (double* x : {&m.scores.f_measure, &m.scores.cemgil, &m.scores.cmlc, &m.scores.cmlt,
                    &m.scores.amlc, &m.scores.amlt, &m.scores.p_score}) {
    *x /= n;
  }
  return m;
}

void add_measures(ordered_json& j, const Scores& s) {
  j["f_measure"] = s.f_measure;
  j["cemgil"] = s.cemgil;
  j["cmlc"] = s.cmlc;
  j["cmlt"] = s.cmlt;
  j["amlc"] = s.amlc;
  j["amlt"] = s.amlt;
  j["p_score"] = s.p_score;
  j["reference_beats"] = s.reference_beats;
  j["estimated_beats"] = s.estimated_beats;
}

ordered_json mean_json(const MeanScore& m) {
  ordered_json j{{"name", m.name}, {"files", m.files}};
  add_measures(j, m.scores);
  j["audio_s"] = json_number(m.audio_s);
  j["tracking_s"] = json_number(m.tracking_s);
  return j;
}

std::string cell(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string group_of(std::string_view stem) {
  const auto cut = stem.rfind('_');
  return std::string(cut == std::string_view::npos ? stem : stem.substr(0, cut));
}

EvalReport summarize(std::vector<FileScore> files, bool group_by_prefix) {
  if (files.empty()) throw std::invalid_argument("summarize: no files");
  EvalReport report;
  report.files = std::move(files);
  std::vector<const FileScore*> all;
  std::map<std::string, std::vector<const FileScore*>> groups;
  for (const FileScore& f : report.files) {
    all.push_back(&f);
    if (group_by_prefix) groups[group_of(f.name)].push_back(&f);
  }
  report.mean = mean_of("mean", all);
  for (const auto& [name, members] : groups) report.groups.push_back(mean_of(name, members));
  return report;
}

std::string to_table(const EvalReport& report) {
  struct Row {
    std::string name;
    const Scores* scores;
    std::string tempo;
    double audio_s;
    double tracking_s;
  };
  std::vector<Row> rows;
  for (const FileScore& f : report.files) {
    rows.push_back({f.name, &f.scores, cell(f.tempo_bpm, "%.1f"), f.audio_s, f.tracking_s});
  }
  for (const MeanScore& g : report.groups) {
    rows.push_back({"group " + g.name + " (" + std::to_string(g.files) + ")", &g.scores, "",
                    g.audio_s, g.tracking_s});
  }
  const MeanScore& m = report.mean;
  rows.push_back(
      {"mean (" + std::to_string(m.files) + ")", &m.scores, "", m.audio_s, m.tracking_s});
  std::size_t width = 4;  // "file"
  for (const Row& r : rows) width = std::max(width, r.name.size());
  const int w = static_cast<int>(width);

  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %6s %6s %6s %6s %6s %6s %6s %7s %8s %8s\n", w, "file", "F",
                "Cemgil", "CMLc", "CMLt", "AMLc", "AMLt", "P", "tempo", "audio_s", "time_s");
  out += line;
  for (const Row& r : rows) {
    const Scores& s = *r.scores;
    std::snprintf(line, sizeof line, "%-*s %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %6.3f %7s %8s %8s\n",
                  w, r.name.c_str(), s.f_measure, s.cemgil, s.cmlc, s.cmlt, s.amlc, s.amlt,
                  s.p_score, r.tempo.c_str(), cell(r.audio_s, "%.1f").c_str(),
                  cell(r.tracking_s, "%.3f").c_str());
    out += line;
  }
  return out;
}

std::string to_json(const EvalReport& report) {
  ordered_json files = ordered_json::array();
  for (const FileScore& f : report.files) {
    ordered_json j{{"name", f.name}, {"input", f.input}, {"annotation", f.annotation}};
    add_measures(j, f.scores);
    j["tempo_bpm"] = json_number(f.tempo_bpm);
    j["audio_s"] = json_number(f.audio_s);
    j["tracking_s"] = json_number(f.tracking_s);
    files.push_back(std::move(j));
  }
  ordered_json doc{{"files", std::move(files)}};
  if (!report.groups.empty()) {
    ordered_json groups = ordered_json::array();
    for (const MeanScore& g : report.groups) groups.push_back(mean_json(g));
    doc["groups"] = std::move(groups);
  }
  doc["mean"] = mean_json(report.mean);
  return doc.dump(2) + '\n';
}

}  // namespace keypose::beat
