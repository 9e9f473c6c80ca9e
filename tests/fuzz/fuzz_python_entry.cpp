// libFuzzer target: the scenario entry points the Python module calls (hyservo.Scenario and its
// s["key"] / s["key"] = v, with_overrides, load_scenario): a scenario text with overrides
// (parse_scenario, scenario_document), a dotted key's declaration (scenario_key_field) and an
// override's KEY=VALUE text (parse_override). The input is split at its first two NUL bytes: the
// scenario text, then override lines "KEY=VALUE" (one a line), then a key to look up. Each call
// either succeeds or throws ScenarioError; anything else (a crash, another exception, a sanitizer
// report, a hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/scenario/document.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace {

std::string_view part(std::string_view& rest) {
  const std::size_t nul = rest.find('\0');
  const std::string_view head = rest.substr(0, nul);
  rest = nul == std::string_view::npos ? std::string_view() : rest.substr(nul + 1);
  return head;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  const std::string_view text = part(rest);
  const std::string_view lines = part(rest);
  const std::string key(rest);
  std::vector<hyservo::ScenarioOverride> overrides;
  for (std::size_t from = 0; from < lines.size() && overrides.size() < 16;) {
    const std::size_t end = std::min(lines.find('\n', from), lines.size());
    try {
      overrides.push_back(hyservo::parse_override(std::string(lines.substr(from, end - from))));
    } catch (const hyservo::ScenarioError&) {
      // a line that is not KEY=VALUE: refused with a message, fine
    }
    from = end + 1;
  }
  try {
    (void)hyservo::scenario_document(text, "fuzz.toml", overrides);
  } catch (const hyservo::ScenarioError&) {
  }
  try {
    (void)hyservo::parse_scenario(text, "fuzz.toml", overrides);
  } catch (const hyservo::ScenarioError&) {
  }
  (void)hyservo::scenario_key_field(key);
  return 0;
}
