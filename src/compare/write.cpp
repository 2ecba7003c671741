// compare.json and compare.html (docs/compare.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "keypose/compare/compare.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"
#include "keypose/vocab/vocabulary.hpp"

namespace keypose::compare {

namespace {

using nlohmann::json;

/// The page shows the dancers at most this often, Hz (its data stays a few MB for 4 minutes).
constexpr double kPageRateHz = 12.5;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
template <typename T>
json opt(const std::optional<T>& v) {
  if (!v) return nullptr;
  if constexpr (std::is_floating_point_v<T>) return num(*v);
  return json(*v);
}

json side_json(const Side& s) {
  return {{"input", s.input},
          {"motion", s.motion},
          {"song", s.song},
          {"duration_s", s.duration_s},
          {"song_start_s", s.song_start_s},
          {"rate_hz", s.rate_hz},
          {"frames", s.frames},
          {"points", s.points},
          {"keyposes", s.keyposes},
          {"tempo_bpm", num(s.tempo_bpm)},
          {"beat_locked", s.beat_locked},
          {"beat_lock_p", num(s.beat_lock_p)}};
}

json parts_json(const std::vector<PartError>& parts) {
  json j = json::object();
  for (const auto& p : parts) j[to_string(p.part)] = num(p.rms_m);
  return j;
}

json document(const Result& r) {
  json kps = json::array();
  for (const auto& k : r.keyposes) {
    kps.push_back({{"index", k.index},
                   {"frame", k.frame},
                   {"hit", k.hit},
                   {"outside", k.outside},
                   {"offset_s", opt(k.offset_s)},
                   {"beat_offset_s", opt(k.beat_offset_s)},
                   {"ref_beat_offset_s", num(k.ref_beat_offset_s)},
                   {"ref_still_s", opt(k.ref_still_s)},
                   {"still_s", opt(k.still_s)},
                   {"ref_time_s", num(k.ref_time_s)},
                   {"aligned_s", num(k.aligned_s)},
                   {"other_frame", opt(k.other_frame)},
                   {"other_time_s", opt(k.other_time_s)},
                   {"pose_error_m", opt(k.pose_error_m)},
                   {"parts", k.parts.empty() ? json(nullptr) : parts_json(k.parts)},
                   {"worst_part", k.worst_part ? json(to_string(*k.worst_part)) : json(nullptr)},
                   {"class", opt(k.vocabulary_class)},
                   {"class_label", k.vocabulary_class && *k.vocabulary_class >= 0
                                       ? json(vocab::class_label(
                                             static_cast<std::size_t>(*k.vocabulary_class)))
                                       : json(nullptr)},
                   {"score", k.score},
                   {"rank", k.rank}});
  }
  const Summary& s = r.summary;
  json worst = json::array();
  for (std::size_t i : s.worst) {
    const auto& k = r.keyposes[i];
    worst.push_back({{"index", k.index},
                     {"frame", k.frame},
                     {"pose_error_m", opt(k.pose_error_m)},
                     {"part", k.worst_part ? json(to_string(*k.worst_part)) : json(nullptr)}});
  }
  json part_means = json::object();
  for (std::size_t p = 0; p < s.part_mean_m.size(); ++p) {
    if (std::isfinite(s.part_mean_m[p]))
      part_means[to_string(static_cast<Part>(p))] = s.part_mean_m[p];
  }
  char text[512];
  if (std::isfinite(s.mean_offset_s) && std::isfinite(s.mean_pose_error_m)) {
    const double mean_ms = std::round(1000.0 * std::abs(s.mean_offset_s));
    char timing[96];
    if (mean_ms == 0.0) {
      std::snprintf(timing, sizeof timing, "on time on average");
    } else {
      std::snprintf(timing, sizeof timing, "on average %.0f ms %s", mean_ms,
                    s.mean_offset_s < 0.0 ? "early" : "late");
    }
    std::snprintf(text, sizeof text,
                  "%zu of %zu keyposes hit; %s (spread %.0f ms); pose off by %.0f mm on average; "
                  "score %.0f / 100 (%s)",
                  s.hits, s.keyposes, timing,
                  std::isfinite(s.sd_offset_s) ? 1000.0 * s.sd_offset_s : 0.0,
                  1000.0 * s.mean_pose_error_m, s.score, s.grade.c_str());
  } else {  // nothing hit: no timing, no pose to speak of
    std::snprintf(text, sizeof text, "%zu of %zu keyposes hit; score %.0f / 100 (%s)", s.hits,
                  s.keyposes, s.score, s.grade.c_str());
  }
  const Normalisation& n = r.normalisation;
  const Alignment& a = r.alignment;
  return {
      {"ref", side_json(r.ref)},
      {"other", side_json(r.other)},
      {"normalisation",
       {{"points", n.points},
        {"dropped_ref", n.dropped_ref},
        {"dropped_other", n.dropped_other},
        {"root", n.root},
        {"heading", n.heading},
        {"body_scale", n.body_scale},
        {"scale_from", n.scale_from},
        {"scale_lengths", n.scale_lengths},
        {"what",
         "points matched by name; each pose moved to its body centre (root), turned so that the "
         "heading pair's line is the x axis (heading), OTHER's lengths multiplied by body_scale "
         "(the median ratio of REF's to OTHER's bone lengths)"}}},
      {"alignment",
       {{"method", a.method},
        {"reason", a.reason},
        {"beat_shift", a.beat_shift},
        {"ref_s", a.ref_s},
        {"other_s", a.other_s}}},
      {"keyposes", std::move(kps)},
      {"summary",
       {{"keyposes", s.keyposes},
        {"hits", s.hits},
        {"hit_share",
         s.keyposes ? static_cast<double>(s.hits) / static_cast<double>(s.keyposes) : 0.0},
        {"missed", s.missed},
        {"timing",
         {{"mean_offset_s", num(s.mean_offset_s)},
          {"sd_offset_s", num(s.sd_offset_s)},
          {"mean_abs_offset_s", num(s.mean_abs_offset_s)},
          {"mean_beat_offset_s", num(s.mean_beat_offset_s)},
          {"sd_beat_offset_s", num(s.sd_beat_offset_s)}}},
        {"pose",
         {{"mean_error_m", num(s.mean_pose_error_m)}, {"parts_m", part_means}, {"worst", worst}}},
        {"score", s.score},
        {"grade", s.grade},
        {"text", text}}},
      {"warnings", r.warnings},
  };
}

// The poses for the page as a JSON array text: every step-th frame, millimetres as integers
// (written directly: a 4-minute pair is ~400,000 numbers).
std::string poses_text(const std::vector<double>& poses_m, std::size_t points, double rate_hz,
                       std::size_t& step) {
  step = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(rate_hz / kPageRateHz)));
  const std::size_t frames = points ? poses_m.size() / (points * 3) : 0;
  std::string out = "[";
  out.reserve(frames / step * points * 3 * 5 + 2);
  char buf[24];
  bool first = true;
  for (std::size_t f = 0; f < frames; f += step) {
    for (std::size_t k = 0; k < points * 3; ++k) {
      const double v = poses_m[f * points * 3 + k];
      if (!first) out += ',';
      first = false;
      if (std::isfinite(v)) {
        const int n = std::snprintf(buf, sizeof buf, "%ld", std::lround(1000.0 * v));
        out.append(buf, static_cast<std::size_t>(n));
      } else {
        out += "null";
      }
    }
  }
  out += ']';
  return out;
}

