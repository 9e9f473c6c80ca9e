// Plausibility warnings (scenario/plausibility.hpp): each check against its closed form, silent on
// the consistent scenarios, and naming the key, the value and the numbers compared.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "hyservo/core/parameters.hpp"
#include "hyservo/scenario/plausibility.hpp"
#include "scenario_files.hpp"

namespace hyservo {
namespace {

std::vector<PlausibilityWarning> warnings_of(const std::string& name,
                                             const std::vector<ScenarioOverride>& overrides = {}) {
  return plausibility_warnings(parse_scenario(test::scenario_text(name), name, overrides));
}

bool has(const std::vector<PlausibilityWarning>& w, const std::string& key,
         const std::string& part) {
  for (const auto& x : w) {
    if (x.key == key && x.text().find(part) != std::string::npos) return true;
  }
  return false;
}

TEST(Plausibility, TheConsistentScenariosAreSilent) {
  for (const char* name :
       {"consistent-case1", "consistent-case2", "robust-case1", "consistent-case1-orifice",
        "unmodeled-valve-case1", "saturation-low-usat"}) {
    const auto w = warnings_of(name);
    EXPECT_TRUE(w.empty()) << name << ": " << (w.empty() ? "" : w.front().text());
  }
}

TEST(Plausibility, ALengthInMillimetresWrittenInMetres) {
  const auto w = warnings_of("consistent-case1", {{"trajectory.amplitude_m", "20"}});
  EXPECT_TRUE(has(w, "trajectory.amplitude_m", "= 20 m: the reference reaches |x1d| = "));
  EXPECT_TRUE(has(w, "trajectory.amplitude_m", "beyond a metre"));
  // One metre exactly is not beyond it.
  EXPECT_FALSE(has(warnings_of("consistent-case1", {{"trajectory.amplitude_m", "0.9"}}),
                   "trajectory.amplitude_m", "beyond a metre"));
}

TEST(Plausibility, AReferenceOutsideTheEndStops) {
  const auto w = warnings_of("single-rod-case1", {{"plant.end_stops.max_position_m", "0.015"}});
  EXPECT_TRUE(has(w, "trajectory.amplitude_m", "outside the end stops"));
}

TEST(Plausibility, ASamplePeriodWhoseNyquistFrequencyIsBelowTheFastestMode) {
  const Scenario s = parse_scenario(test::scenario_text("consistent-case1"), "c1");
  const double fastest = fastest_mode_rad_per_s(s.true_parameters);
  // pi / T_s just below and just above the fastest mode.
  const double slow = std::numbers::pi / fastest * 1.01, fast = std::numbers::pi / fastest * 0.99;
  EXPECT_TRUE(has(warnings_of("consistent-case1", {{"simulation.period_s", std::to_string(slow)}}),
                  "simulation.period_s", "below the plant's fastest mode"));
  EXPECT_FALSE(has(warnings_of("consistent-case1", {{"simulation.period_s", std::to_string(fast)}}),
                   "simulation.period_s", "fastest mode"));
  EXPECT_TRUE(has(warnings_of("consistent-case1", {{"simulation.period_s", "0.2"}}),
                  "simulation.period_s", "pi/T_s = 15.71 rad/s"));
  // The spool: 100 Hz (628 rad/s) against pi / 2e-4 = 15 708 rad/s and pi / 0.006 = 524 rad/s.
  EXPECT_FALSE(has(warnings_of("unmodeled-valve-case1", {{"plant.spool.bandwidth_hz", "100"}}),
                   "simulation.period_s", "spool"));
  EXPECT_TRUE(has(warnings_of("unmodeled-valve-case1", {{"plant.spool.bandwidth_hz", "100"},
                                                        {"simulation.period_s", "0.006"}}),
                  "simulation.period_s", "the spool's natural frequency"));
}

TEST(Plausibility, AForceBeyondTheStallForce) {
  const Scenario s = parse_scenario(test::scenario_text("consistent-case1"), "c1");
  const double stall = s.true_parameters.area_m2 * (s.true_parameters.supply_pressure_Pa -
                                                    s.true_parameters.return_pressure_Pa);
  auto with_force = [](double f) {
    return std::vector<ScenarioOverride>{
        {"disturbance", "[{type = \"constant\", value_N = " + std::to_string(f) + "}]"}};
  };
  EXPECT_TRUE(has(warnings_of("consistent-case1", with_force(1.01 * stall)), "[[disturbance]]",
                  "beyond the stall force A (P_s - P_r) = 1.89e+04 N"));
  EXPECT_TRUE(warnings_of("consistent-case1", with_force(0.99 * stall)).empty());
}

TEST(Plausibility, AReferenceFasterThanTheValveAtUsat) {
  // The paper's printed valve gain: 10 um/s at u_sat against the reference's 62 mm/s.
  EXPECT_TRUE(has(warnings_of("paper-case1"), "[trajectory]", "faster than the valve can follow"));
  const Scenario s = parse_scenario(test::scenario_text("consistent-case1"), "c1");
  const double no_load = s.simulation.u_sat_V / theta_from(s.true_parameters).theta2;
  // A sine of amplitude a and period P peaks at 2 pi a / P (the ramp has settled by 20 s).
  const double a_fast = 1.05 * no_load * 2.0 / (2.0 * std::numbers::pi);
  EXPECT_TRUE(
      has(warnings_of("consistent-case1", {{"trajectory.amplitude_m", std::to_string(a_fast)}}),
          "[trajectory]", "u_sat / theta2 = "));
  const double a_slow = 0.95 * no_load * 2.0 / (2.0 * std::numbers::pi);
  EXPECT_FALSE(
      has(warnings_of("consistent-case1", {{"trajectory.amplitude_m", std::to_string(a_slow)}}),
          "[trajectory]", "faster"));
}

}  // namespace
}  // namespace hyservo
