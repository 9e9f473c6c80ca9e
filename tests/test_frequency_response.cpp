// The loop's frequency response measured on the simulation against the closed form of the
// linearised loop (theory/loop.hpp), the margins against closed forms, and the controllers'
// linearisations against their laws.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"
#include "test_controllers.hpp"

using namespace hyservo;

namespace {

using Complex = std::complex<double>;

Scenario case1(const std::vector<ScenarioOverride>& o = {}) {
  return parse_scenario(test::scenario_text("consistent-case1"), "case1", o);
}

double phase_deg(Complex z) {
  return std::arg(z) * 180.0 / M_PI;
}

// Phase difference wrapped to (−180°, 180°].
double phase_difference_deg(Complex a, Complex b) {
  return phase_deg(a / b);
}

}  // namespace

// L(s) = 2/(s + 1)³: phase crossover at ω = √3 with |L| = 1/4 (GM = 20 log10 4); gain crossover
// where (1 + ω²)^{3/2} = 2, PM = 180° − 3 atan ω.
TEST(LoopMargins, MatchTheClosedFormOfAThirdOrderLoop) {
  std::vector<LoopResponse> r;
  for (int i = 0; i <= 3000; ++i) {
    const double f = 0.001 * std::pow(10.0, i / 1000.0);
    const Complex s(0.0, 2.0 * M_PI * f);
    r.push_back(loop_response(f, 0.0, 2.0 / ((s + 1.0) * (s + 1.0) * (s + 1.0))));
  }
  const LoopMargins m = margins_of(r);
  EXPECT_NEAR(m.gain_margin_dB, 20.0 * std::log10(4.0), 1e-4);
  EXPECT_NEAR(m.phase_crossover_Hz, std::sqrt(3.0) / (2.0 * M_PI), 1e-5);
  const double wc = std::sqrt(std::pow(2.0, 2.0 / 3.0) - 1.0);
  EXPECT_NEAR(m.gain_crossover_Hz, wc / (2.0 * M_PI), 1e-5);
  EXPECT_NEAR(m.phase_margin_deg, 180.0 - 3.0 * std::atan(wc) * 180.0 / M_PI, 1e-3);
  // T = L/(1 + L): |T(0)| = 2/3; the peak of |S| is at least 1.
  EXPECT_GT(m.bandwidth_Hz, m.gain_crossover_Hz);
  EXPECT_GE(m.peak_sensitivity, 1.0);
}

TEST(LoopMargins, WithoutCrossingsAreInfinite) {
  std::vector<LoopResponse> r;
  for (double f : {1.0, 10.0, 100.0}) r.push_back(loop_response(f, 0.0, Complex(0.1 / f, 0.0)));
  const LoopMargins m = margins_of(r);
  EXPECT_TRUE(std::isinf(m.gain_margin_dB));
  EXPECT_TRUE(std::isinf(m.phase_margin_deg));
  EXPECT_TRUE(std::isnan(m.gain_crossover_Hz));
}

// PID's law at rest: c = −kp x1 − kd x2 + I, I⁺ = I − T_s ki x1 (the back-calculation is idle
// inside the limit): its linearisation is that state space, to rounding.
TEST(Linearisation, OfPidIsItsStateSpace) {
  const Scenario s = case1();
  const auto c = make_controller(s, "pid");
  const auto& pid = dynamic_cast<const PidController&>(*c);
  const std::optional<LinearisedController> l = c->linearised({}, {});
  ASSERT_TRUE(l);
  ASSERT_EQ(l->states, 2u);  // I for the next output, and the I the last output used
  const PidGains& g = pid.gains();
  const double T = s.simulation.period_s;
  EXPECT_NEAR(l->D[0], -g.kp, 1e-6 * g.kp);
  EXPECT_NEAR(l->D[1], -g.kd, 1e-6 * (1.0 + g.kd));
  EXPECT_NEAR(l->D[2], 0.0, 1e-9);
  EXPECT_NEAR(l->C[0], 1.0, 1e-9);
  EXPECT_NEAR(l->A[0], 1.0, 1e-9);
  EXPECT_NEAR(l->B[0], -T * g.ki, 1e-6 * T * g.ki);
  EXPECT_TRUE(l->left_out.empty());
}

