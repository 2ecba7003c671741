#include "keypose/batch/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <utility>

#include "core/atomic_file_internal.hpp"
#include "core/markup_internal.hpp"
#include "keypose/error.hpp"

namespace keypose::batch {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using detail::xml_escape;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json stats_json(const Stats& s) {
  return {{"n", s.n},           {"mean", num(s.mean)}, {"std", num(s.std)},       {"min", num(s.min)},
          {"q1", num(s.q1)},    {"median", num(s.median)}, {"q3", num(s.q3)}, {"max", num(s.max)}};
}

double quantile(const std::vector<double>& sorted, double p) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

// "12.3" with `digits` decimals; "–" for NaN.
std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string pct(double v) { return std::isfinite(v) ? fixed(100.0 * v, 1) + " %" : "–"; }
// "0.014", "3.2e-17": a p-value in two significant digits.
std::string sci(double v) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

bool is_ok(const ItemRecord& r) { return r.status == "ok"; }
bool has_bases(const ItemRecord& r) {
  return is_ok(r) && std::isfinite(r.rho_keypose[0]) && std::isfinite(r.rho_uniform[0]);
}

// A bar histogram as inline SVG.
std::string histogram_svg(const std::vector<Bin>& bins, const std::string& x_label, int digits,
                          const std::string& id) {
  constexpr double kW = 640, kH = 240, kLeft = 48, kRight = 12, kTop = 12, kBottom = 44;
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"" + id + "\" viewBox=\"0 0 640 240\" width=\"640\" height=\"240\" role=\"img\" aria-label=\"" +
                    xml_escape(x_label) + " histogram\">";
  if (bins.empty()) {
    svg += "<text x=\"320\" y=\"120\" text-anchor=\"middle\">no values</text></svg>";
    return svg;
  }
  std::size_t top = 1;
  for (const auto& b : bins) top = std::max(top, b.count);
  const double lo = bins.front().lo, hi = bins.back().hi;
  const double pw = kW - kLeft - kRight, ph = kH - kTop - kBottom;
  const auto x = [&](double v) { return kLeft + (v - lo) / (hi - lo) * pw; };
  const auto y = [&](double c) { return kTop + ph - c / static_cast<double>(top) * ph; };
  char buf[256];
  svg += "<g fill=\"#4c78a8\">";
  for (const auto& b : bins) {
    std::snprintf(buf, sizeof buf, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\"><title>%s – %s: %zu</title></rect>",
                  x(b.lo) + 1.0, y(static_cast<double>(b.count)), std::max(0.0, x(b.hi) - x(b.lo) - 2.0),
                  kTop + ph - y(static_cast<double>(b.count)), fixed(b.lo, digits).c_str(), fixed(b.hi, digits).c_str(),
                  b.count);
    svg += buf;
  }
  svg += "</g><g stroke=\"#333\"><line x1=\"48\" y1=\"196\" x2=\"628\" y2=\"196\"/><line x1=\"48\" y1=\"12\" x2=\"48\" y2=\"196\"/></g>";
  svg += "<g font-size=\"11\" text-anchor=\"middle\">";
  const std::size_t every = std::max<std::size_t>(1, (bins.size() + 9) / 10);
  for (std::size_t i = 0; i <= bins.size(); i += every) {
    const double v = i < bins.size() ? bins[i].lo : hi;
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"210\">%s</text>", x(v), fixed(v, digits).c_str());
    svg += buf;
  }
  std::snprintf(buf, sizeof buf, "<text x=\"338\" y=\"232\">%s</text>", xml_escape(x_label).c_str());
  svg += buf;
  svg += "</g><g font-size=\"11\" text-anchor=\"end\">";
  for (std::size_t c : {std::size_t{0}, top}) {
    std::snprintf(buf, sizeof buf, "<text x=\"42\" y=\"%.1f\">%zu</text>", y(static_cast<double>(c)) + 4.0, c);
    svg += buf;
  }
  svg += "</g><text font-size=\"11\" transform=\"translate(12 98) rotate(-90)\" text-anchor=\"middle\">items</text></svg>";
  return svg;
}

const char* kCss =
    "body{font:14px/1.45 system-ui,sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;color:#222}"
    "table{border-collapse:collapse;margin:.5em 0 1.5em}th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}"
    "th{background:#f3f3f3}td.l,th.l{text-align:left}tr.failed td{background:#fff0f0}"
    "code{font-size:12px}.note{color:#555;font-size:13px}h2{margin-top:1.6em}"
    ".warn{background:#fff7ed;border:1px solid #fdba74;border-radius:6px;padding:6px 10px;font-size:13px}";

}  // namespace

