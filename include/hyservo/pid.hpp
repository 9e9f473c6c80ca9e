// The industrial baseline: PID with velocity feedforward and back-calculation. Registered as "pid".
#pragma once

#include <optional>

#include "hyservo/controller.hpp"
#include "hyservo/fields.hpp"

namespace hyservo {

namespace detail {
struct PidLaneLaw;  // steps two of them at once (src/pid.cpp)
}  // namespace detail

/// Gains of the industrial baseline, a PID position controller with velocity feedforward and
/// back-calculation anti-windup.
struct PidGains {
  double kp = 0.0;               ///< V/m
  double ki = 0.0;               ///< V/(m·s)
  double kd = 0.0;               ///< V·s/m (on the measured velocity error: no differentiation)
  double tracking_time_s = 0.0;  ///< T_t of the back-calculation; > 0 when ki > 0
  double u_limit_V = 0.0;        ///< the actuator limit the anti-windup tracks (u_sat)
  /// Throws std::invalid_argument naming the first gain out of range (kp > 0; ki, kd >= 0).
  void validate() const;
};

/// [controllers.pid]: kp required; ki, kd default to 0; tracking_time_s is required when
/// ki > 0. u_limit_V is not in the file: it is the scenario's simulation.u_sat_V. The tuner moves
/// the gains that are > 0 (a zero gain stays off).
inline constexpr Field<PidGains> kPidGainFields[] = {
    {{"kp", "V/m", Range::positive(), std::nullopt, "kp, proportional gain on x1d - x1",
      TuneScale::log},
     &PidGains::kp},
    {{"ki", "V/(m*s)", Range::non_negative(), 0.0, "ki, integral gain (0: no integral)",
      TuneScale::log},
     &PidGains::ki},
    {{"tracking_time_s", "s", Range::non_negative(), 0.0,
      "T_t, time constant of the back-calculation anti-windup; > 0 when ki > 0", TuneScale::log},
     &PidGains::tracking_time_s},
    {{"kd", "V*s/m", Range::non_negative(), 0.0,
      "kd, gain on the measured velocity error x1d' - x2", TuneScale::log},
     &PidGains::kd}};

/// PID with velocity feedforward and back-calculation anti-windup (Åström & Hägglund):
///   e = x1d − x1,  ė = ẋ1d − x2 (measured velocity),  u_ff = θ2n ẋ1d
///   u = u_ff + kp e + I + kd ė,   İ = ki e + (sat(u) − u)/T_t,  sat = clamp to ±u_limit
/// u_ff is the command that holds the velocity ẋ1d in steady state on the design model (5).
/// Discretisation: explicit Euler at T_s, the output of sample k using I_k. The command returned
/// is u (the actuator clips it); the integrator tracks the clipped value, so it does not wind up.
class PidController final : public Controller {
 public:
  PidController(const Theta& nominal, const PidGains& gains, double period_s);
  const char* name() const noexcept override { return "pid"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;
  /// Several of them stepped together (ControllerLanes): two lanes at a time in one vector of
  /// two doubles, each lane step()'s arithmetic in its order, so bit for bit its numbers.
  std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const override;
  const PidGains& gains() const noexcept { return gains_; }

 private:
  friend struct detail::PidLaneLaw;
  Theta nominal_;
  PidGains gains_;
  double period_s_;
  double integral_ = 0.0, integral_out_ = 0.0;
};

}  // namespace hyservo
