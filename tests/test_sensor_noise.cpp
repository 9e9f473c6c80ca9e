// The sensor noise drawn once into a table (what a Monte Carlo sample's controllers share) is
// the noise the loop draws itself, bit for bit; a table drawn for other sensors is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

// Sample 3 of robust-case1 (its plant, disturbance and noise seed), over 3 s: the window force
// and the noise both act.
Scenario sample_of_robust_case1() {
  const Scenario s = parse_scenario(test::scenario_text("robust-case1"), "robust-case1.toml",
                                    {{"simulation.horizon_s", "3.0"}});
  return apply_draw(s, draw_sample(s, 1, 3));
}

bool same_series(const SimulationResult& a, const SimulationResult& b) {
  if (a.series.columns.size() != b.series.columns.size()) return false;
  for (std::size_t i = 0; i < a.series.columns.size(); ++i) {
    const auto& x = a.series.columns[i];
    const auto& y = b.series.columns[i];
    if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEST(SensorNoise, TheTableIsWhatTheLoopDrawsBitwise) {
  const Scenario s = sample_of_robust_case1();
  ASSERT_FALSE(s.simulation.sensors.ideal());
  const PlantModel plant = make_plant(s);
  const int n = plant.substeps(s.simulation);
  const PrecomputedInputs pre = precompute_inputs(s.trajectory, s.disturbance, s.simulation, n);
  const PrecomputedInputs noisy = with_sensor_noise(pre, s.simulation.sensors);
  const PrecomputedInputs split = with_sensor_noise(pre, s.simulation.sensors, 3);
  ASSERT_EQ(noisy.sensor_noise.size(), 3 * static_cast<std::size_t>(pre.periods + 1));
  EXPECT_EQ(sensor_noise_bytes(s.simulation), noisy.sensor_noise.size() * sizeof(double));
  EXPECT_EQ(std::memcmp(split.sensor_noise.data(), noisy.sensor_noise.data(),
                        noisy.sensor_noise.size() * sizeof(double)),
            0)
      << "three threads draw the same table";
  EXPECT_TRUE(noisy.force_N == pre.force_N) << "the force table is kept";
  for (const char* controller : {"srise", "rise", "pid"}) {
    SimulationConfig cfg = s.simulation;
    cfg.record = true;
    auto c = make_controller(s, controller);
    const SimulationResult loop =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
    const SimulationResult with_pre =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg, &pre);
    const SimulationResult with_noise =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg, &noisy);
    ASSERT_TRUE(loop.completed) << controller << ": " << loop.failure;
    EXPECT_TRUE(same_series(loop, with_pre)) << controller;
    EXPECT_TRUE(same_series(loop, with_noise)) << controller;
    EXPECT_EQ(loop.metrics.rms_error_m, with_noise.metrics.rms_error_m) << controller;
  }
}

TEST(SensorNoise, ATableDrawnForOtherSensorsIsRefused) {
  const Scenario s = sample_of_robust_case1();
  const PlantModel plant = make_plant(s);
  const PrecomputedInputs pre =
      precompute_inputs(s.trajectory, s.disturbance, s.simulation, plant.substeps(s.simulation));
  auto c = make_controller(s, "srise");
  for (int change = 0; change < 2; ++change) {
    SensorModel other = s.simulation.sensors;
    if (change == 0) other.seed += 1;
    if (change == 1) other.velocity_noise_m_per_s *= 2.0;
    const PrecomputedInputs noisy = with_sensor_noise(pre, other);
    try {
      simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation, &noisy);
      ADD_FAILURE() << "a table for other sensors was accepted (change " << change << ")";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("sensor noise was drawn for another seed"),
                std::string::npos)
          << e.what();
    }
  }
  // The resolutions are not part of the noise: a table serves any quantisation.
  SimulationConfig coarser = s.simulation;
  coarser.sensors.position_resolution_m *= 10.0;
  const PrecomputedInputs noisy = with_sensor_noise(pre, s.simulation.sensors);
  EXPECT_NO_THROW(
      simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, coarser, &noisy));
}

