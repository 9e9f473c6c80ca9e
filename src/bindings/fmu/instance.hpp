// One instance of the hyservo FMU (fmi2Component): the scenario and options from the FMU's
// resources, the variables (fmu.hpp, the same list modelDescription.xml was written from), their
// values by value reference, and the controller or open-loop plant built at the end of
// initialization from the parameters. Every failure is logged through the importer's logger and
// returned as fmi2Error; nothing is shared between instances.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fmi2.h"
#include "hyservo/bindings/fmu.hpp"
#include "hyservo/control/controller.hpp"
#include "hyservo/engine/open_loop.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo::fmu {

class Instance {
 public:
  /// Throws std::exception with the reason when the resources cannot be read or do not match.
  Instance(std::string name, const std::string& resource_dir, const std::string& guid,
           const fmi2CallbackFunctions* callbacks, bool logging);

  /// fmi2SetupExperiment: the start at 0; a stop time, if defined, at or after it (steps past it
  /// are then refused).
  fmi2Status setup(double start_time, bool stop_defined, double stop_time);
  fmi2Status enter_initialization();
  fmi2Status exit_initialization();
  fmi2Status do_step(double t, double h);
  fmi2Status terminate();
  fmi2Status reset();
  fmi2Status get_real(const fmi2ValueReference* vr, size_t n, fmi2Real* out);
  fmi2Status set_real(const fmi2ValueReference* vr, size_t n, const fmi2Real* in);
  fmi2Status get_boolean(const fmi2ValueReference* vr, size_t n, fmi2Boolean* out);
  fmi2Status set_boolean(const fmi2ValueReference* vr, size_t n, const fmi2Boolean* in);
  /// Logs and returns fmi2Error (also for calls the FMU does not support).
  fmi2Status error(const std::string& message);
  void set_logging(bool on) { logging_ = on; }
  double last_time() const { return static_cast<double>(k_) * period_; }

 private:
  enum class State { instantiated, initialization, stepping, terminated, failed };
  fmi2Status check_vr(fmi2ValueReference vr, bool boolean, const char* call);
  fmi2Status step_controller();
  fmi2Status step_plant();
  void update_plant_outputs();
  Scenario scenario_with_parameters() const;

  std::string name_;
  const fmi2CallbackFunctions* callbacks_;
  bool logging_;
  std::string source_, text_;
  FmuOptions options_;
  std::vector<FmuVariable> vars_;
  std::vector<double> values_;  // by value reference
  State state_ = State::instantiated;
  double period_ = 0.0;
  Scenario written_;   // the resources' scenario as written
  Scenario scenario_;  // with the parameters set before initialization
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<OpenLoopPlant> plant_;
  long k_ = 0;
  std::optional<double> stop_time_;  // the experiment's, if the master defined one
};

}  // namespace hyservo::fmu
