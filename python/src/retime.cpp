// keypose.retime: a dance moved onto other music (docs/retime.md), as `keypose retime` computes
// and writes it.
#include <optional>
#include <string>

#include "common.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"
#include "keypose/retime/retime.hpp"
#include "keypose/retime/write.hpp"

namespace keypose::python {

namespace {

py::ssize_t ssize(std::size_t n) { return static_cast<py::ssize_t>(n); }

py::dict knots_dict(const std::vector<retime::Knot>& knots) {
  std::vector<double> source, target;
  for (const auto& k : knots) {
    source.push_back(k.source_s);
    target.push_back(k.target_s);
  }
  py::dict d;
  d["source_s"] = adopt(std::move(source));
  d["target_s"] = adopt(std::move(target));
  return d;
}

}  // namespace

void bind_retime(py::module_& m) {
  m.def(
      "retime",
      [](py::handle input, py::handle to, std::optional<double> tempo_bpm, std::optional<long> start_beat,
         bool truncate, double out_rate_hz, py::handle audio, py::handle out, const std::string& report,
         const py::kwargs& kwargs) {
        ParsedOptions parsed = parse_options("retime", kwargs, kAllGroups);
        if (!audio.is_none()) parsed.settings.audio = path_of(audio, "audio");
        retime::Options o;
        if (!to.is_none()) o.to_song = path_of(to, "to");
        o.tempo_bpm = tempo_bpm.value_or(0.0);
        o.start_beat = start_beat;
        o.truncate = truncate;
        o.rate_hz = out_rate_hz;
        o.analysis = parsed.settings;
        if (!parsed.explicit_weights.empty()) {
          throw OptionError("retime(): weights=[…] is not taken here; give weights_preset or a weights file");
        }
        if (report != "html" && report != "none") {
          throw OptionError("--report: expected html or none, got \"" + report + "\"");
        }
        const std::string path = path_of(input, "input");
        std::optional<std::string> out_dir;
        if (!out.is_none()) out_dir = path_of(out, "out");
        retime::Result r;
        std::optional<retime::Written> written;
        {
          py::gil_scoped_release release;
          r = retime::retime(path, o);
          if (out_dir) {
            report::OutputOptions outputs;
            outputs.html = report == "html";
            written = retime::write_retime(r, *out_dir, o.analysis, outputs);
          }
        }
        py::dict d;
        const std::size_t points = r.motion.names.size();
        d["positions"] = adopt(std::vector<double>(r.motion.positions),
                               {ssize(r.motion.frames), ssize(points), 3});
        d["names"] = r.motion.names;
        d["unit"] = motion::to_string(r.motion.unit);
        d["rate_hz"] = r.rate_hz;
        d["frames"] = r.motion.frames;
        d["audio_offset_s"] = r.audio_offset_s;
        d["source_frames"] = adopt(std::vector<double>(r.source_frames));
        d["source_rate_hz"] = r.source_rate_hz;
        d["knots"] = knots_dict(r.knots);
        d["keyposes"] = knots_dict(r.keyposes);
        d["tempo_bpm_source"] = r.tempo_bpm_source;
        d["tempo_bpm_target"] = r.tempo_bpm_target;
        d["tempo_ratio"] = r.tempo_ratio;
        d["start_beat"] = r.start_beat;
        d["beat_level"] = r.beat_level;
        d["format"] = io::to_string(r.format);
        d["warnings"] = r.warnings;
        if (written) {
          py::dict w;
          w["motion"] = written->motion;
          w["song"] = written->song;
          w["analysis"] = written->analysis;
          w["retime_json"] = written->retime_json;
          d["written"] = w;
        } else {
          d["written"] = py::none();
        }
        return d;
      },
      py::arg("input"), py::kw_only(), py::arg("to") = py::none(), py::arg("tempo_bpm") = py::none(),
      py::arg("start_beat") = py::none(), py::arg("truncate") = false, py::arg("out_rate_hz") = 0.0,
      py::arg("audio") = py::none(), py::arg("out") = py::none(), py::arg("report") = "html",
      "retime(input, *, to=None, tempo_bpm=None, start_beat=None, truncate=False, out_rate_hz=0.0, "
       "audio=None, out=None, report='html', **options) -> dict\n\n"
       "Moves a dance onto other music beat for beat, as `keypose retime` does (docs/retime.md): "
       "`input` a motion with its song (`audio`) or an analysis folder; `to` the new song or "
       "`tempo_bpm` a tempo. Returns the retimed motion as stored (positions: frames x points x 3 in "
       "the input's unit and axes, exactly what the CLI writes), its rate, audio_offset_s (new song "
       "time of frame 0), source_frames (the input frame each output frame shows), the map's knots "
       "and the keyposes' new times (arrays source_s, target_s), the tempo ratio, start_beat and "
       "warnings. With `out`, also writes what `keypose retime --out OUT` writes (its paths in "
       "'written').\n\nOptions (those of analyze(), for the analyses of the input and the result).");
}

}  // namespace keypose::python
