// The module's identification calls (py_identify.cpp).
#pragma once

#include <pybind11/pybind11.h>

namespace hyservo::python {

/// identify(time, u, x1, scenario, ...) and excite(scenario, signal, ...) on module `m`.
void bind_identification(pybind11::module_& m);

}  // namespace hyservo::python
