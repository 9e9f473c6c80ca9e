// The constrained gain tuner: gains by name, the tuned file, and the search itself.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <sstream>

#include "hyservo/hyservo.hpp"
#include "hyservo/studies/tune.hpp"
#include "hyservo/theory/theory.hpp"
#include "scenario_files.hpp"
#include "test_controllers.hpp"

using namespace hyservo;

namespace {

using test::scenario_text;

Scenario short_case1(double horizon_s = 2.0) {
  return parse_scenario(scenario_text("consistent-case1"), "consistent-case1.toml",
                        {{"simulation.horizon_s", std::to_string(horizon_s)}});
}

}  // namespace

TEST(Tune, GainsAreReadAndWrittenAsInTheFile) {
  const Scenario s = short_case1();
  const GainSet g = tunable_gains(s, "srise");
  ASSERT_EQ(g.names.size(), 7u);
  EXPECT_EQ(g.names[3], "kr1");
  EXPECT_DOUBLE_EQ(g.values[3], 20.0);  // as written, not as run (scaled by the volt-gain factor)
  EXPECT_DOUBLE_EQ(srise_gains(s)->kr1, 20.0 * s.volt_gain_scale);
  GainSet h = g;
  h.values[3] = 40.0;
  const Scenario t = with_gains(s, "srise", h);
  EXPECT_DOUBLE_EQ(srise_gains(t)->kr1, 40.0 * s.volt_gain_scale);
  EXPECT_EQ(tunable_gains(s, "pid").names,
            (std::vector<std::string>{"kp", "ki", "tracking_time_s"}));
  EXPECT_THROW(tunable_gains(parse_scenario(scenario_text("paper-case1"), "p"), "pid"),
               ScenarioError);
}

TEST(Tune, TunedFileKeepsCommentsAndReadsBackExactly) {
  const std::string text = scenario_text("consistent-case1");
  const Scenario s = parse_scenario(text, "c1");
  GainSet g = tunable_gains(s, "rise");
  g.values = {60.5, 110.25, 40.125, 21.0, 0.0625};
  const std::string out = tuned_scenario_text(text, "c1", s, "rise", g, "two\nlines");
  EXPECT_EQ(out.rfind("# two\n# lines\n", 0), 0u);
  EXPECT_NE(out.find("name = \"consistent-case1-tuned\""), std::string::npos);
  // Tuning a tuned scenario keeps one suffix.
  EXPECT_EQ(tuned_scenario_name("consistent-case1-tuned"), "consistent-case1-tuned");
  EXPECT_EQ(tuned_scenario_name("tuned"), "tuned-tuned");
  EXPECT_NE(out.find("k2 = 110.25"), std::string::npos);
  // The comment of rise.kr1 kept, and saying what the value was.
  EXPECT_NE(out.find("# tuned, was 20.0; [V/(m/s^2)]"), std::string::npos);
  const Scenario back = parse_scenario(out, "tuned");
  EXPECT_EQ(tunable_gains(back, "rise").values, g.values);
  EXPECT_EQ(srise_gains(back)->k2, srise_gains(s)->k2);  // other controllers untouched
  // A key the file lacks is added to its table.
  Scenario p = s;
  set_gain_as_written(p, "pid", "kd", 1.0);
  GainSet pg = tunable_gains(p, "pid");
  const std::string with_kd = tuned_scenario_text(text, "c1", p, "pid", pg, "x");
  EXPECT_DOUBLE_EQ(gain_as_written(parse_scenario(with_kd, "t"), "pid", "kd"), 1.0);
}

// The search improves the objective of the scenario's gains and every constraint holds at the
// result; it is deterministic.
TEST(Tune, ImprovesTheObjectiveWithinTheConstraints) {
  const Scenario s = short_case1(4.0);
  TuneSettings t;
  t.controller = "pid";
  t.max_evaluations = 60;
  const TuneResult a = tune(s, t);
  ASSERT_TRUE(a.found_feasible);
  EXPECT_LE(a.evaluations, 60);
  EXPECT_LT(a.after_evaluation.objective_mm, 0.5 * a.before_evaluation.objective_mm);
  EXPECT_LE(a.after_evaluation.max_abs_u_cmd_V, s.simulation.u_sat_V);
  EXPECT_LE(a.after_evaluation.max_u_cmd_variation_V_per_s, t.max_variation_V_per_s);
  // Judged again from scratch, the reported point gives the reported numbers.
  const TuneEvaluation again = evaluate_gains(s, t, a.after);
  EXPECT_EQ(again.objective_mm, a.after_evaluation.objective_mm);
  const TuneResult b = tune(s, t);
  EXPECT_EQ(a.after.values, b.after.values);

  // A chattering bound below what any tracking command needs leaves nothing feasible, and the
  // tuner says so rather than returning an infeasible point as tuned.
  t.max_variation_V_per_s = 1e-6;
  t.max_evaluations = 20;
  const TuneResult c = tune(s, t);
  EXPECT_FALSE(c.found_feasible);
  EXPECT_FALSE(c.after_evaluation.no_chattering);
}

