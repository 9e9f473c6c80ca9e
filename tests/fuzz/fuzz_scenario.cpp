// libFuzzer target: any bytes given to the scenario parser and validator either parse into a
// scenario or are rejected with a ScenarioError, and a scenario with an [uncertainty] table draws
// valid plants. Anything else (a crash, another exception, a
// sanitizer report, a hang) is a bug; the input that showed it goes into tests/fuzz/regressions/,
// which the ordinary test suite replays (FuzzRegressions in tests/test_scenario.cpp).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const hyservo::Scenario s = hyservo::parse_scenario(text, "fuzz.toml");
    for (const auto& name : s.controllers) (void)hyservo::make_controller(s, name);
    (void)hyservo::make_plant(s);
    // A scenario that parses with an [uncertainty] table draws only physical plants: validate()
    // throwing std::invalid_argument here would escape and count as a crash.
    if (s.uncertainty) {
      for (std::uint64_t k = 0; k < 3; ++k) {
        const hyservo::Scenario x = hyservo::apply_draw(s, hyservo::draw_sample(s, 7, k));
        x.true_parameters.validate();
        (void)hyservo::make_plant(x);
      }
    }
  } catch (const hyservo::ScenarioError&) {
    // rejected with a message: fine
  }
  return 0;
}
