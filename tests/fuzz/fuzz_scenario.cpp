// libFuzzer target: any bytes given to the scenario parser and validator either parse into a
// scenario or are rejected with a ScenarioError. Anything else (a crash, another exception, a
// sanitizer report, a hang) is a bug; the input that showed it goes into tests/fuzz/regressions/,
// which the ordinary test suite replays (FuzzRegressions in tests/test_scenario.cpp).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hyservo/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const hyservo::Scenario s = hyservo::parse_scenario(text, "fuzz.toml");
    for (const auto& name : s.controllers) (void)hyservo::make_controller(s, name);
    (void)hyservo::make_plant(s);
  } catch (const hyservo::ScenarioError&) {
    // rejected with a message: fine
  }
  return 0;
}
