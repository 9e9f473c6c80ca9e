// One closed loop of a plant model and a controller, period by period: sample, measure (with
// the sensor model), control, limit, integrate.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/random.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"
#include "hyservo/model/rk4.hpp"

namespace hyservo {

namespace detail {
/// std::round(x), inline and without branches on the value (the sensors round three times a
/// period, and the fraction of a noisy value is a coin toss for a branch predictor): x plus
/// (½ − 2⁻⁵⁴) with the sign of x, truncated by conversion to an integer, the sign of x kept
/// (−0.3 gives −0.0 as std::round does). The sum reaches the next integer exactly when the
/// fraction is at least ½ (at 0.5 itself by the tie to even of 1 − 2⁻⁵⁴), and stays below it
/// otherwise. From 2⁵² on every double is an integer; NaN and infinities pass through. Done on
/// |x| (the sum and the truncation are symmetric in the sign), the sign put back at the end.
inline double round_half_away(double x) noexcept {
  const double magnitude = std::fabs(x);
  if (!(magnitude < 0x1.0p52)) return x;
  const double shifted = magnitude + 0x1.fffffffffffffp-2;
  return std::copysign(static_cast<double>(static_cast<long long>(shifted)), x);
}

/// What the controller measures at a state, before the sensor model: y, ẏ, the acceleration
/// x3 as configured, the pressures, and the previous period's limited input.
inline Measurement measurement_of(const PlantOutputs& out, double x3, double u_applied) noexcept {
  Measurement m{out.state.y_m, out.state.v_m_per_s, x3};
  m.pL_Pa = out.state.pL_Pa;
  m.p1_Pa = out.p1_Pa;
  m.p2_Pa = out.p2_Pa;
  m.u_applied_V = u_applied;
  return m;
}

/// The sensor model of simulator.hpp on a measurement: the period's noise n added to x1, x2, x3,
/// each then quantised to its resolution (none where it is 0).
inline void apply_sensors(const SensorModel& s, const std::array<double, 3>& n,
                          Measurement& m) noexcept {
  auto quantise = [](double v, double q) { return q > 0.0 ? q * round_half_away(v / q) : v; };
  m.x1_m = quantise(m.x1_m + n[0], s.position_resolution_m);
  m.x2_m_per_s = quantise(m.x2_m_per_s + n[1], s.velocity_resolution_m_per_s);
  m.x3_m_per_s2 = quantise(m.x3_m_per_s2 + n[2], s.acceleration_resolution_m_per_s2);
}

/// What a loop does with a sensor model each period: nothing (ideal), quantise without noise
/// (apply_noise_free_sensors), or draw the noise and apply it.
enum class SensorKind { exact, quantising, noisy };
inline SensorKind sensor_kind(const SensorModel& s) noexcept {
  return s.ideal()        ? SensorKind::exact
         : s.noise_free() ? SensorKind::quantising
                          : SensorKind::noisy;
}

/// Whether adding a zero (±0.0) to x may change its bits: for −0.0 (−0.0 + +0.0 = +0.0) and NaN (a
/// signalling one comes out quiet); every other x, the infinities included, is x + ±0.0 bit for
/// bit under the default rounding.
inline bool zero_may_change(double x) noexcept {
  return std::isnan(x) || (x == 0.0 && std::signbit(x));
}

/// apply_sensors() for sensors without noise (SensorModel::noise_free: every deviation 0), the
/// period's noise taken from `noise()` only where it can change a bit. Their noise 0·z = ±0.0
/// leaves every channel as it is unless it reads −0.0 or NaN (zero_may_change), so they quantise
/// alone and draw the noise only for such a measurement (then apply_sensors() with it, for the
/// same bits): a quantisation-only sensor model costs no random draws.
template <class NoiseOfPeriod>
inline void apply_noise_free_sensors(const SensorModel& s, NoiseOfPeriod&& noise,
                                     Measurement& m) noexcept {
  if (zero_may_change(m.x1_m) || zero_may_change(m.x2_m_per_s) || zero_may_change(m.x3_m_per_s2))
      [[unlikely]] {
    apply_sensors(s, noise(), m);
    return;
  }
  apply_sensors(s, {-0.0, -0.0, -0.0}, m);  // x + −0.0 is x for every x
}

/// Whether every component of a state is finite, in one test instead of one per component: x − x
/// is +0 for a finite x and NaN for ±∞ and NaN, so their sum is NaN exactly when one is not.
template <std::size_t N>
inline bool all_finite(const std::array<double, N>& x) noexcept {
  static_assert(N > 0);
  double sum = x[0] - x[0];
  for (std::size_t i = 1; i < N; ++i) sum += x[i] - x[i];
  return !std::isnan(sum);
}

/// Whether period [t, t + T_s] meets the force's support [first, second] (else f = 0 at all its
/// stage times and the period skips the force terms).
inline bool period_meets_support(double t, double period_s,
                                 const std::pair<double, double>& support) noexcept {
  return t + period_s >= support.first && t <= support.second;
}

/// The stage times of period k at which a period's force is taken: t_k + j h/2, j = 0 … 2n, with
/// j = 2n exactly t_{k+1} = (k + 1) T_s (as precompute_inputs() has them).
inline double stage_time(long k, std::size_t j, std::size_t last, double period_s,
                         double h) noexcept {
  const double t = static_cast<double>(k) * period_s;
  return j == 0      ? t
         : j == last ? static_cast<double>(k + 1) * period_s
                     : t + 0.5 * h * static_cast<double>(j);
}
}  // namespace detail

/// One closed loop, configured once; `step()` advances one controller period. `step()` is
/// real-time safe: noexcept, no allocation, no I/O (tested with a malloc-counting guard). The
/// objects passed in must outlive the loop.
template <PlantConcept Plant>
class ClosedLoop {
 public:
  /// `pre`, if given, must have been built for this trajectory, disturbance and settings
  /// (checked by simulate()); otherwise the trajectory and force are evaluated as needed.
  ClosedLoop(const Plant& plant, const PlantParameters& nominal, Controller& controller,
             const Trajectory& trajectory, const Disturbance& disturbance,
             const SimulationConfig& config, const PrecomputedInputs* pre = nullptr)
      : plant_(plant),
        nominal_(nominal),
        controller_(controller),
        trajectory_(trajectory),
        disturbance_(disturbance),
        config_(config),
        pre_(pre),
        substeps_(resolve_substeps(config, plant.fastest_mode_rad_per_s())),
        h_(config.period_s / substeps_),
        periods_(std::lround(config.horizon_s / config.period_s)),
        support_(disturbance.support()),
        forces_(disturbance.components().empty() ? 0
                                                 : static_cast<std::size_t>(2 * substeps_ + 1)) {
    if constexpr (kFoldPeriods) propagator_.emplace(plant, h_, substeps_);
    reset();
  }

