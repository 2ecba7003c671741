// The whole method: keypose.analyze (the dict of result.json), keypose.analysis (everything, as
// arrays) and Analysis.write (the files of `keypose analyze --out`).
#include "common.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"

namespace keypose::python {

namespace {

py::ssize_t ssize(std::size_t n) { return static_cast<py::ssize_t>(n); }

// Runs the pipeline as `keypose analyze` does: options checked, motion read and prepared, weights
// found for its markers, then the analysis. `keep_reconstructions`: the bases' world
// reconstructions (the CLI keeps them for its report).
std::shared_ptr<const pipeline::AnalyzeResult> run(const char* function, py::handle input, py::handle audio,
                                                   const py::kwargs& kwargs, bool keep_reconstructions) {
  ParsedOptions parsed = parse_options(function, kwargs, kAllGroups);
  if (!audio.is_none()) parsed.settings.audio = path_of(audio, "audio");
  std::shared_ptr<pipeline::AnalyzeResult> result;
  if (py::isinstance<Motion>(input)) {
    const Motion& mo = input.cast<const Motion&>();
    if (parsed.given_any(kMotionGroups)) {
      throw OptionError(std::string(function) +
                        "(): reading and preparation options go to read_motion(); this Motion is already "
                        "prepared (with the options it records)");
    }
    pipeline::AnalyzeOptions o = options_for(parsed, *mo.clip);
    o.read = mo.read;
    o.prepare = mo.prepare;
    o.reduce.keep_reconstructions = keep_reconstructions;
    motion::Clip clip = *mo.clip;  // analyze() takes its clip by value: one copy of the motion
    py::gil_scoped_release release;
    result = std::make_shared<pipeline::AnalyzeResult>(pipeline::analyze(std::move(clip), o));
  } else {
    const std::string path = path_of(input, "motion");
    const pipeline::AnalyzeOptions base = parsed.settings.options();
    pipeline::Inputs in;
    {
      py::gil_scoped_release release;
      base.validate();
      in = pipeline::load_inputs(path, base);  // the motion read while the song is tracked
    }
    pipeline::AnalyzeOptions o = options_for(parsed, in.clip);
    o.reduce.keep_reconstructions = keep_reconstructions;
    py::gil_scoped_release release;
    result = std::make_shared<pipeline::AnalyzeResult>(
        pipeline::analyze(std::move(in.clip), o, std::move(in.song)));
  }
  return result;
}

py::object result_dict(const pipeline::AnalyzeResult& r) {
  std::string text;
  {
    py::gil_scoped_release release;
    text = report::result_json(r);
  }
  return parse_json(text);
}

std::optional<BasisResult> basis(const Analysis& a, const std::unique_ptr<reduce::BasisResult>& b) {
  if (!b) return std::nullopt;
  return BasisResult{{a.result, b.get()}, a.result->clip.markers()};
}

}  // namespace

void bind_analysis(py::module_& m) {
  const std::string options = option_docs(kAllGroups);

  py::class_<Analysis>(m, "Analysis",
                       "Everything one analysis computed (keypose.analysis): the result.json dict, the "
                       "motion, energies, beats, keyposes, the three PCA bases with their latent "
                       "trajectories and reconstructions as arrays.")
      .def_property_readonly("result", [](const Analysis& a) { return result_dict(*a.result); },
                             "the dict of result.json (exactly what keypose.analyze returns)")
      .def_property_readonly(
          "motion", [](const Analysis& a) { return Motion{{a.result, &a.result->clip}, a.result->options.read, a.result->options.prepare}; },
          "the prepared Motion analysed (shares the analysis' memory)")
      .def_property_readonly("pauses", [](const Analysis& a) { return Pauses{{a.result, &a.result->pauses}}; },
                             "energies and pause candidates")
      .def_property_readonly("beats", [](const Analysis& a) { return Beats{{a.result, &a.result->beats}, a.result->options.beat.mode}; },
                             "the song's beats, song time")
      .def_property_readonly(
          "beats_s",
          [](py::object self) {
            const auto& r = *self.cast<const Analysis&>().result;
            return view(r.beats_motion_s.data(), {ssize(r.beats_motion_s.size())}, self);
          },
          "beats in motion time (song time - offset) inside the motion, s (read-only view)")
      .def_property_readonly("keyposes", [](const Analysis& a) { return Keyposes{{a.result, &a.result->keyposes}}; })
      .def_property_readonly("reduction", [](const Analysis& a) {
            return Reduction{{a.result, &a.result->reduction}, a.result->clip.markers()};
          })
      .def_property_readonly("keypose_basis", [](const Analysis& a) { return basis(a, a.result->reduction.keypose); },
                             "the keypose basis (None with fewer than 2 keyposes)")
      .def_property_readonly("uniform_basis", [](const Analysis& a) { return basis(a, a.result->reduction.uniform); })
      .def_property_readonly("all_frames_basis", [](const Analysis& a) { return basis(a, a.result->reduction.all_frames); })
      .def_property_readonly("audio", [](const Analysis& a) {
            const auto& s = a.result->audio;
            py::dict d;
            d["path"] = s.path;
            d["format"] = s.format;
            d["rate_hz"] = s.rate_hz;
            d["channels"] = s.channels;
            d["duration_s"] = s.duration_s;
            d["offset_s"] = s.offset_s;
            return d;
          }, "the song: path, format, rate_hz (Hz), channels, duration_s (s), offset_s (song time of frame 0, s)")
      .def_property_readonly("warnings", [](const Analysis& a) { return a.result->warnings; })
      .def(
          "write",
          [](const Analysis& a, py::handle out_dir, const std::string& report, const std::string& report_audio,
             const std::string& figures) {
            if (report != "html" && report != "none") {
              throw OptionError("--report: expected html or none, got \"" + report + "\"");
            }
            if (figures != "none" && figures != "svg") {
              throw OptionError("--figures: expected none or svg, got \"" + figures + "\"");
            }
            report::OutputOptions o;
            o.html = report == "html";
            o.html_options.audio = report::parse_report_audio(report_audio);
            o.svg_figures = figures == "svg";
            const std::string dir = path_of(out_dir, "out_dir");
            py::gil_scoped_release release;
            return report::write_analysis(*a.result, dir, {}, o);
          },
          py::arg("out_dir"), py::arg("report") = "html", py::arg("report_audio") = "embed",
          py::arg("figures") = "none",
          "Writes the files of `keypose analyze --out OUT_DIR` (result.json, energy.csv, keyposes.csv, "
          "latent_*.csv, beats.txt, report.html, figures/*.svg), all or nothing. Returns the paths written.")
      .def("__repr__", [](const Analysis& a) {
        return "<keypose.Analysis " + a.result->clip.source() + ": " + std::to_string(a.result->keyposes.keyposes.size()) +
               " keyposes>";
      });

  m.def(
      "analyze",
      [](py::handle motion, py::handle audio, const py::kwargs& kwargs) {
        return result_dict(*run("analyze", motion, audio, kwargs, false));
      },
      py::arg("motion"), py::arg("audio") = py::none(),
      ("analyze(motion, audio=None, **options) -> dict\n\n"
       "Runs the method end to end on a motion (a path: dance folder, .c3d, .bvh, .amc, .trc, .csv; or "
       "a Motion from read_motion) and its song (`audio`: a path; None = the song beside the motion). "
       "Returns a dict with exactly the keys and values of the result.json that `keypose analyze` "
       "writes (docs/output.md; seconds, metres, Hz, BPM as its keys say). Raises InputError naming "
       "the file, OptionError naming the option (the CLI's messages).\n\n"
       "Options (the long options of `keypose analyze`, '-' -> '_', with its defaults):\n" +
       options)
          .c_str());
  m.def(
      "analysis",
      [](py::handle motion, py::handle audio, const py::kwargs& kwargs) {
        return Analysis{run("analysis", motion, audio, kwargs, true)};
      },
      py::arg("motion"), py::arg("audio") = py::none(),
      ("analysis(motion, audio=None, **options) -> Analysis\n\n"
       "As analyze(), but returns an Analysis: the result dict (Analysis.result) plus the motion, "
       "energies, beats, keyposes and bases as objects and NumPy arrays, and Analysis.write().\n\n"
       "Options:\n" +
       options)
          .c_str());
  m.def(
      "analyze_defaults", []() { return option_defaults(kAllGroups); },
      "{option: default} of analyze()'s keyword options: the defaults of `keypose analyze`.");
}

}  // namespace keypose::python
