// keypose.vocabulary: one pose vocabulary of analysed dances (docs/method.md §8), the dict that
// `keypose vocabulary … --out FILE` writes.
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "keypose/error.hpp"
#include "keypose/vocab/vocabulary.hpp"

namespace keypose::python {

void bind_vocabulary(py::module_& m) {
  m.def(
      "vocabulary",
      [](const py::args& analyses, long long classes, py::handle out) {
        if (analyses.empty()) throw OptionError("vocabulary(): give at least one analysis folder");
        // As analyze(classes=…) and the CLI: a negative count is an option error, not a TypeError.
        if (classes < 0) {
          throw OptionError("--classes: must be 0 or a whole number up to the keyposes, got " +
                            std::to_string(classes));
        }
        std::vector<std::string> dirs;
        for (const auto& a : analyses) dirs.push_back(path_of(a, "analysis"));
        std::optional<std::string> out_path;
        if (!out.is_none()) out_path = path_of(out, "out");
        std::string text;
        {
          py::gil_scoped_release release;
          vocab::Options o;
          o.classes = static_cast<std::size_t>(classes);
          o.validate();
          std::vector<vocab::Dance> dances;
          for (const auto& d : dirs) dances.push_back(vocab::read_analysis(d));
          const vocab::Shared s = vocab::build_shared(dances, o);
          if (out_path) vocab::write_shared(s, *out_path);
          text = vocab::to_json(s);
        }
        return parse_json(text);
      },
      py::kw_only(), py::arg("classes") = 0, py::arg("out") = py::none(),
      "vocabulary(*analyses, classes=0, out=None) -> dict\n\n"
      "One pose vocabulary of the dances analysed into the folders `analyses` (written by "
      "`keypose analyze`), as `keypose vocabulary` computes it (docs/method.md section 8): markers "
      "matched by name, body size normalised, every keypose clustered together. Returns the dict "
      "`keypose vocabulary --out FILE` writes: markers, dances (per dance its class per keypose, "
      "the classes hit and missed, the dropped markers, its pattern), vocabulary (the shared "
      "classes) and warnings. classes=0 chooses the number from the data. With `out` (a file, or "
      "a folder for OUT/vocabulary.json), also writes it.");
}

}  // namespace keypose::python
