// What a closed-loop run is configured with and gives back: the sensor model, the settings
// ([simulation]), the substep rule, the recorded time series and the result.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hyservo/core/fields.hpp"
#include "hyservo/core/parameters.hpp"
#include "hyservo/core/random.hpp"
#include "hyservo/engine/metrics.hpp"
#include "hyservo/model/plant.hpp"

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
/// For a plant's fastest mode ω: n = ceil(T_s ω / 0.05), at least 1.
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
    {{"position_resolution_m", "m", Range::non_negative(), kStructDefault,
      "q, encoder resolution of x1 (0: exact)"},
     &SensorModel::position_resolution_m},
    {{"position_noise_m", "m", Range::non_negative(), kStructDefault,
      "std of the white noise on x1"},
     &SensorModel::position_noise_m},
    {{"velocity_noise_m_per_s", "m/s", Range::non_negative(), kStructDefault,
      "std of the noise on x2"},
     &SensorModel::velocity_noise_m_per_s},
    {{"acceleration_noise_m_per_s2", "m/s^2", Range::non_negative(), kStructDefault,
      "std of the noise on x3"},
     &SensorModel::acceleration_noise_m_per_s2},
    {{"velocity_resolution_m_per_s", "m/s", Range::non_negative(), kStructDefault,
      "quantisation step of x2, after the noise (0: none)"},
     &SensorModel::velocity_resolution_m_per_s},
    {{"acceleration_resolution_m_per_s2", "m/s^2", Range::non_negative(), kStructDefault,
      "quantisation step of x3, after the noise (0: none)"},
     &SensorModel::acceleration_resolution_m_per_s2},
    {{"seed", "", Range::closed(0.0, 9.2233720368547758e18), kStructDefault,
      "seed of the noise generator (the same for every controller of a run)", TuneScale::none,
      false, FieldKind::integer},
     &SensorModel::seed}};

struct SimulationConfig {
  double period_s = 2e-4;   ///< T_s, controller period [s]
  double horizon_s = 20.0;  ///< simulated time [s]; periods = round(horizon / T_s)
  int substeps = 0;         ///< RK4 substeps per period; 0: automatic (resolve_substeps)
  double u_sat_V = 0.8;     ///< actuator limit |u| ≤ u_sat [V]
  AccelerationMeasurement acceleration = AccelerationMeasurement::true_state;
  PlantState initial{};     ///< plant state at t = 0 (the paper's cases: at rest)
  SensorModel sensors{};    ///< ideal unless a scenario's [sensors] says otherwise
  MetricWindows windows{};  ///< the windows of the windowed metrics ([metrics])
  bool record = true;       ///< store the time series (metrics are computed either way)
  int record_every = 1;     ///< store every n-th period (the last one is always stored)
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// The RK4 substeps per period a run of a plant whose fastest mode is `fastest_mode_rad_per_s`
/// uses: config.substeps when given (> 0), else substeps_for_mode(). The one place "0 =
/// automatic" is resolved; PlantModel::substeps() and run_substeps() (scenario.hpp) call it.
int resolve_substeps(const SimulationConfig& config, double fastest_mode_rad_per_s) noexcept;

/// The values of simulation.acceleration, in AccelerationMeasurement's order.
inline constexpr std::string_view kAccelerationChoices[] = {"true", "from_pressure"};

/// [simulation].
inline constexpr Field<SimulationConfig> kSimulationFields[] = {
    {{"period_s", "s", Range::left_open(0.0, 1.0), std::nullopt, "T_s, the controller period"},
     &SimulationConfig::period_s},
    {{"horizon_s", "s", Range::left_open(0.0, 1e7), std::nullopt,
      "simulated time; at most 1e9 controller periods"},
     &SimulationConfig::horizon_s},
    {{"substeps", "", Range::closed(0.0, 10000.0), kStructDefault,
      "RK4 substeps per period (0: automatic, ceil(T_s omega_h / 0.05))", TuneScale::none, false,
      FieldKind::integer},
     &SimulationConfig::substeps},
    {{"u_sat_V", "V", Range::positive(), std::nullopt, "u_sat, the actuator limit |u| <= u_sat"},
     &SimulationConfig::u_sat_V},
    {{"acceleration", "", Range::closed(0.0, 1.0), kStructDefault,
      "x3 the controller gets: the true acceleration, or (P_L A - B x2)/m with nominal values",
      TuneScale::none, false, FieldKind::choice, kAccelerationChoices},
     FieldAccess<SimulationConfig>{
         [](const SimulationConfig& c) noexcept { return static_cast<double>(c.acceleration); },
         [](SimulationConfig& c, double v) noexcept {
           c.acceleration = static_cast<AccelerationMeasurement>(static_cast<int>(v));
         }}}};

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
