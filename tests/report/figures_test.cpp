// The paper's figures as SVG files: well-formed documents whose marks match the analysis.
#include "keypose/report/figures.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "keypose/demo/synth.hpp"
#include "keypose/error.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/reduce/pca.hpp"
#include "support/synthetic.hpp"
#include "support/test_data.hpp"

namespace keypose::report {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

// Coordinates are written rounded to 0.1 px: a value read back is within half of that.
constexpr double kRoundingPx = 0.05;
// Two independent roundings (e.g. the same point drawn from two computations that differ by
// floating-point noise) may land one step apart.
constexpr double kTwoRoundingsPx = 0.1 + 1e-9;

const std::vector<std::string> kNames = {"timeline.svg", "keyposes.svg", "latent_keyposes.svg",
                                         "latent_keypose_basis.svg", "latent_uniform_basis.svg"};

// ---------------------------------------------------------------------------------------------
// A small, strict XML reader (the subset an SVG file needs): prolog, comments, elements,
// attributes in quotes, character and entity references. Anything else is an error, so a
// document it accepts is well-formed XML.

struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::vector<std::unique_ptr<Element>> children;
  std::string text;  // character data directly inside, decoded

  const std::string& attr(const std::string& key) const {
    static const std::string kNone;
    const auto it = attrs.find(key);
    return it == attrs.end() ? kNone : it->second;
  }
  bool has(const std::string& key) const { return attrs.count(key) != 0; }
  std::string all_text() const {
    std::string s = text;
    for (const auto& c : children) s += c->all_text();
    return s;
  }
  const Element* by_id(const std::string& id) const {
    if (attr("id") == id) return this;
    for (const auto& c : children) {
      if (const Element* e = c->by_id(id)) return e;
    }
    return nullptr;
  }
  void collect(const std::string& tag, std::vector<const Element*>& out) const {
    if (name == tag) out.push_back(this);
    for (const auto& c : children) c->collect(tag, out);
  }
  std::vector<const Element*> all(const std::string& tag) const {
    std::vector<const Element*> out;
    collect(tag, out);
    return out;
  }
  const Element* child(const std::string& tag) const {
    for (const auto& c : children) {
      if (c->name == tag) return c.get();
    }
    return nullptr;
  }
};

class XmlReader {
 public:
  explicit XmlReader(std::string_view s) : s_(s) {}

