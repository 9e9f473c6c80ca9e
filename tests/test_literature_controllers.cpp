// ADRC and RISE with anti-windup: each one's closed form or invariant, on the design model (7)
// integrated here on its own (design_model_loop.hpp), so that the true θ and the true lumped
// disturbance are known exactly. ARC's: test_arc.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "design_model_loop.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/studies/tune.hpp"
#include "paper_gains.hpp"
#include "scenario_files.hpp"

using namespace hyservo;
using namespace hyservo::test;

// The observer's map over one period is exact for inputs held over it: a fine RK4 of the
// continuous observer gives the same state, at small and at large ω_o T.
TEST(Adrc, ObserverDiscretisationIsExactForHeldInputs) {
  for (const double w : {0.5, 974.55, 2e4}) {
    const double v = 3.7, x3 = -0.42;
    ExtendedStateObserver eso(w, kPeriod);
    eso.reset(0.25);
    eso.advance(v, x3);
    double z3 = 0.25, zf = 0.0;
    const int n = 20000;
    const double h = kPeriod / n;
    auto f = [&](double a, double b) {
      return std::array<double, 2>{v + b + 2 * w * (x3 - a), w * w * (x3 - a)};
    };
    for (int i = 0; i < n; ++i) {
      const auto k1 = f(z3, zf);
      const auto k2 = f(z3 + h / 2 * k1[0], zf + h / 2 * k1[1]);
      const auto k3 = f(z3 + h / 2 * k2[0], zf + h / 2 * k2[1]);
      const auto k4 = f(z3 + h * k3[0], zf + h * k3[1]);
      z3 += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
      zf += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
    }
    EXPECT_NEAR(eso.x3_hat(), z3, 1e-12 * std::max(1.0, std::abs(z3))) << "omega_o " << w;
    EXPECT_NEAR(eso.f_hat(), zf, 1e-11 * std::max(1.0, std::abs(zf))) << "omega_o " << w;
  }
}

// On the design model with a disturbance step Δ0 at t0, the observer's error follows the
// double pole: f − f̂ = (Δ0/θ1)(1 + ω_o τ) e^{−ω_o τ}, τ = t − t0 − T (the prediction has one
// period of delay), up to what the hold of x2 and x3 adds while the plant moves (adrc.hpp):
// that departure is first order in T (it halves with the period) and goes to 0 once the loop
// is at rest. Also while the valve is at its limit: the observer is fed the applied input, so
// it does not wind up and still converges to the true f.
struct EsoStepRun {
  double worst_departure = 0.0;  // max |error − closed form| / f
  double final_error = 0.0;      // |error| / f at the end
  bool saturated = false, saturated_at_end = false;
};

EsoStepRun eso_step_run(double period_s, double u_sat, double delta0_V) {
  const AdrcGains g{97.455, 974.55};
  AdrcController c(kNominal, g, period_s);
  DesignModelLoop loop;
  loop.period_s = period_s;
  loop.u_sat_V = u_sat;
  const long steps_to_t0 = 500;
  const double t0 = steps_to_t0 * period_s;
  loop.delta_V = [&](double t) { return t >= t0 - 0.25 * period_s ? delta0_V : 0.0; };
  const double f_true = delta0_V / kNominal.theta1;
  EsoStepRun out;
  for (long k = 0; k < steps_to_t0 + static_cast<long>(0.4 / period_s); ++k) {
    loop.period(c);
    if (k + 1 < steps_to_t0) continue;
    const double tau = (k + 1 - steps_to_t0) * period_s;  // loop.t − t0
    out.saturated |= std::abs(loop.u_cmd) > u_sat;
    out.saturated_at_end = std::abs(loop.u_cmd) > u_sat;
    Measurement y{loop.x[0], loop.x[1], loop.x[2]};
    y.u_applied_V = loop.u_applied;
    AdrcController probe = c;  // the estimate the next step uses, without disturbing c
    probe.step(y, ReferenceSample{});
    const double error = (f_true - probe.f_hat()) / f_true;
    const double lag = std::max(0.0, tau - period_s);
    const double closed = (1.0 + g.omega_o_rad_per_s * lag) * std::exp(-g.omega_o_rad_per_s * lag);
    out.worst_departure = std::max(out.worst_departure, std::abs(error - closed));
    out.final_error = std::abs(error);
  }
  return out;
}

TEST(Adrc, DisturbanceEstimateConvergesAtTheObserverBandwidth) {
  double previous = 0.0;
  for (const double period : {2e-4, 1e-4, 5e-5, 2.5e-5}) {
    const EsoStepRun r = eso_step_run(period, 1e9, 0.02);
    std::printf("T = %g s: largest departure from the closed form %.4f of f, final error %.2g\n",
                period, r.worst_departure, r.final_error);
    EXPECT_LT(r.final_error, 1e-6) << "T = " << period;
    if (previous > 0.0) {
      EXPECT_GT(previous / r.worst_departure, 1.8) << "not first order in T at T = " << period;
    }
    previous = r.worst_departure;
  }
  EXPECT_LT(previous, 0.01);
  // Saturated from the step on (0.2 V against a 0.05 V limit) to the end.
  const EsoStepRun s = eso_step_run(2e-4, 0.05, 0.2);
  EXPECT_TRUE(s.saturated && s.saturated_at_end);
  EXPECT_LT(s.final_error, 1e-6);
}