TEST(Linearisation, OfSriseAndRiseLeavesOutTheSignTerm) {
  const Scenario s = case1();
  for (const char* name : {"srise", "rise", "rise_aw"}) {
    const auto l = make_controller(s, name)->linearised({}, {});
    ASSERT_TRUE(l) << name;
    EXPECT_EQ(l->left_out, "beta sign(z3)") << name;
  }
  for (const char* name : {"pid", "arc", "adrc"}) {
    const auto l = make_controller(s, name)->linearised({}, {});
    ASSERT_TRUE(l) << name;
    EXPECT_TRUE(l->left_out.empty()) << name;
  }
}

// The linear plant with PID is a linear loop: the stepped sine on the simulation gives the closed
// form of the sampled loop from 1 Hz to 1 kHz, and its margins.
TEST(FrequencyResponse, OfPidOnTheLinearPlantIsTheClosedForm) {
  const Scenario s = case1();
  const LinearLoop loop(s, "pid", 0.0);
  FrequencyResponseOptions o;
  o.settle_s = 1.0;
  const FrequencyResponse e = estimate_frequency_response(s, "pid", o);
  ASSERT_TRUE(e.completed) << e.failure;
  ASSERT_EQ(e.points.size(), 31u);
  EXPECT_DOUBLE_EQ(e.points.front().response.f_Hz, 1.0);
  EXPECT_DOUBLE_EQ(e.points.back().response.f_Hz, 1000.0);
  for (const MeasuredResponse& p : e.points) {
    const LoopResponse x = loop.at(p.response.f_Hz);
    EXPECT_NEAR(std::abs(p.response.loop) / std::abs(x.loop), 1.0, 0.01) << p.response.f_Hz;
    EXPECT_NEAR(phase_difference_deg(p.response.loop, x.loop), 0.0, 1.0) << p.response.f_Hz;
    EXPECT_NEAR(std::abs(p.response.plant) / std::abs(x.plant), 1.0, 0.01) << p.response.f_Hz;
    EXPECT_LT(p.distortion, 1e-6) << p.response.f_Hz;  // linear: no harmonics
    EXPECT_LT(p.transient, 1e-6) << p.response.f_Hz;
  }
  // From the same lowest frequency: the bandwidth is read against |T| there.
  const LoopMargins a = loop.margins(1.0, highest_analysed_Hz(s.simulation.period_s));
  EXPECT_NEAR(e.margins.gain_margin_dB, a.gain_margin_dB, 0.2);
  EXPECT_NEAR(e.margins.phase_margin_deg, a.phase_margin_deg, 0.5);
  EXPECT_NEAR(e.margins.gain_crossover_Hz / a.gain_crossover_Hz, 1.0, 0.01);
  EXPECT_NEAR(e.margins.phase_crossover_Hz / a.phase_crossover_Hz, 1.0, 0.01);
  EXPECT_NEAR(e.margins.bandwidth_Hz / a.bandwidth_Hz, 1.0, 0.01);
  EXPECT_NEAR(e.margins.peak_sensitivity / a.peak_sensitivity, 1.0, 0.01);
}

// SRISE is linear about z = 0 but for β sign z3: with an injection large against β/(kr1 k3) and
// small against γ1, the measured L is the closed form without the sign term below the crossover
// (≈ 1.06 Hz), within 2 %.
TEST(FrequencyResponse, OfSriseBelowCrossoverIsTheLinearisation) {
  const Scenario s = case1();
  const LinearLoop loop(s, "srise", 0.0);
  FrequencyResponseOptions o;
  o.amplitude_V = 0.01;
  for (double f : {0.1, 0.2, 0.5, 1.0}) {
    const MeasuredResponse m = measure_frequency(s, "srise", o, f);
    const LoopResponse x = loop.at(m.response.f_Hz);
    EXPECT_NEAR(std::abs(m.response.loop) / std::abs(x.loop), 1.0, 0.02) << f;
    EXPECT_NEAR(phase_difference_deg(m.response.loop, x.loop), 0.0, 1.0) << f;
  }
  const LoopMargins a = loop.margins(0.1, highest_analysed_Hz(s.simulation.period_s));
  EXPECT_NEAR(a.gain_crossover_Hz, 1.06, 0.01);
}

