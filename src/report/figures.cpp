#include "keypose/report/figures.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include "core/markup_internal.hpp"
#include "keypose/error.hpp"
#include "keypose/reduce/pca.hpp"

namespace keypose::report {

void FigureOptions::validate() const {
  auto range = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream ss;
      ss << "figures: " << name << " = " << v << " is outside [" << lo << ", " << hi << "]";
      throw OptionError(ss.str());
    }
  };
  range("width_px", width_px, 300, 4000);
  range("timeline_height_px", timeline_height_px, 150, 4000);
  range("latent_height_px", latent_height_px, 200, 4000);
  range("gallery_cell_px", gallery_cell_px, 40, 1000);
  range("font_px", font_px, 6, 40);
  range("trajectory_tolerance_px", trajectory_tolerance_px, 0, 10);
  range("azimuth_deg", azimuth_deg, -360, 360);
  range("elevation_deg", elevation_deg, -90, 90);
}

namespace {

// Colours: Okabe–Ito (told apart in colour-blind vision), with a dark ink for text and axes.
constexpr const char* kInk = "#222222";
constexpr const char* kMuted = "#666666";
constexpr const char* kGrid = "#e4e4e4";
constexpr const char* kGlobal = "#0072B2";   // E_G
constexpr const char* kLocal = "#D55E00";    // E_L
constexpr const char* kKeypose = "#009E73";  // keyposes, in every figure
constexpr const char* kBeat = "#7a7a7a";
constexpr const char* kTrajectory = "#0072B2";

constexpr double kCharWidthEm = 0.55;
constexpr const char* kTooSmall =
    "the figure is too small for its labels (a larger width or height, or a smaller font)";  // average
                                                                                             // advance
                                                                                             // of a
                                                                                             // sans-serif
                                                                                             // character,
                                                                                             // for
                                                                                             // layout

// ---------------------------------------------------------------------------------------------
// Text and numbers

/// Appends v rounded to 0.1 (user units): "12", "12.3", "-0.5"; never "-0".
void append_num(std::string& out, double v) {
  assert(std::isfinite(v));
  long long t = std::llround(v * 10.0);
  if (t < 0) {
    out += '-';
    t = -t;
  }
  out += std::to_string(t / 10);
  if (t % 10 != 0) {
    out += '.';
    out += static_cast<char>('0' + t % 10);
  }
}

std::string num(double v) {
  std::string s;
  append_num(s, v);
  return s;
}

/// A short text for a time: "12.36 s".
std::string seconds_text(double t_s) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.2f s", t_s);
  return buf;
}

/// The name of the motion: the last component of its source path.
std::string motion_name(const motion::Clip& clip) {
  std::filesystem::path p(clip.source());
  if (p.filename().empty()) p = p.parent_path();
  std::string name = p.filename().string();
  if (name.empty()) name = clip.source();
  return name.empty() ? "motion" : name;
}

double text_width(std::string_view s, double font_px) {
  // Count code points, not bytes.
  std::size_t n = 0;
  for (char ch : s) n += (static_cast<unsigned char>(ch) & 0xC0) != 0x80;
  return static_cast<double>(n) * kCharWidthEm * font_px;
}

// ---------------------------------------------------------------------------------------------
// Axis ticks: 1, 2, 5 × 10^k

struct Ticks {
  std::vector<double> values;
  double step = 1.0;
};

double nice_step(double span, int target) {
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double n = raw / mag;
  return (n < 1.5 ? 1.0 : n < 3.0 ? 2.0 : n < 7.0 ? 5.0 : 10.0) * mag;
}

Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  if (!(hi > lo)) hi = lo + 1.0;
  t.step = nice_step(hi - lo, target);
  if (!std::isfinite(t.step) || !(t.step > 0) || (hi - lo) / t.step > 1000) {  // degenerate span
    t.step = hi - lo;
    t.values = {lo, hi};
    return t;
  }
  const double first = std::ceil(lo / t.step - 1e-9);
  for (double i = first;; i += 1.0) {
    const double v = i * t.step;
    if (v > hi + t.step * 1e-9) break;
    t.values.push_back(std::abs(v) < t.step * 1e-9 ? 0.0 : v);
  }
  return t;
}

std::string tick_label(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 12);
  char buf[64];
  if (std::abs(v) >= 1e6 || step < 1e-6)
    std::snprintf(buf, sizeof buf, "%.3g", v);
  else
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // no "-0.0"
  if (!s.empty() && s[0] == '-') s = "\xE2\x88\x92" + s.substr(1);  // a real minus sign
  return s;
}

// ---------------------------------------------------------------------------------------------
// The document

class Svg {
 public:
  Svg(double width, double height, std::string_view title, std::string_view desc,
      const FigureOptions& o)
      : font_(o.font_px) {
    s_ += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    s_ += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + num(width) +
          "\" height=\"" + num(height) + "\" viewBox=\"0 0 " + num(width) + " " + num(height) +
          "\" font-family=\"sans-serif\" font-size=\"" + num(font_) + "\" fill=\"" + kInk + "\">\n";
    s_ += "<title>" + ::keypose::detail::xml_escape(title) + "</title>\n";
    s_ += "<desc>" + ::keypose::detail::xml_escape(desc) + "</desc>\n";
    s_ += "<rect x=\"0\" y=\"0\" width=\"" + num(width) + "\" height=\"" + num(height) +
          "\" fill=\"#ffffff\"/>\n";
  }
  std::string& raw() { return s_; }
  double font() const { return font_; }

  /// <text> at (x, y) (baseline); `attrs` are extra attributes written as given.
  void text(double x, double y, std::string_view content, std::string_view attrs = {}) {
    s_ += "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\"";
    if (!attrs.empty()) {
      s_ += ' ';
      s_ += attrs;
    }
    s_ += '>';
    s_ += ::keypose::detail::xml_escape(content);
    s_ += "</text>\n";
  }
  /// A letter with a subscript, e.g. E_G: "E" + small "G" below the baseline, then `rest`.
  void subscripted(double x, double y, std::string_view base, std::string_view sub,
                   std::string_view rest, std::string_view attrs = {}) {
    s_ += "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\"";
    if (!attrs.empty()) {
      s_ += ' ';
      s_ += attrs;
    }
    s_ += '>' + ::keypose::detail::xml_escape(base) + "<tspan font-size=\"" + num(font_ * 0.72) +
          "\" dy=\"" + num(font_ * 0.28) + "\">" + ::keypose::detail::xml_escape(sub) + "</tspan>";
    if (!rest.empty()) {
      // dx, not a leading space: renderers differ on spaces at the start of a tspan.
      s_ += "<tspan dx=\"" + num(font_ * 0.3) + "\" dy=\"" + num(-font_ * 0.28) + "\">" +
            ::keypose::detail::xml_escape(rest) + "</tspan>";
    }
    s_ += "</text>\n";
  }
  /// The visible heading of a figure (when titles are on). Returns the height it takes.
  double heading(double x, std::string_view content, bool on) {
    if (!on) return 6.0;
    text(x, font_ * 1.15 + 8.0, content,
         "font-size=\"" + num(font_ * 1.15) + "\" font-weight=\"bold\"");
    return font_ * 1.15 + 16.0;
  }
  std::string finish() {
    s_ += "</svg>\n";
    return std::move(s_);
  }

