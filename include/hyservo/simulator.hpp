// Closed-loop simulation: a controller sampled at a fixed period T_s, its command held over the
// period (zero-order hold) and limited by the actuator, and the continuous plant integrated by
// fixed-step classical Runge–Kutta (RK4) with n substeps per period.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hyservo/controller.hpp"
#include "hyservo/disturbance.hpp"
#include "hyservo/fields.hpp"
#include "hyservo/metrics.hpp"
#include "hyservo/plant.hpp"
#include "hyservo/random.hpp"
#include "hyservo/trajectory.hpp"

namespace hyservo {

/// How the controller gets x3 = ÿ (our reading in docs/paper-reproduction.md).
enum class AccelerationMeasurement {
  true_state,     ///< the true ÿ of (1), f included: what the paper's simulation uses
  from_pressure,  ///< ÿ ≈ (P_L A − B ẏ)/m with nominal parameters: what a rig's sensors give
};

/// RK4 substeps per controller period when none is given: n = ceil(T_s ω / 0.05), the
/// smallest n with h ω ≤ 0.05, h = T_s/n, ω the plant's fastest mode (fastest_mode_rad_per_s:
/// the hydraulic natural frequency ω_h for every shipped plant). For that step RK4's relative
/// amplitude error on the mode, (hω)⁶/144 per step, is below 2·10⁻¹⁰ and its phase error,
/// (hω)⁵/120, below 3·10⁻⁹ rad per step. For the paper's table (ω_h ≈ 975 rad/s, T_s = 0.2 ms) n
/// = 4. tests/test_simulator.cpp shows the default is converged: the error trace differs from a run
/// with 16× the substeps by < 1e-10 m.
int default_substeps(const PlantParameters& p, double period_s) noexcept;
/// The same rule for a plant's fastest mode ω: n = ceil(T_s ω / 0.05), at least 1.
int substeps_for_mode(double omega_rad_per_s, double period_s) noexcept;

/// What the controller's sensors add to the true state (Remark 2 (i): x3 comes from a pressure
/// measurement and is noisy). Per period, in this order: x1 = q·round((y + n1)/q) (an encoder of
/// resolution q reading the position with white noise n1; q = 0 means no quantisation),
/// x2 = Q2(ẏ + n2), x3 = Q3((acceleration as configured) + n3) with Q2, Q3 the same rounding to
/// their resolutions (none by default), and n1, n2, n3 independent zero-mean
/// Gaussians of the given standard deviations: period k's are the first three ziggurat
/// Gaussians of the Philox stream (seed, sensor_noise, counter k) (random.hpp), so a run is
/// reproducible bit for bit on any standard library, the same seed gives every controller the
/// same noise, and period k's noise does not depend on the periods before it. The metrics use
/// the true position.
struct SensorModel {
  double position_resolution_m = 0.0;        ///< q, encoder resolution [m]; 0: exact
  double position_noise_m = 0.0;             ///< std of n1 [m]
  double velocity_noise_m_per_s = 0.0;       ///< std of n2 [m/s]
  double acceleration_noise_m_per_s2 = 0.0;  ///< std of n3 [m/s²]
  /// Quantisation of x2 and x3 as of x1 (a velocity from an ADC, the pressure sensor's ADC step
  /// times A/m for x3): applied after the noise; 0: none
  double velocity_resolution_m_per_s = 0.0;
  double acceleration_resolution_m_per_s2 = 0.0;
  std::uint64_t seed = 1;
  /// The round keys of the Philox stream (seed, sensor_noise): computed once for a run.
  PhiloxRoundKeys noise_keys() const noexcept {
    return philox_round_keys({seed, static_cast<std::uint64_t>(RandomStream::sensor_noise)});
  }
  /// Period k's noise (n1, n2, n3): the first three ziggurat Gaussians of the Philox stream
  /// (seed, sensor_noise, counter k), times the standard deviations; `keys` = noise_keys().
  std::array<double, 3> noise(const ZigguratTable& table, const PhiloxRoundKeys& keys,
                              long k) const noexcept {
    const std::array<double, 3> z = first_three_normals(table, keys, static_cast<std::uint64_t>(k));
    return {position_noise_m * z[0], velocity_noise_m_per_s * z[1],
            acceleration_noise_m_per_s2 * z[2]};
  }
  std::array<double, 3> noise(const ZigguratTable& table, long k) const noexcept {
    return noise(table, noise_keys(), k);
  }
  /// The same noise (seed and the three standard deviations).
  bool same_noise(const SensorModel& o) const noexcept {
    return seed == o.seed && position_noise_m == o.position_noise_m &&
           velocity_noise_m_per_s == o.velocity_noise_m_per_s &&
           acceleration_noise_m_per_s2 == o.acceleration_noise_m_per_s2;
  }
  /// No noise (all three deviations 0): what is left is the quantisation.
  bool noise_free() const noexcept {
    return position_noise_m == 0.0 && velocity_noise_m_per_s == 0.0 &&
           acceleration_noise_m_per_s2 == 0.0;
  }
  bool ideal() const noexcept {
    return position_resolution_m == 0.0 && position_noise_m == 0.0 &&
           velocity_noise_m_per_s == 0.0 && acceleration_noise_m_per_s2 == 0.0 &&
           velocity_resolution_m_per_s == 0.0 && acceleration_resolution_m_per_s2 == 0.0;
  }
};

/// [sensors]: every key optional; absent means an exact measurement.
inline constexpr Field<SensorModel> kSensorFields[] = {
    {{"position_resolution_m", "m", Range::non_negative(), 0.0,
      "q, encoder resolution of x1 (0: exact)"},
     &SensorModel::position_resolution_m},
    {{"position_noise_m", "m", Range::non_negative(), 0.0, "std of the white noise on x1"},
     &SensorModel::position_noise_m},
    {{"velocity_noise_m_per_s", "m/s", Range::non_negative(), 0.0, "std of the noise on x2"},
     &SensorModel::velocity_noise_m_per_s},
    {{"acceleration_noise_m_per_s2", "m/s^2", Range::non_negative(), 0.0, "std of the noise on x3"},
     &SensorModel::acceleration_noise_m_per_s2},
    {{"velocity_resolution_m_per_s", "m/s", Range::non_negative(), 0.0,
      "quantisation step of x2, after the noise (0: none)"},
     &SensorModel::velocity_resolution_m_per_s},
    {{"acceleration_resolution_m_per_s2", "m/s^2", Range::non_negative(), 0.0,
      "quantisation step of x3, after the noise (0: none)"},
     &SensorModel::acceleration_resolution_m_per_s2},
    {{"seed", "", Range::closed(0.0, 9.2233720368547758e18), 1.0,
      "seed of the noise generator (the same for every controller of a run)", TuneScale::none,
      false, FieldKind::integer},
     &SensorModel::seed}};

struct SimulationConfig {
  double period_s = 2e-4;   ///< T_s, controller period [s]
  double horizon_s = 20.0;  ///< simulated time [s]; periods = round(horizon / T_s)
  int substeps = 0;         ///< RK4 substeps per period; 0 → default_substeps()
  double u_sat_V = 0.8;     ///< actuator limit |u| ≤ u_sat [V]
  AccelerationMeasurement acceleration = AccelerationMeasurement::true_state;
  PlantState initial{};     ///< plant state at t = 0 (the paper's cases: at rest)
  SensorModel sensors{};    ///< ideal unless a scenario's [sensors] says otherwise
  MetricWindows windows{};  ///< the windows of the windowed metrics ([metrics])
  bool record = true;       ///< store the time series (metrics are computed either way)
  int record_every = 1;     ///< store every n-th period (the last one is always stored)
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
  /// The substeps a run of the plant `truth` uses: `substeps`, or default_substeps() when 0.
  int substeps_for(const PlantParameters& truth) const noexcept {
    return substeps > 0 ? substeps : default_substeps(truth, period_s);
  }
};

/// [simulation]: the numeric keys (the string key `acceleration` is "true" or "from_pressure").
inline constexpr Field<SimulationConfig> kSimulationFields[] = {
    {{"period_s", "s", Range::left_open(0.0, 1.0), std::nullopt, "T_s, the controller period"},
     &SimulationConfig::period_s},
    {{"horizon_s", "s", Range::left_open(0.0, 1e7), std::nullopt,
      "simulated time; at most 1e9 controller periods"},
     &SimulationConfig::horizon_s},
    {{"substeps", "", Range::closed(0.0, 10000.0), 0.0,
      "RK4 substeps per period (0: automatic, ceil(T_s omega_h / 0.05))", TuneScale::none, false,
      FieldKind::integer},
     &SimulationConfig::substeps},
    {{"u_sat_V", "V", Range::positive(), std::nullopt, "u_sat, the actuator limit |u| <= u_sat"},
     &SimulationConfig::u_sat_V}};

/// Named time series: `columns[i]` holds the samples of signal `names[i]`. Names carry SI units
/// (`x1_m`, `u_cmd_V`); the first column is `time_s`.
struct TimeSeries {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
  /// The column named `name`; throws std::out_of_range if there is none.
  const std::vector<double>& signal(const std::string& name) const;
  bool has(const std::string& name) const noexcept;
};

struct SimulationResult {
  std::string controller;
  std::string plant_model;
  int substeps = 0;
  TimeSeries series;
  Metrics metrics;
  bool completed = true;  ///< false when the run was stopped by a numerical or physical fault
  std::string failure;    ///< what stopped it: time, signal, value
  /// The command or the state was not finite in the very first period, from the initial state:
  /// the values given cannot be simulated (hyservo run treats that as bad input, exit 2).
  bool not_finite_from_start = false;
};

}  // namespace hyservo

