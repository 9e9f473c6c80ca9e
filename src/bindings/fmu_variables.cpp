// The variables of an FMU, its identifier and its GUID: what both the export (libhyservo) and
// the FMU binary (over libhyservo_core alone) compute from the scenario, so they agree by
// construction.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "hyservo/bindings/fmu.hpp"
#include "hyservo/core/hash.hpp"
#include "hyservo/core/version.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/document.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

// The value of a dotted key as the scenario file writes it, else its declared default.
std::optional<double> written_or_default(const nlohmann::json& doc, const std::string& key) {
  const nlohmann::json* node = &doc;
  std::stringstream ks(key);
  for (std::string part; std::getline(ks, part, '.');) {
    if (!node->is_object() || !node->contains(part)) {
      node = nullptr;
      break;
    }
    node = &(*node)[part];
  }
  if (node && node->is_number()) return node->get<double>();
  if (const std::optional<FieldInfo> f = scenario_key_field(key))
    return f->default_value.optional();
  return std::nullopt;
}

FmuVariable real(std::string name, FmuCausality c, FmuRole r, std::optional<double> start,
                 std::string unit, std::string doc) {
  FmuVariable v;
  v.name = std::move(name);
  v.causality = c;
  v.role = r;
  v.start = start;
  v.unit = std::move(unit);
  v.description = std::move(doc);
  return v;
}

void add_controller_variables(std::vector<FmuVariable>& vars, const Scenario& s,
                              const nlohmann::json& doc, const FmuOptions& o) {
  const ControllerSpec& spec = controller_spec(o.controller);
  if (!s.find_controller(o.controller)) {
    throw ScenarioError(s.source + ": the scenario does not define [controllers." + o.controller +
                        "]: its gains are the FMU's parameters");
  }
  for (const FieldInfo& f : spec.fields) {
    vars.push_back(
        real(std::string(f.name), FmuCausality::parameter, FmuRole::gain,
             written_or_default(doc, "controllers." + o.controller + "." + std::string(f.name)),
             std::string(f.unit), std::string(f.doc)));
  }
  using C = FmuCausality;
  using R = FmuRole;
  vars.push_back(real("x1_m", C::input, R::measurement, 0.0, "m", "measured position y"));
  vars.push_back(real("x2_m_per_s", C::input, R::measurement, 0.0, "m/s", "measured velocity"));
  vars.push_back(
      real("x3_m_per_s2", C::input, R::measurement, 0.0, "m/s^2", "measured acceleration"));
  vars.push_back(real("pL_Pa", C::input, R::measurement, 0.0, "Pa", "load pressure P_L"));
  vars.push_back(real("u_applied_V", C::input, R::measurement, 0.0, "V",
                      "the previous period's input after the actuator limit"));
  if (o.reference_inputs) {
    vars.push_back(real("x1d_m", C::input, R::reference, 0.0, "m", "desired position"));
    vars.push_back(real("x1d_m_per_s", C::input, R::reference, 0.0, "m/s", "its derivative"));
    vars.push_back(real("x1d_m_per_s2", C::input, R::reference, 0.0, "m/s^2", "2nd derivative"));
    vars.push_back(real("x1d_m_per_s3", C::input, R::reference, 0.0, "m/s^3", "3rd derivative"));
  }
  vars.push_back(real("u_cmd_V", C::output, R::command, std::nullopt, "V",
                      "command for [t_k, t_k+1), before the actuator limit"));
  if (!o.reference_inputs) {
    vars.push_back(real("x1d_m", C::output, R::reference_output, std::nullopt, "m",
                        "the scenario's desired position at t_k"));
  }
  const auto c = make_controller(s, o.controller);
  for (const char* n : c->internal_names()) {
    vars.push_back(real(n, C::output, R::internal, std::nullopt, "", "internal signal"));
  }
}

