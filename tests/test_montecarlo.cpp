// Monte Carlo over Ω_θ: draws, reproducibility across threads and shards, replay, statistics,
// the sensor model and the [uncertainty] / [sensors] tables.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hyservo/io/output.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

using test::scenario_text;

// The robustness scenario, shortened to keep the suite fast (sanitizers run it too); the
// disturbance window lies beyond the horizon: these tests are about draws and bookkeeping.
Scenario robust(double horizon_s = 3.0) {
  return parse_scenario(scenario_text("robust-case1"), "robust-case1.toml",
                        {{"simulation.horizon_s", std::to_string(horizon_s)}});
}

std::string parse_error(const std::string& text) {
  try {
    (void)parse_scenario(text, "t.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string parse_error_with(const std::string& text, const std::vector<ScenarioOverride>& o) {
  try {
    (void)parse_scenario(text, "t.toml", o);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(MonteCarlo, DrawIsAPureFunctionOfSeedAndIndexAndStaysInTheBox) {
  const Scenario s = robust();
  ASSERT_TRUE(s.uncertainty);
  const SampleDraw a = draw_sample(s, 7, 3), b = draw_sample(s, 7, 3), c = draw_sample(s, 7, 4),
                   d = draw_sample(s, 8, 3);
  EXPECT_EQ(a.truth.mass_kg, b.truth.mass_kg);
  EXPECT_EQ(a.noise_seed, b.noise_seed);
  EXPECT_NE(a.truth.mass_kg, c.truth.mass_kg);
  EXPECT_NE(a.truth.mass_kg, d.truth.mass_kg);
  for (std::uint64_t k = 0; k < 200; ++k) {
    const SampleDraw x = draw_sample(s, 1, k);
    for (const ParameterSpread& sp : s.uncertainty->plant) {
      const double f =
          x.truth.*plant_parameter(sp.key) / (s.true_parameters.*plant_parameter(sp.key));
      EXPECT_GE(f, sp.low) << sp.key;
      EXPECT_LE(f, sp.high) << sp.key;
    }
    EXPECT_EQ(x.truth.area_m2, s.true_parameters.area_m2);  // not uncertain: unchanged
    EXPECT_GE(x.amplitude_scale, 0.5);
    EXPECT_LE(x.amplitude_scale, 1.5);
    EXPECT_GE(x.frequency_scale, 0.5);
    EXPECT_LE(x.frequency_scale, 2.0);
    EXPECT_DOUBLE_EQ(x.theta.theta1, theta_from(x.truth).theta1);
  }
  // The sample's scenario: true plant and disturbance changed, nominal model not.
  const Scenario x = apply_draw(s, a);
  EXPECT_EQ(x.true_parameters.mass_kg, a.truth.mass_kg);
  EXPECT_EQ(x.nominal_parameters.mass_kg, s.nominal_parameters.mass_kg);
  const auto& w0 = std::get<WindowSineDisturbance>(s.disturbance.components()[0]);
  const auto& w = std::get<WindowSineDisturbance>(x.disturbance.components()[0]);
  EXPECT_DOUBLE_EQ(w.amplitude_N, w0.amplitude_N * a.amplitude_scale);
  EXPECT_DOUBLE_EQ(w.start_s, w0.start_s + a.start_shift_s);
  // One full period over the window whatever the frequency.
  EXPECT_NEAR((w.end_s - w.start_s) * w.angular_frequency_rad_per_s, 2 * M_PI, 1e-12);
  EXPECT_EQ(x.simulation.sensors.seed, a.noise_seed);
}

TEST(MonteCarlo, SameSeedSameNumbersWhateverThreadsOrShards) {
  const Scenario s = robust();
  MonteCarloSettings m;
  m.seed = 5;
  m.samples = 9;
  m.threads = 1;
  const MonteCarloRows one = run_montecarlo(s, m);
  m.threads = 2;
  const MonteCarloRows two = run_montecarlo(s, m);
  EXPECT_EQ(partial_json(one).dump(), partial_json(two).dump());
  m.table_budget_bytes = 0;  // no tables: inputs evaluated in the loop, the same numbers
  EXPECT_EQ(partial_json(run_montecarlo(s, m)).dump(), partial_json(one).dump());
  m.table_budget_bytes = kPrecomputeBudgetBytes;
  for (const std::size_t together : {1u, 3u, 64u}) {  // groups of other sizes: the same numbers
    m.samples_together = together;
    EXPECT_EQ(partial_json(run_montecarlo(s, m)).dump(), partial_json(one).dump()) << together;
  }
  m.samples_together = 0;
  EXPECT_THROW(run_montecarlo(s, m), std::invalid_argument);
  m.samples_together = MonteCarloSettings{}.samples_together;
  ASSERT_EQ(one.runs.size(), 9u * s.controllers.size());

  // Three shards, each through its JSON file's text, merged: the same files as one run.
  std::vector<MonteCarloRows> parts;
  std::vector<std::string> names;
  for (long i = 3; i >= 1; --i) {  // any order
    m.shard = Shard{i, 3};
    const std::string file = partial_json(run_montecarlo(s, m)).dump();
    names.push_back("part" + std::to_string(i));
    parts.push_back(rows_from_partial(nlohmann::json::parse(file), names.back()));
  }
  const MonteCarloRows merged = merge_partials(parts, names);
  EXPECT_EQ(montecarlo_json(merged, summarize(merged)).dump(2),
            montecarlo_json(one, summarize(one)).dump(2));
  EXPECT_EQ(samples_csv(merged), samples_csv(one));

  // A partial left out, given twice, or of another study is refused with the reason.
  auto merge_error = [&](std::vector<MonteCarloRows> p, std::vector<std::string> n) {
    try {
      (void)merge_partials(p, n);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(merge_error({parts[0], parts[1]}, {"a", "b"}).find("a shard is missing"),
            std::string::npos);
  EXPECT_NE(merge_error({parts[0], parts[0], parts[1], parts[2]}, {"a", "b", "c", "d"})
                .find("is in both a and b"),
            std::string::npos);
  MonteCarloRows other = parts[1];
  other.header["seed"] = 6;
  EXPECT_NE(merge_error({parts[0], other, parts[2]}, {"a", "b", "c"}).find("another study"),
            std::string::npos);
}

TEST(MonteCarlo, ReplayingASampleGivesItsRowBitwise) {
  const Scenario s = robust();
  MonteCarloSettings m;
  m.seed = 11;
  m.samples = 4;
  const MonteCarloRows rows = run_montecarlo(s, m);
  for (const SampleRun& r : rows.runs) {
    const Scenario x = apply_draw(s, draw_sample(s, 11, r.sample));
    SimulationConfig cfg = x.simulation;
    cfg.record = false;
    auto c = make_controller(x, r.controller);
    const SimulationResult again =
        simulate(make_plant(x), x.nominal_parameters, *c, x.trajectory, x.disturbance, cfg);
    EXPECT_EQ(metrics_json(again.metrics).dump(), metrics_json(r.metrics).dump())
        << r.controller << " sample " << r.sample;
  }
}

TEST(MonteCarlo, SummaryStatisticsAgainstClosedForms) {
  MonteCarloRows rows;
  rows.header = {{"controllers", {"srise"}}, {"u_sat_V", 0.8}};
  // max |z1| = 0, 1, ..., 9 m on samples 0..9 (worst: sample 9); |u_cmd| above u_sat on 3 of 10;
  // sample 10 failed.
  for (std::uint64_t k = 0; k <= 10; ++k) {
    SampleRun r;
    r.sample = k;
    r.controller = "srise";
    r.metrics.max_abs_error_m = static_cast<double>(k);
    r.metrics.max_abs_u_cmd_V = k < 3 ? 1.0 : 0.1;
    r.completed = k < 10;
    rows.runs.push_back(r);
  }
  const auto summary = summarize(rows);
  ASSERT_EQ(summary.size(), 1u);
  const ControllerSummary& c = summary[0];
  EXPECT_EQ(c.samples, 11u);
  EXPECT_EQ(c.completed, 10u);
  ASSERT_EQ(c.failed_samples.size(), 1u);
  EXPECT_EQ(c.failed_samples[0], 10u);
  EXPECT_DOUBLE_EQ(c.exceeded_u_sat_share, 3.0 / 11.0);
  const MetricDistribution& e = c.metrics.front();
  ASSERT_EQ(e.metric, "max_abs_error_m");
  EXPECT_EQ(e.count, 10u);
  EXPECT_DOUBLE_EQ(e.mean, 4.5);
  EXPECT_NEAR(e.std, std::sqrt(82.5 / 9.0), 1e-12);  // sample std of 0..9
  EXPECT_DOUBLE_EQ(e.p05, 0.45);                     // numpy.percentile(range(10), 5)
  EXPECT_DOUBLE_EQ(e.p50, 4.5);
  EXPECT_DOUBLE_EQ(e.p95, 8.55);
  EXPECT_EQ(e.max, 9.0);
  EXPECT_EQ(e.worst_sample, 9u);
}

TEST(MonteCarlo, RejectsWhatCannotRun) {
  Scenario s = robust();
  MonteCarloSettings m;
  m.samples = 2;
  m.controllers = {"lqr"};
  EXPECT_THROW(run_montecarlo(s, m), ScenarioError);
  m.controllers = {};
  m.shard = Shard{1, 3};
  EXPECT_THROW(run_montecarlo(s, m), std::invalid_argument);  // more shards than samples
  EXPECT_THROW(parse_shard("0/3"), std::invalid_argument);
  EXPECT_THROW(parse_shard("4/3"), std::invalid_argument);
  EXPECT_THROW(parse_shard("1-3"), std::invalid_argument);
  EXPECT_EQ(parse_shard("2/3").index, 2);
  s.uncertainty.reset();
  EXPECT_THROW(draw_sample(s, 1, 0), ScenarioError);
  EXPECT_THROW(rows_from_partial(nlohmann::json{{"format", "x"}}, "f.json"), std::invalid_argument);
}

// A sample whose run fails (the orifice plant leaves its pressure envelope on a low supply
// pressure) is kept as failed with the reason: out of the distributions, listed by index.
TEST(MonteCarlo, FailedSamplesAreListedNotHidden) {
  std::string text = scenario_text("consistent-case1-orifice");
  text += "\n[uncertainty.plant]\nsupply_pressure_Pa = [0.5e6, 2.5e6]\n";
  const Scenario s = parse_scenario(text, "o.toml", {{"simulation.horizon_s", "12.0"}});
  MonteCarloSettings m;
  m.samples = 12;
  m.controllers = {"srise"};
  const MonteCarloRows rows = run_montecarlo(s, m);
  const auto summary = summarize(rows);
  std::size_t failed = 0;
  for (const SampleRun& r : rows.runs) {
    if (r.completed) continue;
    ++failed;
    EXPECT_NE(r.failure.find("Assumption 1"), std::string::npos) << r.failure;
    // The envelope |P_L| < P_s - P_r: only low supply pressures fail.
    EXPECT_LT(rows.draws[r.sample].truth.supply_pressure_Pa, 2.0e6);
  }
  ASSERT_GT(failed, 0u);
  ASSERT_LT(failed, 12u);
  EXPECT_EQ(summary[0].failed_samples.size(), failed);
  EXPECT_EQ(summary[0].completed + failed, 12u);
  EXPECT_EQ(summary[0].metrics.front().count, 12u - failed);
}

TEST(MonteCarlo, UncertaintyAndSensorTablesAreCheckedWithFileLineAndRange) {
  const std::string base = scenario_text("consistent-case1");
  EXPECT_NE(parse_error(base + "\n[uncertainty.plant]\nmass_kg = 1.5\n")
                .find("uncertainty.plant.mass_kg = 1.5: out of range"),
            std::string::npos);
  EXPECT_NE(
      parse_error(base + "\n[uncertainty.plant]\nmas_kg = 0.1\n").find("did you mean 'mass_kg'"),
      std::string::npos);
  EXPECT_NE(parse_error(base + "\n[uncertainty.plant]\nmass_kg = [40.0, 20.0]\n")
                .find("expected [low, high] with low <= high"),
            std::string::npos);
  EXPECT_NE(parse_error(base + "\n[uncertainty.disturbance]\nstart_shift_s = [-11.0, 0.0]\n")
                .find("would start a disturbance before t = 0"),
            std::string::npos);
  EXPECT_NE(parse_error(base + "\n[uncertainty.disturbance]\nfrequency_scale = [0.0, 1.0]\n")
                .find("frequency_scale"),
            std::string::npos);
  EXPECT_NE(parse_error(base + "\n[sensors]\nposition_resolution_m = -1e-6\n")
                .find("sensors.position_resolution_m = -1e-06: out of range"),
            std::string::npos);
  EXPECT_NE(parse_error(base + "\n[uncertainty]\nsamples = 0\n").find("uncertainty.samples"),
            std::string::npos);
  // The error names the file and line.
  EXPECT_EQ(parse_error(base + "\n[uncertainty.plant]\nmass_kg = 1.5\n").rfind("t.toml:", 0), 0u);
  // Absolute intervals are read as such.
  const Scenario s = parse_scenario(base + "\n[uncertainty.plant]\nmass_kg = [25.0, 35.0]\n", "t");
  ASSERT_TRUE(s.uncertainty);
  EXPECT_FALSE(s.uncertainty->plant[0].relative);
  const double m = draw_sample(s, 1, 0).truth.mass_kg;
  EXPECT_GE(m, 25.0);
  EXPECT_LE(m, 35.0);
}

namespace {
// Passes the SRISE command through and keeps what the controller was given each period.
class MeasurementSpy final : public Controller {
 public:
  explicit MeasurementSpy(std::unique_ptr<Controller> inner) : inner_(std::move(inner)) {}
  const char* name() const noexcept override { return "spy"; }
  void reset() noexcept override { inner_->reset(); }
  double step(const Measurement& y, const ReferenceSample& r) noexcept override {
    seen.push_back(y);  // a test double: allocation is fine here
    return inner_->step(y, r);
  }
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }
  std::vector<Measurement> seen;

 private:
  std::unique_ptr<Controller> inner_;
};

struct Sensed {
  PeriodRecord record;
  Measurement measured;
};
}  // namespace

// The sensor model of SimulationConfig: encoder quantisation, white noise of the given standard
// deviation, reproducible from the seed; ideal sensors give the exact state.
TEST(Sensors, QuantisationNoiseAndSeed) {
  Scenario s =
      parse_scenario(scenario_text("consistent-case1"), "c1", {{"simulation.horizon_s", "4.0"}});
  const PlantModel plant = make_plant(s);
  const auto& lin = *plant.as<LinearValvePlant>();
  auto run = [&](const SensorModel& m, std::vector<Sensed>& out) {
    SimulationConfig cfg = s.simulation;
    cfg.sensors = m;
    MeasurementSpy c(make_controller(s, "srise"));
    ClosedLoop<LinearValvePlant> loop(lin, s.nominal_parameters, c, s.trajectory, s.disturbance,
                                      cfg);
    out.clear();
    for (long k = 0; k <= loop.periods(); ++k) {
      const PeriodRecord r = loop.step();
      out.push_back(Sensed{r, c.seen.back()});
    }
  };
  std::vector<Sensed> ideal, quantised, noisy, again;
  run(SensorModel{}, ideal);
  for (const auto& r : ideal) {
    EXPECT_EQ(r.measured.x1_m, r.record.state.y_m);
    EXPECT_EQ(r.measured.x2_m_per_s, r.record.state.v_m_per_s);
    EXPECT_EQ(r.measured.x3_m_per_s2, r.record.x3_m_per_s2);
  }
  SensorModel q;
  q.position_resolution_m = 1e-5;
  run(q, quantised);
  for (const auto& r : quantised) {
    const double counts = r.measured.x1_m / 1e-5;
    EXPECT_NEAR(counts, std::round(counts), 1e-6);
    EXPECT_LE(std::fabs(r.measured.x1_m - r.record.state.y_m), 0.5e-5 * (1 + 1e-9));
  }
  SensorModel q23;  // x2 and x3 quantised to their resolutions
  q23.velocity_resolution_m_per_s = 1e-3;
  q23.acceleration_resolution_m_per_s2 = 0.05;
  std::vector<Sensed> q2;
  run(q23, q2);
  for (const auto& r : q2) {
    EXPECT_NEAR(r.measured.x2_m_per_s / 1e-3, std::round(r.measured.x2_m_per_s / 1e-3), 1e-6);
    EXPECT_NEAR(r.measured.x3_m_per_s2 / 0.05, std::round(r.measured.x3_m_per_s2 / 0.05), 1e-6);
    EXPECT_LE(std::fabs(r.measured.x2_m_per_s - r.record.state.v_m_per_s), 0.5e-3 * (1 + 1e-9));
    EXPECT_EQ(r.measured.x1_m, r.record.state.y_m);
  }
  SensorModel n;
  n.acceleration_noise_m_per_s2 = 0.3;
  n.velocity_noise_m_per_s = 2e-3;
  n.seed = 42;
  run(n, noisy);
  run(n, again);
  double s3 = 0, s2 = 0, m3 = 0;
  for (std::size_t k = 0; k < noisy.size(); ++k) {
    EXPECT_EQ(noisy[k].measured.x3_m_per_s2, again[k].measured.x3_m_per_s2);  // same seed
    const PeriodRecord& r = noisy[k].record;
    EXPECT_EQ(r.x3_m_per_s2, noisy[k].measured.x3_m_per_s2);  // the record keeps the measured x3
    const double e3 =
        noisy[k].measured.x3_m_per_s2 - load_acceleration(s.true_parameters, r.state, r.f_N);
    const double e2 = noisy[k].measured.x2_m_per_s - r.state.v_m_per_s;
    m3 += e3;
    s3 += e3 * e3;
    s2 += e2 * e2;
  }
  const double N = static_cast<double>(noisy.size());  // 20 001 samples: std within ~1 %
  EXPECT_NEAR(std::sqrt(s3 / N), 0.3, 0.3 * 0.03);
  EXPECT_NEAR(std::sqrt(s2 / N), 2e-3, 2e-3 * 0.03);
  EXPECT_NEAR(m3 / N, 0.0, 4 * 0.3 / std::sqrt(N));
  n.seed = 43;
  run(n, again);
  EXPECT_NE(noisy[10].measured.x3_m_per_s2, again[10].measured.x3_m_per_s2);
}

// A drawn plant too stiff for the period fails alone, with the reason (no hang, no bad_alloc);
// the scenario's own plant that stiff is refused when read.
TEST(MonteCarlo, ADrawnPlantTooStiffForThePeriodFailsWithTheReason) {
  // beta_e = 5.4e12 Pa: its leakage pole 4 beta_e C_l / V_t = 2.4e6 1/s, the fastest mode, needs
  // 9770 substeps; beta_e and C_l drawn within +-20 % each, some samples need > 10000.
  const Scenario s =
      parse_scenario(scenario_text("robust-case1"), "robust-case1.toml",
                     {{"simulation.horizon_s", "0.02"}, {"plant.bulk_modulus_Pa", "5.4e12"}});
  MonteCarloSettings m;
  m.samples = 12;
  m.controllers = {"pid"};
  const MonteCarloRows rows = run_montecarlo(s, m);
  // Those within the limit run (the substeps resolve the leakage pole too).
  int too_stiff = 0, completed = 0;
  for (const SampleRun& r : rows.runs) {
    if (r.failure.find("RK4 substeps per period") != std::string::npos) {
      ++too_stiff;
      EXPECT_NE(r.failure.find("bulk_modulus_Pa"), std::string::npos) << r.failure;
    } else {
      EXPECT_TRUE(r.completed) << r.failure;
      completed += r.completed ? 1 : 0;
    }
  }
  EXPECT_GT(too_stiff, 0);
  EXPECT_GT(completed, 0);
  const std::string msg =
      parse_error_with(scenario_text("robust-case1"), {{"plant.bulk_modulus_Pa", "1e14"}});
  EXPECT_NE(msg.find("needs 180905 RK4 substeps"), std::string::npos) << msg;
}