Stats stats(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  Stats s;
  s.n = values.size();
  if (values.empty()) {
    s.mean = s.std = s.min = s.q1 = s.median = s.q3 = s.max = kNaN;
    return s;
  }
  std::sort(values.begin(), values.end());
  double sum = 0.0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n > 1) {
    double ss = 0.0;
    for (double v : values) ss += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(ss / static_cast<double>(s.n - 1));
  } else {
    s.std = kNaN;
  }
  s.min = values.front();
  s.max = values.back();
  s.q1 = quantile(values, 0.25);
  s.median = quantile(values, 0.5);
  s.q3 = quantile(values, 0.75);
  return s;
}

std::vector<Bin> histogram(const std::vector<double>& values, double width) {
  if (!(width > 0.0)) throw OptionError("histogram: the bin width must be > 0");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(lo <= hi)) return {};
  const double first = std::floor(lo / width);
  const auto n = static_cast<std::size_t>(std::floor(hi / width) - first) + 1;
  std::vector<Bin> bins(n);
  for (std::size_t i = 0; i < n; ++i) {
    bins[i].lo = (first + static_cast<double>(i)) * width;
    bins[i].hi = bins[i].lo + width;
  }
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    auto i = static_cast<std::size_t>(std::floor(v / width) - first);
    bins[std::min(i, n - 1)].count++;
  }
  return bins;
}

Corpus aggregate(const std::vector<ItemRecord>& records) {
  Corpus c;
  c.items = records.size();
  std::array<std::vector<double>, 5> kp, un;
  std::vector<double> dk, du, ratio, tempo;
  for (const auto& r : records) {
    if (!is_ok(r)) {
      ++c.failed;
      continue;
    }
    ++c.ok;
    if (r.resumed) ++c.resumed;
    tempo.push_back(r.tempo_bpm);
    if (!has_bases(r)) continue;
    ++c.with_bases;
    for (std::size_t d = 0; d < 5; ++d) {
      kp[d].push_back(r.rho_keypose[d]);
      un[d].push_back(r.rho_uniform[d]);
    }
    dk.push_back(r.error_keypose_m);
    du.push_back(r.error_uniform_m);
    ratio.push_back(r.error_ratio);
    if (r.error_keypose_m < r.error_uniform_m) ++c.keypose_better;
  }
  for (std::size_t d = 0; d < 5; ++d) {
    c.rho_keypose[d] = stats(kp[d]);
    c.rho_uniform[d] = stats(un[d]);
  }
  c.error_keypose_m = stats(dk);
  c.error_uniform_m = stats(du);
  c.error_ratio = stats(ratio);
  c.tempo_bpm = stats(tempo);
  c.tempo_histogram = histogram(tempo, kTempoBinBpm);
  return c;
}

std::string summary_csv(const std::vector<ItemRecord>& records) {
  std::string out =
      "name,status,resumed,error_kind,error,motion,audio,frames,duration_s,tempo_bpm,beats,keyposes,dim,"
      "rho_keypose_1,rho_keypose_2,rho_keypose_3,rho_keypose_4,rho_keypose_5,"
      "rho_uniform_1,rho_uniform_2,rho_uniform_3,rho_uniform_4,rho_uniform_5,"
      "error_keypose_m,error_uniform_m,error_ratio,"
      "tempo_music_bpm,rate_hz,sync_applied,sync_offset_change_ms,sync_drift_ppm,lock_beat,lock_bar,"
      "beats_per_bar,evidence_p,observed_share,chance_share,locked,bas_fact,bas_bailando,"
      "keypose_candidate_within_1_frame_share,warnings,wall_s\n";
  const auto field = [](const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char ch : s) {
      if (ch == '"') q += '"';
      q += ch;
    }
    return q + "\"";
  };
  for (const auto& r : records) {
    out += field(r.name) + "," + r.status + "," + (r.resumed ? "1" : "0") + "," + r.error_kind + "," + field(r.error) +
           "," + field(r.motion) + "," + field(r.audio) + ",";
    const bool ok = is_ok(r);
    out += ok ? std::to_string(r.frames) + "," + report::number(r.duration_s) + "," + report::number(r.tempo_bpm) +
                    "," + std::to_string(r.beats) + "," + std::to_string(r.keyposes) + "," + std::to_string(r.dim)
              : std::string(",,,,,");
    for (double v : r.rho_keypose) out += "," + report::number(v);
    for (double v : r.rho_uniform) out += "," + report::number(v);
    out += "," + report::number(r.error_keypose_m) + "," + report::number(r.error_uniform_m) + "," +
           report::number(r.error_ratio) + ",";
    if (ok) {
      out += report::number(r.tempo_music_bpm) + "," + report::number(r.rate_hz) + "," +
             (r.sync_applied ? "1" : "0") + "," + report::number(r.sync_offset_change_ms) + "," +
             report::number(r.sync_drift_ppm) + "," + report::number(r.lock_beat) + "," +
             report::number(r.lock_bar) + "," + std::to_string(r.beats_per_bar) + "," +
             report::number(r.evidence_p) + "," + report::number(r.observed_share) + "," +
             report::number(r.chance_share) + "," + (r.locked ? "1" : "0") + "," +
             report::number(r.bas_fact) + "," + report::number(r.bas_bailando) + "," +
             report::number(r.keypose_candidate_within_1_frame_share) + "," + std::to_string(r.warnings);
    } else {
      out += ",,,,,,,,,,,,,,,";
    }
    out += "," + report::number(r.wall_s) + "\n";
  }
  return out;
}

