#pragma once
// The parts of the _dnfkit module, one function each.

#include <pybind11/pybind11.h>

#include <string>

namespace dnfkit::python {

void bind_dsp(pybind11::module_& m);
void bind_dnf(pybind11::module_& m);
void bind_pipeline(pybind11::module_& m);

/// Raises FileNotFoundError (an OSError) naming the file.
[[noreturn]] void file_not_found(const std::string& path);

}  // namespace dnfkit::python
