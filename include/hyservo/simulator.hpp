// Closed-loop simulation: a controller sampled at a fixed period T_s, its command held over the
// period (zero-order hold) and limited by the actuator, and the continuous plant integrated by
// fixed-step classical Runge–Kutta (RK4) with n substeps per period.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hyservo/controller.hpp"
#include "hyservo/disturbance.hpp"
#include "hyservo/plant.hpp"
#include "hyservo/trajectory.hpp"

namespace hyservo {

/// How the controller gets x3 = ÿ (paper-notes §2).
enum class AccelerationMeasurement {
  true_state,     ///< the true ÿ of (1), f included: what the paper's simulation uses
  from_pressure,  ///< ÿ ≈ (P_L A − B ẏ)/m with nominal parameters: what a rig's sensors give
};

/// RK4 substeps per controller period when none is given: n = ceil(T_s ω_h / 0.05), the
/// smallest n with h ω_h ≤ 0.05, h = T_s/n, ω_h the hydraulic natural frequency (the plant's
/// fastest mode). For that step RK4's relative amplitude error on the mode, (hω)⁶/144 per step,
/// is below 2·10⁻¹⁰ and its phase error, (hω)⁵/120, below 3·10⁻⁹ rad per step. For the paper's
/// table (ω_h ≈ 975 rad/s, T_s = 0.2 ms) n = 4. tests/test_simulator.cpp shows the default is
/// converged: the error trace differs from a run with 16× the substeps by < 1e-10 m.
int default_substeps(const PlantParameters& p, double period_s) noexcept;

struct SimulationConfig {
  double period_s = 2e-4;   ///< T_s, controller period [s]
  double horizon_s = 20.0;  ///< simulated time [s]; periods = round(horizon / T_s)
  int substeps = 0;         ///< RK4 substeps per period; 0 → default_substeps()
  double u_sat_V = 0.8;     ///< actuator limit |u| ≤ u_sat [V]
  AccelerationMeasurement acceleration = AccelerationMeasurement::true_state;
  PlantState initial{};  ///< plant state at t = 0 (the paper's cases: at rest)
  bool record = true;    ///< store the time series (metrics are computed either way)
  int record_every = 1;  ///< store every n-th period (the last one is always stored)
  /// Throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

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

/// Metrics over every controller period (not only the stored ones). Error z1 = x1 − x1d.
struct Metrics {
  double max_abs_error_m = 0.0;
  double rms_error_m = 0.0;
  double max_abs_error_final_m = 0.0;  ///< over the last 5 s of the horizon
  /// over the disturbance window and 0.5 s after; empty when there is no window
  std::optional<double> max_abs_error_disturbance_m;
  /// over [0, start of the disturbance window); empty when there is no window
  std::optional<double> max_abs_error_before_disturbance_m;
  double max_abs_u_cmd_V = 0.0;
  double max_abs_u_V = 0.0;
  double saturated_fraction = 0.0;  ///< share of periods with |u_cmd| > u_sat
  /// the same share over the disturbance window and 0.5 s after, and over the time before it;
  /// empty when there is no window
  std::optional<double> saturated_fraction_disturbance;
  std::optional<double> saturated_fraction_before_disturbance;
  std::optional<double> first_saturation_s;
  long periods = 0;  ///< controller periods evaluated
};

struct SimulationResult {
  std::string controller;
  std::string plant_model;
  int substeps = 0;
  TimeSeries series;
  Metrics metrics;
  bool completed = true;  ///< false when the run was stopped by a numerical or physical fault
  std::string failure;    ///< what stopped it: time, signal, value
};

/// Runs one closed loop from t = 0 to the horizon. `true_plant` is what the plant runs,
/// `nominal` what the controller (and the from-pressure acceleration) believe. The controller is
/// reset first. A state that goes non-finite, or an orifice plant whose chamber pressures leave
/// (P_r, P_s), stops the run at that period: the result keeps what was computed until then,
/// with completed = false and the reason.
SimulationResult simulate(const PlantModel& true_plant, const PlantParameters& nominal,
                          Controller& controller, const Trajectory& trajectory,
                          const Disturbance& disturbance, const SimulationConfig& config);

/// One classical RK4 step of a plant model with u and the disturbance held as given functions.
template <class Plant>
PlantState rk4_step(const Plant& plant, const PlantState& x, double u_V, const Disturbance& dist,
                    double t_s, double h_s) noexcept {
  auto add = [](const PlantState& s, const PlantDerivative& d, double c) {
    return PlantState{s.y_m + c * d.dy, s.v_m_per_s + c * d.dv, s.pL_Pa + c * d.dpL};
  };
  const double f0 = dist.evaluate(t_s).f_N;
  const double fm = dist.evaluate(t_s + 0.5 * h_s).f_N;
  const double f1 = dist.evaluate(t_s + h_s).f_N;
  const PlantDerivative k1 = plant.derivative(x, u_V, f0, t_s);
  const PlantDerivative k2 = plant.derivative(add(x, k1, 0.5 * h_s), u_V, fm, t_s + 0.5 * h_s);
  const PlantDerivative k3 = plant.derivative(add(x, k2, 0.5 * h_s), u_V, fm, t_s + 0.5 * h_s);
  const PlantDerivative k4 = plant.derivative(add(x, k3, h_s), u_V, f1, t_s + h_s);
  const double c = h_s / 6.0;
  return PlantState{x.y_m + c * (k1.dy + 2.0 * k2.dy + 2.0 * k3.dy + k4.dy),
                    x.v_m_per_s + c * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv),
                    x.pL_Pa + c * (k1.dpL + 2.0 * k2.dpL + 2.0 * k3.dpL + k4.dpL)};
}

}  // namespace hyservo