// At an amplitude that drives SRISE's robust term to its bound γ1 the loop is no longer linear:
// the distortion says so.
TEST(FrequencyResponse, DistortionShowsTheLoopLeavingItsLinearRange) {
  const Scenario s = case1();
  FrequencyResponseOptions small, large;
  small.amplitude_V = 0.01;
  large.amplitude_V = 0.2;
  EXPECT_LT(measure_frequency(s, "srise", small, 1.0).distortion, 1e-3);
  const MeasuredResponse m = measure_frequency(s, "srise", large, 1.0);
  EXPECT_GT(m.distortion, 0.01);
  EXPECT_GT(m.peak_u_V, 0.5);
}

TEST(FrequencyResponse, BadOptionsAreRefusedNamingThem) {
  const Scenario s = case1();
  auto refusal = [&](const FrequencyResponseOptions& o) {
    try {
      o.validate(s.simulation.period_s, s.simulation.u_sat_V);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  FrequencyResponseOptions o;
  o.amplitude_V = 0.0;
  EXPECT_NE(refusal(o).find("amplitude_V = 0"), std::string::npos) << refusal(o);
  o = {};
  o.to_Hz = 5000.0;
  EXPECT_NE(refusal(o).find("to_Hz = 5000: expected <= 0.45 / simulation.period_s = 2250"),
            std::string::npos)
      << refusal(o);
  o = {};
  o.from_Hz = 2000.0;
  EXPECT_NE(refusal(o).find("from_Hz = 2000"), std::string::npos) << refusal(o);
  // A sine at or above the valve's limit only saturates it (1e300 V gave infinite margins, exit
  // 0); a lowest frequency or a window whose run cannot be held is refused, not attempted
  // (1e-300 Hz asked for a vector of 10^304 samples).
  o = {};
  o.amplitude_V = 0.8;
  EXPECT_NE(refusal(o).find("amplitude_V = 0.8: expected below simulation.u_sat_V = 0.8 V"),
            std::string::npos)
      << refusal(o);
  o = {};
  o.from_Hz = 1e-300;
  EXPECT_NE(refusal(o).find("from_Hz = 1e-300 with window_s = 1 s and settle_s = 5 s: a "
                            "frequency's run of "),
            std::string::npos)
      << refusal(o);
  o = {};
  o.window_s = 1e4;
  EXPECT_NE(refusal(o).find("more than 10000000; raise from_Hz or shorten the windows"),
            std::string::npos)
      << refusal(o);
  o = {};
  o.from_Hz = 0.01;  // 4 cycles: 400 s a window, 1 005 s in all (5.0e6 periods)
  EXPECT_EQ(refusal(o), "");
  EXPECT_THROW(LinearLoop(s, "nope", 0.0), std::exception);
}

// The gain margin is what it says: PID's kp times 10^(GM/20) puts the linear loop on the edge.
TEST(LinearLoop, GainMarginIsTheGainThatMakesItUnstable) {
  const Scenario s = case1();
  const LinearLoop loop(s, "pid", 0.0);
  EXPECT_LT(loop.closed_loop_spectral_radius(), 1.0);
  const double gm = std::pow(10.0, loop.margins(1.0, 1000.0).gain_margin_dB / 20.0);
  auto radius_with = [&](double factor) {  // kp and ki of consistent-case1.toml scaled
    const std::vector<ScenarioOverride> o = {{"controllers.pid.kp", toml_number(157.77 * factor)},
                                             {"controllers.pid.ki", toml_number(3075.2 * factor)}};
    return LinearLoop(case1(o), "pid", 0.0).closed_loop_spectral_radius();
  };
  EXPECT_LT(radius_with(0.98 * gm), 1.0);
  EXPECT_GT(radius_with(1.02 * gm), 1.0);
}

TEST(LinearLoop, OfEveryBuiltInControllerOnCase1IsStable) {
  const Scenario s = case1();
  for (const std::string& name : s.controllers) {
    EXPECT_LT(LinearLoop(s, name, 0.0).closed_loop_spectral_radius(), 1.0) << name;
  }
}

namespace {

// c_k = −kp x1_{k−1}: a controller that is not a law (no linearisation), whose loop is known.
class DelayedProportional final : public Controller {
 public:
  const char* name() const noexcept override { return "delayed_p"; }
  void reset() noexcept override { last_ = 0.0; }
  double step(const Measurement& y, const ReferenceSample&) noexcept override {
    const double c = -kKp * last_;
    last_ = y.x1_m;
    return c;
  }
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }
  static constexpr double kKp = 100.0;

 private:
  double last_ = 0.0;
};

}  // namespace

// Any controller is measured; where it offers no linearisation the analysis says so. Its L is
// kp z⁻¹ P(z), P from the closed form of another controller's loop (the plant is the same).
TEST(FrequencyResponse, OfAControllerWithoutLinearisationIsMeasuredAndSaysSo) {
  const test::ScopedController registered("delayed_p",
                                          "kp x1 one period late (frequency response test)",
                                          [] { return std::make_unique<DelayedProportional>(); });
  const Scenario s = parse_scenario(
      test::scenario_text("consistent-case1") + "\n[controllers.delayed_p]\n", "case1");
  FrequencyResponseOptions o;
  o.per_decade = 2;
  o.to_Hz = 100.0;
  o.settle_s = 1.0;
  const LoopAnalysis a = analyse_loop(s, "delayed_p", o);
  ASSERT_TRUE(a.measured.completed) << a.measured.failure;
  EXPECT_FALSE(a.model);
  EXPECT_NE(a.model_missing.find("'delayed_p' offers no linearisation"), std::string::npos)
      << a.model_missing;
  const LinearLoop pid(s, "pid", 0.0);
  for (const MeasuredResponse& p : a.measured.points) {
    const double f = p.response.f_Hz;
    const Complex expected = DelayedProportional::kKp * pid.at(f).plant *
                             std::polar(1.0, -2.0 * M_PI * f * s.simulation.period_s);
    EXPECT_NEAR(std::abs(p.response.loop / expected), 1.0, 1e-6) << f;
    EXPECT_NEAR(phase_difference_deg(p.response.loop, expected), 0.0, 1e-4) << f;
  }
}

// hyservo check's loops are the closed form's, one per controller with a linearisation.
TEST(LinearLoop, CheckReportsEveryLinearisableControllersMargins) {
  const Scenario s = case1();
  const std::vector<LoopCheck> loops = check_loops(s);
  ASSERT_EQ(loops.size(), s.controllers.size());
  const LoopMargins pid = LinearLoop(s, "pid", 0.0).margins(0.1, 2250.0);
  for (const LoopCheck& l : loops) {
    if (l.controller != "pid") continue;
    EXPECT_DOUBLE_EQ(l.margins.phase_margin_deg, pid.phase_margin_deg);
    EXPECT_DOUBLE_EQ(l.margins.gain_margin_dB, pid.gain_margin_dB);
  }
  const nlohmann::json j = theory_json(check_theory(s, false));
  EXPECT_TRUE(j["linearised_loops"]["rise"]["gain_margin_dB"].is_null());  // no phase crossover
  EXPECT_EQ(j["linearised_loops"]["srise"]["left_out"], "beta sign(z3)");
  EXPECT_TRUE(j["linearised_loops"]["adrc"]["stable"].get<bool>());
}

// ADRC's observer takes the input it applied: the injection is not in it (a disturbance the
// controller does not know), and the closed form, c = K_m m + K_u z⁻¹ c, is what is measured.
TEST(FrequencyResponse, OfAdrcWithItsAppliedInputIsTheClosedForm) {
  const Scenario s = case1();
  const LinearLoop loop(s, "adrc", 0.0);
  FrequencyResponseOptions o;
  o.settle_s = 1.0;
  for (double f : {1.0, 9.0, 22.0, 150.0, 800.0}) {
    const MeasuredResponse m = measure_frequency(s, "adrc", o, f);
    const LoopResponse x = loop.at(m.response.f_Hz);
    EXPECT_NEAR(std::abs(m.response.loop) / std::abs(x.loop), 1.0, 1e-4) << f;
    EXPECT_NEAR(phase_difference_deg(m.response.loop, x.loop), 0.0, 0.01) << f;
  }
}