// For SRISE, Λ of (20) is a constraint: the evaluation reports λ_min from theory.hpp.
TEST(Tune, SriseEvaluationCarriesLambdaMin) {
  const Scenario s = short_case1();
  TuneSettings t;
  t.controller = "srise";
  const TuneEvaluation e = evaluate_gains(s, t, tunable_gains(s, "srise"));
  ASSERT_TRUE(e.lambda_min);
  EXPECT_DOUBLE_EQ(*e.lambda_min, lambda_20(nominal_theta(s), *srise_gains(s)).lambda_min);
  EXPECT_LT(*e.lambda_min, 0.0);  // the paper's gains: not PD (docs/theory.md)
  EXPECT_FALSE(e.feasible());
  t.require_lambda_pd = false;
  EXPECT_TRUE(evaluate_gains(s, t, tunable_gains(s, "srise")).lambda_ok);
}

// SRISE's bound (13) is what SRISE is: the tuner holds ū <= u_sat as a hard constraint, so a
// start with γ1 = u_sat (ū = u_sat + the feedforward's suprema) is infeasible and the result
// brings γ1 down until the bound holds.
TEST(Tune, SriseKeepsTheBound13WithinUSat) {
  Scenario s = short_case1(2.0);
  set_gain_as_written(s, "srise", "gamma1", s.simulation.u_sat_V);
  TuneSettings t;
  t.controller = "srise";
  t.require_lambda_pd = false;
  t.max_evaluations = 60;
  const TuneEvaluation start = evaluate_gains(s, t, tunable_gains(s, "srise"));
  ASSERT_TRUE(start.command_bound_V);
  EXPECT_GT(*start.command_bound_V, s.simulation.u_sat_V);
  EXPECT_FALSE(start.bound_ok);
  EXPECT_FALSE(start.feasible());
  EXPECT_LE(start.max_abs_u_cmd_V, s.simulation.u_sat_V);  // the runs alone would have passed
  const TuneResult r = tune(s, t);
  ASSERT_TRUE(r.found_feasible) << r.stop_reason;
  ASSERT_TRUE(r.after_evaluation.command_bound_V);
  EXPECT_LE(*r.after_evaluation.command_bound_V, s.simulation.u_sat_V);
  const Scenario tuned = with_gains(s, "srise", r.after);
  const FeedforwardBound b =
      feedforward_bound(nominal_theta(tuned), tuned.trajectory, tuned.simulation.horizon_s,
                        tuned.simulation.period_s, srise_gains(tuned)->gamma1);
  EXPECT_LE(b.u_bar_V, tuned.simulation.u_sat_V);
}

// A start 1 mm off under u_sat = 0.11 V (saturation-low-usat): with |u_cmd| <= u_sat the PID
// can only recover slowly, within the limit; with allow_saturation the tuner may let the valve
// clip, and finds gains whose command goes beyond u_sat with a smaller error, the chattering
// bound kept. SRISE's (13) stays a constraint either way.
TEST(Tune, AllowSaturationDropsOnlyTheLimitConstraint) {
  const Scenario s = parse_scenario(scenario_text("saturation-low-usat"),
                                    "saturation-low-usat.toml", {{"simulation.horizon_s", "2.0"}});
  TuneSettings t;
  t.controller = "pid";
  t.objective = TuneObjective::rms_error;
  t.max_evaluations = 40;
  t.max_variation_V_per_s = 20.0 * s.simulation.u_sat_V;
  const TuneResult within = tune(s, t);
  ASSERT_TRUE(within.found_feasible) << within.stop_reason;
  EXPECT_LE(within.after_evaluation.max_abs_u_cmd_V, s.simulation.u_sat_V);
  t.allow_saturation = true;
  const TuneResult clipped = tune(s, t);
  ASSERT_TRUE(clipped.found_feasible) << clipped.stop_reason;
  EXPECT_GT(clipped.after_evaluation.max_abs_u_cmd_V, s.simulation.u_sat_V);
  EXPECT_LT(clipped.after_evaluation.objective_mm, within.after_evaluation.objective_mm);
  EXPECT_LE(clipped.after_evaluation.max_u_cmd_variation_V_per_s, t.max_variation_V_per_s);
  TuneSettings srise = t;
  srise.controller = "srise";
  srise.require_lambda_pd = false;
  Scenario wide = s;
  set_gain_as_written(wide, "srise", "gamma1", s.simulation.u_sat_V);
  EXPECT_FALSE(evaluate_gains(wide, srise, tunable_gains(wide, "srise")).bound_ok);
}

