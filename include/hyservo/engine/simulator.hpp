// Closed-loop simulation: a controller sampled at a fixed period T_s, its command held over the
// period (zero-order hold) and limited by the actuator, and the continuous plant integrated by
// fixed-step classical Runge–Kutta (RK4) with n substeps per period.
#pragma once

#include <string>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/closed_loop.hpp"
#include "hyservo/engine/plant_model.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/engine/together.hpp"

namespace hyservo {

/// The model's registered name ("linear", "orifice", ...).
inline const char* plant_model_name(const PlantModel& m) noexcept {
  return m.name();
}

/// The most RK4 substeps a period may take, chosen or automatic (a stiffer plant is refused
/// with a message instead of hanging or exhausting memory).
inline constexpr int kMaxSubsteps = 10000;
/// Throws std::invalid_argument when `plant` needs more than kMaxSubsteps substeps per period
/// with `config`: the message gives the count, the period and what sets the plant's fastest
/// mode (PlantModel::stiffness_text: the hydraulic parameters, or the model's own elements).
void check_substeps(const PlantModel& plant, const SimulationConfig& config);

/// The samples a recorded run of `config` stores: every record_every-th period from 0 and the
/// last one (periods = round(horizon_s / period_s)), or 0 when config.record is off.
std::size_t recorded_samples(const SimulationConfig& config) noexcept;
/// The columns of a run's series with `controller`: the ten fixed signals and its internals.
std::size_t series_columns(const Controller& controller) noexcept;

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