  void reset() noexcept {
    controller_.reset();
    if (sensors_ == detail::SensorKind::noisy && noise_table_ == nullptr) noise_ = draw_noise(0);
    noise_period_ = 0;
    x_ = plant_.state_from(config_.initial);
    k_ = 0;
    u_applied_ = 0.0;
  }
  long periods() const noexcept { return periods_; }
  long index() const noexcept { return k_; }
  int substeps() const noexcept { return substeps_; }
  /// y, ẏ, P_L of the current state.
  PlantState state() const noexcept { return plant_.outputs(x_).state; }

  /// Samples at t_k, steps the controller, applies the limited command and, unless this is the
  /// last sample (k = periods), integrates the plant to t_{k+1}. A fault leaves the state at t_k.
  PeriodRecord step() noexcept {
    const double t = static_cast<double>(k_) * config_.period_s;
    const ReferenceSample reference =
        pre_ ? pre_->reference[static_cast<std::size_t>(k_)] : evaluate(trajectory_, t);
    // Periods entirely outside the force's support skip the force terms (f = 0 there).
    const bool forced = !forces_.empty() &&
                        (pre_ ? (k_ >= pre_->first_forced_period && k_ <= pre_->last_forced_period)
                              : detail::period_meets_support(t, config_.period_s, support_));
    const std::size_t per = forces_.empty() ? 0 : forces_.size() - 1;
    const std::size_t offset =
        pre_ && forced ? static_cast<std::size_t>(k_ - pre_->first_forced_period) * per : 0;
    const double f = !forced ? 0.0 : (pre_ ? pre_->force_N[offset] : disturbance_.force_N(t));
    const PlantOutputs out = plant_.outputs(x_);
    double x3 = config_.acceleration == AccelerationMeasurement::true_state
                    ? plant_.acceleration(x_, f)
                    : load_acceleration(nominal_, out.state, 0.0);
    Measurement measured = detail::measurement_of(out, x3, u_applied_);
    if (sensors_ == detail::SensorKind::noisy) {
      detail::apply_sensors(config_.sensors, period_noise(), measured);
      x3 = measured.x3_m_per_s2;
    } else if (sensors_ == detail::SensorKind::quantising) {
      detail::apply_noise_free_sensors(
          config_.sensors, [this] { return draw_noise(k_); }, measured);
      x3 = measured.x3_m_per_s2;
    }
    const double u_cmd = controller_.step(measured, reference);
    // The period's record, every field given at once (not default-initialised, then filled in:
    // that zeroes its 120 bytes every period first).
    auto record = [&](double u, Fault fault, const PlantState& next) noexcept {
      return PeriodRecord{t, reference, f, out.state, x3, u_cmd, u, fault, next};
    };
    if (!std::isfinite(u_cmd)) return record(0.0, Fault::command_not_finite, PlantState{});
    const double u = std::clamp(u_cmd, -config_.u_sat_V, config_.u_sat_V);
    u_applied_ = u;
    if (k_ == periods_) {
      ++k_;
      return record(u, Fault::none, out.state);
    }
    // The force at the stage times t + j h/2, j = 0 … 2n.
    std::span<const double> forces;
    if (forced && pre_) {
      forces = std::span<const double>(pre_->force_N).subspan(offset, forces_.size());
    } else if (forced) {
      forces = forces_;
      const std::size_t last = forces_.size() - 1;
      forces_[0] = f;
      for (std::size_t j = 1; j <= last; ++j) {
        forces_[j] = disturbance_.force_N(detail::stage_time(k_, j, last, config_.period_s, h_));
      }
    }
    State x = x_;
    if constexpr (kFoldPeriods) {
      x = propagator_->advance(x, u, forces);
    } else {
      for (int s = 0; s < substeps_; ++s) {
        const std::size_t j = 2 * static_cast<std::size_t>(s);
        x = rk4_step(plant_, x, u, forced ? forces[j] : 0.0, forced ? forces[j + 1] : 0.0,
                     forced ? forces[j + 2] : 0.0, t + s * h_, h_);
      }
    }
    const PlantState next = plant_.outputs(x).state;
    if (!detail::all_finite(x)) return record(u, Fault::state_not_finite, next);
    if constexpr (requires { plant_.within_envelope(x); }) {
      if (!plant_.within_envelope(x)) return record(u, Fault::pressure_envelope, next);
    }
    x_ = x;
    ++k_;
    return record(u, Fault::none, next);
  }