#include "hyservo/rk4.hpp"

namespace hyservo {

/// What stopped a period, if anything (the simulator turns it into a message).
enum class Fault { none, command_not_finite, state_not_finite, pressure_envelope };

/// One controller period as it happened: the sample at t_k, what the controller commanded and
/// the valve got, and whether the integration to t_{k+1} ended in a fault.
struct PeriodRecord {
  double t_s = 0.0;
  ReferenceSample reference;
  double f_N = 0.0;
  PlantState state;          ///< at t_k
  double x3_m_per_s2 = 0.0;  ///< the acceleration the controller measured
  double u_cmd_V = 0.0;
  double u_V = 0.0;
  Fault fault = Fault::none;  ///< fault at the end of this period (state is then at t_k)
  PlantState next_state;      ///< at t_{k+1}, as integrated (meaningful when fault is none)
};

/// What a run needs that does not depend on the plant or the gains: the reference x1d and its
/// derivatives at every sample t_k = k T_s (k = 0 … periods), and the force at every RK4 stage
/// time t_k + j h/2 (j = 0 … 2n − 1, plus the end). A batch of runs with the same trajectory,
/// disturbance, period, horizon and substeps shares one. Built once, read only.
struct PrecomputedInputs {
  double period_s = 0.0;
  long periods = 0;
  int substeps = 0;
  std::span<const ReferenceSample> reference;  ///< periods + 1 samples (in reference_storage)
  /// Owns the reference samples; shared (read only) by tables that differ only in the force.
  std::shared_ptr<const std::vector<ReferenceSample>> reference_storage;
  /// The force of periods first_forced_period … last_forced_period (those whose stage times
  /// meet the disturbance's support), 2n per period plus the end: (last − first + 1)·2n + 1
  /// samples; empty when f ≡ 0. Every other period has f = 0 at all its stage times.
  std::vector<double> force_N;
  long first_forced_period = 0;
  long last_forced_period = -1;
  /// The sensor noise (n1, n2, n3) of periods 0 … periods, three per period, as drawn for
  /// `noise_sensors` (with_sensor_noise()); empty: the loop draws it. A Monte Carlo sample's
  /// controllers share one: the noise is drawn once, not once per controller.
  std::span<const double> sensor_noise;
  std::shared_ptr<const std::vector<double>> sensor_noise_storage;
  SensorModel noise_sensors;
  /// true when this table was built for these settings (period, horizon, substeps)
  bool matches(double period_s_, long periods_, int substeps_) const noexcept {
    return period_s == period_s_ && periods == periods_ && substeps == substeps_;
  }
};
/// `substeps` must be the run's: config.substeps_for(the true plant).
/// `threads` > 1 splits the reference table over that many threads (same table, bit for bit).
PrecomputedInputs precompute_inputs(const Trajectory& trajectory, const Disturbance& disturbance,
                                    const SimulationConfig& config, int substeps, int threads = 1);
/// An upper bound of what precompute_inputs() allocates for these settings [bytes]: the
/// reference samples, and (if the disturbance is not zero) a force per RK4 stage over the whole
/// horizon. Read before a batch or study builds its tables.
std::size_t precomputed_inputs_bytes(const Disturbance& disturbance, const SimulationConfig& config,
                                     int substeps);
/// Batch and Monte Carlo build shared input tables only while their total stays within this
/// (1 GiB): runs beyond it evaluate the reference and the force in the loop — bitwise the same
/// results (test Simulator.PrecomputedInputsGiveTheSameRunBitwise), a little slower, and memory
/// that does not grow with the horizon.
inline constexpr std::size_t kPrecomputeBudgetBytes = std::size_t{1} << 30;
/// `base` with the sensor noise of every period drawn for `sensors` (bitwise what the loop
/// draws); base's tables are kept (the force copied, the reference shared). Sensors without noise
/// (SensorModel::noise_free) get no table: their loop draws a period's noise only for a −0.0
/// channel (detail::apply_noise_free_sensors).
PrecomputedInputs with_sensor_noise(PrecomputedInputs base, const SensorModel& sensors,
                                    int threads = 1);
/// What with_sensor_noise() adds for these settings [bytes] (0 for sensors without noise).
std::size_t sensor_noise_bytes(const SimulationConfig& config);
/// A table for another disturbance or substep count that shares `base`'s reference samples
/// (same trajectory, period and horizon): only the force is computed.
PrecomputedInputs precompute_force(const PrecomputedInputs& base, const Disturbance& disturbance,
                                   int substeps, int threads = 1);

}  // namespace hyservo

