// JSON that comes from outside the process: a results folder's summary.json, a benchmark's
// marker and step results, a folder's manifest. nlohmann's parser is iterative, but copying,
// comparing and printing a document recurse, so a summary.json of 10^6 nested arrays crashed
// `hyservo table` (exit 139). Nesting deeper than kMaxJsonDepth is refused before parsing (the
// files hyservo writes nest 5 levels at most).
#pragma once

#include <string_view>

#include <nlohmann/json.hpp>

namespace hyservo {

inline constexpr int kMaxJsonDepth = 64;

/// The deepest nesting of arrays and objects in a JSON text, strings (with their escapes)
/// skipped. Not a validation: a text that is not JSON gets some number, then nlohmann's error.
int json_nesting(std::string_view text) noexcept;

/// Throws std::invalid_argument ("nested deeper than 64 levels") for a depth past kMaxJsonDepth:
/// for a whole text or a parser callback's depth.
void check_json_depth(int depth);

/// nlohmann::json::parse(text) where json_nesting(text) <= kMaxJsonDepth. Throws
/// std::invalid_argument ("nested deeper than 64 levels") where it is deeper and
/// nlohmann::json::parse_error where the text is not JSON.
nlohmann::json parse_json_input(std::string_view text);

/// The same without exceptions: a discarded value (is_discarded()) for either failure.
nlohmann::json parse_json_input_or_discarded(std::string_view text);

}  // namespace hyservo
