// Identification of the design model (studies/identify.hpp): closed forms, the estimator's
// coverage on logs the linear plant gives, its honesty on logs of other plants, and bad logs
// refused by name. The excitation signals are tested in test_excitation.cpp.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

// A shipped scenario without its [[disturbance]] table.
std::string undisturbed(const std::string& name = "consistent-case1") {
  std::string text = test::scenario_text(name);
  const std::size_t from = text.find("[[disturbance]]");
  const std::size_t to = text.find("\n[", from + 1);
  return text.erase(from, to - from);
}

// A shipped scenario's plant (consistent Case 1's linear one unless told), undisturbed, with
// robust-case1's sensors (a 1 µm encoder on x1), the sensor seed `seed`.
Scenario rig(std::uint64_t seed, const std::string& name = "consistent-case1") {
  return parse_scenario(
      undisturbed(name), "rig",
      {{"sensors.position_resolution_m", "1e-6"}, {"sensors.seed", std::to_string(seed)}});
}

MeasuredLog prbs_log(const Scenario& s, std::uint64_t seed, double duration_s = 20.0) {
  ExcitationOptions o;
  o.seed = seed;
  o.duration_s = duration_s;
  std::string failure;
  MeasuredLog log = excitation_log(s, excitation_signal(o, s.simulation.period_s), &failure);
  EXPECT_EQ(failure, "");
  return log;
}

[[maybe_unused]]  // The statistical tests' sizes: the 100 logs (20 for the plant fit) in
                  // the optimised
// build; under the sanitizers (10x slower) a tenth, checked for accuracy only (coverage needs the
// full count).
#ifdef HYSERVO_SANITIZED
constexpr int kFullCount = 0;
#else
constexpr int kFullCount = 1;
#endif

double relative(double estimate, double truth) {
  return std::fabs(estimate / truth - 1.0);
}

