// The text of a shipped scenario file, for tests that parse it with overrides.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo::test {

/// scenarios/<name>.toml of the source tree (HYSERVO_SOURCE_DIR is set per test target).
inline std::string scenario_text(const std::string& name) {
  std::ifstream in(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + name + ".toml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// One run of `s`'s controller `controller` on its true plant, as the scenario configures it;
/// `record`: keep the time series.
inline SimulationResult run_controller(const Scenario& s, const char* controller, bool record) {
  const auto c = make_controller(s, controller);
  SimulationConfig cfg = s.simulation;
  cfg.record = record;
  return simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
}

}  // namespace hyservo::test
