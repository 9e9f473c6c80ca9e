#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <mutex>
#include <sstream>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/studies/batch.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"
#include "test_controllers.hpp"

using namespace hyservo;

namespace {

std::string case1_text() {
  return test::scenario_text("consistent-case1");
}

}  // namespace

TEST(Grid, ParsesListsAndRanges) {
  const GridAxis a = parse_grid_axis("plant.mass_kg=20,30,40");
  EXPECT_EQ(a.key, "plant.mass_kg");
  EXPECT_EQ(a.values, (std::vector<std::string>{"20", "30", "40"}));
  const GridAxis b = parse_grid_axis("controllers.srise.gamma1=0.5:0.7:3");
  ASSERT_EQ(b.values.size(), 3u);
  EXPECT_DOUBLE_EQ(std::stod(b.values[0]), 0.5);
  EXPECT_DOUBLE_EQ(std::stod(b.values[1]), 0.6);
  EXPECT_DOUBLE_EQ(std::stod(b.values[2]), 0.7);
  const GridAxis c = parse_grid_axis("plant.model=\"linear\",\"orifice\"");
  EXPECT_EQ(c.values[1], "\"orifice\"");
  for (const char* bad : {"plant.mass_kg", "=1,2", "plant.mass_kg=", "plant.mass_kg=1:2",
                          "plant.mass_kg=1:2:0", "plant.mass_kg=1,,2"}) {
    EXPECT_THROW(parse_grid_axis(bad), std::invalid_argument) << bad;
  }
}

TEST(Grid, VariantsAreTheProductLastAxisFastest) {
  const auto v = grid_variants({parse_grid_axis("a=1,2"), parse_grid_axis("b=x,y,z")});
  ASSERT_EQ(v.size(), 6u);
  EXPECT_EQ(v[0][0].value, "1");
  EXPECT_EQ(v[0][1].value, "x");
  EXPECT_EQ(v[1][1].value, "y");
  EXPECT_EQ(v[3][0].value, "2");
  EXPECT_EQ(grid_variants({}).size(), 1u);
}