void add_plant_variables(std::vector<FmuVariable>& vars, const Scenario& s,
                         const nlohmann::json& doc) {
  using C = FmuCausality;
  using R = FmuRole;
  auto add_fields = [&](std::span<const FieldInfo> fields) {
    for (const FieldInfo& f : fields) {
      vars.push_back(real(std::string(f.name), C::parameter, R::plant_parameter,
                          written_or_default(doc, "plant." + std::string(f.name)),
                          std::string(f.unit), std::string(f.doc)));
    }
  };
  add_fields(plant_parameter_fields());
  add_fields(plant_spec(s.plant_model).fields);
  FmuVariable force;
  force.name = "scenario_force";
  force.causality = C::parameter;
  force.role = R::scenario_force;
  force.boolean = true;
  force.start = 1.0;
  force.description = "apply the scenario's disturbance inside (f_N adds to it)";
  vars.push_back(force);
  vars.push_back(real("u_V", C::input, R::plant_input, 0.0, "V", "valve input, held"));
  vars.push_back(real("f_N", C::input, R::plant_input, 0.0, "N", "external load force, held"));
  vars.push_back(real("x1_m", C::output, R::state_output, std::nullopt, "m", "position y"));
  vars.push_back(real("x2_m_per_s", C::output, R::state_output, std::nullopt, "m/s", "velocity"));
  vars.push_back(
      real("x3_m_per_s2", C::output, R::state_output, std::nullopt, "m/s^2", "acceleration"));
  vars.push_back(real("pL_Pa", C::output, R::state_output, std::nullopt, "Pa", "load pressure"));
  const Measurement m = make_plant(s).open_loop(Disturbance{}, s.simulation)->measure(0.0);
  if (!std::isnan(m.p1_Pa)) {
    vars.push_back(real("p1_Pa", C::output, R::state_output, std::nullopt, "Pa", "chamber 1"));
    vars.push_back(real("p2_Pa", C::output, R::state_output, std::nullopt, "Pa", "chamber 2"));
  }
}

}  // namespace

std::string fmu_model_identifier(const FmuOptions& o) {
  return o.kind == FmuKind::plant ? "hyservo_plant" : "hyservo_" + o.controller;
}

std::string fmu_options_text(const FmuOptions& o) {
  return std::string(o.kind == FmuKind::plant ? "plant" : "controller") + "\n" + o.controller +
         "\n" + (o.reference_inputs ? "reference_inputs" : "internal_reference") + "\n";
}

FmuOptions fmu_options_from_text(const std::string& text) {
  std::istringstream in(text);
  std::string kind, controller, reference;
  std::getline(in, kind);
  std::getline(in, controller);
  std::getline(in, reference);
  if ((kind != "plant" && kind != "controller") ||
      (reference != "reference_inputs" && reference != "internal_reference")) {
    throw std::invalid_argument("hyservo_fmu.txt: not an FMU options file");
  }
  return {kind == "plant" ? FmuKind::plant : FmuKind::controller, controller,
          reference == "reference_inputs"};
}

std::vector<FmuVariable> fmu_variables(const std::string& text, const std::string& source,
                                       const FmuOptions& o) {
  return fmu_variables(parse_scenario(text, source), text, source, o);
}

std::vector<FmuVariable> fmu_variables(const Scenario& s, const std::string& text,
                                       const std::string& source, const FmuOptions& o) {
  const nlohmann::json doc = scenario_document(text, source, {});
  std::vector<FmuVariable> vars;
  if (o.kind == FmuKind::controller) {
    if (const auto plugin = Registry::instance().plugin_of(o.controller)) {
      throw std::invalid_argument(
          "controller " + o.controller + " comes from the plugin " + *plugin +
          "; an FMU carries hyservo's own controllers only (its binary does not load plugins), "
          "so it would fail at fmi2Instantiate: export a built-in controller");
    }
    add_controller_variables(vars, s, doc, o);
  } else {
    add_plant_variables(vars, s, doc);
  }
  for (std::size_t i = 0; i < vars.size(); ++i) vars[i].value_reference = static_cast<unsigned>(i);
  return vars;
}

std::string fmu_guid(const std::string& text, const FmuOptions& o) {
  const std::uint64_t h = Fnv1a().add(text).add(fmu_options_text(o)).add(kVersion).value();
  char buf[64];
  std::snprintf(buf, sizeof buf, "{%08x-%04x-%04x-%04x-%012llx}", static_cast<unsigned>(h >> 32),
                static_cast<unsigned>(h >> 16) & 0xffffU, static_cast<unsigned>(h) & 0xffffU,
                static_cast<unsigned>(h >> 48),
                static_cast<unsigned long long>(h & 0xffffffffffffULL));
  return buf;
}

}  // namespace hyservo