// RISE-AW is RISE where the limit is never reached, bit for bit, on every shipped consistent
// scenario's metrics.
TEST(RiseAw, EqualsRiseWhenTheLimitIsNeverReached) {
  for (const char* name : {"consistent-case1", "consistent-case2"}) {
    const Scenario s = parse_scenario(test::scenario_text(name), name);
    SimulationConfig cfg = s.simulation;
    cfg.record = false;
    Metrics m[2];
    for (int i = 0; i < 2; ++i) {
      const auto c = make_controller(s, i == 0 ? "rise" : "rise_aw");
      m[i] = simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg)
                 .metrics;
    }
    const Metrics& a = m[0];
    const Metrics& b = m[1];
    ASSERT_LE(a.max_abs_u_cmd_V, s.simulation.u_sat_V) << name;
    EXPECT_EQ(a.max_abs_error_m, b.max_abs_error_m) << name;
    EXPECT_EQ(a.rms_error_m, b.rms_error_m) << name;
    EXPECT_EQ(a.u_cmd_variation_V_per_s, b.u_cmd_variation_V_per_s) << name;
  }
}

// A step the valve cannot follow at once: RISE's integral winds up while saturated, RISE-AW's
// is held (it does not change in any held period), and RISE-AW overshoots less.
TEST(RiseAw, IntegralDoesNotWindUpWhileSaturated) {
  RiseGains g = test::paper_rise_gains();
  g.kr1 = 20.0 * 2.0322728339955610e-05;  // the consistent volt-gain factor
  g.beta = 0.05 * 2.0322728339955610e-05;
  const double u_sat = 0.005;  // at most ≈ 3 mm/s: the 10 mm step takes seconds
  RiseController rise(kNominal, g, kPeriod), aw(kNominal, g, kPeriod, u_sat);
  auto run = [&](RiseController& c, double& max_integral, double& overshoot, long& held) {
    DesignModelLoop loop;
    loop.u_sat_V = u_sat;
    loop.reference = [](double) { return ReferenceSample{0.01, 0.0, 0.0, 0.0}; };
    c.reset();
    max_integral = overshoot = 0.0;
    held = 0;
    double previous = 0.0;
    bool was_held = false;
    for (int k = 0; k < 10.0 / kPeriod; ++k) {
      loop.period(c);
      // integral_V() is what this step's output used; a held step leaves it for the next one.
      if (was_held) {
        EXPECT_EQ(c.integral_V(), previous) << "held, yet the integral moved at step " << k;
      }
      was_held = c.held();
      held += was_held ? 1 : 0;
      previous = c.integral_V();
      max_integral = std::max(max_integral, std::abs(c.integral_V()));
      overshoot = std::max(overshoot, loop.x[0] - 0.01);
    }
  };
  double rise_integral, rise_overshoot, aw_integral, aw_overshoot;
  long rise_held, aw_held;
  run(rise, rise_integral, rise_overshoot, rise_held);
  run(aw, aw_integral, aw_overshoot, aw_held);
  EXPECT_EQ(rise_held, 0);
  EXPECT_GT(aw_held, 1000);
  EXPECT_LT(aw_integral, 0.5 * rise_integral);
  EXPECT_LT(aw_overshoot, 0.5 * rise_overshoot);
}

// The tuner reaches the new controllers through the registry's field tables (every field it may
// move: ARC's precision of u_s2 is not among them).
TEST(LiteratureControllers, TheTunerTunesThem) {
  const Scenario s = parse_scenario(test::scenario_text("consistent-case1"), "c1",
                                    {{"simulation.horizon_s", "1.0"}});
  for (const char* name : {"arc", "adrc", "rise_aw"}) {
    TuneSettings t;
    t.controller = name;
    t.max_evaluations = 12;
    const GainSet before = tunable_gains(s, name);
    const auto& fields = controller_spec(name).fields;
    const auto tunable = std::count_if(
        fields.begin(), fields.end(), [](const FieldInfo& f) { return f.tune != TuneScale::none; });
    EXPECT_EQ(before.names.size(), static_cast<std::size_t>(tunable)) << name;
    const TuneResult r = tune(s, t);
    EXPECT_TRUE(r.found_feasible) << name;
    EXPECT_LE(r.after_evaluation.objective_mm, r.before_evaluation.objective_mm) << name;
    EXPECT_EQ(r.after.names, before.names) << name;
  }
}
