// A controller defined in this file and registered with one line runs through run, batch,
// montecarlo and tune with no other edit anywhere: the registry is the only list.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;
using hyservo::test::scenario_text;

namespace {

// P control of the position with the design model's velocity feedforward: u = θ2n ẋ1d + kp e.
class TestPController final : public Controller {
 public:
  TestPController(const Theta& nominal, double kp) : nominal_(nominal), kp_(kp) {}
  const char* name() const noexcept override { return "test_p"; }
  void reset() noexcept override { last_error_ = 0.0; }
  double step(const Measurement& y, const ReferenceSample& r) noexcept override {
    last_error_ = r.x_m - y.x1_m;
    return nominal_.theta2 * r.v_m_per_s + kp_ * last_error_;
  }
  std::span<const char* const> internal_names() const noexcept override { return kNames; }
  double internal(std::size_t) const noexcept override { return last_error_; }

 private:
  static constexpr std::array<const char*, 1> kNames{"test_p_error_m"};
  Theta nominal_;
  double kp_;
  double last_error_ = 0.0;
};

ControllerSpec test_p_spec() {
  ControllerSpec spec;
  spec.name = std::string("test_p");
  spec.label = std::string("test P");
  spec.description = std::string("P control with velocity feedforward (registration test)");
  spec.fields = {{"kp", "V/m", Range::positive(), 100.0, "proportional gain", TuneScale::log}};
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<TestPController>(c.nominal, v[0]);
  };
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(test_p_spec);

namespace {

// A plant model of four states registered the same way: the linear plant (3) whose valve flow
// follows the command through a first-order lag, Q = k_g s, τ ṡ = u − s. As τ → 0 it is the
// linear plant; its fastest mode is max(ω_h, 1/τ).
class LagValvePlant {
 public:
  static constexpr std::size_t kStates = 4;
  static constexpr const char* kModelName = "test_lag";
  using State = std::array<double, 4>;
  LagValvePlant(const PlantParameters& p, double tau_s) : linear_(p), tau_s_(tau_s) {}
  const PlantParameters& parameters() const noexcept { return linear_.parameters(); }
  State derivative(const State& x, double u, double f, double t) const noexcept {
    // The linear plant driven by the spool's s instead of u.
    const LinearValvePlant::State d =
        linear_.derivative(LinearValvePlant::State{x[0], x[1], x[2]}, x[3], f, t);
    return {d[0], d[1], d[2], (u - x[3]) / tau_s_};
  }
  PlantOutputs outputs(const State& x) const noexcept { return {PlantState{x[0], x[1], x[2]}}; }
  double acceleration(const State& x, double f) const noexcept {
    return load_acceleration(parameters(), PlantState{x[0], x[1], x[2]}, f);
  }
  static State state_from(const PlantState& s) noexcept {
    return {s.y_m, s.v_m_per_s, s.pL_Pa, 0.0};
  }
  double fastest_mode_rad_per_s() const noexcept {
    return std::max(linear_.fastest_mode_rad_per_s(), 1.0 / tau_s_);
  }