  std::unique_ptr<Element> document() {
    check_utf8();
    if (s_.substr(0, 5) == "<?xml") {
      const auto end = s_.find("?>");
      if (end == std::string_view::npos) fail("unterminated XML declaration");
      i_ = end + 2;
    }
    misc();
    if (peek() != '<') fail("expected the root element");
    auto root = element();
    misc();
    if (i_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("XML byte " + std::to_string(i_) + ": " + what);
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool starts(std::string_view t) const { return s_.substr(i_, t.size()) == t; }
  void space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  void misc() {
    for (;;) {
      space();
      if (!starts("<!--")) return;
      const auto end = s_.find("-->", i_ + 4);
      if (end == std::string_view::npos) fail("unterminated comment");
      i_ = end + 3;
    }
  }
  static bool name_start(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
  }
  static bool name_char(char c) {
    return name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.';
  }
  std::string name() {
    if (!name_start(peek())) fail("expected a name");
    const std::size_t a = i_;
    while (i_ < s_.size() && name_char(s_[i_])) ++i_;
    return std::string(s_.substr(a, i_ - a));
  }
  void reference(std::string& out) {
    const auto end = s_.find(';', i_);
    if (end == std::string_view::npos || end - i_ > 10) fail("'&' that is not a reference");
    const std::string_view ref = s_.substr(i_ + 1, end - i_ - 1);
    if (ref == "amp")
      out += '&';
    else if (ref == "lt")
      out += '<';
    else if (ref == "gt")
      out += '>';
    else if (ref == "quot")
      out += '"';
    else if (ref == "apos")
      out += '\'';
    else if (!ref.empty() && ref[0] == '#') {
      const bool hex = ref.size() > 1 && ref[1] == 'x';
      const std::string digits(ref.substr(hex ? 2 : 1));
      if (digits.empty()) fail("empty character reference");
      const unsigned long cp = std::stoul(digits, nullptr, hex ? 16 : 10);
      if (cp < 0x80)
        out += static_cast<char>(cp);
      else
        out += "?";  // not needed by the tests
    } else {
      fail("unknown entity &" + std::string(ref) + ";");
    }
    i_ = end + 1;
  }
  std::unique_ptr<Element> element() {
    ++i_;  // '<'
    auto e = std::make_unique<Element>();
    e->name = name();
    for (;;) {
      const std::size_t before = i_;
      space();
      if (starts("/>")) {
        i_ += 2;
        return e;
      }
      if (peek() == '>') {
        ++i_;
        break;
      }
      if (i_ == before) fail("expected a space before an attribute");
      const std::string key = name();
      space();
      if (peek() != '=') fail("expected '=' after attribute " + key);
      ++i_;
      space();
      const char q = peek();
      if (q != '"' && q != '\'') fail("attribute value not in quotes");
      ++i_;
      std::string value;
      while (peek() != q) {
        if (i_ >= s_.size()) fail("unterminated attribute value");
        if (peek() == '<') fail("'<' in an attribute value");
        if (peek() == '&')
          reference(value);
        else
          value += s_[i_++];
      }
      ++i_;
      if (!e->attrs.emplace(key, value).second) fail("duplicate attribute " + key);
    }
    // Content.
    for (;;) {
      if (i_ >= s_.size()) fail("unterminated element <" + e->name + ">");
      if (starts("</")) {
        i_ += 2;
        const std::string closing = name();
        if (closing != e->name) fail("</" + closing + "> closes <" + e->name + ">");
        space();
        if (peek() != '>') fail("expected '>'");
        ++i_;
        return e;
      }
      if (starts("<!--")) {
        misc();
        continue;
      }
      if (starts("<![CDATA[") || starts("<!") || starts("<?")) fail("unexpected markup");
      if (peek() == '<') {
        e->children.push_back(element());
        continue;
      }
      if (peek() == '&') {
        reference(e->text);
        continue;
      }
      if (peek() == '>' && i_ >= 2 && s_.substr(i_ - 2, 2) == "]]") fail("']]>' in text");
      e->text += s_[i_++];
    }
  }
  void check_utf8() {
    for (std::size_t k = 0; k < s_.size();) {
      const auto c = static_cast<unsigned char>(s_[k]);
      std::size_t len = c < 0x80             ? 1
                        : (c & 0xE0) == 0xC0 ? 2
                        : (c & 0xF0) == 0xE0 ? 3
                        : (c & 0xF8) == 0xF0 ? 4
                                             : 0;
      if (len == 0 || k + len > s_.size() || (len == 2 && c < 0xC2)) {
        i_ = k;
        fail("not UTF-8");
      }
      for (std::size_t j = 1; j < len; ++j) {
        if ((static_cast<unsigned char>(s_[k + j]) & 0xC0) != 0x80) {
          i_ = k;
          fail("not UTF-8");
        }
      }
      if (len == 1 && c < 0x20 && c != '\n' && c != '\t' && c != '\r') {
        i_ = k;
        fail("control character");
      }
      k += len;
    }
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

std::unique_ptr<Element> parse_svg(const std::string& text) {
  auto root = XmlReader(text).document();
  EXPECT_EQ(root->name, "svg");
  EXPECT_EQ(root->attr("xmlns"), "http://www.w3.org/2000/svg");
  EXPECT_EQ(root->attr("version"), "1.1");
  EXPECT_EQ(root->attr("viewBox"), "0 0 " + root->attr("width") + " " + root->attr("height"));
  EXPECT_NE(root->child("title"), nullptr);
  return root;
}

// ---------------------------------------------------------------------------------------------
// Path data: subpaths and the points of their M/L commands (other commands are read past).

struct Subpath {
  std::vector<std::array<double, 2>> points;  // the M point, then every L point
};

std::vector<Subpath> subpaths(const std::string& d) {
  std::vector<Subpath> out;
  const char* p = d.c_str();
  char cmd = 0;
  auto number = [&](double& v) {
    while (*p == ' ' || *p == ',') ++p;
    char* end = nullptr;
    v = std::strtod(p, &end);
    if (end == p) throw std::runtime_error("path: expected a number at '" + std::string(p) + "'");
    p = end;
  };
  auto at_number = [&] {
    while (*p == ' ' || *p == ',') ++p;
    return (*p >= '0' && *p <= '9') || *p == '-' || *p == '.' || *p == '+';
  };
  while (*p != '\0') {
    if (!at_number()) {
      if (*p == '\0') break;
      cmd = *p++;
      if (cmd == 'z' || cmd == 'Z') continue;
    }
    double a = 0, b = 0, skip = 0;
    switch (cmd) {
      case 'M':
        number(a), number(b);
        out.push_back({{{a, b}}});
        cmd = 'L';  // implicit repeats of M are lines
        break;
      case 'L':
        number(a), number(b);
        if (out.empty()) throw std::runtime_error("path: L before M");
        out.back().points.push_back({a, b});
        break;
      case 'h':
      case 'v':
      case 'H':
      case 'V':
        number(skip);
        break;
      case 'l':
        number(skip), number(skip);
        break;
      case 'a':
        for (int k = 0; k < 7; ++k) number(skip);
        break;
      default:
        throw std::runtime_error(std::string("path: unexpected command ") + cmd);
    }
  }
  return out;
}

std::vector<Subpath> path_of(const Element& root, const std::string& id) {
  const Element* e = root.by_id(id);
  if (e == nullptr) throw std::runtime_error("no element #" + id);
  return subpaths(e->attr("d"));
}

std::size_t vertices(const std::vector<Subpath>& s) {
  std::size_t n = 0;
  for (const auto& p : s) n += p.points.size();
  return n;
}

/// Maximal runs of defined values.
std::size_t finite_runs(const std::vector<double>& v) {
  std::size_t runs = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i]) && (i == 0 || !std::isfinite(v[i - 1]))) ++runs;
  }
  return runs;
}

std::string seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", t);
  return buf;
}

const std::string& figure(const std::vector<ExtraFile>& files, const std::string& name) {
  for (const auto& f : files) {
    if (f.first == name) return f.second;
  }
  throw std::runtime_error("no figure " + name);
}

