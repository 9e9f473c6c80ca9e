#include "instance.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/io/output.hpp"

namespace hyservo::fmu {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the FMU resource " + path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// The communication point's tolerance, as a fraction of T_s (do_step).
constexpr double kCommunicationPointTolerance = 1e-2;
}  // namespace

Instance::Instance(std::string name, const std::string& resource_dir, const std::string& guid,
                   const fmi2CallbackFunctions* callbacks, bool logging)
    : name_(std::move(name)),
      callbacks_(callbacks),
      logging_(logging),
      source_(resource_dir + "/scenario.toml"),
      text_(read(source_)),
      options_(fmu_options_from_text(read(resource_dir + "/hyservo_fmu.txt"))) {
  if (guid != fmu_guid(text_, options_)) {
    throw std::runtime_error("the GUID " + guid + " is not this FMU's (" +
                             fmu_guid(text_, options_) + ")");
  }
  written_ = parse_scenario(text_, source_);
  vars_ = fmu_variables(written_, text_, source_, options_);
  period_ = written_.simulation.period_s;
  reset();
}

fmi2Status Instance::error(const std::string& message) {
  if (callbacks_ && callbacks_->logger) {
    callbacks_->logger(callbacks_->componentEnvironment, name_.c_str(), fmi2Error, "logStatusError",
                       "%s", message.c_str());
  }
  return fmi2Error;
}

fmi2Status Instance::reset() {
  values_.assign(vars_.size(), 0.0);
  for (const FmuVariable& v : vars_) values_[v.value_reference] = v.start.value_or(0.0);
  controller_.reset();
  plant_.reset();
  k_ = 0;
  state_ = State::instantiated;
  return fmi2OK;
}

fmi2Status Instance::setup(double start_time, bool stop_defined, double stop_time) {
  if (state_ != State::instantiated) return error("fmi2SetupExperiment: only after instantiation");
  if (start_time != 0.0) {
    return error("fmi2SetupExperiment: startTime = " + format_number(start_time) +
                 " s; the scenario starts at t = 0");
  }
  if (stop_defined && !(stop_time >= start_time)) {
    return error("fmi2SetupExperiment: stopTime = " + format_number(stop_time) +
                 " s is before startTime = " + format_number(start_time) + " s");
  }
  stop_time_ = stop_defined ? std::optional<double>(stop_time) : std::nullopt;
  return fmi2OK;
}

fmi2Status Instance::enter_initialization() {
  if (state_ != State::instantiated) return error("fmi2EnterInitializationMode: wrong state");
  state_ = State::initialization;
  return fmi2OK;
}

Scenario Instance::scenario_with_parameters() const {
  std::vector<ScenarioOverride> o;
  for (const FmuVariable& v : vars_) {
    const double value = values_[v.value_reference];
    if (v.causality != FmuCausality::parameter || v.role == FmuRole::scenario_force ||
        (v.start && value == *v.start)) {
      continue;
    }
    const std::string table =
        v.role == FmuRole::gain ? "controllers." + options_.controller : "plant";
    o.push_back({table + "." + v.name, toml_number(value)});
  }
  if (o.empty()) return written_;
  return parse_scenario(text_, source_, o);  // checked by the same field tables as the file
}

fmi2Status Instance::exit_initialization() {
  if (state_ != State::initialization) return error("fmi2ExitInitializationMode: wrong state");
  try {
    scenario_ = scenario_with_parameters();
    if (options_.kind == FmuKind::controller) {
      controller_ = make_controller(scenario_, options_.controller);
      controller_->reset();
    } else {
      bool with_force = true;
      for (const FmuVariable& v : vars_) {
        if (v.role == FmuRole::scenario_force) with_force = values_[v.value_reference] != 0.0;
      }
      plant_ = make_plant(scenario_).open_loop(with_force ? scenario_.disturbance : Disturbance{},
                                               scenario_.simulation);
      update_plant_outputs();
    }
  } catch (const std::exception& e) {
    state_ = State::failed;
    return error(std::string("fmi2ExitInitializationMode: ") + e.what());
  }
  state_ = State::stepping;
  return fmi2OK;
}

