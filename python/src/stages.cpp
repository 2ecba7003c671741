// The stages one by one: energies and pause candidates, beat tracking, keypose selection, PCA
// bases (fit, project, reconstruct, contribution, errors).
#include <cmath>
#include <optional>

#include "common.hpp"
#include "keypose/beat/output.hpp"
#include "keypose/error.hpp"
#include "keypose/score/alignment.hpp"

namespace keypose::python {

namespace {

py::ssize_t ssize(std::size_t n) { return static_cast<py::ssize_t>(n); }

// pose_frames() wrapped: the pose vectors and what maps them back to the world.
struct PoseFrames {
  std::shared_ptr<const reduce::PoseFrames> poses;
};

struct Basis {
  std::shared_ptr<const reduce::Basis> basis;
};

std::vector<std::size_t> frame_list(py::handle obj, const char* what) {
  auto a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) {
    PyErr_Clear();
    throw py::type_error(std::string(what) + ": expected a 1-D sequence of frame indices");
  }
  std::vector<std::size_t> out;
  out.reserve(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (a.at(i) < 0) throw OptionError(std::string(what) + ": a frame index is negative: " + std::to_string(a.at(i)));
    out.push_back(static_cast<std::size_t>(a.at(i)));
  }
  return out;
}

std::vector<pause::Candidate> candidates_of(py::handle obj) {
  if (py::isinstance<Pauses>(obj)) return obj.cast<const Pauses&>().result->candidates;
  return py::cast<std::vector<pause::Candidate>>(obj);
}

// A mono float32 signal from a 1-D array, or the mean of the channels of a 2-D samples x channels one.
py::array_t<float, py::array::c_style> mono_of(py::handle signal) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(signal);
  if (!a) {
    PyErr_Clear();
    throw py::type_error("signal: expected an array of samples");
  }
  if (a.ndim() == 1) return a;
  if (a.ndim() != 2) throw py::value_error("signal: expected samples or samples x channels, got " +
                                           std::to_string(a.ndim()) + " dimensions");
  const py::ssize_t n = a.shape(0), ch = a.shape(1);
  if (n == 0) throw py::value_error("signal: no samples (shape 0 x " + std::to_string(ch) + ")");
  if (ch > n || ch == 0) {
    // (2, N) is channels first: read as samples x channels it would be 2 samples of N channels.
    throw py::value_error("signal: expected samples x channels, got shape " + std::to_string(n) + " x " +
                          std::to_string(ch) + (ch > n ? " (more channels than samples: channels first? pass "
                                                         "signal.T)" : " (no channel)"));
  }
  py::array_t<float> mono(n);
  auto r = a.unchecked<2>();
  auto w = mono.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (py::ssize_t c = 0; c < ch; ++c) s += r(i, c);
    w(i) = static_cast<float>(s / static_cast<double>(ch));
  }
  return mono;
}

// n x dims poses (or one pose of dims values) as rows.
py::array_t<double, py::array::c_style> rows_of(py::handle obj, std::size_t dims, const char* what,
                                                bool& single) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(what) + ": expected an array of numbers");
  }
  single = a.ndim() == 1;
  if (!(a.ndim() == 1 || a.ndim() == 2) || a.shape(a.ndim() - 1) != ssize(dims)) {
    std::string shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += (i ? " x " : "") + std::to_string(a.shape(i));
    throw py::value_error(std::string(what) + ": expected " + std::to_string(dims) + " values per row, got shape " +
                          shape);
  }
  return a;
}

// Positions (frames x points x 3, finite) and beat times (1-D, finite) for the alignment scores.
py::array_t<double, py::array::c_style> finite_positions(py::handle obj) {
  auto p = as_doubles(obj, "positions", 3, {-1, -1, 3});
  if (p.shape(0) == 0 || p.shape(1) == 0) {
    throw py::value_error("positions: expected at least one frame and one point, got shape " +
                          std::to_string(p.shape(0)) + " x " + std::to_string(p.shape(1)) + " x 3");
  }
  const double* d = p.data();
  for (py::ssize_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(d[i])) {
      const py::ssize_t per_frame = p.shape(1) * 3;
      throw py::value_error("positions: not finite at frame " + std::to_string(i / per_frame) + ", point " +
                            std::to_string((i % per_frame) / 3) + " (fill gaps first, e.g. keypose.prepare)");
    }
  }
  return p;
}

// score_rate: "native" or a rate in Hz.
score::Options score_options(py::handle score_rate) {
  score::Options o;
  if (py::isinstance<py::str>(score_rate)) {
    o.rate_hz = score::parse_score_rate(py::cast<std::string>(score_rate));
  } else {
    try {
      o.rate_hz = py::cast<double>(score_rate);
    } catch (const py::cast_error&) {
      throw py::type_error("score_rate: expected \"native\" or a rate in Hz");
    }
    if (o.rate_hz == 0.0) throw OptionError("score_rate: must be native or a rate in (0, 1000] Hz, got 0");
  }
  o.validate();
  return o;
}

