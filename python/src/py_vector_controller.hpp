// A controller written in Python with numpy for many runs at once (hyservo.VectorController): its
// step(y, ref) gets the measurements of a group of runs as numpy arrays (y.x1_m[i] is run i's) and
// returns their commands, so that a Monte Carlo study pays Python's call once per group and
// period instead of once per run. In a study each run's C++ controller is a PythonVectorController;
// the group's lanes (Controller::lanes) make one instance of the Python class for the whole group
// and step it, and a run stepped alone has an instance of its own for a group of one. Every call
// takes the GIL (a study runs without it); the first exception goes to the study's FirstError and
// the commands of that period become NaN (the runs stop there).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "hyservo/control/controller.hpp"
#include "py_controller.hpp"

namespace hyservo::python {

/// One instance of a VectorController class for `n` runs, with the arrays its step() reads (made
/// once, filled each period: the class must copy what it keeps). Made and used with the GIL held.
class VectorCall {
 public:
  /// `gains`: the instance's `gains` (None: the class's own).
  VectorCall(const pybind11::object& cls, const pybind11::object& gains, std::size_t n);
  /// The commands of the runs measuring y at reference r; throws what Python raised, or
  /// std::invalid_argument for a result that is not n numbers.
  void step(std::span<const Measurement> y, const ReferenceSample& r, std::span<double> u_cmd);

 private:
  pybind11::object object_, step_, y_;
  pybind11::array_t<double> x1_, x2_, x3_, pL_, p1_, p2_, u_applied_;
  std::size_t n_;
};

class PythonVectorController final : public Controller {
 public:
  /// A run's controller of the class `cls` (a hyservo.VectorController subclass) with its
  /// `gains` (PythonGains::values: a dict, or None); made with the GIL held.
  PythonVectorController(pybind11::object cls, std::shared_ptr<FirstError> errors,
                         pybind11::object gains);
  ~PythonVectorController() override;
  PythonVectorController(const PythonVectorController&) = delete;
  PythonVectorController& operator=(const PythonVectorController&) = delete;
  const char* name() const noexcept override { return name_.c_str(); }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }
  /// One instance for the group when its runs' gains are equal; none (each run steps alone)
  /// otherwise.
  std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const override;

 private:
  pybind11::object cls_, gains_;
  std::shared_ptr<FirstError> errors_;
  std::string name_;
  std::unique_ptr<VectorCall>
      own_;  ///< this run's instance when stepped alone (made at its first step)
  bool failed_ = false;
};

}  // namespace hyservo::python