 private:
  std::string s_;
  double font_;
};

/// Path data built from move/line commands, with counts for the caller.
class PathData {
 public:
  void move(double x, double y) {
    d_ += 'M';
    append_num(d_, x);
    d_ += ' ';
    append_num(d_, y);
    last_ = 'M';
    ++subpaths_;
  }
  void line(double x, double y) {
    d_ += last_ == 'L' ? ' ' : 'L';
    append_num(d_, x);
    d_ += ' ';
    append_num(d_, y);
    last_ = 'L';
  }
  /// Raw relative commands after a move (e.g. "v-7", "h8l-4 7z").
  void append(std::string_view cmds) {
    d_ += cmds;
    last_ = '?';
  }
  bool empty() const { return d_.empty(); }
  std::size_t subpaths() const { return subpaths_; }
  const std::string& d() const { return d_; }

 private:
  std::string d_;
  char last_ = 0;
  std::size_t subpaths_ = 0;
};

/// <path id=… d=… attrs/>; nothing when empty.
void put_path(Svg& svg, std::string_view id, const PathData& d, std::string_view attrs) {
  std::string& s = svg.raw();
  s += "<path";
  if (!id.empty()) {
    s += " id=\"";
    s += id;
    s += '"';
  }
  s += " d=\"";
  s += d.empty() ? std::string("M0 0") : d.d();
  s += "\" ";
  s += attrs;
  s += "/>\n";
}

/// A figure that cannot be drawn: its heading and "not available: why".
std::string not_available(std::string_view heading, std::string_view paper_ref,
                          std::string_view why, const std::string& name, const FigureOptions& o) {
  const double w = o.width_px;
  const double h = std::max(120.0, o.font_px * 9.0);
  const std::string title = std::string(heading) + " \xE2\x80\x94 " + name;
  Svg svg(w, h, title + ": not available: " + std::string(why),
          std::string(paper_ref) + ". Not available: " + std::string(why), o);
  const double top = svg.heading(16, title, true);
  svg.raw() += "<rect x=\"16\" y=\"" + num(top) + "\" width=\"" + num(w - 32) + "\" height=\"" +
               num(h - top - 12) +
               "\" fill=\"#fafafa\" stroke=\"#bbbbbb\" stroke-dasharray=\"6 4\"/>\n";
  svg.text(w / 2, top + (h - top - 12) / 2 + o.font_px * 0.35, "not available: " + std::string(why),
           std::string("text-anchor=\"middle\" fill=\"") + kMuted + "\" font-size=\"" +
               num(o.font_px * 1.1) + "\" class=\"not-available\"");
  return svg.finish();
}

// ---------------------------------------------------------------------------------------------
// Legend: glyph + label items laid out left to right, wrapping.

struct LegendItem {
  std::string glyph;  // SVG drawn in a 22 × 10 box whose top-left is (0, 0), via a translate
  std::string base, sub, rest;  // label: base + subscript + rest (sub may be empty)
};

/// Draws the legend from (x, y) (top) within width; returns the height used.
double legend(Svg& svg, double x0, double y0, double width, const std::vector<LegendItem>& items) {
  const double f = svg.font();
  const double row_h = f * 1.5;
  double x = x0, y = y0;
  for (const auto& it : items) {
    const double label_w = text_width(it.base + it.sub + it.rest, f) + 26.0 + 16.0;
    if (x > x0 && x + label_w > x0 + width) {
      x = x0;
      y += row_h;
    }
    svg.raw() += "<g transform=\"translate(" + num(x) + " " + num(y + row_h / 2 - 5) + ")\">" +
                 it.glyph + "</g>\n";
    const double ty = y + row_h / 2 + f * 0.35;
    if (it.sub.empty())
      svg.text(x + 26, ty, it.base + it.rest);
    else
      svg.subscripted(x + 26, ty, it.base, it.sub, it.rest);
    x += label_w;
  }
  return (y - y0) + row_h;
}

// ---------------------------------------------------------------------------------------------
// Fig. 1 top: the timeline

/// Adds one energy curve to `d`: a subpath per run of defined values (NaN breaks the line). With
/// decimation, a run longer than twice its pixel columns keeps, per column, its minimum and its
/// maximum in time order (plus the run's first and last value), which draws the same picture.
void energy_curve(PathData& d, const std::vector<double>& e, double rate_hz, double x0,
                  double px_per_s, double y_bottom, double px_per_unit, bool decimate) {
  const std::size_t n = e.size();
  auto xf = [&](std::size_t f) { return x0 + static_cast<double>(f) / rate_hz * px_per_s; };
  auto yv = [&](double v) { return y_bottom - v * px_per_unit; };
  std::size_t i = 0;
  while (i < n) {
    while (i < n && !std::isfinite(e[i])) ++i;
    if (i == n) break;
    const std::size_t a = i;
    while (i < n && std::isfinite(e[i])) ++i;
    const std::size_t b = i;  // run [a, b)
    d.move(xf(a), yv(e[a]));
    if (b - a == 1) {
      d.append("h0.1");  // a lone defined value: a dot (round caps)
      continue;
    }
    const double columns = (xf(b - 1) - xf(a));
    if (!decimate || static_cast<double>(b - a) <= 2.0 * columns + 2.0) {
      for (std::size_t f = a + 1; f < b; ++f) d.line(xf(f), yv(e[f]));
      continue;
    }
    // Min/max per pixel column, the column read from x as written (0.1 px), so that a point
    // is counted in the column where it is drawn.
    auto column = [&](std::size_t f) { return std::llround(xf(f) * 10.0) / 10; };
    std::size_t f = a + 1;
    while (f < b - 1) {
      const long long c = column(f);
      std::size_t lo = f, hi = f;
      while (f < b - 1 && column(f) == c) {
        if (e[f] < e[lo]) lo = f;
        if (e[f] > e[hi]) hi = f;
        ++f;
      }
      const std::size_t p = std::min(lo, hi), q = std::max(lo, hi);
      d.line(xf(p), yv(e[p]));
      if (q != p) d.line(xf(q), yv(e[q]));
    }
    d.line(xf(b - 1), yv(e[b - 1]));
  }
}