// A ClosedLoop built directly (not through simulate()) with a table for other sensors does not
// use it: it draws its own noise, so its periods are those of a loop without the table.
TEST(SensorNoise, ALoopGivenAnotherSensorsTableDrawsItsOwn) {
  const Scenario s = sample_of_robust_case1();
  const PlantModel plant = make_plant(s);
  const auto& lin = *plant.as<LinearValvePlant>();
  const PrecomputedInputs pre =
      precompute_inputs(s.trajectory, s.disturbance, s.simulation, plant.substeps(s.simulation));
  SensorModel other = s.simulation.sensors;
  other.seed += 1;
  const PrecomputedInputs foreign = with_sensor_noise(pre, other);
  auto a = make_controller(s, "srise");
  auto b = make_controller(s, "srise");
  ClosedLoop<LinearValvePlant> own(lin, s.nominal_parameters, *a, s.trajectory, s.disturbance,
                                   s.simulation, &pre);
  ClosedLoop<LinearValvePlant> given(lin, s.nominal_parameters, *b, s.trajectory, s.disturbance,
                                     s.simulation, &foreign);
  for (long k = 0; k <= own.periods(); ++k) {
    const PeriodRecord x = own.step(), y = given.step();
    ASSERT_EQ(x.x3_m_per_s2, y.x3_m_per_s2) << "k = " << k;
    ASSERT_EQ(x.u_cmd_V, y.u_cmd_V) << "k = " << k;
  }
}

namespace {

// Sensors that only quantise, every channel (what an encoder and two ADCs without noise give).
SensorModel quantising_only(std::uint64_t seed) {
  SensorModel s;
  s.position_resolution_m = 1e-6;
  s.velocity_resolution_m_per_s = 1e-4;
  s.acceleration_resolution_m_per_s2 = 1e-2;
  s.seed = seed;
  return s;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// A PD law on the measured position and velocity that keeps every measurement it is given.
class Recording final : public Controller {
 public:
  explicit Recording(std::size_t periods) { seen_.reserve(periods + 1); }
  const char* name() const noexcept override { return "recording"; }
  void reset() noexcept override { seen_.clear(); }
  double step(const Measurement& y, const ReferenceSample& r) noexcept override {
    seen_.push_back(y);
    return 40.0 * (r.x_m - y.x1_m) - 0.5 * y.x2_m_per_s;
  }
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }
  const std::vector<Measurement>& seen() const noexcept { return seen_; }

 private:
  std::vector<Measurement> seen_;
};

}  // namespace

// Sensors without noise quantise alone and draw the noise only for a channel that reads −0.0 or
// NaN: on every kind of value (±0, halves of the resolution, huge, infinite, quiet and signalling
// NaN) that gives what adding the period's drawn noise 0·z = ±0.0 gives, bit for bit, and a −0.0
// channel does need the draw.
TEST(SensorNoise, SensorsWithoutNoiseQuantiseAsWithTheirZeroNoiseDrawn) {
  const ZigguratTable& table = ziggurat_table();
  const double values[] = {0.0,
                           -0.0,
                           1e-6,
                           -1e-6,
                           0.5e-6,
                           -0.5e-6,
                           1.5e-4,
                           -2.5e-2,
                           3.7,
                           -12.345,
                           1e300,
                           -1e300,
                           1e-320,
                           -1e-320,
                           HUGE_VAL,
                           -HUGE_VAL,
                           std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::signaling_NaN()};
  int draws = 0, changed_by_the_draw = 0, may_change = 0;
  for (std::uint64_t seed : {1u, 7u}) {
    SensorModel s = quantising_only(seed);
    if (seed == 7) s.velocity_resolution_m_per_s = 0.0;  // an unquantised channel too
    ASSERT_TRUE(s.noise_free());
    ASSERT_FALSE(s.ideal());
    const PhiloxRoundKeys keys = s.noise_keys();
    for (long k = 0; k < 40; ++k) {
      for (const double a : values) {
        for (const double b : values) {
          Measurement m{a, b, k % 2 == 0 ? -0.0 : a};
          Measurement expected = m;
          detail::apply_sensors(s, s.noise(table, keys, k), expected);
          Measurement got = m;
          detail::apply_noise_free_sensors(
              s,
              [&] {
                ++draws;
                return s.noise(table, keys, k);
              },
              got);
          may_change += detail::zero_may_change(m.x1_m) || detail::zero_may_change(m.x2_m_per_s) ||
                        detail::zero_may_change(m.x3_m_per_s2);
          ASSERT_TRUE(same_bits(got.x1_m, expected.x1_m) &&
                      same_bits(got.x2_m_per_s, expected.x2_m_per_s) &&
                      same_bits(got.x3_m_per_s2, expected.x3_m_per_s2))
              << "seed " << seed << ", k = " << k << ", (" << a << ", " << b << ", "
              << m.x3_m_per_s2 << ") gives (" << got.x1_m << ", " << got.x2_m_per_s << ", "
              << got.x3_m_per_s2 << "), expected (" << expected.x1_m << ", " << expected.x2_m_per_s
              << ", " << expected.x3_m_per_s2 << ")";
          Measurement quantised = m;
          detail::apply_sensors(s, {-0.0, -0.0, -0.0}, quantised);
          if (!same_bits(quantised.x1_m, expected.x1_m) ||
              !same_bits(quantised.x2_m_per_s, expected.x2_m_per_s) ||
              !same_bits(quantised.x3_m_per_s2, expected.x3_m_per_s2)) {
            ++changed_by_the_draw;
          }
        }
      }
    }
  }
  EXPECT_GT(changed_by_the_draw, 0) << "no case where a −0.0 channel needs its noise drawn";
  EXPECT_EQ(draws, may_change) << "the noise is drawn only for a −0.0 or NaN channel";
}