/// Every number in the geometry attributes has at most one decimal (0.1 px precision).
void expect_short_numbers(const Element& e, const std::string& file) {
  for (const char* key :
       {"d", "x", "y", "cx", "cy", "r", "width", "height", "transform", "viewBox"}) {
    const std::string& v = e.attr(key);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '.') continue;
      std::size_t digits = 0;
      while (i + 1 + digits < v.size() &&
             std::isdigit(static_cast<unsigned char>(v[i + 1 + digits])))
        ++digits;
      EXPECT_LE(digits, 1u) << file << ": <" << e.name << " " << key << "=\"" << v.substr(0, 80)
                            << "…\">";
      if (digits > 1) return;
    }
  }
  for (const auto& c : e.children) expect_short_numbers(*c, file);
}

/// Parses each file with Python's xml.etree (an independent XML parser); skips when absent.
void python_parses(const std::vector<ExtraFile>& files, const fs::path& dir) {
  const char* python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (std::system(
          (std::string(python) + " -c 'import xml.etree.ElementTree' 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "python3 with xml.etree not found: the independent XML check is skipped";
  }
  std::string cmd =
      std::string(python) +
      " -c 'import sys, xml.etree.ElementTree as E\nfor f in sys.argv[1:]:\n"
      " r = E.parse(f).getroot()\n assert r.tag == \"{http://www.w3.org/2000/svg}svg\", f'";
  for (const auto& f : files) {
    const fs::path p = dir / f.first;
    test::write_text(p, f.second);
    cmd += " '" + p.string() + "'";
  }
  EXPECT_EQ(std::system(cmd.c_str()), 0) << "xml.etree rejected a figure in " << dir;
}

// ---------------------------------------------------------------------------------------------
// Results

/// The demo dance analysed once, its figures made once (writing and analysing take a moment).
class DemoFigures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    dance_ = new std::string(((*dir_) / "dance").string());
    demo::write_demo_dance(*dance_);
    result_ = new pipeline::AnalyzeResult(pipeline::analyze(*dance_));
    files_ = new std::vector<ExtraFile>(figures_svg(*result_));
  }
  static void TearDownTestSuite() {
    delete files_;
    delete result_;
    delete dance_;
    delete dir_;
  }
  static const pipeline::AnalyzeResult& result() { return *result_; }
  static const std::vector<ExtraFile>& files() { return *files_; }
  static std::unique_ptr<Element> doc(const std::string& name) {
    return parse_svg(figure(files(), name));
  }

  static test::TempDir* dir_;
  static std::string* dance_;
  static pipeline::AnalyzeResult* result_;
  static std::vector<ExtraFile>* files_;
};
test::TempDir* DemoFigures::dir_ = nullptr;
std::string* DemoFigures::dance_ = nullptr;
pipeline::AnalyzeResult* DemoFigures::result_ = nullptr;
std::vector<ExtraFile>* DemoFigures::files_ = nullptr;

/// A result made by hand around a synthetic clip: energies 0.5 ± 0.4 m/s (E_L = 0.6 E_G) with a
/// period of 0.5 s, beats every 0.5 s, the given keyposes (each a candidate of both functions),
/// and the three PCA bases of `dim` dimensions.
pipeline::AnalyzeResult hand_made(motion::Clip clip, const std::vector<std::size_t>& keypose_frames,
                                  std::size_t dim = 3) {
  pipeline::AnalyzeResult r;
  const std::size_t n = clip.frames();
  const double rate = clip.rate_hz();
  r.pauses.energy_global_m_s.resize(n);
  r.pauses.energy_local_m_s.resize(n);
  for (std::size_t t = 0; t < n; ++t) {
    const double e =
        0.5 + 0.4 * std::sin(2 * std::numbers::pi * static_cast<double>(t) / (0.5 * rate));
    r.pauses.energy_global_m_s[t] = e;
    r.pauses.energy_local_m_s[t] = 0.6 * e;
  }
  r.pauses.threshold_global_m_s = 0.3;
  r.pauses.threshold_local_m_s = 0.2;
  for (double b = 0.0; b <= clip.last_frame_s(); b += 0.5) r.beats_motion_s.push_back(b);
  for (std::size_t f : keypose_frames) {
    keypose::Keypose k;
    k.frame = f;
    k.time_s = static_cast<double>(f) / rate;
    k.beat_s = k.time_s;
    k.candidates = {r.pauses.candidates.size()};
    r.keyposes.keyposes.push_back(k);
    r.pauses.candidates.push_back({f, k.time_s, pause::Source::both, r.pauses.energy_global_m_s[f],
                                   r.pauses.energy_local_m_s[f]});
  }
  reduce::Options ro;
  ro.dim = dim;
  r.reduction = reduce::reduce(clip, keypose_frames, ro);
  r.clip = std::move(clip);
  return r;
}

/// A clip of `markers` moving points, no frame repeating another.
motion::RawMotion moving_raw(std::size_t frames, std::size_t markers, double rate_hz) {
  return test::make_raw(frames, markers, rate_hz, [rate_hz](std::size_t f, std::size_t m) {
    const double t = static_cast<double>(f) / rate_hz, k = static_cast<double>(m);
    return std::array<double, 3>{0.3 * k + 0.2 * std::sin(1.7 * t + k),
                                 1.0 + 0.1 * k + 0.15 * std::cos(2.3 * t + 0.5 * k),
                                 0.25 * std::sin(0.9 * t * (1 + 0.1 * k))};
  });
}

std::vector<std::size_t> every(std::size_t first, std::size_t step, std::size_t end) {
  std::vector<std::size_t> v;
  for (std::size_t f = first; f < end; f += step) v.push_back(f);
  return v;
}