std::string summary_json(const std::vector<ItemRecord>& records) {
  const Corpus c = aggregate(records);
  Json items = Json::array(), failures = Json::array();
  for (const auto& r : records) {
    Json j = Json::parse(record_json(r));
    j.erase("keypose_version");
    j.erase("inputs");
    j["resumed"] = r.resumed;
    items.push_back(std::move(j));
    if (!is_ok(r)) failures.push_back({{"name", r.name}, {"motion", r.motion}, {"error_kind", r.error_kind}, {"error", r.error}});
  }
  Json kp = Json::array(), un = Json::array();
  for (std::size_t d = 0; d < 5; ++d) {
    Json a = stats_json(c.rho_keypose[d]);
    a["d"] = d + 1;
    kp.push_back(std::move(a));
    Json b = stats_json(c.rho_uniform[d]);
    b["d"] = d + 1;
    un.push_back(std::move(b));
  }
  Json bins = Json::array();
  for (const auto& b : c.tempo_histogram) bins.push_back({{"lo_bpm", b.lo}, {"hi_bpm", b.hi}, {"count", b.count}});
  Json doc;
  doc["keypose_version"] = ::keypose::version();
  doc["counts"] = {{"items", c.items}, {"ok", c.ok}, {"failed", c.failed}, {"resumed", c.resumed}, {"with_bases", c.with_bases}};
  doc["items"] = std::move(items);
  doc["corpus"] = {{"rho_keypose", std::move(kp)},
                   {"rho_uniform", std::move(un)},
                   {"error_keypose_m", stats_json(c.error_keypose_m)},
                   {"error_uniform_m", stats_json(c.error_uniform_m)},
                   {"error_ratio", stats_json(c.error_ratio)},
                   {"keypose_better", c.keypose_better},
                   {"tempo_bpm", stats_json(c.tempo_bpm)},
                   {"tempo_histogram", {{"bin_width_bpm", kTempoBinBpm}, {"bins", std::move(bins)}}}};
  doc["failures"] = std::move(failures);
  return doc.dump(2) + "\n";
}

