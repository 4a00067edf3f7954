// The extension module _dnfkit; the package dnfkit (python/dnfkit/) wraps it.

#include <pybind11/pybind11.h>

#include <string>

#include "bindings.hpp"

namespace dnfkit::python {

void file_not_found(const std::string& path) {
  PyErr_SetString(PyExc_FileNotFoundError, (path + ": no such file").c_str());
  throw pybind11::error_already_set();
}

}  // namespace dnfkit::python

PYBIND11_MODULE(_dnfkit, m) {
  m.doc() = "dnfkit's C++ library (the Deep Neuronal Filter, its cleaning chain and the dsp blocks); "
            "use it through the package `dnfkit`.";
  m.attr("__version__") = DNFKIT_VERSION;
  dnfkit::python::bind_dsp(m);
  dnfkit::python::bind_dnf(m);
  dnfkit::python::bind_pipeline(m);
}