void Instance::update_plant_outputs() {
  double f_ext = 0.0;
  for (const FmuVariable& v : vars_) {
    if (v.role == FmuRole::plant_input && v.name == "f_N") f_ext = values_[v.value_reference];
  }
  const Measurement m = plant_->measure(f_ext);
  for (const FmuVariable& v : vars_) {
    if (v.role != FmuRole::state_output) continue;
    double& out = values_[v.value_reference];
    if (v.name == "x1_m") out = m.x1_m;
    if (v.name == "x2_m_per_s") out = m.x2_m_per_s;
    if (v.name == "x3_m_per_s2") out = m.x3_m_per_s2;
    if (v.name == "pL_Pa") out = m.pL_Pa;
    if (v.name == "p1_Pa") out = m.p1_Pa;
    if (v.name == "p2_Pa") out = m.p2_Pa;
  }
}

fmi2Status Instance::do_step(double t, double h) {
  if (state_ != State::stepping) {
    return error("fmi2DoStep: the FMU is not initialized (or has failed or terminated)");
  }
  if (std::fabs(h - period_) > 1e-9 * period_) {
    return error("fmi2DoStep: communication step " + format_number(h) +
                 " s; this FMU steps by the controller period T_s = " + format_number(period_) +
                 " s only");
  }
  // Within a hundredth of a period of t_k = k T_s: a master that sums t += T_s drifts from k T_s
  // by rounding (over 10⁵ steps, more than 10⁻⁶ T_s), while a skipped or repeated step is off by
  // a whole period.
  const double expected = static_cast<double>(k_) * period_;
  if (std::fabs(t - expected) > kCommunicationPointTolerance * period_) {
    return error("fmi2DoStep: communication point t = " + format_number(t) + " s, expected " +
                 format_number(expected) + " s (step " + std::to_string(k_) + ")");
  }
  // FMI 2.0 (4.2.1): no step past a defined stop time (with the same tolerance).
  if (stop_time_ && expected + period_ > *stop_time_ + kCommunicationPointTolerance * period_) {
    return error("fmi2DoStep: the step from t = " + format_number(t) + " s to " +
                 format_number(t + h) + " s passes the stop time " + format_number(*stop_time_) +
                 " s given to fmi2SetupExperiment");
  }
  for (const FmuVariable& v : vars_) {
    if (v.causality == FmuCausality::input && !std::isfinite(values_[v.value_reference])) {
      return error("fmi2DoStep at t = " + format_number(t) + " s: input " + v.name + " = " +
                   format_number(values_[v.value_reference]) + " is not finite");
    }
  }
  const fmi2Status s = options_.kind == FmuKind::controller ? step_controller() : step_plant();
  if (s == fmi2OK) ++k_;
  return s;
}

fmi2Status Instance::step_controller() {
  Measurement y;
  ReferenceSample r = evaluate(scenario_.trajectory, static_cast<double>(k_) * period_);
  for (const FmuVariable& v : vars_) {
    const double x = values_[v.value_reference];
    if (v.role == FmuRole::measurement) {
      if (v.name == "x1_m") y.x1_m = x;
      if (v.name == "x2_m_per_s") y.x2_m_per_s = x;
      if (v.name == "x3_m_per_s2") y.x3_m_per_s2 = x;
      if (v.name == "pL_Pa") y.pL_Pa = x;
      if (v.name == "u_applied_V") y.u_applied_V = x;
    } else if (v.role == FmuRole::reference) {
      if (v.name == "x1d_m") r.x_m = x;
      if (v.name == "x1d_m_per_s") r.v_m_per_s = x;
      if (v.name == "x1d_m_per_s2") r.a_m_per_s2 = x;
      if (v.name == "x1d_m_per_s3") r.j_m_per_s3 = x;
    }
  }
  const double u = controller_->step(y, r);
  if (!std::isfinite(u)) {
    state_ = State::failed;
    return error("fmi2DoStep: the controller's command is not finite");
  }
  std::size_t internal = 0;
  for (const FmuVariable& v : vars_) {
    double& out = values_[v.value_reference];
    if (v.role == FmuRole::command) out = u;
    if (v.role == FmuRole::reference_output) out = r.x_m;
    if (v.role == FmuRole::internal) out = controller_->internal(internal++);
    if (v.causality == FmuCausality::output && !std::isfinite(out)) {  // data, never NaN
      state_ = State::failed;
      return error("fmi2DoStep: the controller's output " + v.name + " = " + format_number(out) +
                   " is not finite");
    }
  }
  return fmi2OK;
}