#include "hyservo/closed_loop.hpp"
#include "hyservo/together.hpp"

namespace hyservo {

/// Receives a run's stored samples as they are produced, instead of the result keeping them:
/// memory then stays bounded whatever the horizon. Called from simulate(): begin() once, row()
/// for every stored sample, end() once with whether the run completed.
class SeriesSink {
 public:
  virtual ~SeriesSink() = default;
  virtual void begin(const std::vector<std::string>& names) = 0;
  virtual void row(std::span<const double> values) = 0;
  virtual void end(bool completed) = 0;
};

}  // namespace hyservo

#include "hyservo/plant_model.hpp"

namespace hyservo {

/// The model's registered name ("linear", "orifice", ...).
inline const char* plant_model_name(const PlantModel& m) noexcept {
  return m.name();
}

/// The most RK4 substeps a period may take, chosen or automatic (a stiffer plant is refused
/// with a message instead of hanging or exhausting memory).
inline constexpr int kMaxSubsteps = 10000;
/// Throws std::invalid_argument when `plant` needs more than kMaxSubsteps substeps per period
/// with `config`: the message gives the count, the period and the parameters that set the
/// hydraulic mode (β_e, A, V_t, m).
void check_substeps(const PlantModel& plant, const SimulationConfig& config);
/// "omega_h = … rad/s, 4 beta_e C_l / V_t = … 1/s, B/m = … 1/s; from bulk_modulus_Pa = …, …":
/// the plant's time scales and the parameters that set them, for messages.
std::string plant_stiffness_text(const PlantParameters& p);

/// Runs one closed loop from t = 0 to the horizon. `true_plant` is what the plant runs,
/// `nominal` what the controller (and the from-pressure acceleration) believe. The controller is
/// reset first. A state that goes non-finite, or a plant that leaves its envelope (the orifice
/// plant's chamber pressures outside (P_r, P_s)), stops the run at that period: the result keeps
/// what was computed until then, with completed = false and the reason.
/// `pre`: optional precompute_inputs() for this trajectory, disturbance and settings.
/// `sink`: when given (and config.record), the samples go there and result.series stays empty.
SimulationResult simulate(const PlantModel& true_plant, const PlantParameters& nominal,
                          Controller& controller, const Trajectory& trajectory,
                          const Disturbance& disturbance, const SimulationConfig& config,
                          const PrecomputedInputs* pre = nullptr, SeriesSink* sink = nullptr);

}  // namespace hyservo
