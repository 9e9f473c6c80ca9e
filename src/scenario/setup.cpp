// What a parsed scenario builds: its plant models, controllers and their context, and its gains
// as written in the file (the tuner's and --set's view).
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/core/fields.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {

namespace {
PlantModel make_plant(const Scenario& s, const PlantParameters& truth) {
  const PlantSpec& spec = plant_spec(s.plant_model);
  if (s.actuator.any()) return spec.make_actuated(truth, s.plant_fields, s.actuator);
  return spec.make(truth, s.plant_fields);
}
}  // namespace

PlantModel make_plant(const Scenario& s) {
  return make_plant(s, s.true_parameters);
}

int run_substeps(const Scenario& s) {
  return run_substeps(s, s.true_parameters);
}

int run_substeps(const Scenario& s, const PlantParameters& truth) {
  return make_plant(s, truth).substeps(s.simulation);
}

Theta nominal_theta(const Scenario& s) noexcept {
  return theta_from(s.nominal_parameters);
}

ControllerContext controller_context(const Scenario& s) {
  ControllerContext c;
  c.nominal = nominal_theta(s);
  c.nominal_parameters = s.nominal_parameters;
  c.period_s = s.simulation.period_s;
  c.u_sat_V = s.simulation.u_sat_V;
  c.horizon_s = s.simulation.horizon_s;
  c.trajectory = &s.trajectory;
  c.theta_box = uncertainty_theta_box(s);
  return c;
}

std::vector<std::string> known_controllers() {
  return Registry::instance().controller_names();
}

const ControllerSetup* Scenario::find_controller(std::string_view n) const noexcept {
  for (const ControllerSetup& c : controller_setups) {
    if (c.name == n) return &c;
  }
  return nullptr;
}

ControllerSetup* Scenario::find_controller(std::string_view n) noexcept {
  for (ControllerSetup& c : controller_setups) {
    if (c.name == n) return &c;
  }
  return nullptr;
}

std::unique_ptr<Controller> make_controller(const Scenario& s, std::string_view name) {
  const ControllerSetup* setup = s.find_controller(name);
  if (!setup) {
    std::string defined;
    for (const auto& c : s.controllers) defined += (defined.empty() ? "" : ", ") + c;
    std::string hint;
    if (!Registry::instance().controller(name)) {
      const std::string near = nearest_name(name, known_controllers());
      hint = near.empty() ? "; no such controller is registered" : "; did you mean '" + near + "'?";
    }
    throw ScenarioError(s.source + ": controller '" + std::string(name) +
                        "' is not defined in this scenario" + hint + " (it defines: " + defined +
                        ")");
  }
  std::unique_ptr<Controller> c = controller_spec(name).make(controller_context(s), setup->gains);
  if (!c) {
    throw std::runtime_error("controller '" + std::string(name) +
                             "': its factory returned no controller (a bug in the code that "
                             "registered it)");
  }
  return c;
}

namespace {
std::size_t gain_index(const Scenario& s, std::string_view controller, std::string_view gain) {
  if (!s.find_controller(controller)) {
    throw std::invalid_argument("controller '" + std::string(controller) +
                                "' is not defined in this scenario");
  }
  const ControllerSpec& spec = controller_spec(controller);
  const auto i = field_index(spec.fields, gain);
  if (!i) {
    std::vector<std::string> names;
    for (const FieldInfo& f : spec.fields) names.emplace_back(f.name);
    const std::string near = nearest_name(gain, names);
    throw std::invalid_argument("controller '" + std::string(controller) + "' has no gain '" +
                                std::string(gain) + "'" +
                                (near.empty() ? "" : "; did you mean '" + near + "'?"));
  }
  return *i;
}
}  // namespace

double gain_as_written(const Scenario& s, std::string_view controller, std::string_view gain) {
  const std::size_t i = gain_index(s, controller, gain);
  const double v = s.find_controller(controller)->gains[i];
  return controller_spec(controller).fields[i].volt_gain ? v / s.volt_gain_scale : v;
}

void set_gain_as_written(Scenario& s, std::string_view controller, std::string_view gain,
                         double value) {
  const std::size_t i = gain_index(s, controller, gain);
  s.find_controller(controller)->gains[i] =
      controller_spec(controller).fields[i].volt_gain ? value * s.volt_gain_scale : value;
}

}  // namespace hyservo
