// The industrial baseline: PID with velocity feedforward and back-calculation. Registered as "pid".
#pragma once

#include <optional>

#include "hyservo/control/law.hpp"
#include "hyservo/core/fields.hpp"

namespace hyservo {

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
    {{"ki", "V/(m*s)", Range::non_negative(), kStructDefault, "ki, integral gain (0: no integral)",
      TuneScale::log},
     &PidGains::ki},
    {{"tracking_time_s", "s", Range::non_negative(), kStructDefault,
      "T_t, time constant of the back-calculation anti-windup; > 0 when ki > 0", TuneScale::log},
     &PidGains::tracking_time_s},
    {{"kd", "V*s/m", Range::non_negative(), kStructDefault,
      "kd, gain on the measured velocity error x1d' - x2", TuneScale::log},
     &PidGains::kd}};

/// PID with velocity feedforward and back-calculation anti-windup (Åström & Hägglund):
///   e = x1d − x1,  ė = ẋ1d − x2 (measured velocity),  u_ff = θ2n ẋ1d
///   u = u_ff + kp e + I + kd ė,   İ = ki e + (sat(u) − u)/T_t,  sat = clamp to ±u_limit
/// u_ff is the command that holds the velocity ẋ1d in steady state on the design model (5).
/// Discretisation: explicit Euler at T_s, the output of sample k using I_k. The command returned
/// is u (the actuator clips it); the integrator tracks the clipped value, so it does not wind up.
template <class T>
struct PidLaw {
  struct Params {
    T kp, ki, kd, tracking_time_s, u_limit_V;  // PidGains
    T theta2;                                  // θ2n of the nominal model
    T period;                                  // T_s [s]
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.kp...), f(s.ki...), f(s.kd...), f(s.tracking_time_s...), f(s.u_limit_V...));
      (f(s.theta2...), f(s.period...));
    }
  };
  struct State {
    T integral, integral_out;  // I for the next output; the I the last output used
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.integral...), f(s.integral_out...));
    }
  };

  /// With ki = 0 the integral stays 0 (the update is computed and not taken).
  static T step(const Params& p, State& s, const MeasurementOf<T>& y,
                const ReferenceSample& r) noexcept {
    const T e = r.x_m - y.x1_m;
    const T de = r.v_m_per_s - y.x2_m_per_s;
    const T u = p.theta2 * r.v_m_per_s + p.kp * e + s.integral + p.kd * de;
    s.integral_out = s.integral;
    const T applied = law::clamp(u, -p.u_limit_V, p.u_limit_V);
    const T updated = s.integral + p.period * (p.ki * e + (applied - u) / p.tracking_time_s);
    s.integral = law::select(p.ki > law::splat<T>(0.0), updated, s.integral);
    return u;
  }
};

/// PidLaw for a nominal model, gains and period, checked at construction.
class PidController final : public LawController<PidLaw> {
 public:
  PidController(const Theta& nominal, const PidGains& gains, double period_s);
  const char* name() const noexcept override { return "pid"; }
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;
  const PidGains& gains() const noexcept { return gains_; }

 private:
  PidGains gains_;
};

}  // namespace hyservo
