// Keyword options of the Python functions: the long options of `keypose analyze`, read into
// pipeline::AnalyzeSettings, so that names, defaults and the conversion to the library's options
// are the command line's.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "common.hpp"
#include "keypose/error.hpp"

namespace keypose::python {

namespace {

using pipeline::AnalyzeSettings;

// One keyword option: its name, stage, docstring line, and how to read and show it.
struct Spec {
  const char* name;
  Group group;
  const char* doc;
  std::function<void(AnalyzeSettings&, py::handle)> set;
  std::function<py::object(const AnalyzeSettings&)> get;
};

[[noreturn]] void type_error(const std::string& option, const char* expected, py::handle value) {
  throw py::type_error(option + ": expected " + expected + ", got " +
                       std::string(py::str(py::type::handle_of(value).attr("__name__"))));
}

double to_double(const std::string& option, py::handle v) {
  if (PyBool_Check(v.ptr()) || !(PyFloat_Check(v.ptr()) || PyLong_Check(v.ptr()) ||
                                  py::hasattr(v, "__float__"))) {
    type_error(option, "a number", v);
  }
  return py::cast<double>(v);
}

// A whole number; `range` says in words which ones the option takes (the library checks the
// rest of it: "dim: must be in [1, 69] (3 × markers)").
std::size_t to_size(const std::string& option, py::handle v, const char* range) {
  if (PyBool_Check(v.ptr()) || !py::hasattr(v, "__index__")) type_error(option, "an int", v);
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  if (i < py::int_(0) || i > py::int_(std::numeric_limits<std::size_t>::max())) {
    throw OptionError("--" + option + ": must be " + range + ", got " + py::cast<std::string>(py::repr(i)));
  }
  return py::cast<std::size_t>(i);
}

std::string to_text(const std::string& option, py::handle v) {
  if (!py::isinstance<py::str>(v)) type_error(option, "a str", v);
  return py::cast<std::string>(v);
}

// A list of point names: "A,B" as on the command line, or a sequence of str.
std::string to_names(const std::string& option, py::handle v) {
  if (py::isinstance<py::str>(v)) return py::cast<std::string>(v);
  if (!py::isinstance<py::sequence>(v)) type_error(option, "a str \"A,B\" or a sequence of str", v);
  std::string joined;
  for (py::handle item : py::reinterpret_borrow<py::sequence>(v)) {
    if (!py::isinstance<py::str>(item)) type_error(option, "point names (str)", item);
    const std::string name = py::cast<std::string>(item);
    if (name.find(',') != std::string::npos) {
      throw OptionError("--" + option + ": a point name holds a comma: \"" + name + "\"");
    }
    joined += (joined.empty() ? "" : ",") + name;
  }
  return joined;
}

// Underscored name → dashed long option, for messages.
std::string dashed(const char* name) {
  std::string s = name;
  std::replace(s.begin(), s.end(), '_', '-');
  return s;
}

// `range`: for a whole-number option, the numbers it takes, in words.
template <class T>
Spec number(const char* name, T AnalyzeSettings::*field, Group group, const char* doc,
            const char* range = "a whole number ≥ 0") {
  Spec s{name, group, doc, {}, {}};
  const std::string option = dashed(name);
  if constexpr (std::is_same_v<T, double>) {
    s.set = [field, option](AnalyzeSettings& a, py::handle v) { a.*field = to_double(option, v); };
  } else {
    s.set = [field, option, range](AnalyzeSettings& a, py::handle v) { a.*field = to_size(option, v, range); };
  }
  s.get = [field](const AnalyzeSettings& a) { return py::cast(a.*field); };
  return s;
}

Spec text(const char* name, std::string AnalyzeSettings::*field, Group group, const char* doc,
          bool names = false) {
  const std::string option = dashed(name);
  return {name, group, doc,
          [field, option, names](AnalyzeSettings& a, py::handle v) {
            a.*field = names ? to_names(option, v) : to_text(option, v);
          },
          [field](const AnalyzeSettings& a) { return py::cast(a.*field); }};
}

// Path-valued text: str or os.PathLike; None = "" (unset).
Spec path(const char* name, std::string AnalyzeSettings::*field, Group group, const char* doc) {
  return {name, group, doc,
          [field, name](AnalyzeSettings& a, py::handle v) { a.*field = v.is_none() ? "" : path_of(v, name); },
          [field](const AnalyzeSettings& a) {
            return a.*field == "" ? py::object(py::none()) : py::object(py::cast(a.*field));
          }};
}

// The table: every long option of `keypose analyze` that sets an analysis option (the outputs,
// --out, --report, --report-audio, --figures, are Analysis.write's arguments).
const std::vector<Spec>& specs() {
  static const std::vector<Spec> table = [] {
    std::vector<Spec> t;
    t.push_back(number("rate_hz", &AnalyzeSettings::rate_hz, Group::read,
                       "frame rate of the motion, Hz: for AMC, which stores none (120, CMU's), or to "
                       "replace a file's wrong rate; 0 = the file's"));
    t.push_back(path("asf", &AnalyzeSettings::asf, Group::read,
                     "AMC: the skeleton file; None = the .asf beside the .amc"));
    t.push_back(text("take", &AnalyzeSettings::take, Group::read,
                     "FBX, glTF, Collada: the animation to read, by the name `keypose info` lists; "
                     "\"\" = the first that moves a skeleton"));
    t.push_back(text("dance_clock", &AnalyzeSettings::dance_clock, Group::read,
                     "dance folder: \"span\" (its frames spread over the song interval config.json "
                     "names) | \"nominal\" (exactly 25 Hz)"));
    t.push_back({"audio_offset_s", Group::audio,
                 "song time (s) at which motion frame 0 plays; None = from the motion's files",
                 [](AnalyzeSettings& a, py::handle v) {
                   if (v.is_none()) {
                     a.audio_offset_s.reset();
                   } else {
                     a.audio_offset_s = to_double("audio-offset-s", v);
                   }
                 },
                 [](const AnalyzeSettings& a) {
                   return a.audio_offset_s ? py::object(py::float_(*a.audio_offset_s)) : py::object(py::none());
                 }});
    t.push_back(number("frozen_min_frames", &AnalyzeSettings::frozen_min_frames, Group::prepare,
                       "runs of at least this many bit-identical frames are frozen capture (0 = off)",
                       "0 (off) or a whole number ≥ 2"));
    t.push_back({"up_axis", Group::prepare,
                 "the file's up axis, \"x\" | \"y\" | \"z\" | \"-x\" | \"-y\" | \"-z\"; None = what the "
                 "file says, unless the data shows otherwise",
                 [](AnalyzeSettings& a, py::handle v) { a.up_axis = v.is_none() ? "" : to_text("up-axis", v); },
                 [](const AnalyzeSettings& a) {
                   return a.up_axis.empty() ? py::object(py::none()) : py::object(py::cast(a.up_axis));
                 }});
    t.push_back(text("gap_fill", &AnalyzeSettings::gap_fill, Group::prepare,
                     "filling of short gaps: \"none\" | \"linear\" | \"cubic\" (shape-preserving)"));
    t.push_back(number("max_gap_s", &AnalyzeSettings::max_gap_s, Group::prepare,
                       "gaps up to this long (s) are filled; longer ones stay gaps"));
    t.push_back(number("lowpass_hz", &AnalyzeSettings::lowpass_hz, Group::prepare,
                       "zero-phase Butterworth low-pass, -3 dB frequency, Hz; 0 = off"));
    t.push_back(text("centre", &AnalyzeSettings::centre, Group::prepare,
                     "body centre: the mean of these points, \"A,B\" or a list of names; \"\" = the "
                     "reader's, else the pelvis found by name, else the centroid",
                     true));
    t.push_back(text("heading", &AnalyzeSettings::heading, Group::prepare,
                     "heading pair \"LEFT,RIGHT\" or [left, right] (points across the hips); \"\" = "
                     "the reader's, else found by name",
                     true));
    t.push_back(text("energy", &AnalyzeSettings::energy, Group::pause,
                     "energy form: \"speed\" (sum of w|v|) | \"vector\" (|sum of w v|, the paper's "
                     "formula read literally)"));
    t.push_back(number("threshold_quantile", &AnalyzeSettings::threshold_quantile, Group::pause,
                       "pause threshold: this quantile of each energy's own values, (0, 1]"));
    t.push_back({"threshold_m_s", Group::pause,
                 "pause threshold as a fixed speed, m/s, in (0, 1000] (replaces threshold_quantile); "
                 "None = the quantile",
                 [](AnalyzeSettings& a, py::handle v) {
                   if (v.is_none()) {
                     a.threshold_m_s = 0.0;  // unset (AnalyzeSettings: 0 = the quantile)
                     return;
                   }
                   const double x = to_double("threshold-m-s", v);
                   if (!(x > 0.0)) {
                     throw OptionError("--threshold-m-s: must be a speed in (0, 1000] m/s (None: the "
                                       "quantile threshold), got " + std::string(py::str(v)));
                   }
                   a.threshold_m_s = x;
                 },
                 [](const AnalyzeSettings& a) {
                   return a.threshold_m_s == 0.0 ? py::object(py::none()) : py::object(py::float_(a.threshold_m_s));
                 }});
    t.push_back(number("velocity_window_s", &AnalyzeSettings::velocity_window_s, Group::pause,
                       "Savitzky-Golay differentiation window, s"));
    t.push_back(number("minimum_half_window_s", &AnalyzeSettings::minimum_half_window_s, Group::pause,
                       "a local minimum is the lowest value within +- this, s"));
    t.push_back({"weights", Group::pause,
                 "marker weights: a file of \"name,weight\" lines, or a sequence of one weight per "
                 "marker; None = uniform",
                 [](AnalyzeSettings& a, py::handle v) { a.weights = v.is_none() ? "" : path_of(v, "weights"); },
                 [](const AnalyzeSettings&) { return py::object(py::none()); }});
    t.push_back({"weights_preset", Group::pause,
                 "marker weights by name: \"uniform\" | \"extremities\" (hands, feet and head x2); "
                 "None = none",
                 [](AnalyzeSettings& a, py::handle v) {
                   a.weights_preset = v.is_none() ? "" : to_text("weights-preset", v);
                 },
                 [](const AnalyzeSettings& a) {
                   return a.weights_preset.empty() ? py::object(py::none()) : py::object(py::cast(a.weights_preset));
                 }});
    t.push_back(number("default_weight", &AnalyzeSettings::default_weight, Group::pause,
                       "weight of markers a weights file does not list"));
    t.push_back(number("min_bpm", &AnalyzeSettings::min_bpm, Group::beat, "slowest tempo searched, BPM"));
    t.push_back(number("max_bpm", &AnalyzeSettings::max_bpm, Group::beat, "fastest tempo searched, BPM"));
    t.push_back(number("tempo_hint_bpm", &AnalyzeSettings::tempo_hint_bpm, Group::beat,
                       "expected tempo, BPM (0 = none): a prior, not a constraint"));
    t.push_back({"constant_tempo", Group::beat,
                 "one tempo and one phase for the whole song (the paper's literal beat model)",
                 [](AnalyzeSettings& a, py::handle v) {
                   if (!PyBool_Check(v.ptr())) type_error("constant-tempo", "a bool", v);
                   a.constant_tempo = py::cast<bool>(v);
                 },
                 [](const AnalyzeSettings& a) { return py::object(py::bool_(a.constant_tempo)); }});
    t.push_back(text("beat_level", &AnalyzeSettings::beat_level, Group::sync,
                     "\"auto\": the metrical level the motion supports among those the music allows "
                     "| \"music\": the music's own"));
    t.push_back(number("window_s", &AnalyzeSettings::window_s, Group::keypose,
                       "a candidate within +- this of a beat makes a keypose, s"));
    t.push_back(text("window_centre", &AnalyzeSettings::window_centre, Group::sync,
                     "centre of the keypose window: \"beat\" (the paper's) | \"dancer\" (the beat "
                     "plus this dancer's mean lead or lag)"));
    t.push_back(text("sync", &AnalyzeSettings::sync, Group::sync,
                     "\"auto\": estimate the offset and drift between motion and song and apply them "
                     "when the evidence is strong | \"off\""));
    t.push_back(number("sync_search_s", &AnalyzeSettings::sync_search_s, Group::sync,
                       "the offset is searched within +- this of the given one, s (0 = one beat)"));
    t.push_back(number("sync_max_drift", &AnalyzeSettings::sync_max_drift, Group::sync,
                       "clock ratios within 1 +- this are searched (0.03 = 3 %)"));
    t.push_back(text("pose", &AnalyzeSettings::pose, Group::reduce,
                     "pose space for PCA: \"world\" | \"relative\" | \"heading\""));
    t.push_back(number("dim", &AnalyzeSettings::dim, Group::reduce, "latent dimension d (the paper's: 3)",
                       "a whole number from 1 to 3 × the markers"));
    t.push_back(number("classes", &AnalyzeSettings::classes, Group::vocabulary,
                       "pose vocabulary classes (0 = chosen from the data)",
                       "0 or a whole number up to the keyposes"));
    return t;
  }();
  return table;
}

bool in(unsigned groups, Group g) { return (groups & static_cast<unsigned>(g)) != 0; }

}  // namespace

bool ParsedOptions::given_any(unsigned groups) const {
  for (const auto& name : given) {
    for (const auto& s : specs()) {
      if (name == s.name && in(groups, s.group)) return true;
    }
  }
  return false;
}

ParsedOptions parse_options(const char* function, const py::kwargs& kwargs, unsigned groups) {
  ParsedOptions out;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::cast<std::string>(key);
    const auto it = std::find_if(specs().begin(), specs().end(),
                                 [&](const Spec& s) { return name == s.name && in(groups, s.group); });
    if (it == specs().end()) {
      throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" + name + "'");
    }
    if (name == "weights" && !value.is_none() && !py::isinstance<py::str>(value) &&
        !py::hasattr(value, "__fspath__")) {
      const auto w = as_doubles(value, "weights", 1);
      out.explicit_weights.assign(w.data(), w.data() + w.size());
    } else {
      it->set(out.settings, value);
    }
    out.given.push_back(name);
  }
  return out;
}

