// simulate_together() (together.hpp): several samples' runs advanced together give each run
// exactly what simulate() gives alone — metrics, completion and failure bit for bit — with
// sensors, forces, faults, the fallback for other plant models and bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"
#include "test_controllers.hpp"
#ifdef HYSERVO_TEST_FMA_BUILD
#include "fp_contract_here.hpp"
#endif

using namespace hyservo;

namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Every metric, the completion, failure, controller, model and substeps equal, bit for bit.
void expect_same(const SimulationResult& a, const SimulationResult& b, const std::string& what) {
  EXPECT_EQ(a.completed, b.completed) << what;
  EXPECT_EQ(a.failure, b.failure) << what;
  EXPECT_EQ(a.controller, b.controller) << what;
  EXPECT_EQ(a.plant_model, b.plant_model) << what;
  EXPECT_EQ(a.substeps, b.substeps) << what;
  EXPECT_EQ(a.not_finite_from_start, b.not_finite_from_start) << what;
  for (const MetricInfo& m : kMetrics) {
    const std::optional<double> x = metric_value(a.metrics, m), y = metric_value(b.metrics, m);
    ASSERT_EQ(x.has_value(), y.has_value()) << what << ": " << m.name;
    if (x) {
      EXPECT_TRUE(same_bits(*x, *y)) << what << ": " << m.name << " " << *x << " vs " << *y;
    }
  }
}

// Samples of robust-case1 over `horizon` s (its drawn plants, windows and noise seeds), with
// what it owns for simulate_together().
struct Group {
  std::vector<Scenario> scenarios;
  std::vector<PlantModel> plants;
  std::vector<std::vector<std::unique_ptr<Controller>>> owned;
  std::vector<std::vector<Controller*>> controllers;
  std::vector<TogetherSample> samples;

  Group(const std::vector<std::uint64_t>& indices, const std::vector<std::string>& names,
        const std::vector<ScenarioOverride>& overrides, const char* scenario = "robust-case1",
        const std::function<void(Scenario&)>& edit = {}) {
    const Scenario s =
        parse_scenario(test::scenario_text(scenario), std::string(scenario) + ".toml", overrides);
    for (const std::uint64_t i : indices) {
      scenarios.push_back(s.uncertainty ? apply_draw(s, draw_sample(s, 1, i)) : s);
      scenarios.back().simulation.record = false;
      if (edit) edit(scenarios.back());
    }
    for (const Scenario& x : scenarios) {
      plants.push_back(make_plant(x));
      owned.emplace_back();
      controllers.emplace_back();
      for (const std::string& n : names) {
        owned.back().push_back(make_controller(x, n));
        controllers.back().push_back(owned.back().back().get());
      }
    }
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      samples.push_back(TogetherSample{&plants[i], &scenarios[i].nominal_parameters,
                                       &scenarios[i].disturbance, scenarios[i].simulation,
                                       controllers[i]});
    }
  }
  // simulate() on each sample and controller, in simulate_together()'s order.
  std::vector<SimulationResult> alone() const {
    std::vector<SimulationResult> out;
    for (const TogetherSample& s : samples) {
      for (Controller* c : s.controllers) {
        out.push_back(simulate(*s.plant, *s.nominal, *c, scenarios.front().trajectory,
                               *s.disturbance, s.config));
      }
    }
    return out;
  }
  std::vector<SimulationResult> together(const PrecomputedInputs* reference = nullptr) const {
    return simulate_together(samples, scenarios.front().trajectory, reference);
  }
};

void expect_all_same(const Group& g, const PrecomputedInputs* reference = nullptr) {
  const std::vector<SimulationResult> a = g.together(reference), b = g.alone();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) expect_same(a[i], b[i], "run " + std::to_string(i));
}

const std::vector<std::string> kThree = {"srise", "rise", "pid"};

// The message of the std::invalid_argument `f` throws ("" if none).
std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

}  // namespace

TEST(Together, RobustSamplesUnderEveryControllerAreSimulateBitwise) {
  // 3.5 s: the drawn windows (starting near 2 s) and the noise both act; every controller of the
  // scenario, six samples.
  const Group g({0, 1, 2, 3, 4, 5}, {"srise", "rise", "pid", "rise_aw", "arc", "adrc"},
                {{"simulation.horizon_s", "3.5"}});
  ASSERT_TRUE(g.plants.front().runs_together());
  expect_all_same(g);
  const PrecomputedInputs reference = precompute_inputs(
      g.scenarios.front().trajectory, Disturbance{}, g.scenarios.front().simulation, 4);
  expect_all_same(g, &reference);
}