// ---------------------------------------------------------------------------------------------
// The demo

TEST_F(DemoFigures, EveryFigureIsWrittenAndWellFormed) {
  ASSERT_EQ(files().size(), kNames.size());
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    EXPECT_EQ(files()[i].first, kNames[i]);
    const std::string& text = files()[i].second;
    EXPECT_EQ(text.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 0), 0u) << kNames[i];
    const auto root = parse_svg(text);
    EXPECT_EQ(root->attr("font-family"), "sans-serif") << kNames[i];
    EXPECT_THAT(text, Not(HasSubstr("not available"))) << kNames[i];
    EXPECT_THAT(text, Not(HasSubstr("nan"))) << kNames[i];
    expect_short_numbers(*root, kNames[i]);
  }
}

TEST_F(DemoFigures, AnIndependentXmlParserAcceptsThem) {
  test::TempDir tmp;
  python_parses(files(), tmp.path());
}

TEST_F(DemoFigures, TimelineHasOneMarkerPerKeyposeAndOneTickPerBeat) {
  const auto root = doc("timeline.svg");
  const auto& r = result();
  ASSERT_FALSE(r.keyposes.keyposes.empty());
  ASSERT_FALSE(r.beats_motion_s.empty());
  const auto marks = path_of(*root, "keyposes");
  const auto lines = path_of(*root, "keypose-lines");
  const auto beats = path_of(*root, "beats");
  ASSERT_EQ(marks.size(), r.keyposes.keyposes.size());
  EXPECT_EQ(lines.size(), r.keyposes.keyposes.size());
  ASSERT_EQ(beats.size(), r.beats_motion_s.size());

  // Beat ticks and keypose marks sit on one linear time axis: x = x0 + k t.
  const double t0 = r.beats_motion_s.front(), t1 = r.beats_motion_s.back();
  const double x0 = beats.front().points[0][0], x1 = beats.back().points[0][0];
  ASSERT_GT(x1, x0);
  const double k = (x1 - x0) / (t1 - t0);
  for (std::size_t i = 0; i < beats.size(); ++i) {
    EXPECT_NEAR(beats[i].points[0][0], x0 + k * (r.beats_motion_s[i] - t0), 2 * kTwoRoundingsPx)
        << "beat " << i;
  }
  for (std::size_t i = 0; i < marks.size(); ++i) {
    const double x = x0 + k * (r.keyposes.keyposes[i].time_s - t0);
    EXPECT_NEAR(marks[i].points[0][0] + 4.0, x, 2 * kTwoRoundingsPx)
        << "keypose " << i;  // M at the left corner
    EXPECT_NEAR(lines[i].points[0][0], x, 2 * kTwoRoundingsPx) << "keypose " << i;
  }
  // Candidates: one circle per candidate on each curve that fired.
  std::size_t global = 0, local = 0;
  for (const auto& c : r.pauses.candidates) {
    global += (static_cast<unsigned>(c.source) & 1u) != 0;
    local += (static_cast<unsigned>(c.source) & 2u) != 0;
  }
  EXPECT_EQ(path_of(*root, "candidates-global").size(), global);
  EXPECT_EQ(path_of(*root, "candidates-local").size(), local);
  EXPECT_TRUE(root->by_id("threshold-global") && root->by_id("threshold-local"));
  // Axes say what they show.
  const std::string text = root->all_text();
  EXPECT_THAT(text, HasSubstr("time (s)"));
  EXPECT_THAT(text, HasSubstr("energy (m/s)"));
  EXPECT_THAT(text, HasSubstr("keyposes"));
  EXPECT_THAT(text, HasSubstr("beats"));
}

TEST_F(DemoFigures, TimelineCurvesDrawEveryDefinedFrameOfAShortMotion) {
  const auto root = doc("timeline.svg");
  const auto& p = result().pauses;
  // 64 s at 25 Hz is fewer frames than twice the plot's pixel columns: nothing is decimated.
  for (const auto& [id, e] : {std::pair{"energy-global", &p.energy_global_m_s},
                              std::pair{"energy-local", &p.energy_local_m_s}}) {
    const auto curve = path_of(*root, id);
    EXPECT_EQ(curve.size(), finite_runs(*e)) << id;
    std::size_t defined = 0;
    for (double v : *e) defined += std::isfinite(v);
    EXPECT_EQ(vertices(curve), defined) << id;
  }
  // E_G is drawn on one linear energy axis: y = y0 − k E.
  const auto curve = path_of(*root, "energy-global");
  std::vector<double> values;
  for (double v : p.energy_global_m_s) {
    if (std::isfinite(v)) values.push_back(v);
  }
  const auto& pts = curve.front().points;
  ASSERT_EQ(pts.size(), values.size());
  const auto lo = std::min_element(values.begin(), values.end()) - values.begin();
  const auto hi = std::max_element(values.begin(), values.end()) - values.begin();
  const double k = (pts[lo][1] - pts[hi][1]) / (values[hi] - values[lo]);
  ASSERT_GT(k, 0.0);  // higher energy, higher on the page
  for (std::size_t i = 0; i < values.size(); ++i) {
    ASSERT_NEAR(pts[i][1], pts[lo][1] - k * (values[i] - values[lo]), 2 * kTwoRoundingsPx) << i;
  }
}