std::string named_as_option(const std::string& message) {
  const std::size_t colon = message.find(':');
  if (colon == std::string::npos || colon == 0) return message;
  const std::string field = message.substr(0, colon);
  const std::string name = field == "asf_path" ? "asf" : field;
  const bool known = std::any_of(specs().begin(), specs().end(), [&](const Spec& s) { return name == s.name; });
  return known ? "--" + dashed(name.c_str()) + message.substr(colon) : message;
}

py::dict option_defaults(unsigned groups) {
  const AnalyzeSettings defaults;
  py::dict d;
  for (const auto& s : specs()) {
    if (in(groups, s.group)) d[py::str(s.name)] = s.get(defaults);
  }
  return d;
}

std::string option_docs(unsigned groups) {
  const AnalyzeSettings defaults;
  std::string out;
  for (const auto& s : specs()) {
    if (!in(groups, s.group)) continue;
    out += "    ";
    out += s.name;
    out += " = ";
    out += std::string(py::repr(s.get(defaults)));
    out += ": ";
    out += s.doc;
    out += '\n';
  }
  return out;
}

pipeline::AnalyzeOptions options_for(const ParsedOptions& parsed, const motion::Clip& clip) {
  pipeline::AnalyzeOptions o = parsed.settings.options_for(clip);
  if (!parsed.explicit_weights.empty()) {
    if (!parsed.settings.weights_preset.empty()) {
      throw OptionError("--weights-preset: excludes --weights (give one of them)");
    }
    o.pause.weights = parsed.explicit_weights;  // validated against the markers by the stage
  }
  return o;
}

