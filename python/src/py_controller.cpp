#include "py_controller.hpp"

#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <optional>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/engine/detail/closed_loop_run.hpp"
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

PythonGains::PythonGains(const py::object& cls, const std::string& controller) {
  if (!py::hasattr(cls, "gains")) return;
  const py::object gains = cls.attr("gains");
  const std::string where = "hyservo.Controller '" + controller + "': gains";
  if (!py::isinstance<py::dict>(gains)) {
    throw std::invalid_argument(where + " must be a dict {name: default}, not a " +
                                std::string(py::str(py::type::of(gains).attr("__name__"))));
  }
  std::vector<double> defaults;
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(gains)) {
    const std::string name = py::str(key);
    if (!py::isinstance<py::str>(key) || !detail::plain_identifier(name.c_str())) {
      throw std::invalid_argument(where + ": key " + std::string(py::repr(key)) +
                                  ": expected a name of letters, digits and '_'");
    }
    double d = std::numeric_limits<double>::quiet_NaN();
    if (!py::isinstance<py::bool_>(value)) {
      try {
        d = value.cast<double>();
      } catch (const py::cast_error&) {
      }
    }
    if (!std::isfinite(d) || d < 0.0) {
      std::string message = where;
      message += "['";
      message += name;
      message += "'] = ";
      message += std::string(py::repr(value));
      message += ": expected a finite number >= 0 (the gain's default)";
      throw std::invalid_argument(message);
    }
    names_.push_back(name);
    defaults.push_back(d);
  }
  // After the last push_back: the views below must not see a string moved by a reallocation.
  for (std::size_t i = 0; i < names_.size(); ++i) {
    fields_.push_back(FieldInfo{.name = names_[i],
                                .unit = "",
                                .range = Range::non_negative(),
                                .default_value = defaults[i],
                                .doc = "a gain of the Python controller's `gains`",
                                .tune = TuneScale::log});
  }
}

py::object PythonGains::values(std::span<const double> v) const {
  if (names_.empty()) return py::none();
  py::dict d;
  for (std::size_t i = 0; i < names_.size(); ++i) d[py::str(names_[i])] = v[i];
  return d;
}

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
  auto gains = std::make_shared<const PythonGains>(cls, name_);
  spec.fields = gains->fields();
  std::shared_ptr<py::object> owned(new py::object(std::move(cls)), [](py::object* o) {
    const py::gil_scoped_acquire gil;
    delete o;
  });
  spec.make = [owned, gains, errors = errors_, vector](const ControllerContext&, GainValues v) {
    const py::gil_scoped_acquire gil;
    py::object values = gains->values(v);
    if (vector) {
      return std::unique_ptr<Controller>(new PythonVectorController(*owned, errors, values));
    }
    py::object instance = (*owned)();
    if (!values.is_none()) instance.attr("gains") = values;
    return std::unique_ptr<Controller>(new PythonController(std::move(instance), errors));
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