// Margins of the linearised loop as constraints: the PID tuned without them on robust-case1
// leaves a gain margin under 6 dB; with PM >= 45 deg and GM >= 6 dB the tuned loop keeps both
// (measured again on the tuned gains' closed form), at some cost in error.
TEST(Tune, MarginConstraintsHoldOnTheTunedLoop) {
  const Scenario s = parse_scenario(scenario_text("robust-case1"), "robust-case1.toml");
  TuneSettings t;
  t.controller = "pid";
  t.max_evaluations = 80;
  const TuneResult free = tune(s, t);
  ASSERT_TRUE(free.found_feasible);
  EXPECT_FALSE(free.after_evaluation.gain_margin_dB);  // not measured when not constrained
  const LoopMargins free_margins =
      LinearLoop(with_gains(s, "pid", free.after), "pid", 0.0).margins(0.1, 2250.0);
  EXPECT_LT(free_margins.gain_margin_dB, 6.0);

  t.min_phase_margin_deg = 45.0;
  t.min_gain_margin_dB = 6.0;
  const TuneResult held = tune(s, t);
  ASSERT_TRUE(held.found_feasible);
  ASSERT_TRUE(held.after_evaluation.gain_margin_dB);
  EXPECT_GE(*held.after_evaluation.phase_margin_deg, 45.0);
  EXPECT_GE(*held.after_evaluation.gain_margin_dB, 6.0);
  const LoopMargins m =
      LinearLoop(with_gains(s, "pid", held.after), "pid", 0.0).margins(0.1, 2250.0);
  EXPECT_GE(m.gain_margin_dB, 6.0 - 0.01);
  EXPECT_GE(m.phase_margin_deg, 45.0 - 0.01);
  EXPECT_GE(held.after_evaluation.objective_mm, free.after_evaluation.objective_mm);
}

TEST(Tune, MarginConstraintsNeedALinearisation) {
  const test::ScopedController registered("no_linearisation",
                                          "a controller that offers no linearisation (tune test)",
                                          [] { return std::make_unique<test::NanFrom>(1000000); });
  const Scenario s =
      parse_scenario(scenario_text("consistent-case1") + "\n[controllers.no_linearisation]\n",
                     "case1", {{"simulation.horizon_s", "0.5"}});
  TuneSettings t;
  t.controller = "no_linearisation";
  t.max_evaluations = 2;
  t.min_phase_margin_deg = 30.0;
  try {
    (void)tune(s, t);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'no_linearisation' offers no linearisation"),
              std::string::npos)
        << e.what();
  }
}

// A NaN bound or one no loop can have was taken and met by nothing: "no gains met every
// constraint", exit 1, with no word on why. Refused naming the setting.
TEST(Tune, BoundsNoLoopCanMeetAreRefused) {
  const Scenario s =
      parse_scenario(scenario_text("consistent-case1"), "case1", {{"simulation.horizon_s", "0.5"}});
  auto refusal = [&](auto set) {
    TuneSettings t;
    t.controller = "pid";
    t.max_evaluations = 2;
    set(t);
    try {
      (void)tune(s, t);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(refusal([&](TuneSettings& t) { t.min_phase_margin_deg = nan; }),
            "min_phase_margin_deg = nan: expected -180 to 180 deg");
  EXPECT_EQ(refusal([](TuneSettings& t) { t.min_phase_margin_deg = 1e300; }),
            "min_phase_margin_deg = 1e+300: expected -180 to 180 deg");
  EXPECT_NE(refusal([](TuneSettings& t) {
              t.min_gain_margin_dB = -std::numeric_limits<double>::infinity();
            }).find("min_gain_margin_dB = -inf"),
            std::string::npos);
  EXPECT_NE(refusal([](TuneSettings& t) {
              t.max_peak_sensitivity = 0.5;
            }).find("max_peak_sensitivity = 0.5: expected 1 to 1e6"),
            std::string::npos);
  EXPECT_NE(refusal([](TuneSettings& t) {
              t.max_variation_V_per_s = std::numeric_limits<double>::infinity();
            }).find("max_variation_V_per_s = inf: expected a chattering bound"),
            std::string::npos);
  // The command line puts "hyservo tune: " before a refusal: the library's own says no "tune:".
  EXPECT_EQ(refusal([](TuneSettings& t) { t.max_evaluations = 0; }),
            "max_evaluations = 0: expected at least 1");
  EXPECT_EQ(refusal([](TuneSettings& t) { t.min_phase_margin_deg = 30.0; }), "");
}