std::string timeline_svg(const pipeline::AnalyzeResult& r, const FigureOptions& o,
                         const std::string& name) {
  static constexpr const char* kHeading = "Motion energy, beats and keyposes";
  static constexpr const char* kRef =
      "Fig. 1 (top) of Perera et al.: global energy E_G and local energy E_L (m/s) over motion "
      "time, their thresholds, beats, pause candidates and keyposes";
  const auto& clip = r.clip;
  const auto& p = r.pauses;
  const std::size_t n = clip.frames();
  if (n < 2 || !(clip.rate_hz() > 0)) {
    return not_available(kHeading, kRef, "the motion has fewer than 2 frames", name, o);
  }
  if (p.energy_global_m_s.size() != n || p.energy_local_m_s.size() != n) {
    return not_available(kHeading, kRef, "no energy was computed for this motion", name, o);
  }
  double e_max = 0.0;
  bool any = false;
  for (const auto* e : {&p.energy_global_m_s, &p.energy_local_m_s}) {
    for (double v : *e) {
      if (std::isfinite(v)) {
        e_max = std::max(e_max, v);
        any = true;
      }
    }
  }
  if (!any) {
    return not_available(kHeading, kRef,
                         "the energy is undefined at every frame (no frame whose differentiation "
                         "window holds only valid frames)",
                         name, o);
  }
  for (double t : {p.threshold_global_m_s, p.threshold_local_m_s}) {
    if (std::isfinite(t)) e_max = std::max(e_max, t);
  }
  if (!(e_max > 0)) e_max = 1.0;

  const double f = o.font_px;
  const double w = o.width_px, h = o.timeline_height_px;
  const double duration_s = static_cast<double>(n - 1) / clip.rate_hz();
  std::ostringstream desc;
  desc << kRef << ". Motion " << name << ": " << n << " frames at " << clip.rate_hz() << " Hz; "
       << r.beats_motion_s.size() << " beats, " << p.candidates.size() << " pause candidates, "
       << r.keyposes.keyposes.size() << " keyposes.";
  Svg svg(w, h, std::string(kHeading) + " \xE2\x80\x94 " + name, desc.str(), o);
  double top = svg.heading(12, std::string(kHeading) + " \xE2\x80\x94 " + name, o.titles);

  const Ticks yt0 = nice_ticks(0.0, e_max * 1.04, 5);
  const double y_max = std::ceil(e_max * 1.04 / yt0.step - 1e-9) * yt0.step;
  const Ticks yt = nice_ticks(0.0, y_max, 5);
  std::size_t label_chars = 0;
  for (double v : yt.values) label_chars = std::max(label_chars, tick_label(v, yt.step).size());
  const double left = 12 + f * 1.4 + static_cast<double>(label_chars) * kCharWidthEm * f + 8;
  const double right = w - 16;

  // Legend.
  const std::string glyph_line_g = std::string("<path d=\"M0 5h22\" stroke=\"") + kGlobal +
                                   "\" stroke-width=\"1.6\" fill=\"none\"/>";
  const std::string glyph_line_l = std::string("<path d=\"M0 5h22\" stroke=\"") + kLocal +
                                   "\" stroke-width=\"1.6\" fill=\"none\"/>";
  const std::string glyph_threshold =
      std::string("<path d=\"M0 2h22\" stroke=\"") + kGlobal +
      "\" stroke-dasharray=\"4 2.5\" fill=\"none\"/><path d=\"M0 8h22\" stroke=\"" + kLocal +
      "\" stroke-dasharray=\"4 2.5\" fill=\"none\"/>";
  const std::string glyph_beat =
      std::string("<path d=\"M7 10v-8M15 10v-8\" stroke=\"") + kBeat + "\" stroke-width=\"1.2\"/>";
  const std::string glyph_candidate =
      std::string("<circle cx=\"6\" cy=\"5\" r=\"2.6\" fill=\"#ffffff\" stroke=\"") + kGlobal +
      "\"/><circle cx=\"16\" cy=\"5\" r=\"2.6\" fill=\"#ffffff\" stroke=\"" + kLocal + "\"/>";
  const std::string glyph_keypose = std::string("<path d=\"M11 3v8\" stroke=\"") + kKeypose +
                                    "\" stroke-opacity=\"0.5\"/><path d=\"M7 0h8l-4 6z\" fill=\"" +
                                    kKeypose + "\"/>";
  std::vector<LegendItem> items = {
      {glyph_line_g, "E", "G", "global energy"},     {glyph_line_l, "E", "L", "local energy"},
      {glyph_threshold, "thresholds", "", ""},       {glyph_beat, "beats", "", ""},
      {glyph_candidate, "pause candidates", "", ""}, {glyph_keypose, "keyposes", "", ""},
  };
  top += legend(svg, left, top, right - left, items) + 10;  // 10: room for the keypose markers

  const double bottom = h - (f * 2.9 + 10);
  if (bottom - top < 40 || right - left < 40)
    return not_available(kHeading, kRef, kTooSmall, name, o);
  const double plot_w = right - left, plot_h = bottom - top;
  const double px_per_s = plot_w / duration_s;
  const double px_per_unit = plot_h / y_max;
  auto x_of = [&](double t) { return left + t * px_per_s; };
  auto y_of = [&](double v) { return bottom - v * px_per_unit; };
  std::string& s = svg.raw();

  // Grid (horizontal, at the energy ticks).
  {
    PathData grid;
    for (double v : yt.values) {
      if (v <= 0) continue;
      grid.move(left, y_of(v));
      grid.append("h" + num(plot_w));
    }
    put_path(svg, "grid", grid, std::string("stroke=\"") + kGrid + "\" fill=\"none\"");
  }
  // Keyposes: a faint line across the plot and a marker above it.
  const auto& kps = r.keyposes.keyposes;
  {
    PathData lines, marks;
    for (const auto& k : kps) {
      const double x = x_of(k.time_s);
      lines.move(x, top);
      lines.append("V" + num(bottom));
      marks.move(x - 4, top - 9);
      marks.append("h8l-4 7z");
    }
    put_path(svg, "keypose-lines", lines,
             std::string("stroke=\"") + kKeypose +
                 "\" stroke-opacity=\"0.45\" stroke-width=\"1\" fill=\"none\"");
    put_path(svg, "keyposes", marks, std::string("fill=\"") + kKeypose + "\" stroke=\"none\"");
  }
  // Thresholds.
  {
    const auto thr = [&](const char* id, double v, const char* colour) {
      if (!std::isfinite(v)) return;
      PathData d;
      d.move(left, y_of(v));
      d.append("h" + num(plot_w));
      put_path(svg, id, d,
               std::string("stroke=\"") + colour + "\" stroke-dasharray=\"6 3.5\" fill=\"none\"");
    };
    thr("threshold-global", p.threshold_global_m_s, kGlobal);
    thr("threshold-local", p.threshold_local_m_s, kLocal);
  }
  // The curves: E_L under E_G.
  for (const auto& [id, e, colour] : {std::tuple{"energy-local", &p.energy_local_m_s, kLocal},
                                      std::tuple{"energy-global", &p.energy_global_m_s, kGlobal}}) {
    PathData d;
    energy_curve(d, *e, clip.rate_hz(), left, px_per_s, bottom, px_per_unit, o.decimate);
    put_path(svg, id, d,
             std::string("stroke=\"") + colour +
                 "\" stroke-width=\"1.3\" stroke-linejoin=\"round\" stroke-linecap=\"round\" "
                 "fill=\"none\"");
  }
  // Pause candidates on the curve(s) that fired.
  {
    PathData cg, cl;
    const auto circle = [](PathData& d, double x, double y) {
      d.move(x - 2.6, y);
      d.append("a2.6 2.6 0 1 0 5.2 0a2.6 2.6 0 1 0-5.2 0z");
    };
    for (const auto& c : p.candidates) {
      const double x = x_of(c.time_s);
      const auto src = static_cast<unsigned>(c.source);
      if ((src & 1u) && std::isfinite(c.energy_global_m_s))
        circle(cg, x, y_of(c.energy_global_m_s));
      if ((src & 2u) && std::isfinite(c.energy_local_m_s)) circle(cl, x, y_of(c.energy_local_m_s));
    }
    put_path(svg, "candidates-local", cl,
             std::string("fill=\"#ffffff\" stroke=\"") + kLocal + "\" stroke-width=\"1.1\"");
    put_path(svg, "candidates-global", cg,
             std::string("fill=\"#ffffff\" stroke=\"") + kGlobal + "\" stroke-width=\"1.1\"");
  }
  // Beats: ticks rising from the time axis.
  {
    PathData d;
    for (double b : r.beats_motion_s) {
      d.move(x_of(b), bottom);
      d.append("v-7");
    }
    put_path(svg, "beats", d,
             std::string("stroke=\"") + kBeat + "\" stroke-width=\"1.2\" fill=\"none\"");
  }
  // Axes, ticks, labels.
  {
    PathData axes;
    axes.move(left, top);
    axes.line(left, bottom);
    axes.line(right, bottom);
    const Ticks xt = nice_ticks(0.0, duration_s, std::max(2, static_cast<int>(plot_w / 90)));
    for (double t : xt.values) {
      axes.move(x_of(t), bottom);
      axes.append("v4");
    }
    for (double v : yt.values) {
      axes.move(left, y_of(v));
      axes.append("h-4");
    }
    put_path(svg, "axes", axes, std::string("stroke=\"") + kInk + "\" fill=\"none\"");
    s += "<g font-size=\"" + num(f * 0.92) + "\">\n";
    for (double t : xt.values) {
      svg.text(x_of(t), bottom + 6 + f, tick_label(t, xt.step), "text-anchor=\"middle\"");
    }
    for (double v : yt.values) {
      svg.text(left - 7, y_of(v) + f * 0.33, tick_label(v, yt.step), "text-anchor=\"end\"");
    }
    s += "</g>\n";
    svg.text((left + right) / 2, bottom + 8 + f * 2.2, "time (s)", "text-anchor=\"middle\"");
    const double lx = 12 + f * 0.9, ly = (top + bottom) / 2;
    svg.text(lx, ly, "energy (m/s)",
             "text-anchor=\"middle\" transform=\"rotate(-90 " + num(lx) + " " + num(ly) + ")\"");
  }
  return svg.finish();
}

