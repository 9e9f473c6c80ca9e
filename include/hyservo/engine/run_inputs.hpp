// What a run takes that does not depend on its plant or gains (the reference, the force, the
// sensor noise, precomputed and shared), what one period records, and where the recorded samples
// go (SeriesSink).
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"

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
/// `substeps` must be the run's: the true plant's PlantModel::substeps(config).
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
