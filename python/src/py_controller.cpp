#include "py_controller.hpp"

#include <pybind11/stl.h>

#include <limits>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/registry.hpp"

namespace py = pybind11;

namespace hyservo::python {

PythonController::PythonController(py::object object) : object_(std::move(object)) {
  name_ = py::str(object_.attr("name"));
  if (name_.empty()) throw std::invalid_argument("hyservo.Controller: name is empty");
  if (Registry::instance().controller(name_)) {
    throw std::invalid_argument("hyservo.Controller: name '" + name_ +
                                "' is a registered C++ controller's; choose another");
  }
  step_ = object_.attr("step");
  internals_fn_ = object_.attr("internals");
  for (const py::handle n : py::iter(object_.attr("internal_names"))) {
    names_.push_back(py::str(n));
  }
  for (const std::string& n : names_) name_ptrs_.push_back(n.c_str());
  internals_.assign(names_.size(), 0.0);
}

void PythonController::keep(std::exception_ptr e) noexcept {
  if (!error_) error_ = std::move(e);
}

void PythonController::reset() noexcept {
  try {
    object_.attr("reset")();
    std::fill(internals_.begin(), internals_.end(), 0.0);
  } catch (...) {
    keep(std::current_exception());
  }
}

double PythonController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (error_) return kNaN;
  // Ctrl-C (the call's stop request): the run stops at this period, not at the loop's next check
  // 1024 periods on, which under a slow Python controller is seconds away. The caller raises
  // KeyboardInterrupt.
  if (stop_requested()) return kNaN;
  try {
    const double u = step_(y, r).cast<double>();
    if (!internals_.empty()) {
      const py::sequence values = internals_fn_();
      if (values.size() != internals_.size()) {
        throw std::invalid_argument("hyservo.Controller '" + name_ + "': internals() returned " +
                                    std::to_string(values.size()) + " values for " +
                                    std::to_string(internals_.size()) + " internal_names");
      }
      for (std::size_t i = 0; i < internals_.size(); ++i) internals_[i] = values[i].cast<double>();
    }
    return u;
  } catch (const py::cast_error&) {
    try {
      throw std::invalid_argument("hyservo.Controller '" + name_ +
                                  "': step() and internals() must return numbers");
    } catch (...) {
      keep(std::current_exception());
    }
  } catch (...) {
    keep(std::current_exception());
  }
  return kNaN;
}

void PythonController::rethrow_if_failed() {
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

}  // namespace hyservo::python