// ---------------------------------------------------------------------------------------------
// Fig. 1 middle: the keypose gallery

std::string gallery_svg(const pipeline::AnalyzeResult& r, const FigureOptions& o,
                        const std::string& name) {
  static constexpr const char* kHeading = "Keyposes (front view, heading removed)";
  static constexpr const char* kRef =
      "Fig. 1 (middle) of Perera et al.: one stick figure per keypose, root-relative with the "
      "dancer's heading removed (facing the viewer), orthographic front view, one scale for all";
  const auto& clip = r.clip;
  const auto& kps = r.keyposes.keyposes;
  if (kps.empty()) return not_available(kHeading, kRef, "no keyposes were found", name, o);
  if (clip.markers() == 0)
    return not_available(kHeading, kRef, "the motion has no points", name, o);
  std::vector<std::size_t> frames;
  for (const auto& k : kps) {
    if (k.frame < clip.frames()) frames.push_back(k.frame);
  }
  if (frames.size() != kps.size()) {
    return not_available(kHeading, kRef, "a keypose lies outside the motion", name, o);
  }

  const reduce::PoseFrames poses = reduce::pose_frames(clip, reduce::PoseSpace::heading);
  const std::size_t m = clip.markers();
  // One scale for all: half-width from the widest |x|, height from the lowest to the highest y.
  double x_abs = 0.0, y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  double z_lo = y_lo, z_hi = -y_lo;
  for (std::size_t f : frames) {
    const auto row = poses.row(f);
    for (std::size_t i = 0; i < m; ++i) {
      const double x = row[3 * i], y = row[3 * i + 1], z = row[3 * i + 2];
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
      x_abs = std::max(x_abs, std::abs(x));
      y_lo = std::min(y_lo, y);
      y_hi = std::max(y_hi, y);
      z_lo = std::min(z_lo, z);
      z_hi = std::max(z_hi, z);
    }
  }
  if (!std::isfinite(y_lo)) {
    return not_available(kHeading, kRef, "every point of every keypose is missing", name, o);
  }
  if (!(x_abs > 0)) x_abs = 0.5;
  if (!(y_hi > y_lo)) y_hi = y_lo + 1.0;

  const double f = o.font_px;
  const double w = o.width_px;
  const double margin = 12;
  const auto cols =
      static_cast<std::size_t>(std::max(1.0, std::floor((w - 2 * margin) / o.gallery_cell_px)));
  const double cell_w = (w - 2 * margin) / static_cast<double>(cols);
  const double pad = std::max(4.0, cell_w * 0.08);
  const double inner_w = cell_w - 2 * pad;
  const double scale = std::min(inner_w / (2 * x_abs), 1.8 * inner_w / (y_hi - y_lo));  // px per m
  const double fig_h = (y_hi - y_lo) * scale;
  const double label_h = f * 1.5;
  const double cell_h = pad + fig_h + 4 + label_h;
  const std::size_t rows = (frames.size() + cols - 1) / cols;

  const std::string title = std::string(kHeading) + " \xE2\x80\x94 " + name;
  const double top0 = (o.titles ? f * 1.15 + 16.0 : 6.0);
  const double h = top0 + static_cast<double>(rows) * cell_h + margin;
  std::ostringstream desc;
  desc << kRef << ". Motion " << name << ": " << frames.size() << " keyposes; "
       << (clip.bones().empty() ? "points (the motion has no bones)" : "bones")
       << "; darker = nearer.";
  Svg svg(w, h, title, desc.str(), o);
  svg.heading(margin, title, o.titles);
  std::string& s = svg.raw();

  // Bones: endpoints as marker indices (a midpoint when a != b); points off every bone as dots.
  const auto& bones = clip.bones();
  std::vector<std::uint8_t> on_bone(m, 0);
  for (const auto& b : bones) {
    for (const auto& e : {b.from, b.to}) {
      if (e.a < m) on_bone[e.a] = 1;
      if (e.b < m) on_bone[e.b] = 1;
    }
  }
  constexpr int kDepthLevels = 5;  // far (light) … near (dark)
  static constexpr std::array<const char*, kDepthLevels> kDepthInk = {
      "#b0b0b0", "#808080", "#505050", "#2a2a2a", "#000000"};
  const auto depth_level = [&](double z) {
    if (!(z_hi > z_lo)) return kDepthLevels - 1;
    const double t = (z - z_lo) / (z_hi - z_lo);
    return std::clamp(static_cast<int>(t * kDepthLevels), 0, kDepthLevels - 1);
  };

  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::size_t frame = frames[k];
    const auto row = poses.row(frame);
    const std::size_t row_index = k / cols, col_index = k % cols;
    const double cx = margin + (static_cast<double>(col_index) + 0.5) * cell_w;
    const double cy = top0 + static_cast<double>(row_index) * cell_h + pad;  // top of the figure
    auto sx = [&](double x) {
      return cx + x * scale;
    };  // front view: +x (dancer's left) to the right
    auto sy = [&](double y) { return cy + (y_hi - y) * scale; };
    auto point = [&](const motion::BoneEnd& e, std::array<double, 3>& out) {
      if (e.a >= m || e.b >= m) return false;
      for (int c = 0; c < 3; ++c) {
        out[static_cast<std::size_t>(c)] = 0.5 * (row[3 * e.a + static_cast<std::size_t>(c)] +
                                                  row[3 * e.b + static_cast<std::size_t>(c)]);
      }
      return std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
    };
    s += "<g class=\"figure\" id=\"keypose-" + std::to_string(k + 1) + "\">\n<title>keypose " +
         std::to_string(k + 1) + ": " + seconds_text(kps[k].time_s) + " (frame " +
         std::to_string(frame) + ")</title>\n";
    // Floor: the lowest point over all keyposes.
    {
      PathData floor;
      floor.move(cx - inner_w / 2, sy(y_lo) + 1.5);
      floor.line(cx + inner_w / 2, sy(y_lo) + 1.5);
      put_path(svg, "", floor, std::string("stroke=\"") + kGrid + "\" stroke-width=\"1.5\"");
    }
    std::array<PathData, kDepthLevels> level;
    for (const auto& b : bones) {
      std::array<double, 3> p0{}, p1{};
      if (!point(b.from, p0) || !point(b.to, p1)) continue;
      auto& d = level[static_cast<std::size_t>(depth_level(0.5 * (p0[2] + p1[2])))];
      d.move(sx(p0[0]), sy(p0[1]));
      d.line(sx(p1[0]), sy(p1[1]));
    }
    PathData dots;
    for (std::size_t i = 0; i < m; ++i) {
      if (on_bone[i]) continue;
      const double x = row[3 * i], y = row[3 * i + 1];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      dots.move(sx(x), sy(y));
      dots.append("h0.1");
    }
    const double stroke = std::clamp(cell_w / 45.0, 1.2, 4.0);
    for (std::size_t l = 0; l < level.size(); ++l) {
      if (level[l].empty()) continue;
      put_path(svg, "", level[l],
               std::string("stroke=\"") + kDepthInk[l] + "\" stroke-width=\"" + num(stroke) +
                   "\" stroke-linecap=\"round\" fill=\"none\"");
    }
    if (!dots.empty()) {
      put_path(svg, "", dots,
               std::string("stroke=\"") + kInk + "\" stroke-width=\"" +
                   num(bones.empty() ? stroke * 2.2 : stroke * 1.6) +
                   "\" stroke-linecap=\"round\" fill=\"none\"");
    }
    svg.text(cx, cy + fig_h + 4 + f, seconds_text(kps[k].time_s), "text-anchor=\"middle\"");
    s += "</g>\n";
  }
  return svg.finish();
}