TEST_F(DemoFigures, GalleryHasOneFigurePerKeyposeWithItsTime) {
  const auto root = doc("keyposes.svg");
  const auto& r = result();
  std::vector<const Element*> figures;
  for (const Element* g : root->all("g")) {
    if (g->attr("class") == "figure") figures.push_back(g);
  }
  ASSERT_EQ(figures.size(), r.keyposes.keyposes.size());
  // Bones where the clip has them (the dance folder's 21), points off every bone as dots.
  const auto& bones = r.clip.bones();
  ASSERT_FALSE(bones.empty());
  std::vector<bool> on_bone(r.clip.markers(), false);
  for (const auto& b : bones)
    on_bone[b.from.a] = on_bone[b.from.b] = on_bone[b.to.a] = on_bone[b.to.b] = true;
  const auto dots = static_cast<std::size_t>(std::count(on_bone.begin(), on_bone.end(), false));
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const auto& k = r.keyposes.keyposes[i];
    ASSERT_NE(figures[i]->child("text"), nullptr);
    EXPECT_EQ(figures[i]->child("text")->text, seconds(k.time_s)) << "figure " << i;
    EXPECT_THAT(figures[i]->child("title")->text, HasSubstr("frame " + std::to_string(k.frame)));
    std::size_t segments = 0;
    for (const Element* path : figures[i]->all("path")) {
      for (const auto& s : subpaths(path->attr("d"))) segments += s.points.size() == 2 ? 1 : 0;
    }
    EXPECT_EQ(segments, bones.size() + 1) << "figure " << i << ": bones and the floor line";
    std::size_t dot_count = 0;
    for (const Element* path : figures[i]->all("path")) {
      for (const auto& s : subpaths(path->attr("d"))) dot_count += s.points.size() == 1 ? 1 : 0;
    }
    EXPECT_EQ(dot_count, dots) << "figure " << i;
  }
}

// Heading removed: the same dance turned about the vertical and moved across the floor gives the
// same gallery (every figure faces the viewer whichever way the dancer faced).
TEST_F(DemoFigures, GalleryIsTheSameWhicheverWayTheDancerFaces) {
  motion::RawMotion raw = io::read_motion(*dance_);
  ASSERT_EQ(raw.up_axis, motion::UpAxis::y);
  test::rotate_raw_about_y(raw, 2.1, 150.0, -80.0);  // the dance folder is in cm
  pipeline::AnalyzeResult turned;
  turned.clip = motion::prepare(std::move(raw));
  turned.keyposes = result().keyposes;
  const auto a = parse_svg(figure(files(), "keyposes.svg"));
  const auto b = parse_svg(figures_svg(turned)[1].second);
  const auto fa = a->all("path"), fb = b->all("path");
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    const auto sa = subpaths(fa[i]->attr("d")), sb = subpaths(fb[i]->attr("d"));
    ASSERT_EQ(sa.size(), sb.size()) << "path " << i;
    for (std::size_t j = 0; j < sa.size(); ++j) {
      ASSERT_EQ(sa[j].points.size(), sb[j].points.size());
      for (std::size_t q = 0; q < sa[j].points.size(); ++q) {
        EXPECT_NEAR(sa[j].points[q][0], sb[j].points[q][0], kTwoRoundingsPx) << "path " << i;
        EXPECT_NEAR(sa[j].points[q][1], sb[j].points[q][1], kTwoRoundingsPx) << "path " << i;
      }
    }
  }
}

/// Screen points of Fig. 2 (circle, with the keypose index from its <title>).
std::vector<std::pair<std::size_t, std::array<double, 2>>> keypose_points(const Element& root) {
  const Element* g = root.by_id("keypose-points");
  if (g == nullptr) throw std::runtime_error("no #keypose-points");
  std::vector<std::pair<std::size_t, std::array<double, 2>>> out;
  for (const Element* c : g->all("circle")) {
    const std::string title = c->child("title")->text;  // "keypose 12: 3.40 s"
    const std::size_t index = std::stoul(title.substr(8)) - 1;
    out.push_back({index, {std::stod(c->attr("cx")), std::stod(c->attr("cy"))}});
  }
  return out;
}

TEST_F(DemoFigures, LatentKeyposesAreTheKeyposesInAnOrthographicView) {
  const auto root = doc("latent_keyposes.svg");
  const auto& r = result();
  const auto& b = *r.reduction.keypose;
  const std::size_t k = r.keyposes.keyposes.size();
  const auto pts = keypose_points(*root);
  ASSERT_EQ(pts.size(), k);
  EXPECT_EQ(path_of(*root, "keypose-stems").size(), k);
  EXPECT_EQ(path_of(*root, "keypose-shadows").size(), k);
  std::vector<bool> seen(k, false);
  // Page = [z1 z2 z3 1] · B: an orthographic view is affine in the latent coordinates, with one
  // scale for all three axes (the 3 × 2 linear part has orthogonal columns of equal length).
  Eigen::MatrixXd z(static_cast<Eigen::Index>(k), 4), page(static_cast<Eigen::Index>(k), 2);
  for (std::size_t i = 0; i < k; ++i) {
    const auto [index, xy] = pts[i];
    ASSERT_LT(index, k);
    EXPECT_FALSE(seen[index]) << "keypose " << index << " drawn twice";
    seen[index] = true;
    const double* l = b.latent.data() + r.keyposes.keyposes[index].frame * b.dim;
    z.row(static_cast<Eigen::Index>(i)) << l[0], l[1], l[2], 1.0;
    page.row(static_cast<Eigen::Index>(i)) << xy[0], xy[1];
  }
  const Eigen::MatrixXd fit = z.colPivHouseholderQr().solve(page);
  const double residual = ((z * fit) - page).cwiseAbs().maxCoeff();
  EXPECT_LE(residual, 2 * kRoundingPx + 1e-6);
  const Eigen::Vector3d cx = fit.block(0, 0, 3, 1), cy = fit.block(0, 1, 3, 1);
  EXPECT_NEAR(cx.norm(), cy.norm(), 1e-3 * cx.norm());
  EXPECT_NEAR(cx.dot(cy), 0.0, 1e-3 * cx.squaredNorm());
  EXPECT_NEAR(fit(2, 0), 0.0, 1e-3 * cx.norm()) << "z3 must be vertical on the page";
  EXPECT_LT(fit(2, 1), 0.0) << "z3 must point up";
  const std::string text = root->all_text();
  for (const char* axis : {"z1", "z2", "z3"}) EXPECT_THAT(text, HasSubstr(axis));
}