fmi2Status Instance::step_plant() {
  double u = 0.0, f = 0.0;
  for (const FmuVariable& v : vars_) {
    if (v.role == FmuRole::plant_input) (v.name == "u_V" ? u : f) = values_[v.value_reference];
  }
  if (!plant_->advance(u, f)) {
    state_ = State::failed;
    return error(std::string("fmi2DoStep: ") + plant_->failure());
  }
  update_plant_outputs();
  return fmi2OK;
}

fmi2Status Instance::terminate() {
  state_ = State::terminated;
  return fmi2OK;
}

fmi2Status Instance::check_vr(fmi2ValueReference vr, bool boolean, const char* call) {
  if (vr >= vars_.size() || vars_[vr].boolean != boolean) {
    return error(std::string(call) + ": no " + (boolean ? "Boolean" : "Real") +
                 " variable has value reference " + std::to_string(vr));
  }
  return fmi2OK;
}

fmi2Status Instance::get_real(const fmi2ValueReference* vr, size_t n, fmi2Real* out) {
  if (n > 0 && (!vr || !out)) return error("fmi2GetReal: null array");
  for (size_t i = 0; i < n; ++i) {
    if (check_vr(vr[i], false, "fmi2GetReal") != fmi2OK) return fmi2Error;
    out[i] = values_[vr[i]];
  }
  return fmi2OK;
}

fmi2Status Instance::set_real(const fmi2ValueReference* vr, size_t n, const fmi2Real* in) {
  if (n > 0 && (!vr || !in)) return error("fmi2SetReal: null array");
  for (size_t i = 0; i < n; ++i) {
    if (check_vr(vr[i], false, "fmi2SetReal") != fmi2OK) return fmi2Error;
    const FmuVariable& v = vars_[vr[i]];
    if (v.causality == FmuCausality::output)
      return error("fmi2SetReal: " + v.name + " is an output");
    if (v.causality == FmuCausality::parameter && state_ != State::instantiated &&
        state_ != State::initialization) {
      return error("fmi2SetReal: " + v.name +
                   " is a fixed parameter; set it before "
                   "fmi2ExitInitializationMode");
    }
    if (!std::isfinite(in[i])) {
      return error("fmi2SetReal: " + v.name + " = " + format_number(in[i]) + " is not finite");
    }
    values_[vr[i]] = in[i];
  }
  return fmi2OK;
}

fmi2Status Instance::get_boolean(const fmi2ValueReference* vr, size_t n, fmi2Boolean* out) {
  if (n > 0 && (!vr || !out)) return error("fmi2GetBoolean: null array");
  for (size_t i = 0; i < n; ++i) {
    if (check_vr(vr[i], true, "fmi2GetBoolean") != fmi2OK) return fmi2Error;
    out[i] = values_[vr[i]] != 0.0 ? fmi2True : fmi2False;
  }
  return fmi2OK;
}

fmi2Status Instance::set_boolean(const fmi2ValueReference* vr, size_t n, const fmi2Boolean* in) {
  if (n > 0 && (!vr || !in)) return error("fmi2SetBoolean: null array");
  for (size_t i = 0; i < n; ++i) {
    if (check_vr(vr[i], true, "fmi2SetBoolean") != fmi2OK) return fmi2Error;
    if (state_ != State::instantiated && state_ != State::initialization) {
      return error("fmi2SetBoolean: " + vars_[vr[i]].name + " is a fixed parameter");
    }
    values_[vr[i]] = in[i] ? 1.0 : 0.0;
  }
  return fmi2OK;
}

}  // namespace hyservo::fmu