// ---------------------------------------------------------------------------------------------
// Figs. 2–4: 3-D plots in a fixed oblique orthographic view

using Vec3 = std::array<double, 3>;

/// The view: screen right r, screen up u, towards the viewer e (orthonormal, right-handed).
struct View {
  Vec3 r{}, u{}, e{};
  explicit View(const FigureOptions& o) {
    const double az = o.azimuth_deg * std::numbers::pi / 180.0;
    const double el = o.elevation_deg * std::numbers::pi / 180.0;
    e = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    r = {-std::sin(az), std::cos(az), 0.0};
    u = {-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el)};
  }
  static double dot(const Vec3& a, const Vec3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }
};

/// A 3-D plot frame: data box, view, and the map to the page.
class Plot3 {
 public:
  Plot3(const std::vector<Vec3>& points, const FigureOptions& o, double x0, double y0, double x1,
        double y1)
      : view_(o) {
    for (int k = 0; k < 3; ++k) {
      lo_[static_cast<std::size_t>(k)] = 0.0;
      hi_[static_cast<std::size_t>(k)] = 0.0;
    }
    for (const auto& p : points) {
      for (std::size_t k = 0; k < 3; ++k) {
        lo_[k] = std::min(lo_[k], p[k]);
        hi_[k] = std::max(hi_[k], p[k]);
      }
    }
    double span = 0.0;
    for (std::size_t k = 0; k < 3; ++k) span = std::max(span, hi_[k] - lo_[k]);
    if (!(span > 0)) span = 1.0;
    for (std::size_t k = 0; k < 3;
         ++k) {  // a little room, and no axis shorter than 1/5 of the longest
      const double pad = 0.06 * span;
      lo_[k] -= pad;
      hi_[k] += pad;
      const double min_len = 0.2 * span;
      if (hi_[k] - lo_[k] < min_len) {
        const double grow = 0.5 * (min_len - (hi_[k] - lo_[k]));
        lo_[k] -= grow;
        hi_[k] += grow;
      }
    }
    // Fit what is drawn (the floor's corners, the axes' ends, the points) to the area, leaving
    // room for the labels outside; one scale for all three axes.
    std::vector<Vec3> drawn = {
        {lo_[0], lo_[1], lo_[2]}, {hi_[0], lo_[1], lo_[2]}, {lo_[0], hi_[1], lo_[2]},
        {hi_[0], hi_[1], lo_[2]}, {hi_[0], 0, 0},           {0, hi_[1], 0},
        {0, 0, hi_[2]},           {lo_[0], 0, 0},           {0, lo_[1], 0}};
    double sx_lo = std::numeric_limits<double>::infinity(), sx_hi = -sx_lo, sy_lo = sx_lo,
           sy_hi = -sx_lo;
    const auto extend = [&](const Vec3& p) {
      const double X = View::dot(p, view_.r), Y = View::dot(p, view_.u);
      sx_lo = std::min(sx_lo, X);
      sx_hi = std::max(sx_hi, X);
      sy_lo = std::min(sy_lo, Y);
      sy_hi = std::max(sy_hi, Y);
    };
    for (const auto& p : drawn) extend(p);
    for (const auto& p : points) extend(p);
    const double room = 2.4 * o.font_px;  // axis names and tick labels outside
    const double aw = (x1 - x0) - 2 * room, ah = (y1 - y0) - 2 * room;
    scale_ = aw < 40 || ah < 40 ? 0.0
                                : std::min(aw / std::max(sx_hi - sx_lo, 1e-12),
                                           ah / std::max(sy_hi - sy_lo, 1e-12));
    ox_ = 0.5 * (x0 + x1) - scale_ * 0.5 * (sx_lo + sx_hi);
    oy_ = 0.5 * (y0 + y1) + scale_ * 0.5 * (sy_lo + sy_hi);
  }
  /// False when the area is too small to hold the plot and its labels.
  bool fits() const { return std::isfinite(scale_) && scale_ > 0; }
  double X(const Vec3& p) const { return ox_ + scale_ * View::dot(p, view_.r); }
  double Y(const Vec3& p) const { return oy_ - scale_ * View::dot(p, view_.u); }
  double depth(const Vec3& p) const { return View::dot(p, view_.e); }
  double lo(std::size_t k) const { return lo_[k]; }
  double hi(std::size_t k) const { return hi_[k]; }

