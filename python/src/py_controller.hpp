// A controller written in Python, run by the C++ simulator: the object's step(y, ref) is called
// once a period (with the GIL held; the run keeps it). step is noexcept in C++: a Python
// exception is kept, the period's command becomes NaN (the simulator stops the run there), and
// the binding re-raises the exception when the run returns.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <string>
#include <vector>

#include "hyservo/control/controller.hpp"

namespace hyservo::python {

class PythonController final : public Controller {
 public:
  /// `object`: an instance of hyservo.Controller (reset, step, name, internal_names, internals).
  explicit PythonController(pybind11::object object);
  const char* name() const noexcept override { return name_.c_str(); }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override { return name_ptrs_; }
  double internal(std::size_t i) const noexcept override { return internals_[i]; }
  /// Re-raises the first exception a call raised, if any.
  void rethrow_if_failed();

 private:
  void keep(std::exception_ptr e) noexcept;
  pybind11::object object_;
  pybind11::object step_, internals_fn_;
  std::string name_;
  std::vector<std::string> names_;
  std::vector<const char*> name_ptrs_;
  std::vector<double> internals_;
  std::exception_ptr error_;
};

}  // namespace hyservo::python