TEST_F(DemoFigures, TrajectoriesHaveOnePointPerValidFrameAndKeyposesMarked) {
  const auto& r = result();
  FigureOptions every_frame;
  every_frame.trajectory_tolerance_px = 0.0;
  const auto all = figures_svg(r, every_frame);
  std::size_t valid = 0, runs = 0;
  for (std::size_t t = 0; t < r.clip.frames(); ++t) {
    valid += r.clip.valid(t);
    runs += r.clip.valid(t) && (t == 0 || !r.clip.valid(t - 1));
  }
  for (const char* name : {"latent_keypose_basis.svg", "latent_uniform_basis.svg"}) {
    const auto full = parse_svg(figure(all, name));
    const auto traj = path_of(*full, "trajectory");
    EXPECT_EQ(traj.size(), runs) << name;
    EXPECT_EQ(vertices(traj), valid) << name;
    EXPECT_EQ(keypose_points(*full).size(), r.keyposes.keyposes.size()) << name;
    // The default leaves out only frames that lie within its tolerance of the line drawn.
    const auto light = parse_svg(figure(files(), name));
    const auto traj_light = path_of(*light, "trajectory");
    ASSERT_EQ(traj_light.size(), runs) << name;
    EXPECT_LT(vertices(traj_light), valid) << name;
    const double bound =
        FigureOptions{}.trajectory_tolerance_px + 2 * std::sqrt(2.0) * kRoundingPx + 1e-9;
    double worst = 0.0;
    for (std::size_t s = 0; s < traj.size(); ++s) {
      const auto& line = traj_light[s].points;
      EXPECT_EQ(traj[s].points.front(), line.front());  // same ends
      EXPECT_EQ(traj[s].points.back(), line.back());
      for (const auto& q : traj[s].points) {
        double best = std::hypot(q[0] - line[0][0], q[1] - line[0][1]);
        for (std::size_t i = 1; i < line.size(); ++i) {
          const double dx = line[i][0] - line[i - 1][0], dy = line[i][1] - line[i - 1][1];
          const double ex = q[0] - line[i - 1][0], ey = q[1] - line[i - 1][1];
          const double len2 = dx * dx + dy * dy;
          const double u = len2 > 0 ? std::clamp((ex * dx + ey * dy) / len2, 0.0, 1.0) : 0.0;
          best = std::min(best, std::hypot(ex - u * dx, ey - u * dy));
        }
        worst = std::max(worst, best);
      }
    }
    EXPECT_LE(worst, bound) << name;
  }
}

// ---------------------------------------------------------------------------------------------
// Made by hand

TEST(Figures, NaNEnergyBreaksTheCurve) {
  auto r = hand_made(motion::prepare(moving_raw(200, 4, 25.0)), every(10, 25, 200));
  auto& eg = r.pauses.energy_global_m_s;
  auto& el = r.pauses.energy_local_m_s;
  for (std::size_t t = 50; t < 60; ++t) eg[t] = el[t] = std::nan("");
  eg[120] = std::nan("");
  const auto root = parse_svg(figures_svg(r)[0].second);
  const auto g = path_of(*root, "energy-global");
  const auto l = path_of(*root, "energy-local");
  ASSERT_EQ(g.size(), 3u);  // [0, 50), [60, 120), [121, 200)
  EXPECT_EQ(g[0].points.size(), 50u);
  EXPECT_EQ(g[1].points.size(), 60u);
  EXPECT_EQ(g[2].points.size(), 79u);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(vertices(l), 190u);
  // The gap is a gap: the last point before it and the first after are 11 frames apart.
  const double px_per_frame = (g[0].points[49][0] - g[0].points[0][0]) / 49.0;
  EXPECT_NEAR(g[1].points[0][0] - g[0].points[49][0], 11 * px_per_frame, kTwoRoundingsPx);
}

TEST(Figures, InvalidFramesBreakTheTrajectory) {
  motion::RawMotion raw = moving_raw(300, 4, 25.0);
  for (std::size_t t = 100; t < 103; ++t) raw.positions[(t * 4 + 1) * 3] = std::nan("");
  motion::PrepareOptions po;
  po.gap_fill = motion::GapFill::none;
  auto r = hand_made(motion::prepare(std::move(raw), po), every(10, 25, 300));
  ASSERT_FALSE(r.clip.valid(101));
  FigureOptions o;
  o.trajectory_tolerance_px = 0.0;
  const auto files = figures_svg(r, o);
  for (std::size_t i : {3u, 4u}) {
    const auto traj = path_of(*parse_svg(files[i].second), "trajectory");
    ASSERT_EQ(traj.size(), 2u) << files[i].first;
    EXPECT_EQ(traj[0].points.size(), 100u);
    EXPECT_EQ(traj[1].points.size(), 197u);
  }
}