TEST(Together, IdealSensorsPressureAccelerationInitialStateAndSubsteps) {
  expect_all_same(Group({7, 8}, kThree,
                        {{"simulation.horizon_s", "2.5"},
                         {"sensors.position_noise_m", "0"},
                         {"sensors.velocity_noise_m_per_s", "0"},
                         {"sensors.acceleration_noise_m_per_s2", "0"},
                         {"sensors.position_resolution_m", "0"}}));
  expect_all_same(Group({9}, kThree,
                        {{"simulation.horizon_s", "2.5"},
                         {"simulation.acceleration", "\"from_pressure\""},
                         {"simulation.initial.position_m", "0.01"},
                         {"simulation.initial.velocity_m_per_s", "-0.02"}}));
  // Samples of different substep counts in one group: each keeps its own stage times.
  Group mixed({10, 11}, kThree, {{"simulation.horizon_s", "2.5"}});
  mixed.samples[1].config.substeps = 7;
  expect_all_same(mixed);
}

TEST(Together, AFaultingRunStopsInTheGroupWithItsExactFailure) {
  Group g({0, 1}, kThree, {{"simulation.horizon_s", "1.0"}});
  test::NanFrom nan(1234);
  std::vector<Controller*> with_nan = {g.controllers[1][0], &nan, g.controllers[1][2]};
  g.samples[1].controllers = with_nan;
  const std::vector<SimulationResult> a = g.together(), b = g.alone();
  ASSERT_EQ(a.size(), 6u);
  EXPECT_FALSE(a[4].completed);
  EXPECT_NE(a[4].failure.find("u_cmd_V = nan is not finite"), std::string::npos) << a[4].failure;
  for (std::size_t i = 0; i < a.size(); ++i) expect_same(a[i], b[i], "run " + std::to_string(i));
  // A state that leaves the finite numbers: a plant with an absurd flow gain.
  Group wild({2}, {"pid"}, {{"simulation.horizon_s", "1.0"}}, "robust-case1",
             [](Scenario& x) { x.true_parameters.flow_gain_m3_per_s_V = 1e300; });
  const std::vector<SimulationResult> c = wild.together(), d = wild.alone();
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FALSE(c[0].completed);
  EXPECT_NE(c[0].failure.find("plant state is not finite"), std::string::npos) << c[0].failure;
  expect_same(c[0], d[0], "wild plant");
}

// A plant model that is not affine with three states (the orifice valve: RK4 substeps, no
// folded map) in a group of many, through the period loop's group path directly: each run's
// result is still simulate()'s (simulate_together() runs such samples one by one).
TEST(Together, AGroupOfOrificePlantsGivesEachRunItsOwnResult) {
  Group g({0, 1}, {"srise", "pid", "adrc"}, {{"simulation.horizon_s", "0.6"}},
          "consistent-case1-orifice");
  g.samples[1].config.substeps = 7;  // another substep count in the same group
  std::vector<SimulationResult> together(6);
  ASSERT_TRUE(g.plants.front().runner().run_together(g.samples, g.scenarios.front().trajectory, {},
                                                     together));
  const std::vector<SimulationResult> alone = g.alone();
  for (std::size_t i = 0; i < alone.size(); ++i)
    expect_same(together[i], alone[i], "run " + std::to_string(i));
}

TEST(Together, OtherPlantModelsAndRecordedRunsRunAloneWithTheSameResults) {
  const Group orifice({0}, {"srise", "pid"}, {{"simulation.horizon_s", "1.0"}},
                      "consistent-case1-orifice");
  EXPECT_FALSE(orifice.plants.front().runs_together());
  expect_all_same(orifice);
  Group recorded({0}, {"srise"}, {{"simulation.horizon_s", "0.5"}});
  recorded.samples[0].config.record = true;
  const std::vector<SimulationResult> a = recorded.together(), b = recorded.alone();
  ASSERT_EQ(a.size(), 1u);
  expect_same(a[0], b[0], "recorded");
  EXPECT_EQ(a[0].series.rows(), b[0].series.rows());
  EXPECT_GT(a[0].series.rows(), 0u);
}

