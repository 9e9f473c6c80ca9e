#include <gtest/gtest.h>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/claims.hpp"

using namespace hyservo;

namespace {

Scenario consistent() {
  return load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
}

SimulationResult run_with(const char* name, double max_e, double rms_e, double before_e,
                          double dist_e, double final_e, double max_u, double sat_before,
                          double sat_during) {
  SimulationResult r;
  r.controller = name;
  Metrics& m = r.metrics;
  m.max_abs_error_m = max_e;
  m.rms_error_m = rms_e;
  m.max_abs_error_before_disturbance_m = before_e;
  m.max_abs_error_disturbance_m = dist_e;
  m.max_abs_error_final_m = final_e;
  m.max_abs_u_cmd_V = max_u;
  m.saturated_fraction_before_disturbance = sat_before;
  m.saturated_fraction_disturbance = sat_during;
  if (sat_before > 0 || sat_during > 0) m.first_saturation_s = sat_before > 0 ? 1.0 : 12.1;
  return r;
}

Verdict verdict_of(const std::vector<ClaimVerdict>& v, const std::string& id) {
  for (const auto& c : v) {
    if (c.id == id) return c.verdict;
  }
  ADD_FAILURE() << "no claim " << id;
  return Verdict::not_evaluated;
}

}  // namespace

// The paper's description, as numbers: every claim holds.
TEST(Claims, ThePapersStoryPassesEveryRunCriterion) {
  const Scenario s = consistent();
  const std::vector<SimulationResult> runs = {
      run_with("srise", 1e-5, 2e-6, 1e-5, 1.5e-5, 1e-7, 0.75, 0.0, 0.0),
      run_with("rise", 1e-4, 3e-5, 2e-5, 1e-4, 1e-6, 3.0, 0.0, 0.2)};
  const auto v = evaluate_claims(s, runs, std::nullopt);
  ASSERT_EQ(v.size(), 6u);
  for (const char* id : {"1", "2", "3", "4", "5a"})
    EXPECT_EQ(verdict_of(v, id), Verdict::holds) << id;
  EXPECT_EQ(verdict_of(v, "5b"), Verdict::not_evaluated);
}

TEST(Claims, EachCriterionCanFail) {
  const Scenario s = consistent();
  // SRISE above u_sat; RISE saturated before the window; errors alike; SRISE error reacting.
  const std::vector<SimulationResult> runs = {
      run_with("srise", 1e-3, 2e-4, 1e-6, 1e-3, 5e-4, 0.9, 0.0, 0.0),
      run_with("rise", 1e-3, 2e-4, 1e-6, 1e-3, 1e-5, 3.0, 0.1, 0.5)};
  const auto v = evaluate_claims(s, runs, std::nullopt);
  for (const char* id : {"1", "2", "3", "4", "5a"})
    EXPECT_EQ(verdict_of(v, id), Verdict::fails) << id;
  EXPECT_NE(v[0].evidence.find("0.9 V"), std::string::npos) << v[0].evidence;
}

TEST(Claims, MissingRunsAreNotEvaluated) {
  const std::vector<SimulationResult> runs = {
      run_with("srise", 1e-5, 2e-6, 1e-5, 1.5e-5, 1e-7, 0.75, 0.0, 0.0)};
  const auto v = evaluate_claims(consistent(), runs, std::nullopt);
  EXPECT_EQ(verdict_of(v, "1"), Verdict::holds);
  for (const char* id : {"2", "3", "4", "5a"}) {
    EXPECT_EQ(verdict_of(v, id), Verdict::not_evaluated) << id;
  }
}

TEST(Claims, TheoremConditionsFromTheCheck) {
  const Scenario s = consistent();
  const TheoryReport t = check_theory(s, false);
  const auto v = evaluate_claims(s, {}, t);
  EXPECT_EQ(verdict_of(v, "5b"), Verdict::fails);
}

// A run shorter than the final window and ending before the disturbance window: those metrics
// are empty (not a number that means something else) and the claims on them not applicable.
TEST(Claims, MetricsAndClaimsThatDoNotApplySaySo) {
  const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml",
                    {{"simulation.horizon_s", "2"}});
  const PlantModel plant = make_plant(s);
  std::vector<SimulationResult> runs;
  for (const char* name : {"srise", "rise"}) {
    auto c = make_controller(s, name);
    runs.push_back(
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation));
    const Metrics& m = runs.back().metrics;
    EXPECT_FALSE(m.max_abs_error_final_m) << name;        // the 5 s final window > the 2 s run
    EXPECT_FALSE(m.max_abs_error_disturbance_m) << name;  // the window starts at 10 s
    EXPECT_FALSE(m.saturated_fraction_disturbance) << name;
    ASSERT_TRUE(m.max_abs_error_before_disturbance_m) << name;
    EXPECT_EQ(*m.max_abs_error_before_disturbance_m, m.max_abs_error_m) << name;
  }
  const auto v = evaluate_claims(s, runs, std::nullopt);
  for (const char* id : {"2", "4", "5a"}) {
    EXPECT_EQ(verdict_of(v, id), Verdict::not_evaluated) << id;
    for (const auto& c : v) {
      if (c.id == id) {
        EXPECT_NE(c.evidence.find("not applicable"), std::string::npos) << c.evidence;
      }
    }
  }
}