  /// Floor grid (z3 = lo), the three axes through the origin with arrows, ticks and labels.
  void draw_frame(Svg& svg, double font) const {
    std::string& s = svg.raw();
    // Floor: the z1–z2 rectangle at the bottom of the box, with grid lines at the ticks.
    const double zf = lo_[2];
    PathData floor, grid;
    floor.move(X({lo_[0], lo_[1], zf}), Y({lo_[0], lo_[1], zf}));
    floor.line(X({hi_[0], lo_[1], zf}), Y({hi_[0], lo_[1], zf}));
    floor.line(X({hi_[0], hi_[1], zf}), Y({hi_[0], hi_[1], zf}));
    floor.line(X({lo_[0], hi_[1], zf}), Y({lo_[0], hi_[1], zf}));
    floor.append("z");
    const Ticks t0 = nice_ticks(lo_[0], hi_[0], 5), t1 = nice_ticks(lo_[1], hi_[1], 5);
    for (double v : t0.values) {
      grid.move(X({v, lo_[1], zf}), Y({v, lo_[1], zf}));
      grid.line(X({v, hi_[1], zf}), Y({v, hi_[1], zf}));
    }
    for (double v : t1.values) {
      grid.move(X({lo_[0], v, zf}), Y({lo_[0], v, zf}));
      grid.line(X({hi_[0], v, zf}), Y({hi_[0], v, zf}));
    }
    put_path(svg, "floor-grid", grid, std::string("stroke=\"") + kGrid + "\" fill=\"none\"");
    put_path(svg, "floor", floor, "stroke=\"#c8c8c8\" fill=\"none\"");
    // Axes.
    PathData axes, heads;
    s += "<g font-size=\"" + num(font * 0.82) + "\" fill=\"" + kMuted + "\">\n";
    for (std::size_t k = 0; k < 3; ++k) {
      Vec3 a{0, 0, 0}, b{0, 0, 0};
      a[k] = lo_[k];
      b[k] = hi_[k];
      const double ax = X(a), ay = Y(a), bx = X(b), by = Y(b);
      axes.move(ax, ay);
      axes.line(bx, by);
      double dx = bx - ax, dy = by - ay;
      const double len = std::hypot(dx, dy);
      if (len < 1e-6) continue;
      dx /= len;
      dy /= len;
      // Arrow head.
      const double hl = 8, hw = 3.2;
      heads.move(bx + dx * 2, by + dy * 2);
      heads.line(bx - dx * hl + dy * hw, by - dy * hl - dx * hw);
      heads.line(bx - dx * hl - dy * hw, by - dy * hl + dx * hw);
      heads.append("z");
      // Ticks: a short mark across the axis, the label on the side away from the plot's centre.
      double px = -dy, py = dx;                          // perpendicular on the page
      if (k == 2 ? px > 0 : py < 0) px = -px, py = -py;  // z3: labels left; z1, z2: below
      const Ticks t = nice_ticks(lo_[k], hi_[k], 4);
      for (double v : t.values) {
        if (v == 0.0 || v <= lo_[k] || v >= hi_[k]) continue;
        Vec3 q{0, 0, 0};
        q[k] = v;
        const double qx = X(q), qy = Y(q);
        axes.move(qx - px * 3, qy - py * 3);
        axes.line(qx + px * 3, qy + py * 3);
        const double lx = qx + px * (font * 0.9 + 4), ly = qy + py * (font * 0.9 + 4) + font * 0.28;
        const char* anchor = std::abs(px) < 0.35 ? "middle" : (px < 0 ? "end" : "start");
        svg.text(lx, ly, tick_label(v, t.step), std::string("text-anchor=\"") + anchor + "\"");
      }
      // Axis name beyond the arrow.
      const double nx = bx + dx * (font * 1.2), ny = by + dy * (font * 1.2) + font * 0.35;
      axis_name_at_[k] = {nx, ny};
    }
    s += "</g>\n";
    put_path(svg, "latent-axes", axes, std::string("stroke=\"") + kInk + "\" fill=\"none\"");
    put_path(svg, "", heads, std::string("fill=\"") + kInk + "\" stroke=\"none\"");
    for (std::size_t k = 0; k < 3; ++k) {
      svg.subscripted(axis_name_at_[k][0], axis_name_at_[k][1], "z", std::to_string(k + 1), "",
                      "text-anchor=\"middle\" font-style=\"italic\" class=\"axis-name\"");
    }
  }

 private:
  View view_;
  Vec3 lo_{}, hi_{};
  double scale_ = 1.0, ox_ = 0.0, oy_ = 0.0;
  mutable std::array<std::array<double, 2>, 3> axis_name_at_{};
};

