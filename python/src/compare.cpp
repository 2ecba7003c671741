// keypose.compare: one performance against another (docs/compare.md), as `keypose compare`
// computes and writes it.
#include <optional>
#include <string>

#include "common.hpp"
#include "keypose/compare/compare.hpp"

namespace keypose::python {

void bind_compare(py::module_& m) {
  m.def(
      "compare",
      [](py::handle ref, py::handle other, py::handle out, const std::string& align,
         py::handle ref_audio, py::handle other_audio, double dtw_band_s) {
        compare::Options o;
        o.align = compare::parse_align_mode(align);
        o.dtw_band_s = dtw_band_s;
        if (!ref_audio.is_none()) o.ref_analysis.audio = path_of(ref_audio, "ref_audio");
        if (!other_audio.is_none()) o.other_analysis.audio = path_of(other_audio, "other_audio");
        o.validate();
        const std::string r = path_of(ref, "ref");
        const std::string t = path_of(other, "other");
        std::optional<std::string> out_dir;
        if (!out.is_none()) out_dir = path_of(out, "out");
        std::string text;
        {
          py::gil_scoped_release release;
          const compare::Result result = compare::compare(r, t, o);
          if (out_dir) compare::write_compare(result, *out_dir);
          text = compare::compare_json(result);
        }
        return parse_json(text);
      },
      py::arg("ref"), py::arg("other"), py::kw_only(), py::arg("out") = py::none(),
      py::arg("align") = "auto", py::arg("ref_audio") = py::none(),
      py::arg("other_audio") = py::none(), py::arg("dtw_band_s") = 8.0,
      "compare(ref, other, *, out=None, align='auto', ref_audio=None, other_audio=None, "
      "dtw_band_s=8.0) -> dict\n\n"
      "One performance against another, as `keypose compare REF OTHER --out OUT` "
      "(docs/compare.md): "
      "`ref` and `other` each an analysis folder, a dance folder, or a motion file with its song "
      "(`ref_audio`, `other_audio`). Returns compare.json as a dict (keyposes, summary, alignment, "
      "normalisation, ref, other, warnings); with `out`, also writes compare.json and "
      "compare.html.");
}

}  // namespace keypose::python