TEST(Overrides, AreValidatedLikeFileValues) {
  const std::string text = case1_text();
  const Scenario s = parse_scenario(text, "x.toml", {{"plant.mass_kg", "36.0"}});
  EXPECT_EQ(s.true_parameters.mass_kg, 36.0);
  const Scenario n = parse_scenario(text, "x.toml", {{"nominal.mass_kg", "33"}});
  EXPECT_EQ(n.nominal_parameters.mass_kg, 33.0);
  EXPECT_EQ(n.true_parameters.mass_kg, 30.0);
  try {
    parse_scenario(text, "x.toml", {{"plant.mass_kg", "-1.0"}});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("plant.mass_kg = -1: out of range"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(parse_scenario(text, "x.toml", {{"plant.mass_kgs", "1.0"}}), ScenarioError);
  EXPECT_THROW(parse_scenario(text, "x.toml", {{"plant.model", "orifice"}}), ScenarioError);
  EXPECT_THROW(parse_scenario(text, "x.toml", {{"name.x", "1"}}), ScenarioError);
}

// The batch gives bitwise the same metrics whatever the thread count, and the same as one
// simulate() per variant.
TEST(Batch, ThreadCountDoesNotChangeResults) {
  const std::string text = case1_text();
  std::vector<Scenario> scenarios;
  for (const auto& v : grid_variants({parse_grid_axis("plant.mass_kg=20:40:5"),
                                      parse_grid_axis("simulation.horizon_s=11.0")})) {
    scenarios.push_back(parse_scenario(text, "x.toml", v));
  }
  const std::vector<std::string> ctrls{"srise", "rise"};
  const auto one = run_batch(scenarios, ctrls, 1);
  const auto two = run_batch(scenarios, ctrls, 2);
  const auto three = run_batch(scenarios, ctrls, 3);
  // With no memory for tables, every run evaluates its inputs in the loop: the same numbers.
  const auto no_tables = run_batch(scenarios, ctrls, 2, 0);
  ASSERT_EQ(one.size(), 10u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    for (const auto* other : {&two, &three, &no_tables}) {
      EXPECT_EQ(one[i].variant, (*other)[i].variant);
      EXPECT_EQ(one[i].controller, (*other)[i].controller);
      EXPECT_EQ(one[i].metrics.max_abs_error_m, (*other)[i].metrics.max_abs_error_m);
      EXPECT_EQ(one[i].metrics.rms_error_m, (*other)[i].metrics.rms_error_m);
      EXPECT_EQ(one[i].metrics.max_abs_u_cmd_V, (*other)[i].metrics.max_abs_u_cmd_V);
    }
  }
  const Scenario& s = scenarios[3];
  auto c = make_controller(s, "rise");
  const SimulationResult r =
      simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation);
  EXPECT_EQ(one[7].variant, 3u);
  EXPECT_EQ(one[7].controller, "rise");
  EXPECT_EQ(one[7].metrics.max_abs_error_m, r.metrics.max_abs_error_m);
  EXPECT_EQ(one[7].metrics.rms_error_m, r.metrics.rms_error_m);
}

// With sensors, runs whose inputs and noise agree share one noise table (each period's noise
// drawn once): every run is simulate()'s bit for bit, with two noise seeds, and with a budget that
// holds the shared inputs but no noise table (the noise then drawn in each run).
TEST(Batch, RunsWithSensorsShareTheirNoiseAndGiveSimulatesNumbers) {
  std::ifstream in(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/robust-case1.toml");
  std::ostringstream os;
  os << in.rdbuf();
  std::vector<Scenario> scenarios;
  for (const auto& v : grid_variants({parse_grid_axis("controllers.srise.kr1=15,25"),
                                      parse_grid_axis("sensors.seed=1,2"),
                                      parse_grid_axis("simulation.horizon_s=2.0")})) {
    scenarios.push_back(parse_scenario(os.str(), "robust.toml", v));
  }
  ASSERT_FALSE(scenarios[0].simulation.sensors.ideal());
  const std::vector<std::string> ctrls{"srise", "pid"};
  const auto shared = run_batch(scenarios, ctrls, 2);
  const std::size_t inputs_only = precomputed_inputs_bytes(
      scenarios[0].disturbance, scenarios[0].simulation, run_substeps(scenarios[0]));
  const auto drawn = run_batch(scenarios, ctrls, 2, inputs_only);
  ASSERT_EQ(shared.size(), 8u);
  for (std::size_t i = 0; i < shared.size(); ++i) {
    const Scenario& s = scenarios[shared[i].variant];
    auto c = make_controller(s, shared[i].controller);
    SimulationConfig cfg = s.simulation;
    cfg.record = false;
    const SimulationResult r =
        simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
    for (const auto* run : {&shared[i], &drawn[i]}) {
      EXPECT_TRUE(run->completed) << i;
      EXPECT_EQ(run->metrics.max_abs_error_m, r.metrics.max_abs_error_m) << i;
      EXPECT_EQ(run->metrics.rms_error_m, r.metrics.rms_error_m) << i;
      EXPECT_EQ(run->metrics.u_cmd_variation_V_per_s, r.metrics.u_cmd_variation_V_per_s) << i;
    }
  }
  // The two seeds draw different noise.
  EXPECT_NE(shared[0].metrics.rms_error_m, shared[2].metrics.rms_error_m);
}

// A stop request (interrupt.hpp: the Python module's Ctrl-C) ends a run at its next check as
// failed, skips batch jobs not started, and leaves later runs untouched once cleared.
TEST(StopRequest, EndsARunAndSkipsBatchJobsThenClears) {
  const Scenario s = parse_scenario(case1_text(), "case1", {{"simulation.horizon_s", "1.0"}});
  const auto run = [&] {
    const auto c = make_controller(s, "srise");
    return simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance,
                    s.simulation);
  };
  const SimulationResult before = run();
  ASSERT_TRUE(before.completed);
  request_stop();
  EXPECT_TRUE(stop_requested());
  const SimulationResult stopped = run();
  EXPECT_FALSE(stopped.completed);
  EXPECT_NE(stopped.failure.find("interrupted"), std::string::npos) << stopped.failure;
  EXPECT_EQ(stopped.metrics.periods, 0);
  const std::vector<BatchRun> skipped = run_batch({s, s}, {"srise", "pid"}, 2);
  ASSERT_EQ(skipped.size(), 4u);
  for (const BatchRun& b : skipped) {
    EXPECT_FALSE(b.completed);
    EXPECT_EQ(b.failure, kInterruptedFailure);
  }
  EXPECT_EQ(skipped[1].controller, "pid");  // still in (scenario, controller) order
  clear_stop_request();
  const SimulationResult after = run();
  ASSERT_TRUE(after.completed);
  EXPECT_EQ(after.series.columns, before.series.columns);  // bitwise the same run
}

// An exception in a job reaches the caller (never std::terminate), after every thread is done.
TEST(ParallelForEachIndex, AnExceptionInAJobIsRethrownHere) {
  std::vector<int> done(100, 0);
  EXPECT_THROW(parallel_for_each_index(done.size(), 2,
                                       [&](std::size_t i) {
                                         if (i == 3) throw std::runtime_error("job 3");
                                         done[i] = 1;
                                       }),
               std::runtime_error);
  EXPECT_EQ(done[3], 0);
}

TEST(Grid, KeyGivenTwiceAndTooLargeGridsAreRefused) {
  EXPECT_THROW(check_grid({parse_grid_axis("plant.mass_kg=1,2"), parse_grid_axis("a=1"),
                           parse_grid_axis("plant.mass_kg=3")}),
               std::invalid_argument);
  EXPECT_THROW(check_grid({parse_grid_axis("a=0:1:10000"), parse_grid_axis("b=0:1:10000")}),
               std::invalid_argument);  // 1e8 > the 1e7 limit, refused before anything is built
  EXPECT_NO_THROW(check_grid({parse_grid_axis("a=0:1:1000"), parse_grid_axis("b=0:1:1000")}));
  // An axis with no values (Python's {"plant.mass_kg": []} segfaulted the batch).
  try {
    check_grid({parse_grid_axis("a=1"), GridAxis{"plant.mass_kg", {}}});
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "grid key 'plant.mass_kg' has no values: give one or more");
  }
}

