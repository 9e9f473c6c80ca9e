// Step-response metrics (detail/step_response.hpp) against the closed form of a second-order
// step, and in runs: present for step references, empty for the others.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include "hyservo/engine/detail/step_response.hpp"
#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

constexpr double kZeta = 0.5, kOmegaN = 10.0;  // rad/s

// The unit step response of ω_n² / (s² + 2ζω_n s + ω_n²).
double second_order(double t) {
  const double wd = kOmegaN * std::sqrt(1.0 - kZeta * kZeta);
  return 1.0 - std::exp(-kZeta * kOmegaN * t) *
                   (std::cos(wd * t) + kZeta / std::sqrt(1.0 - kZeta * kZeta) * std::sin(wd * t));
}

// The first t in [a, b] where f changes sign (f(a) and f(b) of opposite signs), by bisection.
double root(const std::function<double(double)>& f, double a, double b) {
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    ((f(a) < 0) == (f(m) < 0) ? a : b) = m;
  }
  return 0.5 * (a + b);
}

}  // namespace

TEST(StepResponse, MatchesTheSecondOrderClosedForm) {
  const double T = 1e-3;
  detail::StepResponseAccumulator acc(detail::StepSpec{0.0, 6.0, 0.0, 1.0});
  for (long k = 0; k <= 6000; ++k) acc.add(k * T, second_order(k * T));
  Metrics m;
  acc.finish(m);
  const double overshoot = 100.0 * std::exp(-M_PI * kZeta / std::sqrt(1.0 - kZeta * kZeta));
  ASSERT_TRUE(m.step_overshoot_percent);
  EXPECT_NEAR(*m.step_overshoot_percent, overshoot, 1e-3 * overshoot);
  // Exact times from the closed form: rise 10 % → 90 % (both before the first peak at
  // π / ω_d), settling the last crossing of the 2 % band's edge.
  const double t_peak = M_PI / (kOmegaN * std::sqrt(1.0 - kZeta * kZeta));
  const double rise = root([](double t) { return second_order(t) - 0.9; }, 0.0, t_peak) -
                      root([](double t) { return second_order(t) - 0.1; }, 0.0, t_peak);
  ASSERT_TRUE(m.step_rise_time_s);
  EXPECT_NEAR(*m.step_rise_time_s, rise, T);
  double settling = 0.0;  // the latest t where |y − 1| = 0.02, scanned then refined
  for (double t = 0.0; t < 6.0; t += 1e-4) {
    if (std::fabs(second_order(t) - 1.0) >= 0.02) settling = t;
  }
  settling = root([](double t) { return std::fabs(second_order(t) - 1.0) - 0.02; }, settling,
                  settling + 1e-4);
  ASSERT_TRUE(m.step_settling_time_s);
  EXPECT_NEAR(*m.step_settling_time_s, settling, T);
  EXPECT_NEAR(*m.step_peak_time_s, t_peak, T);
  EXPECT_NEAR(*m.step_peak_m, 1.0 + overshoot / 100.0, 1e-6);
  EXPECT_EQ(*m.step_undershoot_percent, 0.0);
  EXPECT_NEAR(*m.step_steady_state_error_m, 0.0, 1e-12);
}

TEST(StepResponse, ADownwardStepAndAResponseThatNeverSettles) {
  detail::StepResponseAccumulator down(detail::StepSpec{1.0, 7.0, 2.0, 1.0});
  for (long k = 0; k <= 7000; ++k) {
    const double t = k * 1e-3;
    down.add(t, t < 1.0 ? 2.0 : 2.0 - second_order(t - 1.0));
  }
  Metrics m;
  down.finish(m);
  EXPECT_NEAR(*m.step_overshoot_percent,
              100.0 * std::exp(-M_PI * kZeta / std::sqrt(1.0 - kZeta * kZeta)), 0.02);
  EXPECT_NEAR(*m.step_peak_time_s, M_PI / (kOmegaN * std::sqrt(1.0 - kZeta * kZeta)), 1e-3);
  // Oscillating ±5 % about the final value, outside the band at the end: rises, never settles.
  detail::StepResponseAccumulator ringing(detail::StepSpec{0.0, 5.0, 0.0, 1.0});
  for (long k = 0; k <= 5000; ++k)
    ringing.add(k * 1e-3, 1.0 + 0.05 * std::cos(2.0 * M_PI * k * 1e-3));
  Metrics r;
  ringing.finish(r);
  EXPECT_FALSE(r.step_settling_time_s);
  EXPECT_TRUE(r.step_rise_time_s);
}

TEST(StepResponse, RunsOfAStepReportThemAndOtherReferencesDoNot) {
  const std::string text = test::scenario_text("consistent-case1");
  auto metrics = [&](const std::vector<ScenarioOverride>& o) {
    const Scenario s = parse_scenario(text, "case1", o);
    const PlantModel plant = make_plant(s);
    auto c = make_controller(s, "pid");
    return simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation)
        .metrics;
  };
  const Metrics step =
      metrics({{"simulation.horizon_s", "1"},
               {"trajectory", "{type = \"step\", final_m = 0.005, transition_s = 0.05}"}});
  ASSERT_TRUE(step.step_rise_time_s && step.step_settling_time_s && step.step_overshoot_percent);
  EXPECT_GT(*step.step_rise_time_s, 0.0);
  EXPECT_LT(*step.step_settling_time_s, 0.2);
  EXPECT_NEAR(*step.step_steady_state_error_m, 0.0, 1e-6);
  const Metrics sine = metrics({{"simulation.horizon_s", "1"}});
  EXPECT_FALSE(sine.step_rise_time_s || sine.step_overshoot_percent || sine.step_peak_m);
  // The metrics table (and so summary.json, the batch CSV, samples.csv) carries them by name.
  ASSERT_NE(find_metric("step_overshoot_percent"), nullptr);
  EXPECT_EQ(metric_value(step, *find_metric("step_overshoot_percent")),
            step.step_overshoot_percent);
}