TEST(Figures, WithoutAKeyposeBasisTheLatentFiguresSayWhy) {
  auto one = hand_made(motion::prepare(moving_raw(200, 4, 25.0)), {60});
  ASSERT_EQ(one.reduction.keypose, nullptr);
  ASSERT_EQ(one.reduction.uniform, nullptr);
  const auto files = figures_svg(one);
  ASSERT_EQ(files.size(), kNames.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(files[i].first, kNames[i]);
    const auto root = parse_svg(files[i].second);
    const std::string text = root->all_text();
    if (i < 2) {
      EXPECT_THAT(text, Not(HasSubstr("not available"))) << kNames[i];
    } else {
      EXPECT_THAT(text, HasSubstr("not available: no ")) << kNames[i];
      EXPECT_THAT(text, HasSubstr("at least 2 keyposes, 1 was found")) << kNames[i];
      EXPECT_EQ(root->by_id("trajectory"), nullptr);
    }
  }
  // The one keypose still has its figure in the gallery and its mark on the timeline.
  EXPECT_EQ(path_of(*parse_svg(files[0].second), "keyposes").size(), 1u);

  auto none = hand_made(motion::prepare(moving_raw(200, 4, 25.0)), {});
  const auto files0 = figures_svg(none);
  EXPECT_THAT(parse_svg(files0[1].second)->all_text(),
              HasSubstr("not available: no keyposes were found"));
  EXPECT_THAT(parse_svg(files0[2].second)->all_text(), HasSubstr("0 were found"));
}

TEST(Figures, FewerThanThreeLatentDimensionsSayWhy) {
  auto r = hand_made(motion::prepare(moving_raw(200, 4, 25.0)), every(10, 25, 200), 2);
  ASSERT_NE(r.reduction.keypose, nullptr);
  const auto files = figures_svg(r);
  for (std::size_t i = 2; i < files.size(); ++i) {
    EXPECT_THAT(parse_svg(files[i].second)->all_text(),
                HasSubstr("not available: the analysis kept d = 2"))
        << files[i].first;
  }
  EXPECT_THAT(files[1].second, Not(HasSubstr("not available")));
}

TEST(Figures, AMotionWithoutBonesIsDrawnAsPoints) {
  auto r = hand_made(motion::prepare(moving_raw(200, 4, 25.0)), every(10, 25, 200));
  ASSERT_TRUE(r.clip.bones().empty());
  const auto root = parse_svg(figures_svg(r)[1].second);
  std::size_t figures = 0;
  for (const Element* g : root->all("g")) {
    if (g->attr("class") != "figure") continue;
    ++figures;
    std::size_t dots = 0, segments = 0;
    for (const Element* p : g->all("path")) {
      for (const auto& s : subpaths(p->attr("d"))) (s.points.size() == 1 ? dots : segments) += 1;
    }
    EXPECT_EQ(dots, 4u);
    EXPECT_EQ(segments, 1u);  // the floor line only
  }
  EXPECT_EQ(figures, 8u);
}

TEST(Figures, NamesAreEscaped) {
  motion::RawMotion raw = moving_raw(200, 4, 25.0);
  raw.source = "/takes/a<b & \"c\" 'd'\xff.trc";
  raw.names[0] = "<&\">";
  auto r = hand_made(motion::prepare(std::move(raw)), every(10, 25, 200));
  const auto files = figures_svg(r);
  for (const auto& [name, text] : files) {
    const auto root = parse_svg(text);  // well-formed despite the name
    EXPECT_THAT(root->child("title")->text, HasSubstr("a<b & \"c\" 'd'\xEF\xBF\xBD.trc")) << name;
    EXPECT_THAT(text, HasSubstr("a&lt;b &amp; &quot;c&quot; &apos;d&apos;")) << name;
  }
  test::TempDir tmp;
  python_parses(files, tmp.path());
}