 private:
  LinearValvePlant linear_;
  double tau_s_;
};
static_assert(PlantConcept<LagValvePlant>);

PlantSpec test_lag_spec() {
  PlantSpec spec;
  spec.name = std::string("test_lag");
  spec.description = std::string("linear plant with a first-order valve lag (registration test)");
  spec.fields = {{"valve_time_constant_s", "s", Range::positive(), 1e-3,
                  "tau, time constant of the valve's first-order lag"}};
  spec.make = [](const PlantParameters& p, GainValues v) -> PlantModel {
    return LagValvePlant(p, v[0]);
  };
  return spec;
}

}  // namespace

HYSERVO_REGISTER_PLANT(test_lag_spec);

namespace {

// The robust Case 1 (it has an [uncertainty] box), 2 s, with the test controller added.
std::string scenario_with_test_p() {
  return scenario_text("robust-case1") + "\n[controllers.test_p]\nkp = 150.0\n";
}

Scenario short_scenario() {
  return parse_scenario(scenario_with_test_p(), "robust-case1+test_p",
                        {{"simulation.horizon_s", "2.0"}});
}

}  // namespace

TEST(Registration, OneLineMakesTheControllerKnown) {
  EXPECT_NE(Registry::instance().controller("test_p"), nullptr);
  const auto names = known_controllers();
  EXPECT_NE(std::find(names.begin(), names.end(), "test_p"), names.end());
  bool listed = false;
  for (const auto& c : controllers_json()) listed = listed || c.at("name") == "test_p";
  EXPECT_TRUE(listed);
  // Registering the same name twice is refused.
  EXPECT_THROW(Registry::instance().add_controller(test_p_spec()), std::invalid_argument);
}

TEST(Registration, RunsThroughRunWithItsOwnColumnsAndGains) {
  const Scenario s = short_scenario();
  ASSERT_NE(s.find_controller("test_p"), nullptr);
  EXPECT_DOUBLE_EQ(gain_as_written(s, "test_p", "kp"), 150.0);
  // Through run_scenario (what `hyservo run` calls): its CSV with its internal, its gains and
  // label in summary.json.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hyservo-test-p-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  RunSettings settings;
  settings.controllers = {"test_p"};
  settings.record_every = 100;
  const ScenarioRun run = run_scenario(s, settings, dir);
  ASSERT_EQ(run.results.size(), 1u);
  const SimulationResult& r = run.results[0];
  EXPECT_TRUE(r.completed) << r.failure;
  EXPECT_LT(r.metrics.max_abs_error_m, 5e-3);  // it tracks: under 5 mm on a 20 mm sine
  std::ifstream csv(dir / "test_p.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",test_p_error_m"), std::string::npos) << header;
  std::ifstream summary_file(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(summary_file);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(j.at("controllers").at("test_p").at("gains").at("kp"), 150.0);
  EXPECT_EQ(j.at("schema").at("controllers").at("test_p").at("label"), "test P");
  // A gain out of its declared range is rejected with the key, value and range.
  try {
    (void)parse_scenario(scenario_with_test_p(), "f", {{"controllers.test_p.kp", "-1.0"}});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(
        std::string(e.what()).find("controllers.test_p.kp = -1: out of range, expected > 0 V/m"),
        std::string::npos)
        << e.what();
  }
}

TEST(Registration, RunsThroughBatch) {
  const std::string text = scenario_with_test_p();
  std::vector<Scenario> variants;
  for (const char* kp : {"100.0", "200.0"}) {
    variants.push_back(parse_scenario(
        text, "b", {{"simulation.horizon_s", "2.0"}, {"controllers.test_p.kp", kp}}));
  }
  const auto runs = run_batch(variants, {"test_p", "srise"}, 2);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].controller, "test_p");
  EXPECT_TRUE(runs[0].completed && runs[2].completed);
  // Each batch run is the run of its variant, bit for bit, and the gain reached the controller.
  for (std::size_t v = 0; v < 2; ++v) {
    const auto c = make_controller(variants[v], "test_p");
    SimulationConfig cfg = variants[v].simulation;
    cfg.record = false;
    const SimulationResult r = simulate(make_plant(variants[v]), variants[v].nominal_parameters, *c,
                                        variants[v].trajectory, variants[v].disturbance, cfg);
    EXPECT_EQ(runs[2 * v].metrics.max_abs_error_m, r.metrics.max_abs_error_m);
    EXPECT_EQ(runs[2 * v].metrics.rms_error_m, r.metrics.rms_error_m);
  }
  EXPECT_NE(runs[0].metrics.rms_error_m, runs[2].metrics.rms_error_m);
}

TEST(Registration, RunsThroughMonteCarlo) {
  const Scenario s = short_scenario();
  MonteCarloSettings settings;
  settings.samples = 6;
  settings.controllers = {"test_p"};
  settings.threads = 2;
  const MonteCarloRows rows = run_montecarlo(s, settings);
  ASSERT_EQ(rows.runs.size(), 6u);
  const auto summary = summarize(rows);
  ASSERT_EQ(summary.size(), 1u);
  EXPECT_EQ(summary[0].controller, "test_p");
  EXPECT_EQ(summary[0].completed, 6u);
}

TEST(Registration, RunsThroughTune) {
  const Scenario s = short_scenario();
  TuneSettings settings;
  settings.controller = "test_p";
  settings.max_evaluations = 12;
  settings.threads = 2;
  const TuneResult r = tune(s, settings);
  ASSERT_EQ(r.before.names, std::vector<std::string>{"kp"});
  EXPECT_TRUE(r.found_feasible);
  EXPECT_LE(r.after_evaluation.objective_mm, r.before_evaluation.objective_mm);
}

// The four-state plant from scenario text: its own key in [plant], its own substep rule, and the
// lag's effect vanishing as τ → 0 (the result approaches the linear plant's).
TEST(Registration, AFourStatePlantRunsFromAScenario) {
  const std::string base = scenario_text("consistent-case1");
  auto with_lag = [&](const char* tau) {
    std::string t = base;
    const std::string from = "model = \"linear\"";
    t.replace(t.find(from), from.size(),
              std::string("model = \"test_lag\"\nvalve_time_constant_s = ") + tau);
    return parse_scenario(t, "lag", {{"simulation.horizon_s", "11.0"}});
  };
  const Scenario lin = parse_scenario(base, "lin", {{"simulation.horizon_s", "11.0"}});
  auto run = [](const Scenario& s) {
    const auto c = make_controller(s, "pid");
    SimulationConfig cfg = s.simulation;
    cfg.record = false;
    return simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  };
  const SimulationResult r0 = run(lin);
  double previous = 1.0;
  for (const char* tau : {"1e-3", "1e-4", "1e-5"}) {
    const Scenario s = with_lag(tau);
    EXPECT_EQ(s.plant_fields, std::vector<double>{std::stod(tau)});
    EXPECT_EQ(make_plant(s).state_size(), 4u);
    const SimulationResult r = run(s);
    ASSERT_TRUE(r.completed) << r.failure;
    EXPECT_EQ(r.plant_model, "test_lag");
    // 1/τ = 1e5 rad/s needs ceil(2e-4 · 1e5 / 0.05) = 400 substeps.
    if (std::string(tau) == "1e-5") {
      EXPECT_EQ(r.substeps, 400);
    }
    const double gap = std::fabs(r.metrics.max_abs_error_m - r0.metrics.max_abs_error_m);
    EXPECT_LT(gap, previous) << "tau = " << tau;  // shrinks with τ
    previous = gap;
  }
  EXPECT_LT(previous, 1e-3 * r0.metrics.max_abs_error_m);
  // Its key is checked like any other.
  try {
    (void)with_lag("-1.0");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("plant.valve_time_constant_s = -1: out of range"),
              std::string::npos)
        << e.what();
  }
  // The theory checks, which need the state (y, y', P_L), say so instead of guessing.
  EXPECT_THROW((void)check_theory(with_lag("1e-4"), false), std::invalid_argument);
}
