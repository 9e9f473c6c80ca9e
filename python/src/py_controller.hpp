// A controller written in Python, run by the C++ simulator: the object's step(y, ref) is called
// once a period (in simulate with the GIL held, the run keeps it; in a study each call takes it).
// step is noexcept in C++: a Python exception is kept, the period's command becomes NaN (the
// simulator stops the run there), and the binding re-raises the exception when the run returns.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/fields.hpp"

namespace hyservo::python {

/// The first exception of the Python controllers of one study (runs on several threads).
class FirstError {
 public:
  void keep(std::exception_ptr e) noexcept;
  void rethrow_if_any();

 private:
  std::mutex mutex_;
  std::exception_ptr error_;
};

class PythonController final : public Controller {
 public:
  /// `object`: an instance of hyservo.Controller (reset, step, name, internal_names, internals),
  /// stepped with the GIL held by the caller (simulate).
  explicit PythonController(pybind11::object object);
  /// One run's controller of a study (batch, montecarlo): its calls take the GIL themselves (the
  /// study runs without it, on worker threads), and its first exception goes to `errors` too.
  PythonController(pybind11::object object, std::shared_ptr<FirstError> errors);
  ~PythonController() override;
  PythonController(const PythonController&) = delete;
  PythonController& operator=(const PythonController&) = delete;
  const char* name() const noexcept override { return name_.c_str(); }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override { return name_ptrs_; }
  double internal(std::size_t i) const noexcept override { return internals_[i]; }
  /// Re-raises the first exception a call raised, if any.
  void rethrow_if_failed();

 private:
  void keep(std::exception_ptr e) noexcept;
  double call_step(const Measurement& y, const ReferenceSample& r);
  std::shared_ptr<FirstError> errors_;  ///< set for a study's controller: it takes the GIL
  pybind11::object object_;
  pybind11::object step_, internals_fn_;
  std::string name_;
  std::vector<std::string> names_;
  std::vector<const char*> name_ptrs_;
  std::vector<double> internals_;
  std::exception_ptr error_;
};

/// The gains a Python controller class declares: its `gains` attribute, {name: default >= 0},
/// each searched on a log scale by the tuner as the built-ins' gains are. Read once, when the
/// class is registered; the fields' names point into this object, which is never moved (it is
/// held by a shared_ptr beside the spec that lists them).
class PythonGains {
 public:
  /// Throws std::invalid_argument naming the class and the gain for a `gains` that is not a dict
  /// of identifiers to finite numbers >= 0.
  PythonGains(const pybind11::object& cls, const std::string& controller);
  PythonGains(const PythonGains&) = delete;
  PythonGains& operator=(const PythonGains&) = delete;
  const std::vector<FieldInfo>& fields() const noexcept { return fields_; }
  /// A run's values as the dict its instance gets as `gains`, or None when the class declares
  /// none. With the GIL held.
  pybind11::object values(std::span<const double> v) const;

 private:
  std::vector<std::string> names_;
  std::vector<FieldInfo> fields_;
};

/// A hyservo.Controller subclass (or, `vector`, a hyservo.VectorController subclass) registered
/// as a controller for one study: each run's controller is a new instance of the class (made with
/// the GIL taken; a vector class's instance is made per group of runs), under the class's `name`,
/// its `gains` set to the values the scenario's [controllers.<name>] table gives (PythonGains);
/// closed (or destroyed), the name is removed from the registry again.
class PythonControllerClass {
 public:
  PythonControllerClass(pybind11::object cls, bool vector);
  ~PythonControllerClass() { close(); }
  PythonControllerClass(const PythonControllerClass&) = delete;
  PythonControllerClass& operator=(const PythonControllerClass&) = delete;
  const std::string& name() const noexcept { return name_; }
  void close() noexcept;
  /// Re-raises the first exception any of its runs' controllers raised.
  void rethrow_if_failed() { errors_->rethrow_if_any(); }

 private:
  std::string name_;
  std::shared_ptr<FirstError> errors_ = std::make_shared<FirstError>();
  bool registered_ = false;
};

}  // namespace hyservo::python
