// Shared pieces of the Python module `keypose._keypose` (docs/python.md): NumPy arrays that view
// C++-owned memory, the keyword options of the pipeline, and the wrapper types that several areas
// of the module hand to one another.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "keypose/beat/tracker.hpp"
#include "keypose/io/motion_file.hpp"
#include "keypose/keypose/select.hpp"
#include "keypose/motion/clip.hpp"
#include "keypose/pause/energy.hpp"
#include "keypose/pipeline/analyze.hpp"
#include "keypose/pipeline/settings.hpp"
#include "keypose/reduce/pca.hpp"

namespace keypose::python {

namespace py = pybind11;

// ---------------------------------------------------------------------------------------------
// Arrays. Two ways out of C++ without copying:
//  * view()  — a read-only array over memory an existing Python object owns (a Motion, an
//              Analysis …); the array keeps that object alive through its `base`.
//  * adopt() — a fresh result vector moved into a capsule that the array owns.

/// A read-only C-order NumPy view of `data` with `shape`, kept alive by `owner`.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  static_assert(!std::is_same_v<T, std::size_t> || sizeof(std::size_t) == sizeof(std::uint64_t));
  using Out = std::conditional_t<std::is_same_v<T, std::size_t>, std::uint64_t, T>;
  std::size_t n = 1;
  for (py::ssize_t s : shape) n *= static_cast<std::size_t>(s);
  py::array a;
  if (n == 0) {
    a = py::array_t<Out>(shape);  // nothing to view: NumPy owns an empty buffer
  } else {
    a = py::array_t<Out>(shape, reinterpret_cast<const Out*>(data), owner);
  }
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// A writable NumPy array that owns `values` (moved, not copied), with `shape`.
template <class T>
py::array adopt(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  using Out = std::conditional_t<std::is_same_v<T, std::size_t>, std::uint64_t, T>;
  auto heap = std::make_unique<std::vector<T>>(std::move(values));
  if (heap->empty()) return py::array_t<Out>(shape);
  const T* data = heap->data();
  py::capsule owner(heap.get(), [](void* p) { delete static_cast<std::vector<T>*>(p); });
  [[maybe_unused]] std::vector<T>* owned_by_capsule = heap.release();  // after the capsule exists
  return py::array_t<Out>(shape, reinterpret_cast<const Out*>(data), owner);
}

/// A 1-D writable array that owns `values`.
template <class T>
py::array adopt(std::vector<T>&& values) {
  const auto n = static_cast<py::ssize_t>(values.size());
  return adopt(std::move(values), {n});
}

/// A C-contiguous float64 array of `obj` (no copy when it already is one), checked to have
/// `ndim` dimensions and, where `shape` is not -1, those sizes. `what` names it in errors.
py::array_t<double, py::array::c_style> as_doubles(py::handle obj, const char* what, std::size_t ndim,
                                                   std::initializer_list<py::ssize_t> shape = {});

/// A path argument: str or os.PathLike → std::string.
std::string path_of(py::handle obj, const char* what);

// ---------------------------------------------------------------------------------------------
// Keyword options: the long options of `keypose analyze` (pipeline::AnalyzeSettings), `-` → `_`.

/// Which stage an option belongs to; a function accepts the groups it uses.
enum class Group : unsigned {
  read = 1, audio = 2, prepare = 4, pause = 8, beat = 16, keypose = 32, reduce = 64,
  sync = 128,  ///< the clock between motion and song, and the beat level (analyze() only)
  vocabulary = 256,  ///< the pose vocabulary (analyze() only)
};
constexpr unsigned operator|(Group a, Group b) { return static_cast<unsigned>(a) | static_cast<unsigned>(b); }
constexpr unsigned operator|(unsigned a, Group b) { return a | static_cast<unsigned>(b); }
constexpr unsigned kAllGroups = 511;
constexpr unsigned kMotionGroups = Group::read | Group::prepare;

/// Settings parsed from keyword arguments, plus what Python can give and the CLI cannot.
struct ParsedOptions {
  pipeline::AnalyzeSettings settings;
  std::vector<double> explicit_weights;  ///< weights=[…] (one per marker) instead of a file
  std::vector<std::string> given;        ///< names of the options given
  bool given_any(unsigned groups) const;
};

/// Parses `kwargs` for `function` (used in messages), accepting the options of `groups`. An
/// unknown name raises TypeError naming it ("f() got an unexpected keyword argument 'x'"), a
/// value of the wrong type TypeError naming the option; ranges are left to the library
/// (OptionError with the CLI's message).
ParsedOptions parse_options(const char* function, const py::kwargs& kwargs, unsigned groups);

/// A library message "field: …" with the field named as the long option the CLI spells ("--window-s:
/// …"), when it is one of the keyword options (asf_path → --asf); other messages as they are.
std::string named_as_option(const std::string& message);

/// {name: default} of the options in `groups`, as Python values (None for "unset").
py::dict option_defaults(unsigned groups);

/// "name (default): doc" lines of the options in `groups`, for docstrings.
std::string option_docs(unsigned groups);

/// The library options of `parsed`, with the weights of `clip` (file, preset or explicit).
pipeline::AnalyzeOptions options_for(const ParsedOptions& parsed, const motion::Clip& clip);

// ---------------------------------------------------------------------------------------------
// Wrapped objects. Results are immutable and shared: an Analysis hands out its clip, pauses,
// beats and bases without copying (shared_ptr aliasing), and arrays view them.

/// A prepared motion (keypose.Motion) and the options it was read and prepared with.
struct Motion {
  std::shared_ptr<const motion::Clip> clip;
  io::ReadOptions read;
  motion::PrepareOptions prepare;
};

/// keypose.Pauses: energies and pause candidates.
struct Pauses {
  std::shared_ptr<const pause::Result> result;
};

/// keypose.Beats: tempo and beat times of a song, with the tempo mode used.
struct Beats {
  std::shared_ptr<const beat::BeatResult> result;
  beat::TempoMode mode = beat::TempoMode::dynamic;
};

/// keypose.Keyposes.
struct Keyposes {
  std::shared_ptr<const keypose::Result> result;
};

/// keypose.BasisResult: one evaluated PCA basis.
struct BasisResult {
  std::shared_ptr<const reduce::BasisResult> result;
  std::size_t markers = 0;
};

/// keypose.Reduction: the three bases of the paper's evaluation.
struct Reduction {
  std::shared_ptr<const reduce::Result> result;
  std::size_t markers = 0;
};

/// keypose.Analysis: everything one analysis computed.
struct Analysis {
  std::shared_ptr<const pipeline::AnalyzeResult> result;
};

/// The Motion of a Python object that must be one (TypeError otherwise).
const Motion& motion_of(py::handle obj, const char* what);

/// json.loads(text).
py::object parse_json(const std::string& text);

// Registration of each area's classes and functions.
void bind_motion(py::module_& m);
void bind_stages(py::module_& m);
void bind_analysis(py::module_& m);
void bind_retime(py::module_& m);
void bind_vocabulary(py::module_& m);
void bind_compare(py::module_& m);

}  // namespace keypose::python
