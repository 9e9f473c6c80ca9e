// The plant's initial state ([simulation.initial]), the recovery metric, and the shipped
// saturation scenarios (docs/saturation.md): what they saturate and which claims they judge.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

Scenario shipped(const std::string& name) {
  return load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + name + ".toml");
}

// consistent-case1.toml with the first `from` replaced by `to`.
std::string test_scenario_with(const std::string& from, const std::string& to) {
  std::string text = test::scenario_text("consistent-case1");
  const auto at = text.find("\n" + from + "\n");
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at + 1, from.size(), to);
}

SimulationResult run(const Scenario& s, const std::string& controller, SimulationConfig cfg) {
  auto c = make_controller(s, controller);
  return simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
}

}  // namespace

// [simulation.initial]: a plant that starts 5 mm off the reference; the PID brings the error
// into the band, and last_outside_band_s says when it did for good.
TEST(Saturation, InitialPositionErrorAndRecoveryTime) {
  const Scenario s =
      parse_scenario(test_scenario_with("[simulation]",
                                        "[simulation.initial]\nposition_m = 0.005\n\n[simulation]"),
                     "initial");
  EXPECT_EQ(s.simulation.initial.y_m, 0.005);
  const SimulationResult r = run(s, "pid", s.simulation);
  const auto& t = r.series.signal("time_s");
  const auto& z = r.series.signal("z1_m");
  EXPECT_DOUBLE_EQ(z.front(), 0.005);
  ASSERT_TRUE(r.metrics.last_outside_band_s);
  const double settled = *r.metrics.last_outside_band_s;
  EXPECT_GT(settled, 0.0);
  EXPECT_LT(settled, 1.0);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] > settled && t[k] < 10.0) {
      ASSERT_LE(std::fabs(z[k]), 1e-4) << "t = " << t[k];
    }
  }
  EXPECT_THROW(parse_scenario(test_scenario_with("[simulation]",
                                                 "[simulation.initial]\nload_pressure_Pa = 3e7\n\n"
                                                 "[simulation]"),
                              "bad"),
               ScenarioError);
}

// The shipped saturation scenarios do what docs/saturation.md says: SRISE's bound (13) holds and
// its command stays inside u_sat, every controller that does not bound its command by design
// goes beyond it, and every run completes.
TEST(Saturation, ScenariosSaturateEveryDesignButSrise) {
  for (const char* name : {"saturation-initial-error", "saturation-low-usat"}) {
    const Scenario s = shipped(name);
    EXPECT_FALSE(s.reproduces_paper) << name;
    const FeedforwardBound b =
        feedforward_bound(nominal_theta(s), s.trajectory, s.simulation.horizon_s,
                          s.simulation.period_s, srise_gains(s)->gamma1);
    EXPECT_LE(b.u_bar_V, s.simulation.u_sat_V) << name;
    SimulationConfig cfg = s.simulation;
    cfg.record = false;
    for (const std::string& c : s.controllers) {
      const SimulationResult r = run(s, c, cfg);
      EXPECT_TRUE(r.completed) << name << " " << c << ": " << r.failure;
      if (c == "srise") {
        EXPECT_LE(r.metrics.max_abs_u_cmd_V, s.simulation.u_sat_V) << name;
      } else {
        EXPECT_GT(r.metrics.max_abs_u_cmd_V, s.simulation.u_sat_V) << name << " " << c;
      }
    }
  }
}

// judged_claims: the saturation scenarios judge the paper's claims 1 and 2, and only those; an
// unknown claim id is bad input with the key named.
TEST(Saturation, ScenariosJudgeClaimsOneAndTwo) {
  const Scenario s = shipped("saturation-initial-error");
  EXPECT_EQ(s.judged_claims, (std::vector<std::string>{"1", "2"}));
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hyservo-claims-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  RunSettings settings;
  settings.series = false;
  const ScenarioRun r = run_scenario(s, settings, dir);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(r.claims.size(), 2u);
  EXPECT_EQ(r.claims[0].id, "1");
  EXPECT_EQ(r.claims[1].id, "2");
  EXPECT_EQ(r.claims[0].verdict, Verdict::holds);  // SRISE stays inside u_sat
  try {
    parse_scenario(test_scenario_with("[plant]", "judged_claims = [\"7\"]\n\n[plant]"), "bad");
    ADD_FAILURE() << "judged_claims = [\"7\"] accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("judged_claims"), std::string::npos) << e.what();
  }
}