TEST(Together, BadInputIsRefusedAsSimulateRefusesIt) {
  Group g({0}, {"srise"}, {{"simulation.horizon_s", "0.5"}});
  g.samples[0].config.u_sat_V = -1.0;
  EXPECT_FALSE(refusal([&] { (void)g.together(); }).empty());
  EXPECT_EQ(refusal([&] { (void)g.together(); }), refusal([&] { (void)g.alone(); }));
  // A controller the recorder cannot hold: the same refusal as simulate()'s.
  Group wide({0}, {"srise"}, {{"simulation.horizon_s", "0.5"}});
  test::NamedInternals<20> too_many = test::too_many_internals();
  const std::vector<Controller*> one = {&too_many};
  wide.samples[0].controllers = one;
  const std::string together = refusal([&] { (void)wide.together(); });
  EXPECT_NE(together.find("more internal signals"), std::string::npos) << together;
  EXPECT_EQ(together, refusal([&] { (void)wide.alone(); }));
  // A reference table for another horizon is refused, as simulate() refuses tables for other
  // settings, rather than ignored.
  const Group timed({0}, {"srise"}, {{"simulation.horizon_s", "0.5"}});
  SimulationConfig longer = timed.scenarios[0].simulation;
  longer.horizon_s = 1.0;
  const PrecomputedInputs other =
      precompute_inputs(timed.scenarios[0].trajectory, Disturbance{}, longer, 4);
  const std::string mismatch = refusal([&] { (void)timed.together(&other); });
  EXPECT_NE(mismatch.find("reference table was built for another period or horizon"),
            std::string::npos)
      << mismatch;
  TogetherSample empty;
  EXPECT_THROW((void)simulate_together(std::span<const TogetherSample>(&empty, 1),
                                       g.scenarios[0].trajectory),
               std::invalid_argument);
  EXPECT_TRUE(simulate_together({}, g.scenarios[0].trajectory).empty());
}

TEST(Together, AStopRequestEndsEveryRunAsSimulateEndsIt) {
  const Group g({0, 1}, kThree, {{"simulation.horizon_s", "0.5"}});
  request_stop();
  const std::vector<SimulationResult> a = g.together(), b = g.alone();
  clear_stop_request();
  ASSERT_EQ(a.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_FALSE(a[i].completed);
    EXPECT_EQ(a[i].failure, std::string("t = 0 s: ") + kInterruptedFailure);
    expect_same(a[i], b[i], "run " + std::to_string(i));
  }
}

#ifdef HYSERVO_TEST_FMA_BUILD
// The closed loop and the lanes are templates, compiled in whichever file instantiates them (a
// plugin's, a user's program): compiled for a processor with FMA they give the baseline
// library's results bit for bit, because no a · b + c is fused (-ffp-contract=off travels with
// the library's target). Without that flag this test fails: GCC fuses the plant map's and the
// metrics' products.
TEST(Together, LoopsCompiledForAProcessorWithFmaGiveTheSameBits) {
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) {
    GTEST_SKIP() << "this processor has no AVX2 and FMA";
  }
  const Group g({0, 1}, kThree, {});
  const std::vector<SimulationResult> alone = g.alone();
  const Trajectory& trajectory = g.scenarios.front().trajectory;
  std::size_t i = 0;
  for (const TogetherSample& s : g.samples) {
    for (Controller* c : s.controllers) {
      const SimulationResult here = test::closed_loop_here(
          *s.plant->as<LinearValvePlant>(), *s.nominal, *c, trajectory, *s.disturbance, s.config);
      expect_same(here, alone[i], "closed loop, run " + std::to_string(i));
      ++i;
    }
  }
  const std::vector<SimulationResult> lanes = test::lanes_here(g.samples, trajectory);
  ASSERT_EQ(lanes.size(), alone.size());
  for (std::size_t j = 0; j < lanes.size(); ++j) {
    expect_same(lanes[j], alone[j], "lanes, run " + std::to_string(j));
  }
}
#endif