 private:
  using State = typename Plant::State;
  // An affine plant of three states: each period's substeps folded into one affine map.
  static constexpr bool kFoldPeriods = is_affine_plant<Plant>() && Plant::kStates == 3;

  // Period k's noise (SensorModel::noise: a pure function of (seed, k), whatever came before),
  // out of line: the generator's code kept out of the period's hot path.
  [[gnu::noinline]] std::array<double, 3> draw_noise(long k) const noexcept {
    return config_.sensors.noise(ziggurat_, noise_keys_, k);
  }

  // Period k's noise, from the table or drawn.
  std::array<double, 3> period_noise() noexcept {
    if (noise_table_ != nullptr) {
      const double* row = noise_table_ + 3 * static_cast<std::size_t>(k_);
      return {row[0], row[1], row[2]};
    }
    // Drawn one period ahead: the generator's ten dependent multiplications then run beside the
    // period's plant and controller work instead of in front of the measurement. (A period
    // stepped again after a fault draws its own noise again.)
    const std::array<double, 3> n = noise_period_ == k_ ? noise_ : draw_noise(k_);
    noise_ = draw_noise(k_ + 1);
    noise_period_ = k_ + 1;
    return n;
  }

  const Plant& plant_;
  const PlantParameters& nominal_;
  Controller& controller_;
  const Trajectory& trajectory_;
  const Disturbance& disturbance_;
  SimulationConfig config_;
  const PrecomputedInputs* pre_;
  int substeps_;
  double h_;
  long periods_;
  std::pair<double, double> support_;
  std::vector<double> forces_;  // sized once; reused every period
  std::optional<LinearRk4Propagator> propagator_;
  detail::SensorKind sensors_ = detail::sensor_kind(config_.sensors);
  const ZigguratTable& ziggurat_ = ziggurat_table();
  PhiloxRoundKeys noise_keys_ = config_.sensors.noise_keys();
  // The precomputed noise, if any and drawn for these sensors (simulate() refuses another's; a
  // loop built directly draws its own instead).
  const double* noise_table_ = pre_ != nullptr && !pre_->sensor_noise.empty() &&
                                       pre_->noise_sensors.same_noise(config_.sensors)
                                   ? pre_->sensor_noise.data()
                                   : nullptr;
  std::array<double, 3> noise_{};  // period noise_period_'s (position, velocity, acceleration)
  long noise_period_ = 0;
  State x_{};
  long k_ = 0;
  double u_applied_ = 0.0;  // the limited input of the previous period
};

}  // namespace hyservo