// A loop whose sensors only quantise, started at v = −0.0 so that period 0 takes the draw: every
// measurement its controller is given is the true state's with the period's drawn noise added and
// quantised (the sensor model as SensorModel describes it), and simulate_together() gives the same
// run.
TEST(SensorNoise, AQuantisingOnlyLoopMeasuresWhatItsDrawnZeroNoiseGives) {
  Scenario s = sample_of_robust_case1();
  const ZigguratTable& table = ziggurat_table();
  std::uint64_t seed = 1;  // one whose first velocity draw is positive: +0.0 turns −0.0 into +0.0
  for (; seed < 64; ++seed) {
    SensorModel probe = quantising_only(seed);
    probe.velocity_noise_m_per_s = 1.0;  // only to see the draw's sign
    if (probe.noise(table, 0)[1] > 0.0) break;
  }
  s.simulation.sensors = quantising_only(seed);
  ASSERT_LT(seed, 64u);
  s.simulation.initial.v_m_per_s = -0.0;
  const PlantModel plant = make_plant(s);
  const auto& lin = *plant.as<LinearValvePlant>();
  const SensorModel& sensors = s.simulation.sensors;
  const long periods = std::lround(s.simulation.horizon_s / s.simulation.period_s);
  Recording c(static_cast<std::size_t>(periods));
  ClosedLoop<LinearValvePlant> loop(lin, s.nominal_parameters, c, s.trajectory, s.disturbance,
                                    s.simulation);
  double u_before = 0.0;
  for (long k = 0; k <= periods; ++k) {
    const PeriodRecord r = loop.step();
    ASSERT_EQ(r.fault, Fault::none) << "k = " << k;
    const LinearValvePlant::State x{r.state.y_m, r.state.v_m_per_s, r.state.pL_Pa};
    Measurement expected =
        detail::measurement_of(lin.outputs(x), lin.acceleration(x, r.f_N), u_before);
    detail::apply_sensors(sensors, sensors.noise(table, k), expected);
    const Measurement& seen = c.seen().at(static_cast<std::size_t>(k));
    ASSERT_TRUE(same_bits(seen.x1_m, expected.x1_m) &&
                same_bits(seen.x2_m_per_s, expected.x2_m_per_s) &&
                same_bits(seen.x3_m_per_s2, expected.x3_m_per_s2))
        << "k = " << k;
    u_before = r.u_V;
  }
  EXPECT_FALSE(std::signbit(c.seen().front().x2_m_per_s)) << "period 0's −0.0 took its draw";

  // No table is drawn for such sensors: there is nothing in it a run would read.
  EXPECT_EQ(sensor_noise_bytes(s.simulation), 0u);
  const PrecomputedInputs pre =
      precompute_inputs(s.trajectory, s.disturbance, s.simulation, plant.substeps(s.simulation));
  EXPECT_TRUE(with_sensor_noise(pre, sensors).sensor_noise.empty());

  Recording alone(static_cast<std::size_t>(periods)), together(static_cast<std::size_t>(periods));
  SimulationConfig cfg = s.simulation;
  cfg.record = false;
  const SimulationResult a =
      simulate(plant, s.nominal_parameters, alone, s.trajectory, s.disturbance, cfg);
  Controller* const ctrl[] = {&together};
  const TogetherSample sample{&plant, &s.nominal_parameters, &s.disturbance, cfg, ctrl};
  const std::vector<SimulationResult> b = simulate_together({&sample, 1}, s.trajectory);
  ASSERT_TRUE(a.completed && b.at(0).completed);
  EXPECT_TRUE(same_bits(a.metrics.rms_error_m, b[0].metrics.rms_error_m));
  ASSERT_EQ(alone.seen().size(), together.seen().size());
  EXPECT_EQ(std::memcmp(alone.seen().data(), together.seen().data(),
                        alone.seen().size() * sizeof(Measurement)),
            0);
  EXPECT_EQ(
      std::memcmp(alone.seen().data(), c.seen().data(), alone.seen().size() * sizeof(Measurement)),
      0);
}
