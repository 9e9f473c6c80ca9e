// SimulationConfig on its own: the automatic substeps and the validation of a config set in code,
// and the checks simulate() makes of a controller's internal signal names.
#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "hyservo/core/parameters.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/engine/simulator.hpp"
#include "test_controllers.hpp"

using namespace hyservo;

TEST(Simulator, DefaultSubstepsFromHydraulicFrequency) {
  const double w = fastest_mode_rad_per_s(paper_table_parameters());
  EXPECT_EQ(substeps_for_mode(w, 2e-4), 4);  // 2e-4·974.6/0.05 = 3.9
  EXPECT_EQ(substeps_for_mode(w, 1e-5), 1);
  PlantParameters stiff = paper_table_parameters();
  stiff.bulk_modulus_Pa *= 4;  // ω_h doubles
  EXPECT_EQ(substeps_for_mode(fastest_mode_rad_per_s(stiff), 2e-4), 8);
  // 0 is automatic, resolved from the mode; a given count is kept whatever the mode.
  SimulationConfig c;
  c.period_s = 2e-4;
  EXPECT_EQ(resolve_substeps(c, w), 4);
  c.substeps = 3;
  EXPECT_EQ(resolve_substeps(c, w), 3);
  EXPECT_EQ(resolve_substeps(c, 1e9), 3);
}

TEST(Simulator, ConfigRejectedByName) {
  SimulationConfig cfg;
  cfg.period_s = -1;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  cfg = SimulationConfig{};
  cfg.u_sat_V = 0;
  try {
    cfg.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("u_sat_V"), std::string::npos);
  }
}

// A config set in code is held to the same ranges as a scenario file's keys (kSimulationFields,
// kSensorFields, kMetricWindowFields), with the range in the message; a sensor seed may be any
// 64-bit value (a study draws them).
TEST(Simulator, ConfigHeldToTheKeysRanges) {
  auto message = [](const SimulationConfig& cfg) {
    try {
      cfg.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  SimulationConfig cfg;
  cfg.period_s = 2.0;  // the file's range is (0, 1] s
  EXPECT_EQ(message(cfg), "simulation period_s = 2 is out of range: expected (0, 1] s");
  cfg = SimulationConfig{};
  cfg.substeps = 20000;
  EXPECT_NE(message(cfg).find("simulation substeps = 20000"), std::string::npos);
  cfg = SimulationConfig{};
  cfg.horizon_s = 1e6;
  cfg.period_s = 1e-4;
  EXPECT_NE(message(cfg).find("at most 1e9 controller periods"), std::string::npos);
  cfg = SimulationConfig{};
  cfg.sensors.velocity_noise_m_per_s = -1.0;
  EXPECT_EQ(message(cfg), "sensors velocity_noise_m_per_s = -1 is out of range: expected >= 0 m/s");
  cfg = SimulationConfig{};
  cfg.windows.error_band_m = 0.0;
  EXPECT_NE(message(cfg).find("metrics error_band_m = 0"), std::string::npos);
  cfg = SimulationConfig{};
  cfg.sensors.seed = ~std::uint64_t{0};
  EXPECT_EQ(message(cfg), "");
}

// A controller's internal signals are recorded beside the fixed columns: simulate() refuses
// names that are not plain identifiers, that are a fixed column's, or that repeat.
TEST(Simulator, InternalSignalNamesAreCheckedBeforeARun) {
  const PlantParameters p = paper_table_parameters();
  const LinearValvePlant plant(p);
  SimulationConfig cfg;
  cfg.horizon_s = 0.01;
  auto refusal = [&](Controller& c) {
    try {
      (void)simulate(plant, p, c, Trajectory{}, Disturbance{}, cfg);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  test::NamedInternals<2> fine({"s_hat", "e2"});
  EXPECT_EQ(refusal(fine), "");
  test::NamedInternals<1> column({"z1_m"});
  EXPECT_NE(refusal(column).find("'z1_m', a fixed column's name"), std::string::npos)
      << refusal(column);
  test::NamedInternals<1> spaced({"my signal"});
  EXPECT_NE(refusal(spaced).find("expected a plain identifier"), std::string::npos);
  test::NamedInternals<1> null({nullptr});
  EXPECT_NE(refusal(null).find("(null)"), std::string::npos);
  test::NamedInternals<2> twice({"e2", "e2"});
  EXPECT_NE(refusal(twice).find("two internal signals 'e2'"), std::string::npos);
}

// An internal signal that is not finite where the run records it stops the run, failed and
// naming the signal, with the rows before it kept (it was recorded as NaN with completed = true).
// A run that records nothing does not read the internals, and completes.
TEST(Simulator, AnInternalSignalThatIsNotFiniteStopsARecordedRun) {
  const PlantParameters p = paper_table_parameters();
  const LinearValvePlant plant(p);
  SimulationConfig cfg;
  cfg.horizon_s = 0.01;  // 50 periods
  cfg.record_every = 5;
  test::NanInternalFrom c(22);  // NaN after the 22nd step: first recorded at k = 25
  const SimulationResult r = simulate(plant, p, c, Trajectory{}, Disturbance{}, cfg);
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.failure,
            "t = 0.005 s: the controller's internal signal ratio = nan is not finite; run stopped");
  EXPECT_EQ(r.series.rows(), 5u);  // k = 0, 5, 10, 15, 20
  for (const double x : r.series.signal("ratio")) EXPECT_EQ(x, 1.0);
  cfg.record = false;
  EXPECT_TRUE(simulate(plant, p, c, Trajectory{}, Disturbance{}, cfg).completed);
}