/// Viridis at t ∈ [0, 1] (9 stops, linear between them), "#rrggbb".
std::string viridis(double t) {
  static constexpr std::array<std::array<int, 3>, 9> kStops = {{{68, 1, 84},
                                                                {71, 44, 122},
                                                                {59, 81, 139},
                                                                {44, 113, 142},
                                                                {33, 144, 141},
                                                                {39, 173, 129},
                                                                {92, 200, 99},
                                                                {170, 220, 50},
                                                                {253, 231, 37}}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 8.0;
  const auto i = std::min<std::size_t>(7, static_cast<std::size_t>(t));
  const double a = t - static_cast<double>(i);
  char buf[8];
  int c[3];
  for (std::size_t k = 0; k < 3; ++k) {
    c[k] = static_cast<int>(std::lround(kStops[i][k] * (1 - a) + kStops[i + 1][k] * a));
  }
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

/// Why a basis cannot be plotted in 3-D, or "" when it can.
std::string latent_missing(const pipeline::AnalyzeResult& r, const reduce::BasisResult* b,
                           const char* basis) {
  const std::size_t k = r.keyposes.keyposes.size();
  if (b == nullptr) {
    if (k < 2) {
      return std::string("no ") + basis + " basis: a basis needs at least 2 keyposes, " +
             std::to_string(k) + (k == 1 ? " was" : " were") + " found";
    }
    return std::string("no ") + basis + " basis in this analysis";
  }
  if (b->dim < 3) {
    return "the analysis kept d = " + std::to_string(b->dim) + " latent dimension" +
           (b->dim == 1 ? "" : "s") + "; a 3-D plot needs d \xE2\x89\xA5 3 (--dim 3)";
  }
  if (b->latent.size() != r.clip.frames() * b->dim) return "the latent coordinates were not kept";
  return {};
}

Vec3 latent_at(const reduce::BasisResult& b, std::size_t frame) {
  const double* z = b.latent.data() + frame * b.dim;
  return {z[0], z[1], z[2]};
}

bool finite3(const Vec3& p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

/// ρ(3) of a basis as text: "variance kept ρ(3) = 0.912".
std::string rho3_text(const reduce::BasisResult& b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "variance kept \xCF\x81(3) = %.3f", b.contribution[2]);
  return buf;
}

/// Heading, legend and the basis' ρ(3) of a 3-D figure; returns the y where the plot area starts.
double latent_top(Svg& svg, const FigureOptions& o, const std::string& title,
                  const reduce::BasisResult& b, const std::vector<LegendItem>& items) {
  double top = svg.heading(12, title, o.titles);
  const double lh = legend(svg, 16, top, o.width_px - 32, items);
  // Bottom right, in the margin the plot keeps free for labels.
  svg.text(o.width_px - 16, o.latent_height_px - 10, rho3_text(b) + " \xC2\xB7 axes in m",
           std::string("text-anchor=\"end\" fill=\"") + kMuted + "\"");
  return top + lh + 6;
}

std::string glyph_keypose_dot() {
  return std::string("<circle cx=\"11\" cy=\"5\" r=\"3.6\" fill=\"") + kKeypose +
         "\" stroke=\"#ffffff\" stroke-width=\"0.8\"/>";
}

std::string latent_keyposes_svg(const pipeline::AnalyzeResult& r, const FigureOptions& o,
                                const std::string& name) {
  static constexpr const char* kHeading = "Keyposes in the keypose basis";
  static constexpr const char* kRef =
      "Fig. 2 of Perera et al.: the keyposes alone, projected to the first three latent axes "
      "z1, z2, z3 of the keypose PCA basis (m)";
  const reduce::BasisResult* b = r.reduction.keypose.get();
  if (const auto why = latent_missing(r, b, "keypose"); !why.empty()) {
    return not_available(kHeading, kRef, why, name, o);
  }
  const auto& kps = r.keyposes.keyposes;
  std::vector<Vec3> pts;
  std::vector<std::size_t> which;
  for (std::size_t i = 0; i < kps.size(); ++i) {
    if (kps[i].frame >= r.clip.frames()) continue;
    const Vec3 p = latent_at(*b, kps[i].frame);
    if (!finite3(p)) continue;
    pts.push_back(p);
    which.push_back(i);
  }
  if (pts.size() < 2)
    return not_available(kHeading, kRef, "fewer than 2 keyposes have latent coordinates", name, o);

  const double w = o.width_px, h = o.latent_height_px, f = o.font_px;
  const std::string title = std::string(kHeading) + " \xE2\x80\x94 " + name;
  std::ostringstream desc;
  desc << kRef << ". Motion " << name << ": " << pts.size() << " keyposes, coloured by time; "
       << rho3_text(*b) << ".";
  Svg svg(w, h, title, desc.str(), o);
  std::string glyph_time;
  for (int i = 0; i < 3; ++i) {
    glyph_time += "<circle cx=\"" + num(3.5 + 7.5 * i) + "\" cy=\"5\" r=\"3.2\" fill=\"" +
                  viridis(0.1 + 0.4 * i) + "\"/>";
  }
  const std::string glyph_stem =
      "<path d=\"M11 0v8\" stroke=\"#c2c2c2\" stroke-width=\"0.8\"/><ellipse cx=\"11\" cy=\"8.5\" "
      "rx=\"3\" "
      "ry=\"1.4\" fill=\"#bdbdbd\"/>";
  const double top = latent_top(svg, o, title, *b,
                                {{glyph_time, "keyposes (colour: time)", "", ""},
                                 {glyph_stem, "drop line and shadow on the floor", "", ""}});
  const double bar_w = 14, bar_room = f * 5.5 + bar_w;
  const Plot3 plot(pts, o, 12, top, w - 12 - bar_room, h - 10);
  if (!plot.fits()) return not_available(kHeading, kRef, kTooSmall, name, o);
  plot.draw_frame(svg, f);

  const double t0 = kps[which.front()].time_s, t1 = kps[which.back()].time_s;
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  std::vector<std::size_t> order(pts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
    return plot.depth(pts[a]) < plot.depth(pts[c]);
  });
  std::string& s = svg.raw();
  // Depth cue: a drop line from each keypose to the floor and its shadow there.
  {
    PathData stems, shadows;
    for (std::size_t i : order) {
      const Vec3 floor = {pts[i][0], pts[i][1], plot.lo(2)};
      stems.move(plot.X(pts[i]), plot.Y(pts[i]));
      stems.line(plot.X(floor), plot.Y(floor));
      shadows.move(plot.X(floor) - 2.4, plot.Y(floor));
      shadows.append("a2.4 1.1 0 1 0 4.8 0a2.4 1.1 0 1 0-4.8 0z");
    }
    put_path(svg, "keypose-shadows", shadows, "fill=\"#bdbdbd\" stroke=\"none\"");
    put_path(svg, "keypose-stems", stems, "stroke=\"#c2c2c2\" stroke-width=\"0.6\" fill=\"none\"");
  }
  s += "<g id=\"keypose-points\" stroke=\"#ffffff\" stroke-width=\"0.8\">\n";
  for (std::size_t i : order) {
    const auto& k = kps[which[i]];
    s += "<circle cx=\"" + num(plot.X(pts[i])) + "\" cy=\"" + num(plot.Y(pts[i])) +
         "\" r=\"4.2\" fill=\"" + viridis((k.time_s - t0) / span) + "\"><title>keypose " +
         std::to_string(which[i] + 1) + ": " + seconds_text(k.time_s) + "</title></circle>\n";
  }
  s += "</g>\n";
  // Colour bar: time.
  const double bx = w - 12 - bar_room + f * 1.5, by0 = top + 30,
               by1 = std::min(h - 40, by0 + (h - top) * 0.45);
  s += "<defs><linearGradient id=\"time-gradient\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">";
  for (int i = 0; i <= 8; ++i) {
    s += "<stop offset=\"" + num(i / 8.0 * 100.0) + "%\" stop-color=\"" + viridis(i / 8.0) + "\"/>";
  }
  s += "</linearGradient></defs>\n";
  s += "<rect x=\"" + num(bx) + "\" y=\"" + num(by0) + "\" width=\"" + num(bar_w) + "\" height=\"" +
       num(by1 - by0) + "\" fill=\"url(#time-gradient)\" stroke=\"" + kInk +
       "\" stroke-width=\"0.6\"/>\n";
  svg.text(bx + bar_w / 2, by0 - 8, "time (s)", "text-anchor=\"middle\"");
  const Ticks tt = nice_ticks(t0, t1 > t0 ? t1 : t0 + 1, 4);
  s += "<g font-size=\"" + num(f * 0.85) + "\">\n";
  PathData marks;
  for (double v : tt.values) {
    if (v < t0 || v > t0 + span) continue;
    const double y = by1 - (v - t0) / span * (by1 - by0);
    marks.move(bx + bar_w, y);
    marks.append("h3");
    svg.text(bx + bar_w + 5, y + f * 0.3, tick_label(v, tt.step));
  }
  s += "</g>\n";
  put_path(svg, "", marks, std::string("stroke=\"") + kInk + "\" fill=\"none\"");
  return svg.finish();
}

/// Douglas–Peucker: marks in `keep` the points of a polyline to draw so that every point left
/// out lies within `tol` of the simplified line. The ends are always kept; tol = 0 keeps all.
void simplify(const std::vector<std::array<double, 2>>& p, double tol,
              std::vector<std::uint8_t>& keep) {
  const std::size_t n = p.size();
  keep.assign(n, tol > 0 ? 0 : 1);
  if (tol <= 0 || n < 2) return;
  keep.front() = keep.back() = 1;
  std::vector<std::pair<std::size_t, std::size_t>> stack = {{0, n - 1}};
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    if (b <= a + 1) continue;
    const double dx = p[b][0] - p[a][0], dy = p[b][1] - p[a][1];
    const double len2 = dx * dx + dy * dy;
    double worst = -1.0;
    std::size_t at = a;
    for (std::size_t i = a + 1; i < b; ++i) {
      const double ex = p[i][0] - p[a][0], ey = p[i][1] - p[a][1];
      double dist2;
      if (len2 == 0.0) {
        dist2 = ex * ex + ey * ey;
      } else {  // distance to the segment (not the line: a trajectory may turn back)
        const double u = std::clamp((ex * dx + ey * dy) / len2, 0.0, 1.0);
        const double fx = ex - u * dx, fy = ey - u * dy;
        dist2 = fx * fx + fy * fy;
      }
      if (dist2 > worst) {
        worst = dist2;
        at = i;
      }
    }
    if (worst > tol * tol) {
      keep[at] = 1;
      stack.emplace_back(a, at);
      stack.emplace_back(at, b);
    }
  }
}