py::array_t<double, py::array::c_style> as_doubles(py::handle obj, const char* what, std::size_t ndim,
                                                   std::initializer_list<py::ssize_t> shape) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(what) + ": expected an array of numbers");
  }
  if (static_cast<std::size_t>(a.ndim()) != ndim) {
    throw py::value_error(std::string(what) + ": expected " + std::to_string(ndim) +
                          " dimension(s), got " + std::to_string(a.ndim()));
  }
  std::size_t i = 0;
  for (py::ssize_t want : shape) {
    if (want >= 0 && a.shape(static_cast<py::ssize_t>(i)) != want) {
      throw py::value_error(std::string(what) + ": expected size " + std::to_string(want) +
                            " along axis " + std::to_string(i) + ", got " +
                            std::to_string(a.shape(static_cast<py::ssize_t>(i))));
    }
    ++i;
  }
  return a;
}

std::string path_of(py::handle obj, const char* what) {
  if (py::isinstance<py::str>(obj)) return py::cast<std::string>(obj);
  if (py::hasattr(obj, "__fspath__")) {
    py::object p = obj.attr("__fspath__")();
    if (py::isinstance<py::str>(p)) return py::cast<std::string>(p);
  }
  throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                       std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
}

py::object parse_json(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

}  // namespace keypose::python