// The coverage test: 100 logs of 20 s of PRBS (±0.05 V, a bit every 4 periods, each log
// its own register start and sensor seed) on the linear plant with a 1 µm encoder: θ within 1 %
// of the truth every time, and the truth inside the 95 % interval of each θi in at least 90.
TEST(Identify, RecoversThetaOfTheLinearPlantWithCalibratedIntervals) {
  constexpr int kRepetitions = kFullCount ? 100 : 10;
  int covered[3] = {0, 0, 0};
  double worst[3] = {0, 0, 0};
  for (int rep = 0; rep < kRepetitions; ++rep) {
    const Scenario s = rig(1000 + rep);
    const Theta truth = theta_from(s.true_parameters);
    const Identification id = identify_design_model(prbs_log(s, 7 + 31 * rep));
    ASSERT_TRUE(id.converged) << rep;
    const ThetaEstimate& e = id.output_error;
    const double est[3] = {e.theta.theta1, e.theta.theta2, e.theta.theta3};
    const double se[3] = {e.standard_error.theta1, e.standard_error.theta2,
                          e.standard_error.theta3};
    const double tr[3] = {truth.theta1, truth.theta2, truth.theta3};
    for (int i = 0; i < 3; ++i) {
      worst[i] = std::max(worst[i], relative(est[i], tr[i]));
      if (std::fabs(est[i] - tr[i]) <= id.z * se[i]) ++covered[i];
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(worst[i], 0.01) << "theta" << i + 1;
    if (kFullCount) {
      EXPECT_GE(covered[i], 90) << "theta" << i + 1;
    }
    std::printf("theta%d: worst relative error %.2e, truth inside the 95 %% interval %d/%d\n",
                i + 1, worst[i], covered[i], kRepetitions);
  }
}

// θ of the table's plant back to its m, B and k_g with A, V_t, β_e, k_t fixed: the closed form.
TEST(Identify, PhysicalParametersFromThetaInvertThetaFrom) {
  const PlantParameters p = paper_table_parameters();
  const PlantParameters q = physical_from_theta(theta_from(p), p);
  EXPECT_NEAR(q.mass_kg / p.mass_kg, 1.0, 1e-12);
  EXPECT_NEAR(q.viscous_friction_N_s_per_m / p.viscous_friction_N_s_per_m, 1.0, 1e-12);
  EXPECT_NEAR(q.flow_gain_m3_per_s_V / p.flow_gain_m3_per_s_V, 1.0, 1e-12);
  Theta t = theta_from(p);
  t.theta3 *= 0.01;  // less damping than k_t m alone gives: B < 0
  try {
    (void)physical_from_theta(t, p);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not a physical plant"), std::string::npos) << e.what();
  }
}

TEST(Identify, NormalQuantile) {
  EXPECT_NEAR(normal_quantile_two_sided(0.95), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_quantile_two_sided(0.99), 2.5758293035489, 1e-12);
  EXPECT_THROW((void)normal_quantile_two_sided(1.0), std::invalid_argument);
}

// With the exact sensors the equation error's only error is the filter's treatment of x1 as
// linear between samples: its θ within 0.5 %; the output error's within 1e-6.
TEST(Identify, ExactMeasurementsGiveTheTruth) {
  const Scenario s = parse_scenario(undisturbed(), "exact");
  const Theta truth = theta_from(s.true_parameters);
  const Identification id = identify_design_model(prbs_log(s, 3));
  const Theta& ee = id.equation_error.theta;
  const Theta& oe = id.output_error.theta;
  EXPECT_LT(relative(ee.theta1, truth.theta1), 5e-3);
  EXPECT_LT(relative(ee.theta2, truth.theta2), 5e-3);
  EXPECT_LT(relative(ee.theta3, truth.theta3), 5e-3);
  EXPECT_LT(relative(oe.theta1, truth.theta1), 1e-6);
  EXPECT_LT(relative(oe.theta2, truth.theta2), 1e-6);
  EXPECT_LT(relative(oe.theta3, truth.theta3), 1e-6);
  EXPECT_GT(id.nrmse_fit_percent, 99.999);
}

// A log from a plant that the design model does not describe gets its fit and residual tests,
// which say so: the orifice valve near its centre fits x1 as well as the quantisation allows in
// rms, but its residuals are neither white nor independent of u. The single-rod cylinder of
// single-rod-case1, played open loop, drifts (the same opening moves it faster one way than the
// other) into its end stop after about 5 s: the fit reports well under 95 % and residuals that
// are neither white nor independent of u.
TEST(Identify, ModelMismatchIsReportedByTheResiduals) {
  const Identification orifice =
      identify_design_model(prbs_log(rig(5, "consistent-case1-orifice"), 11));
  EXPECT_GT(orifice.nrmse_fit_percent, 99.0);
  EXPECT_FALSE(orifice.residuals_white);
  EXPECT_FALSE(orifice.residuals_independent);
  const Identification single_rod = identify_design_model(prbs_log(rig(5, "single-rod-case1"), 11));
  EXPECT_LT(single_rod.nrmse_fit_percent, 95.0);
  EXPECT_FALSE(single_rod.residuals_white);
  EXPECT_FALSE(single_rod.residuals_independent);
}

std::string message_of(const std::string& csv) {
  const auto path = std::filesystem::temp_directory_path() / "hyservo_identify_bad_log.csv";
  std::ofstream(path) << csv;
  try {
    (void)read_log(path);
  } catch (const std::invalid_argument& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  return {};
}

std::string rows(std::size_t n, double step, const char* header = "time_s,u_V,x1_m") {
  std::string csv = std::string(header) + "\n";
  for (std::size_t k = 0; k < n; ++k) {
    csv += std::to_string(static_cast<double>(k) * step) + "," + (k % 3 ? "0.1" : "-0.1") + "," +
           std::to_string(1e-6 * static_cast<double>(k)) + "\n";
  }
  return csv;
}

TEST(Identify, BadLogsAreRefusedWithWhatIsWrong) {
  EXPECT_NE(message_of(rows(300, 2e-4, "time_s,u_V,y_m")).find("no column x1_m"),
            std::string::npos);
  EXPECT_NE(message_of(rows(20, 2e-4)).find("20 rows, expected at least 200"), std::string::npos);
  std::string gap = rows(300, 2e-4);
  gap.replace(gap.find("\n0.000400,"), 10, "\n0.000500,");
  EXPECT_NE(message_of(gap).find("uniformly spaced"), std::string::npos) << message_of(gap);
  std::string bad = rows(300, 2e-4);
  bad.replace(bad.rfind("\n") - 3, 3, "abc");
  EXPECT_NE(message_of(bad).find("expected a finite number"), std::string::npos) << message_of(bad);
  std::string flat = "time_s,u_V,x1_m\n";
  for (int k = 0; k < 300; ++k) flat += std::to_string(k * 2e-4) + ",0.2,0\n";
  EXPECT_NE(message_of(flat).find("u_V is constant"), std::string::npos) << message_of(flat);
}

// A record shorter than twice the filter's settling time 10/λ would leave only start-up samples
// (with a period of 1e-300 s every filtered regressor is zero, once reported as "x1 does not
// move").
TEST(Identify, ARecordShorterThanTheFiltersSettlingIsRefused) {
  MeasuredLog log{"rig.csv", 2e-4, {}, {}, {}, {}};
  for (int k = 0; k < 300; ++k) {
    log.u_V.push_back(k % 3 ? 0.1 : -0.1);
    log.x1_m.push_back(1e-6 * k);
  }
  IdentifyOptions slow;
  slow.filter_bandwidth_Hz = 10.0;  // 20/λ = 0.318 s against the log's 0.0598 s
  auto refusal = [&](const IdentifyOptions& o) -> std::string {
    try {
      (void)identify_design_model(log, o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return {};
  };
  EXPECT_NE(refusal(slow).find("rig.csv: the log is 0.0598 s long, shorter than 0.3183098862 s, "
                               "twice the settling time"),
            std::string::npos);
  log.period_s = 1e-300;
  EXPECT_NE(refusal({}).find("(filter_bandwidth_Hz = 250): a longer record"), std::string::npos);
}

// The identified fragment appended to consistent Case 1 (its [nominal] and [uncertainty]):
// consistent Case 1 sizes k_g so that (13) holds with equality for γ1 = 0.7 V, so with the
// identified θ (off in its last digits) γ1 is sized again by the same bound, to u_sat minus the
// sum of suprema (13) of the identified θ (what summary.json's largest_gamma1_V says). SRISE then
// keeps (13) and tracks the true plant within 2x the error it has with the true θ.
TEST(Identify, TheIdentifiedScenarioRunsSriseWithinTwiceTheTrueModelsError) {
  const Identification id = identify_design_model(prbs_log(rig(2), 5));
  const std::string base = test::scenario_text("consistent-case1");
  const Scenario truth = parse_scenario(base, "truth");
  const std::string text = base + "\n" + identified_fragment(id, truth.true_parameters, "log");
  const Scenario first = parse_scenario(text, "id");
  const Theta theta = theta_from(first.nominal_parameters);
  EXPECT_NEAR(theta.theta1 / id.output_error.theta.theta1, 1.0, 1e-9);
  EXPECT_NEAR(theta.theta3 / id.output_error.theta.theta3, 1.0, 1e-9);
  const SimulationConfig& c = first.simulation;
  auto bound = [&](double gamma1) {
    return feedforward_bound(theta, first.trajectory, c.horizon_s, c.period_s, gamma1);
  };
  const double gamma1 =
      std::floor(1e9 * std::min(0.7, c.u_sat_V - bound(0.7).sum_of_suprema_V)) / 1e9;
  EXPECT_GT(gamma1, 0.7 - 1e-6);
  const Scenario identified =
      parse_scenario(text, "id", {{"controllers.srise.gamma1", format_number(gamma1)}});
  EXPECT_LE(bound(gamma1).u_bar_V, c.u_sat_V) << "(13)";
  const double with_truth = test::run_controller(truth, "srise", false).metrics.max_abs_error_m;
  const double with_identified =
      test::run_controller(identified, "srise", false).metrics.max_abs_error_m;
  EXPECT_LE(with_identified, 2.0 * with_truth);
  std::printf("gamma1 %.9f V; max |z1|: %.6g m with the identified theta, %.6g m with the true\n",
              gamma1, with_identified, with_truth);
}

// Fits of `model`'s own m, B and k_g on `logs` PRBS logs of `duration_s` of the scenario, each
// started 10 % off in m and B and 5 % in k_g: every fit converged, within 0.1 % of the truth and
// above `min_fit` %; returns how many of the logs' 95 % intervals hold the truth, per parameter.
std::array<int, 3> own_fit_coverage(const std::string& scenario, int logs, double duration_s,
                                    std::uint64_t seed, double min_fit = 0.0) {
  std::array<int, 3> covered{0, 0, 0};
  for (int rep = 0; rep < logs; ++rep) {
    const Scenario s = rig(seed + static_cast<std::uint64_t>(rep), scenario);
    Scenario start = s;
    start.true_parameters.mass_kg *= 1.1;
    start.true_parameters.viscous_friction_N_s_per_m *= 0.9;
    start.true_parameters.flow_gain_m3_per_s_V *= 1.05;
    const PlantFit f =
        fit_plant(start, prbs_log(s, 5 + 17 * static_cast<std::uint64_t>(rep), duration_s));
    EXPECT_TRUE(f.converged) << scenario << " log " << rep;
    EXPECT_GT(f.checks.nrmse_fit_percent, min_fit) << scenario << " log " << rep;
    const double truth[3] = {s.true_parameters.mass_kg,
                             s.true_parameters.viscous_friction_N_s_per_m,
                             s.true_parameters.flow_gain_m3_per_s_V};
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_LT(relative(f.values[i], truth[i]), 1e-3) << f.names[i] << " in log " << rep;
      if (std::fabs(f.values[i] - truth[i]) <= f.checks.z * f.standard_errors[i]) ++covered[i];
    }
  }
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf("%s, %s: the truth inside the 95 %% interval in %d of %d logs\n", scenario.c_str(),
                kDefaultPlantFitNames[i].c_str(), covered[i], logs);
  }
  return covered;
}

// The output error of the orifice-valve plant's own model on its logs (5 s of PRBS each, 20
// logs): every fit within 0.1 % of the truth, and the truth inside the 95 % interval of each
// parameter in at least 17 of the 20.
TEST(Identify, ThePlantModelsOwnFitRecoversItsParameters) {
  const int logs = kFullCount ? 20 : 2;
  const std::array<int, 3> covered = own_fit_coverage("consistent-case1-orifice", logs, 5.0, 300);
  for (std::size_t i = 0; i < 3; ++i) {
    if (kFullCount) {
      EXPECT_GE(covered[i], 17) << kDefaultPlantFitNames[i];
    }
  }
  EXPECT_THROW((void)fit_plant(rig(1), prbs_log(rig(1), 1, 1.0), {"no_such_key"}),
               std::invalid_argument);
}

// The same for the single-rod cylinder of single-rod-case1 (two chambers, friction, end stops),
// on 2 s open-loop logs, which stay inside its stroke (20 logs): within 0.1 % of the truth, fit
// above 99.9 %, and the truth inside the 95 % interval of each parameter in at least 17 of the 20.
TEST(Identify, TheSingleRodModelsOwnFitRecoversItsParameters) {
  const int logs = kFullCount ? 20 : 1;
  const std::array<int, 3> covered = own_fit_coverage("single-rod-case1", logs, 2.0, 400, 99.9);
  for (std::size_t i = 0; i < 3; ++i) {
    if (kFullCount) {
      EXPECT_GE(covered[i], 17) << kDefaultPlantFitNames[i];
    }
  }
}

// A closed-loop experiment on single-rod-case1's cylinder, which an open-loop one runs into its
// end stop: its PID holds the initial position while 2 s of PRBS is added to its command. The log
// holds the input the valve got (the PID's command plus the PRBS, within u_sat) and x1 through the
// 1 µm encoder, and stays near the start; the design model's fit reports the mismatch (its
// residuals are not white).
TEST(Identify, AClosedLoopExperimentKeepsTheSingleRodCylinderInItsStroke) {
  const Scenario s = rig(8, "single-rod-case1");
  ExcitationOptions o;
  o.seed = 21;
  o.duration_s = 2.0;
  const std::vector<double> w = excitation_signal(o, s.simulation.period_s);
  std::string failure;
  const MeasuredLog log = closed_loop_excitation_log(s, "pid", w, &failure);
  ASSERT_EQ(failure, "");
  ASSERT_EQ(log.u_V.size(), w.size());
  double peak = 0.0, differs = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    peak = std::max(peak, std::fabs(log.x1_m[k]));
    EXPECT_LE(std::fabs(log.u_V[k]), s.simulation.u_sat_V);
    differs = std::max(differs, std::fabs(log.u_V[k] - w[k]));           // the PID's own share
    EXPECT_EQ(log.x1_m[k], 1e-6 * std::round(log.x1_m[k] / 1e-6)) << k;  // the encoder's steps
  }
  EXPECT_LT(peak, 0.005);  // the end stops are at ±30 mm
  EXPECT_GT(differs, 0.0);
  const Identification design = identify_design_model(log);
  EXPECT_FALSE(design.residuals_white);
  std::printf("largest |x1| %.3g m; design model fit %.3f %%\n", peak, design.nrmse_fit_percent);
}

}  // namespace