// A 10-minute capture at 120 Hz: the curves keep their extremes in a file that stays small.
TEST(Figures, LongMotionsGiveCompactFiles) {
  constexpr std::size_t kFrames = 72000;
  auto r = hand_made(motion::prepare(moving_raw(kFrames, 3, 120.0)), every(60, 240, kFrames));
  auto& eg = r.pauses.energy_global_m_s;
  eg[40000] = 3.0;  // one frame's spike must survive decimation
  for (std::size_t t = 50000; t < 50100; ++t) eg[t] = std::nan("");
  const auto files = figures_svg(r);
  // Budgets (about 100 kB each is what they take): the 72,000 frames must not show in the size.
  constexpr std::size_t kTimelineBytes = 150'000, kFigureBytes = 250'000;
  EXPECT_LE(files[0].second.size(), kTimelineBytes);
  for (const auto& [name, text] : files) EXPECT_LE(text.size(), kFigureBytes) << name;

  const auto root = parse_svg(files[0].second);
  const auto curve = path_of(*root, "energy-global");
  ASSERT_EQ(curve.size(), 2u);  // the NaN gap still breaks the line
  const double left =
      root->by_id("axes") ? subpaths(root->by_id("axes")->attr("d"))[0].points[0][0] : 0.0;
  const double width = std::stod(root->attr("width"));
  EXPECT_LE(vertices(curve), 2 * static_cast<std::size_t>(width - left) + 8);
  EXPECT_EQ(path_of(*root, "beats").size(), r.beats_motion_s.size());
  EXPECT_EQ(path_of(*root, "keyposes").size(), r.keyposes.keyposes.size());

  // Decimated or not, every pixel column spans the same heights (the spike included).
  FigureOptions all_points;
  all_points.decimate = false;
  const auto full = path_of(*parse_svg(figures_svg(r, all_points)[0].second), "energy-global");
  EXPECT_EQ(vertices(full), kFrames - 100);
  auto columns = [](const std::vector<Subpath>& c) {
    std::map<long, std::pair<double, double>> span;  // column → (top, bottom)
    for (const auto& s : c) {
      for (const auto& p : s.points) {
        const auto [it, fresh] = span.try_emplace(std::lround(std::floor(p[0])), p[1], p[1]);
        if (!fresh)
          it->second = {std::min(it->second.first, p[1]), std::max(it->second.second, p[1])};
      }
    }
    return span;
  };
  const auto decimated = columns(curve), every_frame = columns(full);
  EXPECT_EQ(decimated.size(), every_frame.size());
  std::size_t differ = 0;
  for (const auto& [column, span] : every_frame) {
    const auto it = decimated.find(column);
    differ += it == decimated.end() || it->second != span;
  }
  EXPECT_EQ(differ, 0u) << "columns whose drawn extent changed";
  double top = 1e300;
  for (const auto& [column, span] : decimated) top = std::min(top, span.first);
  double spike_y = 1e300;
  for (const auto& s : full) {
    for (const auto& p : s.points) spike_y = std::min(spike_y, p[1]);
  }
  EXPECT_EQ(top, spike_y) << "the one-frame spike is drawn";
  // The analysis itself is untouched.
  EXPECT_EQ(eg[40000], 3.0);
  EXPECT_EQ(eg.size(), kFrames);
}

TEST(Figures, DegenerateDataStillGivesWellFormedFigures) {
  for (double level : {0.0, 1e-300, 1e300}) {
    auto r = hand_made(motion::prepare(moving_raw(100, 4, 25.0)), every(10, 25, 100));
    std::fill(r.pauses.energy_global_m_s.begin(), r.pauses.energy_global_m_s.end(), level);
    std::fill(r.pauses.energy_local_m_s.begin(), r.pauses.energy_local_m_s.end(), level);
    r.pauses.threshold_global_m_s = r.pauses.threshold_local_m_s = level;
    for (auto& c : r.pauses.candidates) c.energy_global_m_s = c.energy_local_m_s = level;
    const auto root = parse_svg(figures_svg(r)[0].second);
    EXPECT_EQ(path_of(*root, "energy-global").size(), 1u) << level;
    EXPECT_THAT(root->all_text(), Not(HasSubstr("nan"))) << level;
    EXPECT_THAT(root->all_text(), Not(HasSubstr("inf"))) << level;
  }
  // Every energy undefined: said, not drawn.
  auto r = hand_made(motion::prepare(moving_raw(100, 4, 25.0)), every(10, 25, 100));
  std::fill(r.pauses.energy_global_m_s.begin(), r.pauses.energy_global_m_s.end(), std::nan(""));
  std::fill(r.pauses.energy_local_m_s.begin(), r.pauses.energy_local_m_s.end(), std::nan(""));
  EXPECT_THAT(parse_svg(figures_svg(r)[0].second)->all_text(),
              HasSubstr("not available: the energy is undefined"));
}

TEST(Figures, AFigureTooSmallForItsLabelsSaysSo) {
  auto r = hand_made(motion::prepare(moving_raw(100, 4, 25.0)), every(10, 25, 100));
  FigureOptions o;
  o.width_px = 300;
  o.font_px = 40;
  o.latent_height_px = 200;
  o.timeline_height_px = 150;
  const auto files = figures_svg(r, o);
  for (std::size_t i : {0u, 2u, 3u, 4u}) {
    EXPECT_THAT(parse_svg(files[i].second)->all_text(),
                HasSubstr("not available: the figure is too small"))
        << files[i].first;
  }
}

TEST(Figures, OptionsOutOfRangeAreRejected) {
  auto r = hand_made(motion::prepare(moving_raw(100, 4, 25.0)), every(10, 25, 100));
  const auto bad = [&](auto set) {
    FigureOptions o;
    set(o);
    EXPECT_THROW((void)figures_svg(r, o), OptionError);
  };
  bad([](FigureOptions& o) { o.width_px = 100; });
  bad([](FigureOptions& o) { o.width_px = std::nan(""); });
  bad([](FigureOptions& o) { o.font_px = 0; });
  bad([](FigureOptions& o) { o.gallery_cell_px = 10; });
  bad([](FigureOptions& o) { o.trajectory_tolerance_px = -1; });
  bad([](FigureOptions& o) { o.elevation_deg = 120; });
  FigureOptions ok;
  ok.titles = false;
  ok.width_px = 400;
  for (const auto& [name, text] : figures_svg(r, ok)) {
    const auto root = parse_svg(text);
    EXPECT_EQ(root->attr("width"), "400") << name;
  }
}

}  // namespace
}  // namespace keypose::report
