#include "hyservo/scenario/document.hpp"

#include "hyservo/engine/metrics.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/model/plant.hpp"
#include "hyservo/registry.hpp"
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

std::vector<ScenarioTable> scenario_tables() {
  std::vector<ScenarioTable> out;
  const std::span<const FieldInfo> plant = plant_parameter_fields();
  out.push_back({"plant", {plant.begin(), plant.end()}});
  out.push_back({"plant.spool", field_infos(kSpoolFields)});
  out.push_back({"plant.friction", field_infos(kFrictionFields)});
  out.push_back({"plant.end_stops", field_infos(kEndStopFields)});
  out.push_back({"simulation", field_infos(kSimulationFields)});
  out.push_back({"simulation.initial", field_infos(kInitialStateFields)});
  out.push_back({"sensors", field_infos(kSensorFields)});
  out.push_back({"metrics", field_infos(kMetricWindowFields)});
  out.push_back({"uncertainty", field_infos(kUncertaintyFields)});
  out.push_back({"controllers", field_infos(kControllerOptionFields)});
  for (const ControllerSpec* c : Registry::instance().controllers()) {
    out.push_back({"controllers." + c->name, c->fields});
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> scenario_key_tables() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const ScenarioTable& t : scenario_tables()) {
    out.emplace_back(t.name, fields_markdown(t.fields));
  }
  return out;
}

std::optional<FieldInfo> scenario_key_field(std::string_view key) {
  const auto dot = key.rfind('.');
  if (dot == std::string_view::npos) return std::nullopt;
  const std::string_view table = key.substr(0, dot), name = key.substr(dot + 1);
  for (const ScenarioTable& t : scenario_tables()) {
    if (t.name == table) {
      if (auto f = find_in(t.fields, name)) return f;
    }
  }
  if (table == "plant") {
    for (const PlantSpec* p : Registry::instance().plants()) {
      if (auto f = find_in(p->fields, name)) return f;
    }
  }
  return std::nullopt;
}

}  // namespace hyservo
