// The module's tuning and FMU export (py_tools.cpp): what `hyservo tune` and `hyservo export-fmu`
// compute, from Python.
#pragma once

#include <pybind11/pybind11.h>

namespace hyservo::python {

/// tune(...) and export_fmu(...) on module `m`.
void bind_tools(pybind11::module_& m);

}  // namespace hyservo::python