std::string latent_trajectory_svg(const pipeline::AnalyzeResult& r, const reduce::BasisResult* b,
                                  const char* basis, const char* heading, const char* ref,
                                  const FigureOptions& o, const std::string& name) {
  if (const auto why = latent_missing(r, b, basis); !why.empty()) {
    return not_available(heading, ref, why, name, o);
  }
  const auto& clip = r.clip;
  const std::size_t n = clip.frames();
  std::vector<Vec3> all;
  all.reserve(n);
  std::size_t valid = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const Vec3 p = latent_at(*b, t);
    all.push_back(p);
    if (clip.valid(t) && finite3(p)) ++valid;
  }
  if (valid == 0)
    return not_available(heading, ref, "no valid frame has latent coordinates", name, o);
  std::vector<Vec3> bounds;
  bounds.reserve(valid);
  for (std::size_t t = 0; t < n; ++t) {
    if (clip.valid(t) && finite3(all[t])) bounds.push_back(all[t]);
  }

  const double w = o.width_px, h = o.latent_height_px, f = o.font_px;
  const std::string title = std::string(heading) + " \xE2\x80\x94 " + name;
  std::ostringstream desc;
  desc << ref << ". Motion " << name << ": " << valid << " valid frames of " << n << ", "
       << r.keyposes.keyposes.size() << " keyposes marked; " << rho3_text(*b) << ".";
  Svg svg(w, h, title, desc.str(), o);
  const std::string glyph_traj = std::string("<path d=\"M0 7c6-8 10 4 22-4\" stroke=\"") +
                                 kTrajectory + "\" stroke-width=\"1.2\" fill=\"none\"/>";
  const double top = latent_top(svg, o, title, *b,
                                {{glyph_traj, "motion (every valid frame)", "", ""},
                                 {glyph_keypose_dot(), "keyposes", "", ""}});
  const Plot3 plot(bounds, o, 12, top, w - 12, h - 10);
  if (!plot.fits()) return not_available(heading, ref, kTooSmall, name, o);
  plot.draw_frame(svg, f);

  // Trajectory: a subpath per run of valid frames, simplified (Douglas–Peucker) so that every
  // frame left out lies within the tolerance of the line drawn.
  PathData d;
  const double tol = o.trajectory_tolerance_px;
  std::vector<std::array<double, 2>> run;
  std::vector<std::uint8_t> keep;
  std::size_t t = 0;
  while (t < n) {
    while (t < n && !(clip.valid(t) && finite3(all[t]))) ++t;
    if (t == n) break;
    run.clear();
    while (t < n && clip.valid(t) && finite3(all[t])) {
      run.push_back({plot.X(all[t]), plot.Y(all[t])});
      ++t;
    }
    d.move(run[0][0], run[0][1]);
    if (run.size() == 1) {
      d.append("h0.1");
      continue;
    }
    simplify(run, tol, keep);
    for (std::size_t i = 1; i < run.size(); ++i) {
      if (keep[i]) d.line(run[i][0], run[i][1]);
    }
  }
  put_path(svg, "trajectory", d,
           std::string("stroke=\"") + kTrajectory +
               "\" stroke-width=\"0.9\" stroke-opacity=\"0.55\" stroke-linejoin=\"round\" "
               "stroke-linecap=\"round\" fill=\"none\"");

  // Keyposes, far to near.
  std::vector<std::pair<double, std::size_t>> order;
  const auto& kps = r.keyposes.keyposes;
  for (std::size_t i = 0; i < kps.size(); ++i) {
    if (kps[i].frame < n && finite3(all[kps[i].frame]))
      order.emplace_back(plot.depth(all[kps[i].frame]), i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::string& s = svg.raw();
  s += std::string("<g id=\"keypose-points\" fill=\"") + kKeypose +
       "\" stroke=\"#ffffff\" stroke-width=\"0.8\">\n";
  for (const auto& [depth, i] : order) {
    const Vec3& p = all[kps[i].frame];
    s += "<circle cx=\"" + num(plot.X(p)) + "\" cy=\"" + num(plot.Y(p)) +
         "\" r=\"3.8\"><title>keypose " + std::to_string(i + 1) + ": " +
         seconds_text(kps[i].time_s) + "</title></circle>\n";
  }
  s += "</g>\n";
  return svg.finish();
}

}  // namespace

std::vector<ExtraFile> figures_svg(const pipeline::AnalyzeResult& result,
                                   const FigureOptions& options) {
  options.validate();
  const std::string name = motion_name(result.clip);
  std::vector<ExtraFile> out;
  out.reserve(5);
  out.emplace_back("timeline.svg", timeline_svg(result, options, name));
  out.emplace_back("keyposes.svg", gallery_svg(result, options, name));
  out.emplace_back("latent_keyposes.svg", latent_keyposes_svg(result, options, name));
  out.emplace_back(
      "latent_keypose_basis.svg",
      latent_trajectory_svg(result, result.reduction.keypose.get(), "keypose",
                            "Motion in the keypose basis",
                            "Fig. 3 of Perera et al.: the whole motion as a trajectory "
                            "in the first three latent axes z1, z2, z3 of the keypose "
                            "PCA basis (m), keyposes marked",
                            options, name));
  out.emplace_back(
      "latent_uniform_basis.svg",
      latent_trajectory_svg(result, result.reduction.uniform.get(), "uniform",
                            "Motion in the uniform basis",
                            "Fig. 4 of Perera et al.: the whole motion as a trajectory "
                            "in the first three latent axes z1, z2, z3 of the uniform "
                            "PCA basis (m, as many uniformly spaced frames as keyposes), "
                            "keyposes marked",
                            options, name));
  return out;
}

}  // namespace keypose::report
