// keypose._keypose: the compiled part of the Python package `keypose` (docs/python.md). The
// bindings call the library; no step of the method is computed here.
#include <exception>
#include <string>

#include "common.hpp"
#include "keypose/error.hpp"

PYBIND11_MODULE(_keypose, m) {
  namespace py = pybind11;
  m.doc() = "keypose: keyposes of a dance and a low-dimensional representation built from them "
            "(Perera et al.). Units: metres, seconds, Hz, BPM.";
  m.attr("__version__") = keypose::version();

  // Bad input and bad options, as the CLI's exit codes 2 and 1. Both are ValueErrors.
  auto input_error = py::register_exception<keypose::InputError>(m, "InputError", PyExc_ValueError);
  input_error.attr("__doc__") =
      "Bad input data: an unreadable, malformed or inconsistent file. The message names the file "
      "and where in it.";
  auto option_error = py::register_exception<keypose::OptionError>(m, "OptionError", PyExc_ValueError);
  option_error.attr("__doc__") = "An option outside its allowed range. The message names the option and the range.";
  // The library names an option by its field ("window_s: …"); the message names it as the CLI
  // does ("--window-s: …"), so that both say the same words (registered after register_exception:
  // pybind11 tries the last translator first).
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const keypose::OptionError& e) {
      const std::string text = keypose::python::named_as_option(e.what());
      py::object type = py::module_::import("keypose._keypose").attr("OptionError");
      PyErr_SetString(type.ptr(), text.c_str());
    }
  });

  keypose::python::bind_motion(m);
  keypose::python::bind_stages(m);
  keypose::python::bind_analysis(m);
  keypose::python::bind_retime(m);
  keypose::python::bind_vocabulary(m);
  keypose::python::bind_compare(m);
}