constexpr const char* kPage = R"PAGE(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>keypose compare</title>
<style>
body{font:14px system-ui,sans-serif;margin:1.5em;color:#222}
h1{font-size:1.3em} .summary{background:#f4f4f8;padding:.6em 1em;border-radius:6px}
#stage{display:flex;gap:1em;align-items:flex-start} canvas{border:1px solid #ccc;background:#fff}
table{border-collapse:collapse;margin-top:1em} th,td{padding:2px 8px;border-bottom:1px solid #ddd;text-align:right}
th{cursor:pointer;background:#eee;position:sticky;top:0} tr.missed td{color:#b00} tr:hover td{background:#ffd}
.controls{margin:.5em 0} .warn{color:#a60}
</style></head><body>
<h1>keypose compare</h1>
<p class="summary" id="summary"></p>
<div class="controls"><button id="play">play</button> <input type="range" id="time" min="0" max="1000" value="0" style="width:50em">
 <span id="clock"></span></div>
<div id="stage"><canvas id="view" width="720" height="420"></canvas></div>
<p id="method"></p>
<table id="table"><thead><tr></tr></thead><tbody></tbody></table>
<ul id="warnings" class="warn"></ul>
<script id="data" type="application/json">@DATA@</script>
<script>
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const C = D.compare, S = C.summary;
document.getElementById("summary").textContent = S.text;
document.getElementById("method").textContent = "Alignment: " + C.alignment.method + " (" + C.alignment.reason +
  "). Normalised: root at the body centre, heading, OTHER scaled by " + C.normalisation.body_scale.toFixed(4) +
  " (" + C.normalisation.scale_from + "); " + C.normalisation.points.length + " points matched by name.";
for (const w of C.warnings) { const li = document.createElement("li"); li.textContent = w; document.getElementById("warnings").appendChild(li); }
function interp(x, y, t) {
  let k = 1;
  if (t >= x[x.length - 1]) k = x.length - 1; else if (t > x[0]) { while (x[k] < t) k++; }
  return y[k - 1] + (t - x[k - 1]) / (x[k] - x[k - 1]) * (y[k] - y[k - 1]);
}
const P = D.points, ref = D.ref, oth = D.other;
const t0 = C.ref.song_start_s, t1 = t0 + C.ref.duration_s;
let t = t0, playing = false, last = null;
const slider = document.getElementById("time");
function poseAt(side, songS) {
  const f = Math.round((songS - side.start) * side.rate / side.step);
  const n = side.poses.length / (P * 3);
  if (f < 0 || f >= n) return null;
  return side.poses.slice(f * P * 3, (f + 1) * P * 3);
}
function draw() {
  const cv = document.getElementById("view"), g = cv.getContext("2d");
  g.clearRect(0, 0, cv.width, cv.height);
  const to = interp(C.alignment.ref_s, C.alignment.other_s, t);
  const panels = [[poseAt(ref, t), "REF", "#1f5fbf", 180], [poseAt(oth, to), "OTHER", "#d0501f", 540]];
  const s = 0.17, base = 235;
  for (const [p, name, colour, cx] of panels) {
    g.fillStyle = "#444"; g.fillText(name, cx - 15, 20);
    if (!p) { g.fillText("(outside)", cx - 25, 200); continue; }
    const X = (i) => cx + s * p[i * 3], Y = (i) => base - s * p[i * 3 + 1];
    g.strokeStyle = colour; g.lineWidth = 3;
    for (const [a, b, c, d] of D.bones) {
      g.beginPath(); g.moveTo((X(a) + X(b)) / 2, (Y(a) + Y(b)) / 2); g.lineTo((X(c) + X(d)) / 2, (Y(c) + Y(d)) / 2); g.stroke();
    }
    g.fillStyle = colour;
    for (let i = 0; i < P; i++) { g.beginPath(); g.arc(X(i), Y(i), 2.5, 0, 7); g.fill(); }
  }
  document.getElementById("clock").textContent = "REF " + t.toFixed(2) + " s  ·  OTHER " + to.toFixed(2) + " s (song time)";
  slider.value = Math.round(1000 * (t - t0) / (t1 - t0));
}
slider.oninput = () => { t = t0 + slider.value / 1000 * (t1 - t0); draw(); };
document.getElementById("play").onclick = () => { playing = !playing; last = null; if (playing) requestAnimationFrame(tick); };
function tick(now) {
  if (!playing) return;
  if (last !== null) t += (now - last) / 1000;
  last = now;
  if (t > t1) { t = t0; }
  draw(); requestAnimationFrame(tick);
}
const mm = (v) => v === null || v === undefined ? "" : Math.round(1000 * v);
const cols = [["rank", (k) => k.rank], ["keypose", (k) => k.index], ["REF frame", (k) => k.frame],
  ["REF s", (k) => k.ref_time_s.toFixed(2)], ["hit", (k) => k.hit ? "yes" : (k.outside ? "outside" : "MISSED")],
  ["offset ms", (k) => mm(k.offset_s)], ["vs beat ms", (k) => mm(k.beat_offset_s)],
  ["pose mm", (k) => mm(k.pose_error_m)], ["arms mm", (k) => mm(k.parts && k.parts.arms)],
  ["legs mm", (k) => mm(k.parts && k.parts.legs)], ["trunk mm", (k) => mm(k.parts && k.parts.trunk)],
  ["head mm", (k) => mm(k.parts && k.parts.head)], ["worst part", (k) => k.worst_part || ""],
  ["class", (k) => k.class_label === null ? "" : k.class_label], ["score", (k) => k.score.toFixed(0)]];
const rows = C.keyposes.slice();
let sortCol = 0, sortDir = 1;
function render() {
  const head = document.querySelector("#table thead tr"); head.innerHTML = "";
  cols.forEach(([name], i) => { const th = document.createElement("th"); th.textContent = name + (i === sortCol ? (sortDir > 0 ? " ▲" : " ▼") : "");
    th.onclick = () => { if (sortCol === i) sortDir = -sortDir; else { sortCol = i; sortDir = 1; } render(); }; head.appendChild(th); });
  const key = cols[sortCol][1];
  rows.sort((a, b) => { const x = key(a), y = key(b); const nx = parseFloat(x), ny = parseFloat(y);
    const c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : String(x).localeCompare(String(y)); return sortDir * c; });
  const body = document.querySelector("#table tbody"); body.innerHTML = "";
  for (const k of rows) { const tr = document.createElement("tr"); if (!k.hit) tr.className = "missed";
    for (const [, f] of cols) { const td = document.createElement("td"); td.textContent = f(k); tr.appendChild(td); }
    tr.onclick = () => { t = k.ref_time_s; draw(); }; body.appendChild(tr); }
}
render(); draw();
</script></body></html>
)PAGE";

}  // namespace

std::string compare_json(const Result& result) { return document(result).dump(2) + "\n"; }

std::string compare_html(const Result& result) {
  const std::size_t points = result.normalisation.points.size();
  std::size_t rs = 1, os = 1;
  const std::string ref_poses = poses_text(result.ref_poses_m, points, result.ref.rate_hz, rs);
  const std::string other_poses =
      poses_text(result.other_poses_m, points, result.other.rate_hz, os);
  json data = {{"compare", document(result)}, {"points", points}};
  data["ref"] = {{"rate", result.ref.rate_hz},
                 {"start", result.ref.song_start_s},
                 {"step", rs},
                 {"poses", "@REF_POSES@"}};
  data["other"] = {{"rate", result.other.rate_hz},
                   {"start", result.other.song_start_s},
                   {"step", os},
                   {"poses", "@OTHER_POSES@"}};
  data["bones"] = result.bones;
  std::string text = data.dump();
  // The poses are numbers only: spliced in after the escaping below has nothing to do in them.
  // Inside <script>: no "</" may end the element early.
  std::string safe;
  safe.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      safe += "<\\/";
      ++i;
    } else {
      safe += text[i];
    }
  }
  for (const auto& [mark, poses] :
       {std::pair<const char*, const std::string*>{"\"@REF_POSES@\"", &ref_poses},
        std::pair<const char*, const std::string*>{"\"@OTHER_POSES@\"", &other_poses}}) {
    const auto p = safe.find(mark);
    safe.replace(p, std::strlen(mark), *poses);
  }
  std::string page = kPage;
  const auto at = page.find("@DATA@");
  page.replace(at, 6, safe);
  return page;
}

std::vector<std::string> write_compare(const Result& result, const std::string& out_dir) {
  if (out_dir.empty()) throw InputError("--out: an empty folder name (an unset shell variable?)");
  return report::write_files(
      out_dir, {{"compare.json", compare_json(result)}, {"compare.html", compare_html(result)}});
}

}  // namespace keypose::compare
