// A scenario file read as a document: its values by dotted key, as written (with overrides
// applied), and the declaration of each key. What the Python module's Scenario["plant.mass_kg"]
// reads; the scenario itself (scenario.hpp) is still parsed and validated from the same text.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyservo/core/fields.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {

/// The file's tables with the overrides applied, as JSON: tables become objects, arrays arrays,
/// numbers, strings and booleans themselves (dates and times their TOML text). Throws
/// ScenarioError for a TOML syntax error or an override that cannot be applied.
nlohmann::json scenario_document(std::string_view text, const std::string& source_name,
                                 const std::vector<ScenarioOverride>& overrides);

/// A table of a scenario file whose keys are declared fields, and those fields.
struct ScenarioTable {
  std::string name;  ///< dotted, e.g. "simulation.initial", "controllers.srise"
  std::vector<FieldInfo> fields;
};
/// Every such table, in the order docs/scenarios.md lists them: plant (the parameters every
/// plant model shares), plant.spool, plant.friction, plant.end_stops, simulation,
/// simulation.initial, sensors, metrics, uncertainty, controllers (its own keys), then
/// controllers.<name> for every registered controller. The one list the key docs, `hyservo keys`
/// and key lookups read.
std::vector<ScenarioTable> scenario_tables();

/// scenario_tables() as Markdown, one table each (docs/scenarios.md holds these, checked by a
/// test; `hyservo keys` prints them).
std::vector<std::pair<std::string, std::string>> scenario_key_tables();

/// The declaration of a dotted scenario key ("plant.mass_kg", "simulation.initial.position_m",
/// "controllers.srise.k1"): the field of scenario_tables() it names, or for "plant.<key>" a
/// field of a registered plant model. nullopt when none declares it.
std::optional<FieldInfo> scenario_key_field(std::string_view dotted_key);

}  // namespace hyservo