// A controller the recorder cannot hold: simulate throws inside the batch's worker thread.
TEST(Batch, AnExceptionInAWorkerIsRecordedAsThatRunsFailure) {
  const test::ScopedController registered(
      "too_many_internals", "a controller simulate refuses (batch test)",
      [] { return std::make_unique<test::NamedInternals<20>>(test::too_many_internals()); });
  const Scenario s = parse_scenario(case1_text() + "\n[controllers.too_many_internals]\n", "case1",
                                    {{"simulation.horizon_s", "0.5"}});
  const std::vector<BatchRun> runs = run_batch({s}, {"pid", "too_many_internals"}, 2);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_TRUE(runs[0].completed);  // the other run is unaffected
  EXPECT_FALSE(runs[1].completed);
  EXPECT_NE(runs[1].failure.find("more internal signals"), std::string::npos) << runs[1].failure;
}

// Progress reaches the total once every run is done, from whatever thread, and results do not
// depend on it.
TEST(Progress, BatchAndMonteCarloReportEveryRunAndTheTotal) {
  std::vector<Scenario> scenarios;
  for (const auto& v : grid_variants({parse_grid_axis("plant.mass_kg=20:40:3"),
                                      parse_grid_axis("simulation.horizon_s=0.5")})) {
    scenarios.push_back(parse_scenario(case1_text(), "x.toml", v));
  }
  std::mutex m;
  std::size_t calls = 0, most = 0, total_seen = 0;
  const ProgressFn count = [&](std::size_t done, std::size_t total) {
    const std::lock_guard<std::mutex> lock(m);
    ++calls;
    most = std::max(most, done);
    total_seen = total;
  };
  const auto with = run_batch(scenarios, {"srise", "pid"}, 2, kPrecomputeBudgetBytes, count);
  EXPECT_EQ(calls, 6u);
  EXPECT_EQ(most, 6u);
  EXPECT_EQ(total_seen, 6u);
  const auto without = run_batch(scenarios, {"srise", "pid"}, 2);
  for (std::size_t i = 0; i < with.size(); ++i) {
    EXPECT_EQ(with[i].metrics.max_abs_error_m, without[i].metrics.max_abs_error_m);
  }
  std::ifstream in(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/robust-case1.toml");
  std::ostringstream text;
  text << in.rdbuf();
  const Scenario robust =
      parse_scenario(text.str(), "robust-case1.toml", {{"simulation.horizon_s", "0.5"}});
  MonteCarloSettings mc;
  mc.samples = 9;
  mc.threads = 2;
  mc.controllers = {"pid", "srise"};
  calls = most = 0;
  mc.progress = count;
  (void)run_montecarlo(robust, mc);
  EXPECT_EQ(calls, 2u);  // one call per group of samples run together (8 + 1), with their runs
  EXPECT_EQ(most, 18u);
  EXPECT_EQ(total_seen, 18u);
}
