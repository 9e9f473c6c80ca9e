// A scenario file read as a document: its values by dotted key, as written (with overrides
// applied), and the declaration of each key. What the Python module's Scenario["plant.mass_kg"]
// reads; the scenario itself (scenario.hpp) is still parsed and validated from the same text.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyservo/fields.hpp"
#include "hyservo/scenario.hpp"

namespace hyservo {

/// The file's tables with the overrides applied, as JSON: tables become objects, arrays arrays,
/// numbers, strings and booleans themselves (dates and times their TOML text). Throws
/// ScenarioError for a TOML syntax error or an override that cannot be applied.
nlohmann::json scenario_document(std::string_view text, const std::string& source_name,
                                 const std::vector<ScenarioOverride>& overrides);

/// The declaration of a dotted scenario key ("plant.mass_kg", "simulation.initial.position_m",
/// "controllers.srise.k1"), from the field tables the reader uses: plant (every registered plant
/// model's fields too), simulation, simulation.initial, sensors, metrics, uncertainty and each
/// registered controller. nullopt when none declares it.
std::optional<FieldInfo> scenario_key_field(std::string_view dotted_key);

}  // namespace hyservo
