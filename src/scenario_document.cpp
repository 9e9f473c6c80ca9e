#include "hyservo/scenario_document.hpp"

#include "hyservo/metrics.hpp"
#include "hyservo/plant.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/simulator.hpp"
#include "toml_reader.hpp"

namespace hyservo {
namespace {

nlohmann::json to_json(const toml::node& n) {
  if (const toml::table* t = n.as_table()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : *t) j[std::string(k.str())] = to_json(v);
    return j;
  }
  if (const toml::array* a = n.as_array()) {
    nlohmann::json j = nlohmann::json::array();
    for (const toml::node& v : *a) j.push_back(to_json(v));
    return j;
  }
  if (auto v = n.value_exact<std::string>()) return *v;
  if (auto v = n.value_exact<bool>()) return *v;
  if (auto v = n.value_exact<std::int64_t>()) return *v;
  if (auto v = n.value_exact<double>()) return *v;
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });  // a date, time or date-time: its TOML text
  return os.str();
}

std::optional<FieldInfo> find_in(std::span<const FieldInfo> fields, std::string_view name) {
  if (const auto i = field_index(fields, name)) return fields[*i];
  return std::nullopt;
}

}  // namespace

nlohmann::json scenario_document(std::string_view text, const std::string& source_name,
                                 const std::vector<ScenarioOverride>& overrides) {
  toml::table root = detail::parse_document(text, source_name);
  for (const ScenarioOverride& o : overrides) detail::apply_override(root, o, source_name);
  return to_json(root);
}

std::optional<FieldInfo> scenario_key_field(std::string_view key) {
  const auto dot = key.rfind('.');
  if (dot == std::string_view::npos) return std::nullopt;
  const std::string_view table = key.substr(0, dot), name = key.substr(dot + 1);
  if (table == "plant") {
    if (auto f = find_in(plant_parameter_fields(), name)) return f;
    for (const PlantSpec* p : Registry::instance().plants()) {
      if (auto f = find_in(p->fields, name)) return f;
    }
    return std::nullopt;
  }
  if (table == "plant.spool") return find_in(field_infos(kSpoolFields), name);
  if (table == "plant.friction") return find_in(field_infos(kFrictionFields), name);
  if (table == "plant.end_stops") return find_in(field_infos(kEndStopFields), name);
  if (table == "simulation") return find_in(field_infos(kSimulationFields), name);
  if (table == "simulation.initial") return find_in(field_infos(kInitialStateFields), name);
  if (table == "sensors") return find_in(field_infos(kSensorFields), name);
  if (table == "metrics") return find_in(field_infos(kMetricWindowFields), name);
  if (table == "uncertainty") return find_in(field_infos(kUncertaintyFields), name);
  constexpr std::string_view kControllers = "controllers.";
  if (table.substr(0, kControllers.size()) == kControllers) {
    if (const ControllerSpec* c =
            Registry::instance().controller(table.substr(kControllers.size())))
      return find_in(c->fields, name);
  }
  return std::nullopt;
}

}  // namespace hyservo
