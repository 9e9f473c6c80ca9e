// The sensor noise drawn once into a table (what a Monte Carlo sample's controllers share) is
// the noise the loop draws itself, bit for bit; a table drawn for other sensors is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "hyservo/hyservo.hpp"
#include "hyservo/montecarlo.hpp"
#include "hyservo/scenario.hpp"
#include "hyservo/simulator.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

// Sample 3 of robust-case1 (its plant, disturbance and noise seed), over 3 s: the window force
// and the noise both act.
Scenario sample_of_robust_case1() {
  const Scenario s = parse_scenario(test::scenario_text("robust-case1"), "robust-case1.toml",
                                    {{"simulation.horizon_s", "3.0"}});
  return apply_draw(s, draw_sample(s, 1, 3));
}

bool same_series(const SimulationResult& a, const SimulationResult& b) {
  if (a.series.columns.size() != b.series.columns.size()) return false;
  for (std::size_t i = 0; i < a.series.columns.size(); ++i) {
    const auto& x = a.series.columns[i];
    const auto& y = b.series.columns[i];
    if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEST(SensorNoise, TheTableIsWhatTheLoopDrawsBitwise) {
  const Scenario s = sample_of_robust_case1();
  ASSERT_FALSE(s.simulation.sensors.ideal());
  const PlantModel plant = make_plant(s);
  const int n = plant.substeps(s.simulation);
  const PrecomputedInputs pre = precompute_inputs(s.trajectory, s.disturbance, s.simulation, n);
  const PrecomputedInputs noisy = with_sensor_noise(pre, s.simulation.sensors);
  const PrecomputedInputs split = with_sensor_noise(pre, s.simulation.sensors, 3);
  ASSERT_EQ(noisy.sensor_noise.size(), 3 * static_cast<std::size_t>(pre.periods + 1));
  EXPECT_EQ(sensor_noise_bytes(s.simulation), noisy.sensor_noise.size() * sizeof(double));
  EXPECT_EQ(std::memcmp(split.sensor_noise.data(), noisy.sensor_noise.data(),
                        noisy.sensor_noise.size() * sizeof(double)),
            0)
      << "three threads draw the same table";
  EXPECT_TRUE(noisy.force_N == pre.force_N) << "the force table is kept";
  for (const char* controller : {"srise", "rise", "pid"}) {
    SimulationConfig cfg = s.simulation;
    cfg.record = true;
    auto c = make_controller(s, controller);
    const SimulationResult loop =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
    const SimulationResult with_pre =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg, &pre);
    const SimulationResult with_noise =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg, &noisy);
    ASSERT_TRUE(loop.completed) << controller << ": " << loop.failure;
    EXPECT_TRUE(same_series(loop, with_pre)) << controller;
    EXPECT_TRUE(same_series(loop, with_noise)) << controller;
    EXPECT_EQ(loop.metrics.rms_error_m, with_noise.metrics.rms_error_m) << controller;
  }
}

TEST(SensorNoise, ATableDrawnForOtherSensorsIsRefused) {
  const Scenario s = sample_of_robust_case1();
  const PlantModel plant = make_plant(s);
  const PrecomputedInputs pre =
      precompute_inputs(s.trajectory, s.disturbance, s.simulation, plant.substeps(s.simulation));
  auto c = make_controller(s, "srise");
  for (int change = 0; change < 2; ++change) {
    SensorModel other = s.simulation.sensors;
    if (change == 0) other.seed += 1;
    if (change == 1) other.velocity_noise_m_per_s *= 2.0;
    const PrecomputedInputs noisy = with_sensor_noise(pre, other);
    try {
      simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation, &noisy);
      ADD_FAILURE() << "a table for other sensors was accepted (change " << change << ")";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("sensor noise was drawn for another seed"),
                std::string::npos)
          << e.what();
    }
  }
  // The resolutions are not part of the noise: a table serves any quantisation.
  SimulationConfig coarser = s.simulation;
  coarser.sensors.position_resolution_m *= 10.0;
  const PrecomputedInputs noisy = with_sensor_noise(pre, s.simulation.sensors);
  EXPECT_NO_THROW(
      simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, coarser, &noisy));
}

// A ClosedLoop built directly (not through simulate()) with a table for other sensors does not
// use it: it draws its own noise, so its periods are those of a loop without the table.
TEST(SensorNoise, ALoopGivenAnotherSensorsTableDrawsItsOwn) {
  const Scenario s = sample_of_robust_case1();
  const PlantModel plant = make_plant(s);
  const auto& lin = *plant.as<LinearValvePlant>();
  const PrecomputedInputs pre =
      precompute_inputs(s.trajectory, s.disturbance, s.simulation, plant.substeps(s.simulation));
  SensorModel other = s.simulation.sensors;
  other.seed += 1;
  const PrecomputedInputs foreign = with_sensor_noise(pre, other);
  auto a = make_controller(s, "srise");
  auto b = make_controller(s, "srise");
  ClosedLoop<LinearValvePlant> own(lin, s.nominal_parameters, *a, s.trajectory, s.disturbance,
                                   s.simulation, &pre);
  ClosedLoop<LinearValvePlant> given(lin, s.nominal_parameters, *b, s.trajectory, s.disturbance,
                                     s.simulation, &foreign);
  for (long k = 0; k <= own.periods(); ++k) {
    const PeriodRecord x = own.step(), y = given.step();
    ASSERT_EQ(x.x3_m_per_s2, y.x3_m_per_s2) << "k = " << k;
    ASSERT_EQ(x.u_cmd_V, y.u_cmd_V) << "k = " << k;
  }
}
