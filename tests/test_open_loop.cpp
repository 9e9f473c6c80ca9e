#include <gtest/gtest.h>

#include <cmath>

#include "hyservo/engine/open_loop.hpp"
#include "hyservo/hyservo.hpp"

using namespace hyservo;

namespace {

Scenario shipped(const std::string& name, std::vector<ScenarioOverride> o = {}) {
  return load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + name + ".toml", o);
}

// A closed-loop run, then the open-loop plant driven by that run's applied input u_V.
void expect_replay(const Scenario& s, const std::string& controller) {
  const auto c = make_controller(s, controller);
  const PlantModel plant = make_plant(s);
  const SimulationResult run =
      simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation);
  ASSERT_TRUE(run.completed) << run.failure;
  const auto open = plant.open_loop(s.disturbance, s.simulation);
  const auto& x1 = run.series.signal("x1_m");
  const auto& x2 = run.series.signal("x2_m_per_s");
  const auto& pL = run.series.signal("pL_Pa");
  const auto& x3 = run.series.signal("x3_m_per_s2");
  const auto& u = run.series.signal("u_V");
  const auto& f = run.series.signal("f_N");
  for (std::size_t k = 0; k < x1.size(); ++k) {
    const Measurement m = open->measure(0.0);
    ASSERT_EQ(m.x1_m, x1[k]) << s.name << " k " << k;  // bit for bit
    ASSERT_EQ(m.x2_m_per_s, x2[k]) << k;
    ASSERT_EQ(m.pL_Pa, pL[k]) << k;
    ASSERT_EQ(m.x3_m_per_s2, x3[k]) << k;  // the true acceleration, the force at t_k included
    ASSERT_EQ(open->scenario_force_N(), f[k]) << k;
    if (k + 1 < x1.size()) {
      ASSERT_TRUE(open->advance(u[k], 0.0)) << open->failure();
    }
  }
  EXPECT_EQ(open->period_index(), static_cast<long>(x1.size()) - 1);
}

}  // namespace

TEST(OpenLoopPlant, DrivenByARunsInputItReproducesTheRunBitForBit) {
  // The linear plant (folded periods) with the window disturbance, and the orifice plant (RK4
  // stage by stage).
  expect_replay(shipped("consistent-case1", {{"simulation.horizon_s", "12.0"}}), "srise");
  expect_replay(shipped("consistent-case1-orifice", {{"simulation.horizon_s", "12.0"}}), "rise");
}

TEST(OpenLoopPlant, AnExternalForceAddsToTheScenariosAndResetReturnsToTheStart) {
  const Scenario s = shipped("consistent-case1");
  const PlantModel plant = make_plant(s);
  Disturbance none;
  const auto a = plant.open_loop(none, s.simulation);
  const auto b = plant.open_loop(none, s.simulation);
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(a->advance(0.01, 0.0));
    ASSERT_TRUE(b->advance(0.01, 1000.0));  // f enters m y'' = A P_L - B y' - f
  }
  // A force against the motion slows the cylinder.
  EXPECT_LT(b->measure(0.0).x1_m, a->measure(0.0).x1_m);
  EXPECT_GT(a->measure(0.0).x1_m, 0.0);
  a->reset();
  EXPECT_EQ(a->period_index(), 0);
  EXPECT_EQ(a->measure(0.0).x1_m, 0.0);
  // A non-finite input is refused and leaves the state as it was.
  ASSERT_TRUE(a->advance(0.01, 0.0));
  const Measurement before = a->measure(0.0);
  EXPECT_FALSE(a->advance(std::nan(""), 0.0));
  EXPECT_STRNE(a->failure(), "");
  EXPECT_EQ(a->measure(0.0).x1_m, before.x1_m);
  EXPECT_EQ(a->period_index(), 1);
}