std::string corpus_html(const std::vector<ItemRecord>& records, const std::string& title) {
  const Corpus c = aggregate(records);
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + xml_escape(title) +
                  "</title><style>" + kCss + "</style></head><body>\n";
  h += "<h1>" + xml_escape(title) + "</h1>\n<p>" + std::to_string(c.items) + " items: " + std::to_string(c.ok) +
       " analysed (" + std::to_string(c.resumed) + " from an earlier run), " + std::to_string(c.failed) +
       " failed; " + std::to_string(c.with_bases) +
       " with a keypose and a uniform basis (≥ 2 keyposes) enter Table 1. keypose " + ::keypose::version() + ".</p>\n";

  // Beat-locking: which items' keyposes can be told from chance.
  {
    std::size_t ok_items = 0, locked = 0, applied = 0;
    std::string unlocked;
    for (const auto& rec : records) {
      if (!is_ok(rec)) continue;
      ++ok_items;
      if (rec.locked) ++locked;
      if (rec.sync_applied) ++applied;
      if (!rec.locked && std::isfinite(rec.evidence_p)) {
        if (!unlocked.empty()) unlocked += ", ";
        unlocked += xml_escape(rec.name);
      }
    }
    h += "<h2 id=\"evidence\">Are the keyposes beat-locked?</h2>\n<p class=\"note\">An item is beat-locked when the share "
         "of its beats with a pause in their window exceeds the share expected if the pauses' phases were uniform (exact "
         "binomial p &lt; 0.01; result.json → keypose_evidence). Beat-locked: " +
         std::to_string(locked) + " of " + std::to_string(ok_items) + " items; the sync was corrected in " +
         std::to_string(applied) + ".</p>\n";
    if (!unlocked.empty()) {
      h += "<p class=\"warn\">Not beat-locked (their keyposes cannot be told from chance): " + unlocked +
           ". Their motion may follow the bar rather than the beat (see lock bar below), or the song may be offset or "
           "another dance's: check the song and its offset, try <code>--sync auto</code>, <code>--window-centre "
           "dancer</code> or a wider <code>--window-s</code>.</p>\n";
    }
  }

  // Table 1.
  h += "<h2 id=\"table1\">Table 1 over the corpus: cumulative contribution ratio ρ(d)</h2>\n"
       "<p class=\"note\">ρ(d) = Σ<sub>i≤d</sub> λ<sub>i</sub> / Σ λ<sub>i</sub> of the basis from the keyposes and of "
       "the basis from as many uniformly spaced frames (the paper's baseline); over the " +
       std::to_string(c.with_bases) +
       " items: mean ± standard deviation (n − 1), median and interquartile range [Q1, Q3] (linear "
       "interpolation).</p>\n<table><tr><th rowspan=\"2\">d</th><th colspan=\"3\">keypose basis</th><th colspan=\"3\">uniform "
       "basis</th><th rowspan=\"2\">mean difference</th></tr><tr><th>mean ± std</th><th>median</th><th>[Q1, Q3]</th><th>mean ± "
       "std</th><th>median</th><th>[Q1, Q3]</th></tr>\n";
  for (std::size_t d = 0; d < 5; ++d) {
    const Stats& k = c.rho_keypose[d];
    const Stats& u = c.rho_uniform[d];
    h += "<tr><td>" + std::to_string(d + 1) + "</td><td>" + pct(k.mean) + " ± " + pct(k.std) + "</td><td>" +
         pct(k.median) + "</td><td>[" + pct(k.q1) + ", " + pct(k.q3) + "]</td><td>" + pct(u.mean) + " ± " + pct(u.std) +
         "</td><td>" + pct(u.median) + "</td><td>[" + pct(u.q1) + ", " + pct(u.q3) + "]</td><td>" +
         (std::isfinite(k.mean) && std::isfinite(u.mean) ? fixed(100.0 * (k.mean - u.mean), 1) + " pt" : "–") +
         "</td></tr>\n";
  }
  h += "</table>\n";

  // Errors.
  const Stats& r = c.error_ratio;
  h += "<h2 id=\"errors\">Reconstruction error: (d″ − d′) / d′</h2>\n<p class=\"note\">d′ = Σ<sub>t</sub> ‖P<sup>l</sup>(t) − "
       "P(t)‖ with the keypose basis, d″ the same with the uniform basis (eq. 12), at each item's d. A positive ratio: "
       "the keyposes reconstruct the dance better. Keypose basis better in " +
       std::to_string(c.keypose_better) + " of " + std::to_string(c.with_bases) + " items.</p>\n";
  h += "<table><tr><th class=\"l\"></th><th>n</th><th>mean</th><th>std</th><th>min</th><th>Q1</th><th>median</th><th>Q3</th><th>max</th></tr>\n";
  const auto row = [&](const std::string& label, const Stats& s, int digits, double scale) {
    const auto f = [&](double v) { return fixed(v * scale, digits); };
    h += "<tr><td class=\"l\">" + label + "</td><td>" + std::to_string(s.n) + "</td><td>" + f(s.mean) + "</td><td>" +
         f(s.std) + "</td><td>" + f(s.min) + "</td><td>" + f(s.q1) + "</td><td>" + f(s.median) + "</td><td>" + f(s.q3) +
         "</td><td>" + f(s.max) + "</td></tr>\n";
  };
  row("(d″ − d′) / d′, %", r, 1, 100.0);
  row("d′ (keypose), m", c.error_keypose_m, 2, 1.0);
  row("d″ (uniform), m", c.error_uniform_m, 2, 1.0);
  h += "</table>\n";
  std::vector<double> ratios;
  for (const auto& rec : records) {
    if (has_bases(rec) && std::isfinite(rec.error_ratio)) ratios.push_back(100.0 * rec.error_ratio);
  }
  double width = 5.0;
  if (!ratios.empty()) {
    const auto [mn, mx] = std::minmax_element(ratios.begin(), ratios.end());
    const double span = *mx - *mn;
    for (double w : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0}) {
      width = w;
      if (span / w <= 20.0) break;
    }
  }
  h += histogram_svg(histogram(ratios, width), "(d″ − d′) / d′ (%)", 0, "ratio-histogram") + "\n";

  // Tempo.
  h += "<h2 id=\"tempo\">Tempo</h2>\n<p class=\"note\">The tracker's tempo of every analysed item, bins of " +
       fixed(kTempoBinBpm, 0) + " BPM. Median " + fixed(c.tempo_bpm.median, 1) + " BPM, range " +
       fixed(c.tempo_bpm.min, 1) + "–" + fixed(c.tempo_bpm.max, 1) + " BPM.</p>\n";
  h += histogram_svg(c.tempo_histogram, "tempo (BPM)", 0, "tempo-histogram") + "\n";

  // Failures.
  h += "<h2 id=\"failures\">Failures (" + std::to_string(c.failed) + ")</h2>\n";
  if (c.failed == 0) {
    h += "<p>None.</p>\n";
  } else {
    h += "<table><tr><th class=\"l\">item</th><th class=\"l\">kind</th><th class=\"l\">error</th></tr>\n";
    for (const auto& rec : records) {
      if (is_ok(rec)) continue;
      h += "<tr class=\"failed\"><td class=\"l\">" + xml_escape(rec.name) + "</td><td class=\"l\">" +
           xml_escape(rec.error_kind) + "</td><td class=\"l\"><code>" + xml_escape(rec.error) + "</code></td></tr>\n";
    }
    h += "</table>\n";
  }

  // Every item.
  h += "<h2 id=\"items\">Items</h2>\n<table><tr><th class=\"l\">item</th><th class=\"l\">status</th><th>duration (s)</th>"
       "<th>tempo (BPM)</th><th>keyposes</th><th>beat-locked (p)</th><th>lock beat / bar</th><th>sync</th>"
       "<th>ρ(3) keypose</th><th>ρ(3) uniform</th><th>(d″ − d′) / d′</th><th>time (s)</th></tr>\n";
  for (const auto& rec : records) {
    const bool ok = is_ok(rec);
    h += std::string("<tr") + (ok ? "" : " class=\"failed\"") + "><td class=\"l\">" + xml_escape(rec.name) +
         "</td><td class=\"l\">" + xml_escape(rec.status) + (rec.resumed ? " (earlier run)" : "") + "</td><td>" +
         (ok ? fixed(rec.duration_s, 1) : "–") + "</td><td>" + (ok ? fixed(rec.tempo_bpm, 1) : "–") + "</td><td>" +
         (ok ? std::to_string(rec.keyposes) : "–") + "</td><td>" +
         (ok && std::isfinite(rec.evidence_p) ? std::string(rec.locked ? "yes" : "<b>no</b>") + " (" + sci(rec.evidence_p) + ")" : "–") +
         "</td><td>" + (ok ? fixed(rec.lock_beat, 2) + " / " + fixed(rec.lock_bar, 2) + " (" + std::to_string(rec.beats_per_bar) + ")" : "–") +
         "</td><td>" + (ok && rec.sync_applied ? fixed(rec.sync_offset_change_ms, 0) + " ms, " + fixed(rec.sync_drift_ppm, 0) + " ppm" : "–") +
         "</td><td>" + pct(ok ? rec.rho_keypose[2] : kNaN) +
         "</td><td>" + pct(ok ? rec.rho_uniform[2] : kNaN) + "</td><td>" + pct(ok ? rec.error_ratio : kNaN) + "</td><td>" + fixed(rec.wall_s, 1) +
         "</td></tr>\n";
  }
  h += "</table>\n<p class=\"note\">Per item: <code>&lt;name&gt;/result.json</code> and its report; every number of this "
       "page is in <code>summary.json</code> and <code>summary.csv</code> (docs/batch.md).</p>\n</body></html>\n";
  return h;
}

std::vector<std::string> write_summary(const std::vector<ItemRecord>& records, const std::string& out_dir) {
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out_dir + ": cannot create the folder: " + ec.message());
  const std::vector<std::pair<std::string, std::string>> files = {
      {"summary.csv", summary_csv(records)},
      {"summary.json", summary_json(records)},
      {"corpus.html", corpus_html(records, "keypose batch: " + fs::absolute(out).lexically_normal().filename().string())}};
  std::vector<std::string> written;
  for (const auto& [name, text] : files) {
    detail::write_file_atomically(out / name, text);
    written.push_back((out / name).string());
  }
  return written;
}

}  // namespace keypose::batch
