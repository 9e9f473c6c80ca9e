#include "py_controller.hpp"

#include <pybind11/stl.h>

#include <limits>
#include <optional>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/registry.hpp"
#include "py_vector_controller.hpp"

namespace py = pybind11;

namespace hyservo::python {

void FirstError::keep(std::exception_ptr e) noexcept {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!error_) error_ = std::move(e);
}

void FirstError::rethrow_if_any() {
  std::exception_ptr e;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    e = std::exchange(error_, nullptr);
  }
  if (e) std::rethrow_exception(e);
}

namespace {
std::string controller_name(const py::object& object) {
  std::string name = py::str(object.attr("name"));
  if (name.empty()) throw std::invalid_argument("hyservo.Controller: name is empty");
  if (Registry::instance().controller(name)) {
    throw std::invalid_argument("hyservo.Controller: name '" + name +
                                "' is a registered C++ controller's; choose another");
  }
  return name;
}
}  // namespace

PythonController::PythonController(py::object object) : PythonController(std::move(object), {}) {
  (void)controller_name(object_);  // a name of its own, not a registered C++ controller's
}

PythonController::PythonController(py::object object, std::shared_ptr<FirstError> errors)
    : errors_(std::move(errors)), object_(std::move(object)) {
  name_ = py::str(object_.attr("name"));
  if (name_.empty()) throw std::invalid_argument("hyservo.Controller: name is empty");
  step_ = object_.attr("step");
  internals_fn_ = object_.attr("internals");
  for (const py::handle n : py::iter(object_.attr("internal_names"))) {
    names_.push_back(py::str(n));
  }
  for (const std::string& n : names_) name_ptrs_.push_back(n.c_str());
  internals_.assign(names_.size(), 0.0);
}

PythonController::~PythonController() {
  if (!errors_) return;
  const py::gil_scoped_acquire gil;  // a study's controller may be destroyed on a worker thread
  object_ = py::object();
  step_ = py::object();
  internals_fn_ = py::object();
}

void PythonController::keep(std::exception_ptr e) noexcept {
  if (errors_) errors_->keep(e);
  if (!error_) error_ = std::move(e);
}

void PythonController::reset() noexcept {
  std::optional<py::gil_scoped_acquire> gil;
  if (errors_) gil.emplace();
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
  std::optional<py::gil_scoped_acquire> gil;
  if (errors_) gil.emplace();
  try {
    return call_step(y, r);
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

double PythonController::call_step(const Measurement& y, const ReferenceSample& r) {
  {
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
  }
}

void PythonController::rethrow_if_failed() {
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

PythonControllerClass::PythonControllerClass(py::object cls, bool vector)
    : name_(controller_name(cls)) {
  ControllerSpec spec;
  spec.name = name_;
  spec.label = name_;
  spec.description = "a controller written in Python (" + std::string(py::str(cls)) + ")";
  // The spec holds the class; whoever drops the spec's last copy releases it with the GIL taken.
  std::shared_ptr<py::object> owned(new py::object(std::move(cls)), [](py::object* o) {
    const py::gil_scoped_acquire gil;
    delete o;
  });
  spec.make = [owned, errors = errors_, vector](const ControllerContext&, GainValues) {
    const py::gil_scoped_acquire gil;
    if (vector) return std::unique_ptr<Controller>(new PythonVectorController(*owned, errors));
    return std::unique_ptr<Controller>(new PythonController((*owned)(), errors));
  };
  Registry::instance().add_controller(std::move(spec));
  registered_ = true;
}

void PythonControllerClass::close() noexcept {
  if (!registered_) return;
  registered_ = false;
  Registry::instance().remove_controller(name_);
}

}  // namespace hyservo::python
