// keypose.RawMotion, keypose.Motion and the functions that read, prepare and write motions.
#include <cmath>

#include "common.hpp"
#include "keypose/error.hpp"
#include "keypose/report/write.hpp"

namespace keypose::python {

namespace {

using motion::Clip;
using motion::RawMotion;

py::ssize_t ssize(std::size_t n) { return static_cast<py::ssize_t>(n); }

std::size_t points_of(const RawMotion& raw) { return raw.names.size(); }

// A RawMotion held by Python (immutable once made).
struct Raw {
  std::shared_ptr<const RawMotion> raw;
};

motion::LengthUnit parse_unit(const std::string& unit) {
  if (unit == "m") return motion::LengthUnit::metre;
  if (unit == "cm") return motion::LengthUnit::centimetre;
  if (unit == "mm") return motion::LengthUnit::millimetre;
  throw OptionError("unit: expected \"m\", \"cm\" or \"mm\", got \"" + unit + "\"");
}

// The prepared clip as a raw motion in metres, y up (for writing): the same numbers, names, rate.
RawMotion raw_of(const Clip& clip) {
  RawMotion raw;
  raw.source = clip.source();
  raw.format = clip.format();
  raw.rate_hz = clip.rate_hz();
  raw.frames = clip.frames();
  raw.names = clip.names();
  raw.positions.assign(clip.positions_m().begin(), clip.positions_m().end());
  raw.unit = motion::LengthUnit::metre;
  raw.up_axis = motion::UpAxis::y;
  raw.bones = clip.bones();
  raw.centre_points = clip.centre_markers();
  raw.heading_pair = clip.heading_pair();
  raw.audio_offset_s = clip.audio_offset_s();
  raw.audio_path = clip.audio_path();
  return raw;
}

// Reads and prepares with the read and preparation options in `kwargs`.
Motion load(const std::string& path, const py::kwargs& kwargs) {
  const ParsedOptions parsed = parse_options("read_motion", kwargs, kMotionGroups);
  const pipeline::AnalyzeOptions o = parsed.settings.options();
  Motion m;
  m.read = o.read;
  m.prepare = o.prepare;
  {
    py::gil_scoped_release release;
    m.clip = std::make_shared<const Clip>(pipeline::load_motion(path, o.read, o.prepare));
  }
  return m;
}

Motion prepare_raw(const RawMotion& raw, const py::kwargs& kwargs) {
  const ParsedOptions parsed = parse_options("prepare", kwargs, static_cast<unsigned>(Group::prepare));
  const pipeline::AnalyzeOptions o = parsed.settings.options();
  Motion m;
  m.prepare = o.prepare;
  {
    py::gil_scoped_release release;
    o.prepare.validate();
    m.clip = std::make_shared<const Clip>(motion::prepare(raw, o.prepare));
  }
  return m;
}

}  // namespace

const Motion& motion_of(py::handle obj, const char* what) {
  if (!py::isinstance<Motion>(obj)) {
    throw py::type_error(std::string(what) + ": expected a keypose.Motion (from keypose.read_motion), got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  }
  return obj.cast<const Motion&>();
}

void bind_motion(py::module_& m) {
  py::class_<Raw>(m, "RawMotion",
                  "A motion exactly as a file holds it: native units and axes, gaps as NaN "
                  "(keypose.read_raw_motion). keypose.prepare() turns it into a Motion.")
      .def(py::init([](py::handle positions, double rate_hz, py::object names, const std::string& unit,
                       const std::string& up_axis) {
             const auto p = as_doubles(positions, "positions", 3, {-1, -1, 3});
             auto raw = std::make_shared<RawMotion>();
             raw->source = "<array>";
             raw->format = "array";
             raw->rate_hz = rate_hz;
             raw->frames = static_cast<std::size_t>(p.shape(0));
             const auto points = static_cast<std::size_t>(p.shape(1));
             if (names.is_none()) {
               for (std::size_t i = 0; i < points; ++i) raw->names.push_back("P" + std::to_string(i + 1));
             } else {
               raw->names = py::cast<std::vector<std::string>>(names);
               if (raw->names.size() != points) {
                 throw InputError("<array>: " + std::to_string(raw->names.size()) + " names for " +
                                  std::to_string(points) + " points");
               }
             }
             raw->positions.assign(p.data(), p.data() + p.size());
             raw->unit = parse_unit(unit);
             raw->up_axis = motion::parse_up_axis(up_axis);
             return Raw{std::move(raw)};
           }),
           py::arg("positions"), py::arg("rate_hz"), py::arg("names") = py::none(), py::arg("unit") = "m",
           py::arg("up_axis") = "y",
           "A raw motion from an array frames x points x 3 (copied) in `unit` (\"m\", \"cm\", \"mm\"), "
           "frames per second `rate_hz`, with `up_axis` up; NaN marks a missing sample. "
           "`names`: one per point (default P1, P2, ...).")
      .def_property_readonly(
          "positions",
          [](py::object self) {
            const RawMotion& r = *self.cast<const Raw&>().raw;
            return view(r.positions.data(), {ssize(r.frames), ssize(points_of(r)), 3}, self);
          },
          "frames x points x 3, float64, in `unit` and the file's axes, NaN where missing (read-only "
          "view, no copy)")
      .def_property_readonly("rate_hz", [](const Raw& r) { return r.raw->rate_hz; }, "frames per second, Hz")
      .def_property_readonly("frames", [](const Raw& r) { return r.raw->frames; })
      .def_property_readonly("names", [](const Raw& r) { return r.raw->names; }, "one name per point")
      .def_property_readonly("unit", [](const Raw& r) { return motion::to_string(r.raw->unit); },
                             "length unit of positions: \"m\", \"cm\" or \"mm\"")
      .def_property_readonly("unit_stated", [](const Raw& r) { return r.raw->unit_stated; })
      .def_property_readonly("up_axis", [](const Raw& r) { return motion::to_string(r.raw->up_axis); },
                             "the file axis that points up, as the file says")
      .def_property_readonly("up_axis_stated", [](const Raw& r) { return r.raw->up_axis_stated; })
      .def_property_readonly("source", [](const Raw& r) { return r.raw->source; })
      .def_property_readonly("format", [](const Raw& r) { return r.raw->format; })
      .def_property_readonly("first_time_s", [](const Raw& r) { return r.raw->first_time_s; },
                             "time of frame 0 in the file's own clock, s")
      .def_property_readonly("audio_offset_s", [](const Raw& r) { return r.raw->audio_offset_s; },
                             "song time at which frame 0 plays, s")
      .def_property_readonly("audio_path", [](const Raw& r) { return r.raw->audio_path; })
      .def_property_readonly("facts", [](const Raw& r) { return r.raw->facts; })
      .def_property_readonly("warnings", [](const Raw& r) { return r.raw->warnings; })
      .def("describe", [](const Raw& r) { return parse_json(io::describe_json(*r.raw)); },
           "The file as stored, as a dict: exactly what `keypose info` prints.")
      .def("__repr__", [](const Raw& r) {
        return "<keypose.RawMotion " + r.raw->source + ": " + std::to_string(r.raw->frames) + " frames, " +
               std::to_string(points_of(*r.raw)) + " points, " + motion::to_string(r.raw->unit) + ">";
      });

  py::class_<Motion>(m, "Motion",
                     "A prepared motion: metres, right-handed, y up; immutable (keypose.read_motion).")
      .def_property_readonly(
          "positions",
          [](py::object self) {
            const Clip& c = *self.cast<const Motion&>().clip;
            return view(c.positions_m().data(), {ssize(c.frames()), ssize(c.markers()), 3}, self);
          },
          "frames x markers x 3, float64, metres, y up (read-only view of the motion's memory, no copy)")
      .def_property_readonly("rate_hz", [](const Motion& mo) { return mo.clip->rate_hz(); }, "frames per second, Hz")
      .def_property_readonly("frames", [](const Motion& mo) { return mo.clip->frames(); })
      .def_property_readonly("markers", [](const Motion& mo) { return mo.clip->markers(); })
      .def_property_readonly("names", [](const Motion& mo) { return mo.clip->names(); }, "one name per marker")
      .def_property_readonly(
          "valid",
          [](const Motion& mo) {
            py::array_t<bool> out(ssize(mo.clip->frames()));
            auto w = out.mutable_unchecked<1>();
            for (std::size_t f = 0; f < mo.clip->frames(); ++f) w(ssize(f)) = mo.clip->valid(f);
            return out;
          },
          "per frame, True when it is used (not frozen, no missing coordinate); bool array (a copy: "
          "computed from `status`)")
      .def_property_readonly(
          "status",
          [](py::object self) {
            const Clip& c = *self.cast<const Motion&>().clip;
            return view(reinterpret_cast<const std::uint8_t*>(c.status().data()), {ssize(c.frames())}, self);
          },
          "per frame, why it is not used: 0 valid, 1 frozen, 2 missing; uint8 (read-only view)")
      .def_property_readonly(
          "times_s",
          [](const Motion& mo) {
            std::vector<double> t(mo.clip->frames());
            for (std::size_t f = 0; f < t.size(); ++f) t[f] = mo.clip->time_s(f);
            return adopt(std::move(t));
          },
          "time of each frame, s (frame / rate_hz)")
      .def_property_readonly(
          "centres_m",
          [](const Motion& mo) {
            std::vector<double> c(mo.clip->frames() * 3);
            for (std::size_t f = 0; f < mo.clip->frames(); ++f) {
              const auto x = mo.clip->centre(f);
              std::copy(x.begin(), x.end(), c.begin() + static_cast<std::ptrdiff_t>(3 * f));
            }
            return adopt(std::move(c), {ssize(mo.clip->frames()), 3});
          },
          "body centre of each frame (mean of centre_markers), frames x 3, metres")
      .def_property_readonly("valid_frames", [](const Motion& mo) { return mo.clip->valid_frames(); })
      .def_property_readonly("duration_s", [](const Motion& mo) { return mo.clip->duration_s(); },
                             "length of the take, frames / rate_hz, s")
      .def_property_readonly("last_frame_s", [](const Motion& mo) { return mo.clip->last_frame_s(); },
                             "time of the last frame, (frames - 1) / rate_hz, s")
      .def_property_readonly("source", [](const Motion& mo) { return mo.clip->source(); })
      .def_property_readonly("format", [](const Motion& mo) { return mo.clip->format(); })
      .def_property_readonly("source_unit", [](const Motion& mo) { return motion::to_string(mo.clip->source_unit()); },
                             "the length unit the file was in: \"m\", \"cm\" or \"mm\"")
      .def_property_readonly("source_up_axis",
                             [](const Motion& mo) { return motion::to_string(mo.clip->source_up_axis()); })
      .def_property_readonly("up_axis", [](const Motion& mo) { return motion::to_string(mo.clip->up_axis()); },
                             "the file axis turned onto +y")
      .def_property_readonly("up_axis_detected", [](const Motion& mo) { return mo.clip->up_axis_detected(); })
      .def_property_readonly("centre_markers", [](const Motion& mo) { return mo.clip->centre_markers(); })
      .def_property_readonly("heading_pair", [](const Motion& mo) { return mo.clip->heading_pair(); })
      .def_property_readonly("dropped_points", [](const Motion& mo) { return mo.clip->dropped_points(); })
      .def_property_readonly("filled_samples", [](const Motion& mo) { return mo.clip->filled_samples(); })
      .def_property_readonly("audio_path", [](const Motion& mo) { return mo.clip->audio_path(); },
                             "the song found beside the motion (\"\" when none)")
      .def_property_readonly("audio_offset_s", [](const Motion& mo) { return mo.clip->audio_offset_s(); },
                             "song time at which frame 0 plays, s")
      .def_property_readonly("warnings", [](const Motion& mo) { return mo.clip->warnings(); })
      .def("__len__", [](const Motion& mo) { return mo.clip->frames(); })
      .def("__repr__", [](const Motion& mo) {
        const Clip& c = *mo.clip;
        return "<keypose.Motion " + c.source() + ": " + std::to_string(c.frames()) + " frames at " +
               report::number(c.rate_hz()) + " Hz, " + std::to_string(c.markers()) + " markers>";
      });

  m.def(
      "read_motion",
      [](py::handle path, const py::kwargs& kwargs) { return load(path_of(path, "path"), kwargs); },
      py::arg("path"),
      ("read_motion(path, **options) -> Motion\n\n"
       "Reads any supported motion (dance folder, .c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb, "
       ".dae) and prepares it: "
       "metres, y up, short gaps filled, frozen frames invalid (docs/formats.md). Raises InputError "
       "naming the file and where in it, OptionError for an option out of range.\n\nOptions (the "
       "long options of `keypose analyze`):\n" +
       option_docs(kMotionGroups))
          .c_str());
  m.def(
      "read_raw_motion",
      [](py::handle path, double rate_hz, py::object asf, const std::string& take) {
        io::ReadOptions o;
        o.rate_hz = rate_hz;
        o.take = take;
        if (!asf.is_none()) o.asf_path = path_of(asf, "asf");
        const std::string p = path_of(path, "path");
        std::shared_ptr<RawMotion> raw;
        {
          py::gil_scoped_release release;
          o.validate();
          raw = std::make_shared<RawMotion>(io::read_motion(p, o));
        }
        return Raw{std::move(raw)};
      },
      py::arg("path"), py::arg("rate_hz") = 0.0, py::arg("asf") = py::none(), py::arg("take") = "",
      "read_raw_motion(path, rate_hz=0.0, asf=None, take=\"\") -> RawMotion\n\n"
      "Reads a motion as stored, without preparation (native units, axes and gaps). rate_hz (Hz): "
      "for AMC or to override a wrong rate; 0 = the file's. asf: AMC skeleton file. take: the "
      "animation of an FBX, glTF or Collada file; \"\" = the first that moves a skeleton.");
  m.def(
      "prepare", [](const Raw& raw, const py::kwargs& kwargs) { return prepare_raw(*raw.raw, kwargs); },
      py::arg("raw"),
      ("prepare(raw, **options) -> Motion\n\nPrepares a RawMotion as read_motion does (units to "
       "metres, gaps, up axis, frozen frames, low-pass, body centre).\n\nOptions:\n" +
       option_docs(static_cast<unsigned>(Group::prepare)))
          .c_str());
  m.def(
      "write_motion",
      [](py::handle path, py::handle motion) {
        const std::string p = path_of(path, "path");
        RawMotion converted;
        const RawMotion* raw = nullptr;
        if (py::isinstance<Raw>(motion)) {
          raw = motion.cast<const Raw&>().raw.get();
        } else {
          converted = raw_of(*motion_of(motion, "motion").clip);
          raw = &converted;
        }
        std::vector<std::string> warnings;
        {
          py::gil_scoped_release release;
          warnings = io::write_motion(p, *raw);
        }
        return warnings;
      },
      py::arg("path"), py::arg("motion"),
      "write_motion(path, motion) -> list[str]\n\n"
      "Writes a Motion (metres, y up) or a RawMotion (as stored) by the extension of `path`: .trc, "
      ".c3d or .csv, atomically. Returns warnings about what the format cannot hold.");
}

}  // namespace keypose::python