score::Alignment alignment_of(py::handle positions, double rate_hz, py::handle beats_s, py::handle score_rate) {
  const auto p = finite_positions(positions);
  const auto b = as_doubles(beats_s, "beats_s", 1);
  for (py::ssize_t i = 0; i < b.size(); ++i) {
    if (!std::isfinite(b.data()[i])) throw py::value_error("beats_s: beat " + std::to_string(i) + " is not finite");
  }
  const score::Options o = score_options(score_rate);
  const auto frames = static_cast<std::size_t>(p.shape(0));
  const auto points = static_cast<std::size_t>(p.shape(1));
  py::gil_scoped_release release;
  return score::beat_align({p.data(), static_cast<std::size_t>(p.size())}, frames, points, rate_hz,
                           {b.data(), static_cast<std::size_t>(b.size())}, o);
}

py::object optional_float(const std::optional<double>& v) { return v ? py::object(py::float_(*v)) : py::object(py::none()); }

}  // namespace

void bind_stages(py::module_& m) {
  // --- Energies and pause candidates (eqs. 2-3) ----------------------------------------------
  py::class_<pause::Candidate>(m, "Candidate", "A pause candidate: a local minimum of E_G or E_L below its threshold.")
      .def(py::init([](std::size_t frame, double time_s, const std::string& source, double eg, double el) {
             pause::Candidate c;
             c.frame = frame;
             c.time_s = time_s;
             if (source == "global") c.source = pause::Source::global;
             else if (source == "local") c.source = pause::Source::local;
             else if (source == "both") c.source = pause::Source::both;
             else throw OptionError("source: expected global, local or both, got \"" + source + "\"");
             c.energy_global_m_s = eg;
             c.energy_local_m_s = el;
             return c;
           }),
           py::arg("frame"), py::arg("time_s"), py::arg("source") = "both", py::arg("energy_global_m_s") = 0.0,
           py::arg("energy_local_m_s") = 0.0)
      .def_readonly("frame", &pause::Candidate::frame)
      .def_readonly("time_s", &pause::Candidate::time_s, "s")
      .def_property_readonly("source", [](const pause::Candidate& c) { return pause::to_string(c.source); },
                             "which energy fired: \"global\", \"local\" or \"both\"")
      .def_readonly("energy_global_m_s", &pause::Candidate::energy_global_m_s, "E_G at the frame, m/s")
      .def_readonly("energy_local_m_s", &pause::Candidate::energy_local_m_s, "E_L at the frame, m/s")
      .def("__repr__", [](const pause::Candidate& c) {
        return "<keypose.Candidate frame " + std::to_string(c.frame) + " (" + pause::to_string(c.source) + ")>";
      });

  py::class_<Pauses>(m, "Pauses", "Energies E_G, E_L (eqs. 2-3) and the pause candidates.")
      .def_property_readonly(
          "energy_global_m_s",
          [](py::object self) {
            const auto& r = *self.cast<const Pauses&>().result;
            return view(r.energy_global_m_s.data(), {ssize(r.energy_global_m_s.size())}, self);
          },
          "E_G per frame, m/s, NaN where undefined (read-only view)")
      .def_property_readonly(
          "energy_local_m_s",
          [](py::object self) {
            const auto& r = *self.cast<const Pauses&>().result;
            return view(r.energy_local_m_s.data(), {ssize(r.energy_local_m_s.size())}, self);
          },
          "E_L per frame, m/s, NaN where undefined (read-only view)")
      .def_property_readonly("threshold_global_m_s", [](const Pauses& p) { return p.result->threshold_global_m_s; }, "m/s")
      .def_property_readonly("threshold_local_m_s", [](const Pauses& p) { return p.result->threshold_local_m_s; }, "m/s")
      .def_property_readonly("velocity_half_window_frames",
                             [](const Pauses& p) { return p.result->velocity_half_window_frames; })
      .def_property_readonly("minimum_half_window_frames",
                             [](const Pauses& p) { return p.result->minimum_half_window_frames; })
      .def_property_readonly("minima_global", [](const Pauses& p) { return p.result->minima_global; })
      .def_property_readonly("minima_local", [](const Pauses& p) { return p.result->minima_local; })
      .def_property_readonly("candidates", [](const Pauses& p) { return p.result->candidates; },
                             "list of Candidate, ascending frame")
      .def_property_readonly(
          "candidate_frames",
          [](const Pauses& p) {
            std::vector<std::size_t> f;
            for (const auto& c : p.result->candidates) f.push_back(c.frame);
            return adopt(std::move(f));
          },
          "frames of the candidates, uint64")
      .def_property_readonly("warnings", [](const Pauses& p) { return p.result->warnings; })
      .def("__repr__", [](const Pauses& p) {
        return "<keypose.Pauses " + std::to_string(p.result->candidates.size()) + " candidates>";
      });

  m.def(
      "find_pauses",
      [](py::handle motion, const py::kwargs& kwargs) {
        const Motion& mo = motion_of(motion, "motion");
        const ParsedOptions parsed = parse_options("find_pauses", kwargs, static_cast<unsigned>(Group::pause));
        const pipeline::AnalyzeOptions o = options_for(parsed, *mo.clip);
        std::shared_ptr<const pause::Result> r;
        {
          py::gil_scoped_release release;
          r = std::make_shared<const pause::Result>(pause::find_pauses(*mo.clip, o.pause));
        }
        return Pauses{std::move(r)};
      },
      py::arg("motion"),
      ("find_pauses(motion, **options) -> Pauses\n\nE_G, E_L (eqs. 2-3, m/s) and the pause "
       "candidates of a Motion.\n\nOptions:\n" +
       option_docs(static_cast<unsigned>(Group::pause)))
          .c_str());
  m.def(
      "marker_velocities",
      [](py::handle motion, std::size_t half_window_frames) {
        const Motion& mo = motion_of(motion, "motion");
        std::vector<double> v;
        {
          py::gil_scoped_release release;
          v = pause::marker_velocities(*mo.clip, half_window_frames);
        }
        return adopt(std::move(v), {ssize(mo.clip->frames()), ssize(mo.clip->markers()), 3});
      },
      py::arg("motion"), py::arg("half_window_frames"),
      "marker_velocities(motion, half_window_frames) -> ndarray\n\nVelocity of every marker, m/s, "
      "frames x markers x 3: Savitzky-Golay first derivative over 2h+1 frames; NaN where the window "
      "leaves the clip or touches an invalid frame.");

  // --- Beats ----------------------------------------------------------------------------------
  py::class_<Beats>(m, "Beats", "Tempo and beat times of a song (Goto's onset function, section 2.2).")
      .def_property_readonly("tempo_bpm", [](const Beats& b) { return b.result->tempo_bpm; }, "BPM")
      .def_property_readonly("period_s", [](const Beats& b) { return b.result->period_s; }, "s")
      .def_property_readonly("phase_s", [](const Beats& b) { return b.result->phase_s; }, "time of the first beat, s")
      .def_property_readonly(
          "beats_s",
          [](py::object self) {
            const auto& r = *self.cast<const Beats&>().result;
            return view(r.beats_s.data(), {ssize(r.beats_s.size())}, self);
          },
          "beat times, s, song time, ascending (read-only view)")
      .def_property_readonly(
          "downbeats_s",
          [](py::object self) {
            const auto& r = *self.cast<const Beats&>().result;
            return view(r.downbeats_s.data(), {ssize(r.downbeats_s.size())}, self);
          },
          "first beats of bars, s (may be empty; read-only view)")
      .def_property_readonly("beats_per_bar", [](const Beats& b) { return b.result->beats_per_bar; })
      .def_property_readonly(
          "tempo_curve",
          [](const Beats& b) {
            std::vector<double> t;
            for (const auto& p : b.result->tempo_curve) {
              t.push_back(p.time_s);
              t.push_back(p.bpm);
            }
            return adopt(std::move(t), {ssize(b.result->tempo_curve.size()), 2});
          },
          "local tempo along the song: rows (time_s, bpm) (a copy: stored as pairs)")
      .def_property_readonly("confidence", [](const Beats& b) { return b.result->confidence; }, "in [0, 1]")
      .def_property_readonly(
          "onset",
          [](py::object self) {
            const auto& r = *self.cast<const Beats&>().result;
            return view(r.onset.data(), {ssize(r.onset.size())}, self);
          },
          "the onset function D(t), float32, one value per hop (read-only view)")
      .def_property_readonly("onset_rate_hz", [](const Beats& b) { return b.result->onset_rate_hz; },
                             "values of onset per second, Hz")
      .def_property_readonly("onset_start_s", [](const Beats& b) { return b.result->onset_start_s; },
                             "onset[i] is at onset_start_s + i / onset_rate_hz, s")
      .def_property_readonly("duration_s", [](const Beats& b) { return b.result->duration_s; },
                             "length of the analysed signal, s")
      .def_property_readonly("mode", [](const Beats& b) { return beat::to_string(b.mode); },
                             "the tempo mode: \"dynamic\" or \"constant\"")
      .def_property_readonly("warnings", [](const Beats& b) { return b.result->warnings; })
      .def("to_dict", [](const Beats& b) { return parse_json(beat::to_json(*b.result, b.mode)); },
           "The result as a dict: exactly what `keypose beats --format json` prints.")
      .def("__repr__", [](const Beats& b) {
        return "<keypose.Beats " + std::to_string(b.result->beats_s.size()) + " beats, " +
               std::to_string(b.result->tempo_bpm) + " BPM>";
      });

  m.def(
      "track_beats",
      [](py::handle source, py::object rate_hz, const py::kwargs& kwargs) {
        const ParsedOptions parsed = parse_options("track_beats", kwargs, static_cast<unsigned>(Group::beat));
        const beat::TrackOptions track = parsed.settings.options().beat;
        std::shared_ptr<const beat::BeatResult> r;
        if (py::isinstance<py::str>(source) || py::hasattr(source, "__fspath__")) {
          if (!rate_hz.is_none()) throw OptionError("rate_hz: only with a signal (an audio file says its rate)");
          const std::string path = path_of(source, "source");
          py::gil_scoped_release release;
          track.validate();
          r = std::make_shared<const beat::BeatResult>(beat::track_file(path, track));
        } else {
          if (rate_hz.is_none()) throw py::type_error("track_beats(): a signal needs its sample rate: rate_hz=");
          const double rate = py::cast<double>(rate_hz);
          const auto mono = mono_of(source);  // no copy for a C-contiguous float32 1-D array
          const std::span<const float> samples(mono.data(), static_cast<std::size_t>(mono.size()));
          py::gil_scoped_release release;
          track.validate();
          r = std::make_shared<const beat::BeatResult>(beat::track_signal(samples, rate, track));
        }
        return Beats{std::move(r), track.mode};
      },
      py::arg("source"), py::arg("rate_hz") = py::none(),
      ("track_beats(source, rate_hz=None, **options) -> Beats\n\nBeats of an audio file (WAV, FLAC, "
       "OGG, MP3; path) or of a signal: a NumPy array of samples (or samples x channels, averaged) at "
       "rate_hz (Hz). Times are in seconds from the start of the audio.\n\nOptions:\n" +
       option_docs(static_cast<unsigned>(Group::beat)))
          .c_str());

  // --- Keyposes (section 2.3) -----------------------------------------------------------------
  py::class_<keypose::Keypose>(m, "Keypose", "A keypose: a beat with a pause candidate within the window.")
      .def_readonly("frame", &keypose::Keypose::frame, "the beat's frame, round(beat_s * rate)")
      .def_readonly("time_s", &keypose::Keypose::time_s, "frame / rate, s (motion time)")
      .def_readonly("beat_s", &keypose::Keypose::beat_s, "the beat time it snapped to, s (motion time)")
      .def_readonly("candidates", &keypose::Keypose::candidates, "indices into the candidate list that justified it")
      .def("__repr__", [](const keypose::Keypose& k) { return "<keypose.Keypose frame " + std::to_string(k.frame) + ">"; });

  py::class_<Keyposes>(m, "Keyposes", "The keyposes of a dance and the selection's counts.")
      .def_property_readonly("keyposes", [](const Keyposes& k) { return k.result->keyposes; }, "list of Keypose")
      .def_property_readonly(
          "frames",
          [](const Keyposes& k) {
            std::vector<std::size_t> f;
            for (const auto& x : k.result->keyposes) f.push_back(x.frame);
            return adopt(std::move(f));
          },
          "keypose frames, ascending, uint64")
      .def_property_readonly(
          "times_s",
          [](const Keyposes& k) {
            std::vector<double> t;
            for (const auto& x : k.result->keyposes) t.push_back(x.time_s);
            return adopt(std::move(t));
          },
          "keypose times, s (motion time)")
      .def_property_readonly("window_s", [](const Keyposes& k) { return k.result->window_s; }, "s")
      .def_property_readonly("beats_in_motion", [](const Keyposes& k) { return k.result->beats_in_motion; })
      .def_property_readonly("beats_without_candidate", [](const Keyposes& k) { return k.result->beats_without_candidate; })
      .def_property_readonly("beats_on_invalid_frames", [](const Keyposes& k) { return k.result->beats_on_invalid_frames; })
      .def_property_readonly("beats_sharing_a_frame", [](const Keyposes& k) { return k.result->beats_sharing_a_frame; })
      .def("__len__", [](const Keyposes& k) { return k.result->keyposes.size(); })
      .def("__repr__", [](const Keyposes& k) {
        return "<keypose.Keyposes " + std::to_string(k.result->keyposes.size()) + " keyposes>";
      });

  m.def(
      "select_keyposes",
      [](py::handle motion, py::handle beats_s, py::handle candidates, const py::kwargs& kwargs) {
        const Motion& mo = motion_of(motion, "motion");
        const ParsedOptions parsed = parse_options("select_keyposes", kwargs, static_cast<unsigned>(Group::keypose));
        const keypose::Options options = parsed.settings.options().keypose;
        const auto b = as_doubles(beats_s, "beats_s", 1);
        const std::vector<double> beats(b.data(), b.data() + b.size());
        const std::vector<pause::Candidate> cands = candidates_of(candidates);
        std::shared_ptr<const keypose::Result> r;
        {
          py::gil_scoped_release release;
          options.validate();
          r = std::make_shared<const keypose::Result>(keypose::select_keyposes(*mo.clip, beats, cands, options));
        }
        return Keyposes{std::move(r)};
      },
      py::arg("motion"), py::arg("beats_s"), py::arg("candidates"),
      ("select_keyposes(motion, beats_s, candidates, **options) -> Keyposes\n\nA candidate within "
       "window_s of a beat makes that beat a keypose. beats_s: beat times in motion time (song time "
       "minus the audio offset), s, ascending. candidates: a Pauses or a list of Candidate.\n\nOptions:\n" +
       option_docs(static_cast<unsigned>(Group::keypose)))
          .c_str());

  // --- PCA (section 3, eqs. 5-12) -------------------------------------------------------------
  py::class_<PoseFrames>(m, "PoseFrames", "Pose vectors P(t) of every frame (eq. 5) in a pose space.")
      .def_property_readonly("space", [](const PoseFrames& p) { return reduce::to_string(p.poses->space); })
      .def_property_readonly("frames", [](const PoseFrames& p) { return p.poses->frames; })
      .def_property_readonly("dims", [](const PoseFrames& p) { return p.poses->dims; }, "3 * markers")
      .def_property_readonly(
          "data",
          [](py::object self) {
            const auto& p = *self.cast<const PoseFrames&>().poses;
            return view(p.data.data(), {ssize(p.frames), ssize(p.dims)}, self);
          },
          "frames x dims pose vectors, metres (read-only view)")
      .def_property_readonly(
          "root_m",
          [](py::object self) {
            const auto& p = *self.cast<const PoseFrames&>().poses;
            return view(p.root_m.data(), {ssize(p.frames), 3}, self);
          },
          "frames x 3: the subtracted body centre, metres (0 in world space; read-only view)")
      .def_property_readonly(
          "heading_rad",
          [](py::object self) {
            const auto& p = *self.cast<const PoseFrames&>().poses;
            return view(p.heading_rad.data(), {ssize(p.heading_rad.size())}, self);
          },
          "per frame: the rotation removed about +y, radians (read-only view)")
      .def(
          "to_world",
          [](const PoseFrames& self, py::handle poses) {
            const auto& p = *self.poses;
            const auto a = as_doubles(poses, "poses", 2, {ssize(p.frames), ssize(p.dims)});
            std::vector<double> out(p.frames * p.dims);
            {
              py::gil_scoped_release release;
              for (std::size_t f = 0; f < p.frames; ++f) {
                reduce::to_world(p, f, {a.data() + f * p.dims, p.dims}, {out.data() + f * p.dims, p.dims});
              }
            }
            return adopt(std::move(out), {ssize(p.frames), ssize(p.dims / 3), 3});
          },
          py::arg("poses"),
          "Maps frames x dims pose vectors (one per frame, e.g. a reconstruction) back to world "
          "coordinates: frames x markers x 3, metres.");

  m.def(
      "pose_frames",
      [](py::handle motion, const std::string& pose) {
        const Motion& mo = motion_of(motion, "motion");
        const reduce::PoseSpace space = reduce::parse_pose_space(pose);
        std::shared_ptr<const reduce::PoseFrames> p;
        {
          py::gil_scoped_release release;
          p = std::make_shared<const reduce::PoseFrames>(reduce::pose_frames(*mo.clip, space));
        }
        return PoseFrames{std::move(p)};
      },
      py::arg("motion"), py::arg("pose") = "heading",
      "pose_frames(motion, pose=\"heading\") -> PoseFrames\n\nPose vectors of every frame in a pose "
      "space: \"world\" (as captured), \"relative\" (minus the body centre) or \"heading\" (root-relative, "
      "dancer's heading removed).");

  py::class_<Basis>(m, "Basis", "A PCA basis fitted on chosen frames (eqs. 7-8).")
      .def_static(
          "fit",
          [](const PoseFrames& poses, py::handle frames) {
            const std::vector<std::size_t> f = frame_list(frames, "frames");
            for (std::size_t x : f) {
              if (x >= poses.poses->frames) {
                throw OptionError("frames: frame " + std::to_string(x) + " is outside the " +
                                  std::to_string(poses.poses->frames) + " frames of the poses");
              }
            }
            std::shared_ptr<const reduce::Basis> b;
            {
              py::gil_scoped_release release;
              b = std::make_shared<const reduce::Basis>(reduce::Basis::fit(*poses.poses, f));
            }
            return Basis{std::move(b)};
          },
          py::arg("poses"), py::arg("frames"),
          "Fits the basis on rows `frames` of a PoseFrames (at least 2). Raises InputError otherwise.")
      .def_property_readonly("dims", [](const Basis& b) { return b.basis->dims(); })
      .def_property_readonly("fitted_frames", [](const Basis& b) { return b.basis->fitted_frames(); })
      .def_property_readonly("rank", [](const Basis& b) { return b.basis->rank(); },
                             "components the fitted frames determine (at most fitted_frames - 1)")
      .def_property_readonly(
          "mean",
          [](py::object self) {
            const auto& b = *self.cast<const Basis&>().basis;
            return view(b.mean().data(), {ssize(b.dims())}, self);
          },
          "the mean pose K (eq. 7), metres (read-only view)")
      .def_property_readonly(
          "eigenvalues_m2",
          [](py::object self) {
            const auto& b = *self.cast<const Basis&>().basis;
            return view(b.eigenvalues().data(), {ssize(b.eigenvalues().size())}, self);
          },
          "eigenvalues of the covariance (divisor M - 1), descending, m^2 (read-only view)")
      .def_property_readonly(
          "components",
          [](py::object self) {
            const auto& b = *self.cast<const Basis&>().basis;
            const std::size_t n = b.eigenvalues().size();
            return view(n > 0 ? b.component(0).data() : nullptr, {ssize(n), ssize(b.dims())}, self);
          },
          "row i = eigenvector i (unit length), dims values; W_d is the first d rows (read-only view)")
      .def("contribution", [](const Basis& b, std::size_t d) {
            if (d < 1 || d > b.basis->dims()) {
              throw OptionError("d: must be in [1, " + std::to_string(b.basis->dims()) + "], got " + std::to_string(d));
            }
            return b.basis->contribution(d);
          },
          py::arg("d"), "rho(d) = sum of the first d eigenvalues / sum of all, in [0, 1]")
      .def(
          "project",
          [](const Basis& self, py::handle poses, std::size_t d) {
            const reduce::Basis& b = *self.basis;
            if (d < 1 || d > b.dims()) {
              throw OptionError("d: must be in [1, " + std::to_string(b.dims()) + "], got " + std::to_string(d));
            }
            bool single = false;
            const double* data = nullptr;
            std::size_t n = 0;
            py::array_t<double, py::array::c_style> rows;
            if (py::isinstance<PoseFrames>(poses)) {
              const reduce::PoseFrames& p = *poses.cast<const PoseFrames&>().poses;
              if (p.dims != b.dims()) throw py::value_error("poses: " + std::to_string(p.dims) + " values per pose, the basis has " + std::to_string(b.dims()));
              data = p.data.data();
              n = p.frames;
            } else {
              rows = rows_of(poses, b.dims(), "poses", single);
              data = rows.data();
              n = single ? 1 : static_cast<std::size_t>(rows.shape(0));
            }
            std::vector<double> out(n * d);
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < n; ++i) {
                b.project({data + i * b.dims(), b.dims()}, d, {out.data() + i * d, d});
              }
            }
            if (single) return adopt(std::move(out));
            return adopt(std::move(out), {ssize(n), ssize(d)});
          },
          py::arg("poses"), py::arg("d"),
          "P^d = W_d (P - K) (eq. 9): poses n x dims (or one pose) -> latent n x d (or d), metres.")
      .def(
          "reconstruct",
          [](const Basis& self, py::handle latent) {
            const reduce::Basis& b = *self.basis;
            auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(latent);
            if (!a || !(a.ndim() == 1 || a.ndim() == 2)) {
              PyErr_Clear();
              throw py::type_error("latent: expected an array n x d (or d values)");
            }
            const bool single = a.ndim() == 1;
            const std::size_t d = static_cast<std::size_t>(a.shape(a.ndim() - 1));
            if (d < 1 || d > b.dims()) {
              throw OptionError("latent: d must be in [1, " + std::to_string(b.dims()) + "], got " + std::to_string(d));
            }
            const std::size_t n = single ? 1 : static_cast<std::size_t>(a.shape(0));
            std::vector<double> out(n * b.dims());
            {
              py::gil_scoped_release release;
              for (std::size_t i = 0; i < n; ++i) {
                b.reconstruct({a.data() + i * d, d}, {out.data() + i * b.dims(), b.dims()});
              }
            }
            if (single) return adopt(std::move(out));
            return adopt(std::move(out), {ssize(n), ssize(b.dims())});
          },
          py::arg("latent"),
          "P^l = K + W_d^T P^d (eq. 10): latent n x d (or d values) -> poses n x dims, metres.");

  py::class_<BasisResult>(m, "BasisResult", "One evaluated basis: its frames, rho(1..5), errors (eq. 12), latent trajectory.")
      .def_property_readonly("name", [](const BasisResult& b) { return b.result->name; },
                             "\"keypose\", \"uniform\", \"all_frames\" (or evaluate()'s name)")
      .def_property_readonly(
          "frames",
          [](py::object self) {
            const auto& b = *self.cast<const BasisResult&>().result;
            return view(b.frames.data(), {ssize(b.frames.size())}, self);
          },
          "frames the basis was fitted on, uint64 (read-only view)")
      .def_property_readonly(
          "eigenvalues_m2",
          [](py::object self) {
            const auto& b = *self.cast<const BasisResult&>().result;
            return view(b.eigenvalues.data(), {ssize(b.eigenvalues.size())}, self);
          },
          "all eigenvalues, m^2 (read-only view)")
      .def_property_readonly(
          "contribution",
          [](const BasisResult& b) {
            return adopt(std::vector<double>(b.result->contribution.begin(), b.result->contribution.end()));
          },
          "rho(1..5), each in [0, 1] (a copy: 5 numbers)")
      .def_property_readonly("error_total_m", [](const BasisResult& b) { return b.result->errors.error_total_m; },
                             "d' = sum over valid frames of |P^l(t) - P(t)| (eq. 12), metres")
      .def_property_readonly("mean_marker_error_m",
                             [](const BasisResult& b) { return b.result->errors.mean_marker_error_m; },
                             "mean distance over valid frames and markers, metres")
      .def_property_readonly("mean_marker_error_at_keyposes_m",
                             [](const BasisResult& b) { return b.result->errors.mean_marker_error_at_keyposes_m; },
                             "the same over keypose frames, metres")
      .def_property_readonly("error_frames", [](const BasisResult& b) { return b.result->errors.frames; },
                             "valid frames summed")
      .def_property_readonly("dim", [](const BasisResult& b) { return b.result->dim; },
                             "the dimension evaluated: the one asked, at most the basis's rank")
      .def_property_readonly("rank", [](const BasisResult& b) { return b.result->rank; },
                             "components the basis's frames determine")
      .def_property_readonly(
          "latent",
          [](py::object self) {
            const auto& b = *self.cast<const BasisResult&>().result;
            const std::size_t frames = b.dim > 0 ? b.latent.size() / b.dim : 0;
            return view(b.latent.data(), {ssize(frames), ssize(b.dim)}, self);
          },
          "frames x dim: P^d(t) of every frame (eq. 9), metres (read-only view)")
      .def_property_readonly(
          "reconstruction_m",
          [](py::object self) -> py::object {
            const auto& w = self.cast<const BasisResult&>();
            const auto& b = *w.result;
            if (b.reconstruction_m.empty() || w.markers == 0) return py::none();
            const std::size_t frames = b.reconstruction_m.size() / (w.markers * 3);
            return view(b.reconstruction_m.data(), {ssize(frames), ssize(w.markers), 3}, self);
          },
          "frames x markers x 3: P^l(t) in world coordinates, metres (read-only view); None when not kept "
          "(the all-frames basis never keeps it)")
      .def("__repr__", [](const BasisResult& b) {
        return "<keypose.BasisResult " + b.result->name + ": " + std::to_string(b.result->frames.size()) + " frames>";
      });

  py::class_<Reduction>(m, "Reduction", "The three bases of the paper's evaluation.")
      .def_property_readonly("pose", [](const Reduction& r) { return reduce::to_string(r.result->space); })
      .def_property_readonly("dim", [](const Reduction& r) { return r.result->dim; })
      .def_property_readonly("keypose", [](const Reduction& r) -> std::optional<BasisResult> {
            if (!r.result->keypose) return std::nullopt;
            return BasisResult{{r.result, r.result->keypose.get()}, r.markers};
          }, "the keypose basis; None when fewer than 2 keyposes")
      .def_property_readonly("uniform", [](const Reduction& r) -> std::optional<BasisResult> {
            if (!r.result->uniform) return std::nullopt;
            return BasisResult{{r.result, r.result->uniform.get()}, r.markers};
          }, "as many uniformly spaced valid frames; None with keypose")
      .def_property_readonly("all_frames", [](const Reduction& r) -> std::optional<BasisResult> {
            if (!r.result->all_frames) return std::nullopt;
            return BasisResult{{r.result, r.result->all_frames.get()}, r.markers};
          }, "every valid frame")
      .def_property_readonly("warnings", [](const Reduction& r) { return r.result->warnings; });

  m.def(
      "uniform_frames",
      [](py::handle motion, std::size_t count) {
        const Motion& mo = motion_of(motion, "motion");
        if (count > mo.clip->valid_frames()) {
          throw OptionError("m: at most the " + std::to_string(mo.clip->valid_frames()) + " valid frames, got " +
                            std::to_string(count));
        }
        return adopt(reduce::uniform_frames(*mo.clip, count));
      },
      py::arg("motion"), py::arg("m"),
      "uniform_frames(motion, m) -> ndarray\n\nm frames spaced evenly over the valid frames (the "
      "uniform basis's frames), uint64.");
  m.def(
      "reduce",
      [](py::handle motion, py::handle keypose_frames, const py::kwargs& kwargs) {
        const Motion& mo = motion_of(motion, "motion");
        const ParsedOptions parsed = parse_options("reduce", kwargs, static_cast<unsigned>(Group::reduce));
        reduce::Options options = parsed.settings.options().reduce;
        options.keep_reconstructions = true;
        const std::vector<std::size_t> frames = frame_list(keypose_frames, "keypose_frames");
        std::shared_ptr<const reduce::Result> r;
        {
          py::gil_scoped_release release;
          options.validate(mo.clip->markers());
          r = std::make_shared<const reduce::Result>(reduce::reduce(*mo.clip, frames, options));
        }
        return Reduction{std::move(r), mo.clip->markers()};
      },
      py::arg("motion"), py::arg("keypose_frames"),
      ("reduce(motion, keypose_frames, **options) -> Reduction\n\nFits the keypose, uniform and "
       "all-frames bases and evaluates each at dim (contribution ratios, errors, latent "
       "trajectories, reconstructions).\n\nOptions:\n" +
       option_docs(static_cast<unsigned>(Group::reduce)))
          .c_str());
  m.def(
      "evaluate",
      [](py::handle motion, const PoseFrames& poses, const Basis& basis, py::handle frames, std::size_t dim,
         py::handle keypose_frames, const std::string& name) {
        const Motion& mo = motion_of(motion, "motion");
        if (poses.poses->frames != mo.clip->frames() || poses.poses->dims != 3 * mo.clip->markers()) {
          throw py::value_error("poses: not the pose frames of this motion");
        }
        if (basis.basis->dims() != poses.poses->dims) throw py::value_error("basis: fitted on poses of another size");
        if (dim < 1 || dim > basis.basis->dims()) {
          throw OptionError("dim: must be in [1, " + std::to_string(basis.basis->dims()) + "], got " + std::to_string(dim));
        }
        std::vector<std::size_t> f = frame_list(frames, "frames");
        const std::vector<std::size_t> k = frame_list(keypose_frames, "keypose_frames");
        std::shared_ptr<const reduce::BasisResult> r;
        {
          py::gil_scoped_release release;
          r = std::make_shared<const reduce::BasisResult>(
              reduce::evaluate(*mo.clip, *poses.poses, *basis.basis, name, std::move(f), dim, k, true));
        }
        if (r->dim < dim) {
          const std::string text = "evaluate: dim " + std::to_string(dim) + " is beyond the basis's rank " +
                                   std::to_string(r->dim) + " (the components beyond it are the eigen-solver's "
                                   "choice): evaluated at dim " + std::to_string(r->dim);
          if (PyErr_WarnEx(PyExc_UserWarning, text.c_str(), 1) != 0) throw py::error_already_set();
        }
        return BasisResult{std::move(r), mo.clip->markers()};
      },
      py::arg("motion"), py::arg("poses"), py::arg("basis"), py::arg("frames"), py::arg("dim"),
      py::arg("keypose_frames") = py::tuple(), py::arg("name") = "custom",
      "evaluate(motion, poses, basis, frames, dim, keypose_frames=(), name=\"custom\") -> BasisResult\n\n"
      "Projects and reconstructs every frame with `basis` at `dim`: latent trajectory, world "
      "reconstruction, rho(1..5) and errors (eq. 12). `frames`: those the basis was fitted on (recorded); "
      "`keypose_frames`: where mean_marker_error_at_keyposes_m is measured.");

  // --- Motion-music alignment: the Beat Align Scores (docs/method.md, "Alignment scores") -------
  m.def(
      "beat_align_score",
      [](py::handle positions, double rate_hz, py::handle beats_s, const std::string& variant,
         py::handle score_rate) -> py::object {
        const score::Variant v = score::parse_variant(variant);
        const score::Alignment a = alignment_of(positions, rate_hz, beats_s, score_rate);
        const std::optional<double>& s = v == score::Variant::fact ? a.fact.score : a.bailando.score;
        if (!s) {
          std::string why = "beat_align_score: undefined";
          for (const auto& w : a.warnings) {
            if (w.starts_with(v == score::Variant::fact ? "bas_fact: undefined" : "bas_bailando: undefined")) why = w;
          }
          if (PyErr_WarnEx(PyExc_UserWarning, why.c_str(), 1) != 0) throw py::error_already_set();
        }
        return optional_float(s);
      },
      py::arg("positions"), py::arg("rate_hz"), py::arg("beats_s"), py::arg("variant") = "fact",
      py::arg("score_rate") = score::kReferenceRateHz,
      "beat_align_score(positions, rate_hz, beats_s, variant=\"fact\", score_rate=60.0) -> float | None\n\n"
      "The Beat Align Score of `positions` (frames x points x 3, finite; every point is a joint) sampled "
      "at `rate_hz`, against `beats_s` (music beats in motion time, s). variant \"fact\" (FACT / AIST++: "
      "mean over motion beats) or \"bailando\" (Bailando: mean over music beats). score_rate: 60 (default, "
      "AIST++'s: natural cubic spline resampling), another rate in Hz, or \"native\" (rate_hz itself). "
      "None, with a UserWarning, where the reference itself fails (no music beat; Bailando: no motion beat).");
  m.def(
      "beat_alignment",
      [](py::handle positions, double rate_hz, py::handle beats_s, py::handle score_rate) {
        score::Alignment a = alignment_of(positions, rate_hz, beats_s, score_rate);
        py::dict d;
        d["bas_fact"] = optional_float(a.fact.score);
        d["bas_bailando"] = optional_float(a.bailando.score);
        d["score_rate_hz"] = a.rate_hz;
        d["motion_rate_hz"] = a.motion_rate_hz;
        d["resampled"] = a.resampled;
        d["frames"] = a.frames;
        d["points"] = a.points;
        d["joint_set"] = a.joint_set;
        d["beats_s"] = adopt(std::move(a.beats_s));
        d["motion_beats_fact"] = adopt(std::move(a.fact.motion_beats));
        d["motion_beats_bailando"] = adopt(std::move(a.bailando.motion_beats));
        d["music_beats_fact"] = adopt(std::move(a.fact.music_beats));
        d["music_beats_bailando"] = adopt(std::move(a.bailando.music_beats));
        d["warnings"] = a.warnings;
        return d;
      },
      py::arg("positions"), py::arg("rate_hz"), py::arg("beats_s"), py::arg("score_rate") = score::kReferenceRateHz,
      "beat_alignment(positions, rate_hz, beats_s, score_rate=60.0) -> dict\n\n"
      "Both Beat Align Scores with what they were computed from: bas_fact, bas_bailando (None where "
      "undefined), score_rate_hz, frames (T at that rate), points, the motion beats and the music-beat "
      "frames of each definition, beats_s (those on the motion's frames), warnings.");
}

}  // namespace keypose::python