// Controller::lanes: each built-in controller stepped as lanes gives, lane by lane, what its own
// step() gives, bit for bit, commands and internals, on measurements no closed loop would make
// (drawn at random around the reference); a group of mixed types and a controller without lanes
// give none (the engine then steps each).
void expect_lanes_step_as_alone(const Group& g) {
  const Trajectory& trajectory = g.scenarios.front().trajectory;
  const double T = g.scenarios.front().simulation.period_s;
  for (std::size_t c = 0; c < g.controllers.front().size(); ++c) {
    std::vector<Controller*> lanes_group;
    std::vector<std::unique_ptr<Controller>> alone;
    for (std::size_t s = 0; s < g.scenarios.size(); ++s) {
      lanes_group.push_back(g.controllers[s][c]);
      lanes_group.back()->reset();
      alone.push_back(make_controller(g.scenarios[s], g.controllers[s][c]->name()));
      alone.back()->reset();
    }
    const std::string name = lanes_group.front()->name();
    const std::unique_ptr<ControllerLanes> lanes = lanes_group.front()->lanes(lanes_group);
    ASSERT_NE(lanes, nullptr) << name;
    std::mt19937_64 draw(17);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::vector<Measurement> y(lanes_group.size());
    std::vector<double> u(lanes_group.size());
    long held = 0, clamped = 0;
    for (long k = 0; k < 2000; ++k) {
      const ReferenceSample r = evaluate(trajectory, static_cast<double>(k) * T);
      // In the second half every error is positive and a thousand times larger: the integrators
      // wind up, and the laws' limits (SRISE's projection, RISE-AW's hold, PID's clamp) are met.
      auto error = [&] { return k < 1000 ? unit(draw) : 1e3 * (1.0 + unit(draw)); };
      for (Measurement& m : y) {
        m = Measurement{r.x_m + 1e-3 * error(), r.v_m_per_s + 1e-2 * error(),
                        r.a_m_per_s2 + error()};
        m.pL_Pa = 1e6 * unit(draw);
        m.u_applied_V = unit(draw);
      }
      // Lane 0 at k = 0 measures the reference itself: its errors (and SRISE's z3) are then 0.
      if (k == 0) y[0] = Measurement{r.x_m, r.v_m_per_s, r.a_m_per_s2};
      lanes->step(y, r, u);
      for (std::size_t i = 0; i < y.size(); ++i) {
        const double own = alone[i]->step(y[i], r);
        ASSERT_TRUE(same_bits(u[i], own)) << name << " lane " << i << " period " << k;
        for (std::size_t j = 0; j < alone[i]->internal_names().size(); ++j) {
          ASSERT_TRUE(same_bits(lanes_group[i]->internal(j), alone[i]->internal(j)))
              << name << " lane " << i << " internal " << j << " period " << k;
        }
        if (const auto* rise = dynamic_cast<const RiseController*>(alone[i].get())) {
          held += rise->held() ? 1 : 0;
        }
        if (const auto* pid = dynamic_cast<const PidController*>(alone[i].get())) {
          clamped += std::fabs(own) > pid->gains().u_limit_V ? 1 : 0;
        }
        if (const auto* own_srise = dynamic_cast<const SriseController*>(alone[i].get())) {
          const auto& lane = dynamic_cast<const SriseController&>(*lanes_group[i]);
          ASSERT_TRUE(same_bits(lane.z3(), own_srise->z3())) << "lane " << i << " period " << k;
          ASSERT_EQ(lane.saturated_internal_steps(), own_srise->saturated_internal_steps())
              << "lane " << i << " period " << k;
        }
      }
    }
    // The lanes (a pair and a lane alone here) must have met each law's limits: SRISE's
    // projection of (9), RISE-AW's hold, PID's clamp of its back-calculation.
    if (name == "srise") {
      long projected = 0;
      for (const auto& own : alone) {
        projected += dynamic_cast<const SriseController&>(*own).saturated_internal_steps();
      }
      EXPECT_GT(projected, 0) << "the test never reaches SRISE's projection";
    }
    if (name == "rise_aw") {
      EXPECT_GT(held, 0) << "the test never reaches RISE-AW's hold";
    }
    if (name == "pid") {
      EXPECT_GT(clamped, 0) << "the test never reaches PID's clamp";
    }
  }
}

TEST(Together, ControllersSteppedAsLanesGiveTheirOwnStepsBitwise) {
  const Group g({0, 1, 2}, {"srise", "rise", "pid", "rise_aw", "arc", "adrc"}, {});
  expect_lanes_step_as_alone(g);
  // PID without integral action: its lanes keep the integral where step() skips the update.
  expect_lanes_step_as_alone(Group({0, 1, 2}, {"pid"}, {{"controllers.pid.ki", "0"}}));
  const std::vector<Controller*> mixed = {g.controllers[0][0], g.controllers[1][1]};
  EXPECT_EQ(mixed.front()->lanes(mixed), nullptr);
  test::NanFrom nan(10);
  const std::vector<Controller*> plain = {&nan};
  EXPECT_EQ(nan.lanes(plain), nullptr);
}

// A run that faults among lanes stops alone (run again for its exact message) while the runs
// beside it, stepped in the same lanes, go on to their own results.
TEST(Together, ARunThatFaultsAmongLanesStopsWhileTheOthersGoOn) {
  Group g({0, 1, 2}, kThree, {{"simulation.horizon_s", "1.0"}});
  g.scenarios[1].true_parameters.flow_gain_m3_per_s_V = 1e300;
  g.plants[1] = make_plant(g.scenarios[1]);
  const std::vector<SimulationResult> a = g.together(), b = g.alone();
  ASSERT_EQ(a.size(), 9u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].completed, i < 3 || i >= 6) << "run " << i << ": " << a[i].failure;
    expect_same(a[i], b[i], "run " + std::to_string(i));
  }
}
